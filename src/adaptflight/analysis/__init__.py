"""Analysis of designs: loop margins of the cascade and closed-loop maps of a baseline (this
package), time-delay margins by simulation (``delay_margin``), the L1 reference-system design
(``l1_design``, ``augmentation``), Monte Carlo margins (``monte_carlo``), gain searches
(``tuning``) and the structured H-infinity tuning of the baseline cascade
(``structured_tuning``)."""

from adaptflight.analysis.closed_loop import BaselineLoop, baseline_loop
from adaptflight.analysis.loops import AxisLoops, axis_loops, cascade_margins

__all__ = ["AxisLoops", "BaselineLoop", "axis_loops", "baseline_loop", "cascade_margins"]
