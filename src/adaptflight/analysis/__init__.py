"""Analysis: loop margins of the cascade, closed-loop maps of a baseline (more as they land)."""

from adaptflight.analysis.closed_loop import BaselineLoop, baseline_loop
from adaptflight.analysis.loops import AxisLoops, axis_loops, cascade_margins

__all__ = ["AxisLoops", "BaselineLoop", "axis_loops", "baseline_loop", "cascade_margins"]
