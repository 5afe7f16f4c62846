"""Analysis of designs: loop margins of the cascade and closed-loop maps of a baseline, time-delay
margins by simulation (``delay_margin``), the L1 reference-system design (``l1_design``,
``augmentation``), designs judged as sampled (``sampled``: ``check_design``) and with frozen
estimates (``frozen``), Monte Carlo margins (``monte_carlo``), failure boundaries
(``boundary``), gain searches (``tuning``), the structured H-infinity tuning of the baseline
cascade (``structured_tuning``), the autopilots' rate loops (``autopilot_loops``) and log
replay and identification (``replay``).

The names below are importable from this package; all but the cascade's loops load their module
on first use (the package import stays cheap for the command line)."""

import importlib

from adaptflight.analysis.closed_loop import BaselineLoop, baseline_loop
from adaptflight.analysis.loops import AxisLoops, axis_loops, cascade_margins

#: public name -> the module defining it (loaded on first access)
_LAZY = {
    **dict.fromkeys(("BaselineAssumptions", "L1ReferenceNorms", "L1ReferenceThreshold",
                     "ObserverL1FilterSweep", "baseline_assumptions", "first_order_filter_ss",
                     "l1_reference_gain", "l1_reference_matrix", "l1_reference_norms",
                     "l1_reference_threshold", "observer_l1_filter_sweep"), "augmentation"),
    **dict.fromkeys(("rate_loop", "rate_loop_margins"), "autopilot_loops"),
    **dict.fromkeys(("BoundaryResult", "failure_boundary"), "boundary"),
    **dict.fromkeys(("DelayMarginResult", "simulated_delay_margin", "simulated_delay_margins"),
                    "delay_margin"),
    **dict.fromkeys(("FrozenLoop", "frozen_at", "frozen_loop"), "frozen"),
    **dict.fromkeys(("FilterCheck", "PerformanceBounds", "ReferenceSystemCheck", "actuator_recast",
                     "filter_check", "l0_delay_margin", "l1_filter", "performance_bounds",
                     "pwc_design_norms", "reference_system_check", "small_gain_condition"),
                    "l1_design"),
    **dict.fromkeys(("MonteCarloMargins", "monte_carlo_margins"), "monte_carlo"),
    **dict.fromkeys(("RateAxisFit", "ShadowReplay", "identify_rate_axis", "shadow_replay"),
                    "replay"),
    **dict.fromkeys(("DesignCheck", "LawCheck", "check_design", "regressor_peaks",
                     "sampled_radius", "tick_spectral_radius"), "sampled"),
    **dict.fromkeys(("LoopWeights", "StructuredTuning", "performance_weight",
                     "robustness_weight", "thesis_weights", "tune_axis"), "structured_tuning"),
    **dict.fromkeys(("Dimension", "GridSearchResult", "OptimizeResult", "grid_search",
                     "optimize"), "tuning"),
}  # fmt: skip

__all__ = ["AxisLoops", "BaselineLoop", "axis_loops", "baseline_loop", "cascade_margins",
           *sorted(_LAZY)]  # fmt: skip


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
