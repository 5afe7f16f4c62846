"""Batched evaluators of the pitch-axis adaptive designs for grid searches (analysis.tuning).

Each evaluator maps a batch of gain points to metrics with one simulation batch (per-run gains
through ``AdaptiveLaw.run_gamma``):

* :func:`disturbance_evaluator`: S3/S4 on the worst-case vehicle; ``e_inf`` = sup |e| of the
  observer (rad/s; the thesis's criterion, Sec. 13.2.4), ``max_error_deg`` = peak
  ``|Theta - Theta_des|`` after the onset with the nominal cascade's undisturbed response as
  ``Theta_des`` (``PitchScenario.desired = "nominal"``).
* :func:`delay_margin_evaluator`: the simulated time-delay margin of every point (points x
  candidate delays in one batch), ``tdm_s``.
"""

from __future__ import annotations

import math

import numpy as np

from adaptflight.analysis.delay_margin import simulated_delay_margins
from adaptflight.errors import ParameterError, describe
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.scenarios.pitch import run_pitch_batch, vehicle
from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
from adaptflight.scenarios.registry import get_scenario
from adaptflight.signals import Step
from adaptflight.sim import Loop, SimConfig

__all__ = ["GAIN_AXES", "delay_margin_evaluator", "disturbance_evaluator", "thesis_gain_axes"]

#: Gain names of each scheme, in :class:`PitchDesign` order.
GAIN_AXES = {"mrac": ("g1", "g2", "g3", "g4"), "l1": ("g1", "g2", "g3", "g4", "g5")}


def thesis_gain_axes(scheme: str = "mrac", n: int = 10) -> dict[str, np.ndarray]:
    """``np.logspace(-4, 1, n)`` for every gain of ``scheme`` (Sec. 13.2.4)."""
    if scheme not in GAIN_AXES:
        raise ParameterError(describe("scheme", f"one of {sorted(GAIN_AXES)}", scheme))
    return {k: np.logspace(-4, 1, n) for k in GAIN_AXES[scheme]}


def _design(scheme: str, points: dict, base: PitchDesign | None) -> tuple[PitchDesign, int]:
    names = GAIN_AXES[scheme]
    missing = [k for k in names if k not in points]
    if missing:
        raise ParameterError(describe("points", f"values for {names}", sorted(points)))
    n = int(np.size(points[names[0]]))
    d = (base or PitchDesign(scheme=scheme)).with_(
        scheme=scheme, gammas=tuple(np.asarray(points[k], float) for k in names)
    )
    return d, n


def disturbance_evaluator(scenario: str = "S4", scheme: str = "mrac", base=None):
    """Evaluator of ``scheme`` in the registered pitch ``scenario`` (S3 or S4)."""
    sc = get_scenario(scenario)
    if getattr(sc, "disturbance", None) not in ("load", "loss"):
        raise ParameterError(
            describe("scenario", "a pitch disturbance scenario (S3, S4)", scenario)
        )
    sc = sc.with_(desired="nominal")  # one desired response (the nominal cascade) for all points

    def evaluate(points: dict) -> dict[str, np.ndarray]:
        d, n = _design(scheme, points, base)
        ctrl = pitch_controller(d, prefilter=sc.prefilter, u_sat=sc.u_sat)
        met = run_pitch_batch(sc, ctrl, n_runs=n)
        ok = met["status"] == "ok"
        return {
            "e_inf": np.where(ok, met["observer_error_max_rad_s"], np.inf),
            "max_error_deg": np.where(ok, met["max_error_deg"], np.inf),
        }

    return evaluate


def delay_margin_evaluator(
    scheme: str = "mrac",
    case: str = "worst",
    *,
    max_extra: int = 20,
    subdivide: int = 2,
    t_end: float = 40.0,
    band: float = 0.05,
    window: float = 5.0,
    base=None,
):
    """Evaluator of the simulated time-delay margin ``tdm_s`` of each gain point.

    :func:`~adaptflight.analysis.delay_margin.simulated_delay_margins` of a 10-deg step
    (final value within ``band`` over the last ``window`` s), candidates ``0 .. max_extra`` fine
    ticks of ``ts / subdivide``; all points x candidates run as one batch.
    """
    m = max_extra + 1

    def evaluate(points: dict) -> dict[str, np.ndarray]:
        d, n = _design(scheme, points, base)
        rep = {k: np.repeat(np.asarray(points[k], float), m) for k in GAIN_AXES[scheme]}
        d = d.with_(gammas=tuple(rep[k] for k in GAIN_AXES[scheme]))
        loop = Loop(
            plant=PitchAxisPlant(params=vehicle(case)),
            controller=pitch_controller(d, prefilter=False),
            reference=Step(amplitude=math.radians(10.0)),
        )
        margin, *_ = simulated_delay_margins(
            loop, SimConfig(t_end=t_end), n, max_extra_samples=max_extra, band=band,
            window=window, subdivide=subdivide,
        )  # fmt: skip
        return {"tdm_s": margin}

    return evaluate
