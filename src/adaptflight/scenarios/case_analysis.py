"""Analyses of a named case: its time-delay margin by simulation and its L1 filter design.

Used by ``adaptflight tdm`` and ``adaptflight design l1-filter``.
"""

from __future__ import annotations

import math

import numpy as np

from adaptflight.analysis.augmentation import l1_reference_threshold
from adaptflight.analysis.delay_margin import DelayMarginResult, simulated_delay_margin
from adaptflight.plants import dc8_short_period
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.scenarios.cases import Case, ConfigError
from adaptflight.scenarios.dc8 import DC8Scenario
from adaptflight.scenarios.pitch import PitchScenario, vehicle
from adaptflight.scenarios.pitch_designs import PitchDesign, l1_filter_design, pitch_controller
from adaptflight.signals import Step
from adaptflight.sim import Loop, SimConfig

__all__ = ["case_delay_margin", "case_filter_design"]


def case_delay_margin(
    case: Case,
    vehicles: tuple[str, ...] = ("nominal", "worst"),
    *,
    resolution: float = 0.005,
    max_delay: float = 0.1,
    t_end: float = 40.0,
) -> dict[str, DelayMarginResult]:
    """Time-delay margin of a pitch case's controller (Table 13.12 procedure: a 10-deg step,
    all candidate delays in one batch, final value within 5 % over the last 5 s).

    ``resolution`` is 0.01 s (the controller period) or 0.005 s; ``vehicles`` are names of
    :func:`~adaptflight.scenarios.vehicle` (``worst`` = the minimum-phase-margin case).
    """
    if not isinstance(case.scenario, PitchScenario):
        raise ConfigError(describe_case(case, "a pitch case (pitch-*) for the delay margin"))
    if not (isinstance(resolution, int | float) and resolution in (0.01, 0.005)):
        raise ConfigError(f"resolution: value {resolution!r} is invalid (0.01 or 0.005 s)")
    sub = round(0.01 / resolution)
    if not (isinstance(max_delay, int | float) and 0 < max_delay <= 1.0):
        raise ConfigError(f"max_delay: value {max_delay!r} is invalid (in (0, 1] s)")
    if not (isinstance(t_end, int | float) and 10.0 <= t_end <= 600.0):
        raise ConfigError(f"t_end: value {t_end!r} is invalid (in [10, 600] s)")
    n = round(max_delay / resolution)
    ctrl = pitch_controller(case.design or PitchDesign(scheme="baseline"), prefilter=False)
    out = {}
    for v in vehicles:
        loop = Loop(
            plant=PitchAxisPlant(params=vehicle(v)),
            controller=ctrl,
            reference=Step(amplitude=math.radians(10.0)),
        )
        out[v] = simulated_delay_margin(
            loop, SimConfig(t_end=t_end), max_extra_samples=n, subdivide=sub
        )
    return out


def describe_case(case: Case, rule: str) -> str:
    return f"scenario: value {case.id!r} is invalid ({rule})"


def case_filter_design(case: Case) -> dict:
    """The L1 filter design behind a case.

    * pitch L1 cases: ``||G_d G_1||_L1`` against ``K`` (Fig. 13.6), the K where ``G_d G_1`` and
      ``C(s)`` lose stability, and the norm at the case's K;
    * DC-8 L1 cases: the reference-system thresholds of Theorem 10.4.2 (Figs. 10.1, 10.2) with
      the stated ``lambda~ = Lambda - 1`` and the sign that reproduces the printed numbers.
    """
    sc = case.scenario
    if isinstance(sc, PitchScenario) and case.design is not None and case.design.scheme == "l1":
        K = np.unique(np.r_[np.linspace(0.1, 80.0, 800), case.design.K])
        sw = l1_filter_design(K)
        i = int(np.flatnonzero(K == case.design.K)[0])
        finite = np.isfinite(sw.norm)
        j = int(np.nanargmin(np.where(finite, sw.norm, np.nan)))
        edge = j == 0 or j == int(np.flatnonzero(finite)[-1])
        return {
            "kind": "pitch L1 (Sec. 13.3.1, Fig. 13.6)",
            "K": float(case.design.K),
            "norm_GdG1_at_K": float(sw.norm[i]),
            "K_GdG1_unstable": sw.K_unstable,
            "K_filter_unstable": sw.K_filter_unstable,
            "K_min_norm_on_grid": float(K[j]),
            "min_norm_on_grid": float(sw.norm[j]),
            # a minimum on the grid's edge is where the search stopped, not an optimum
            "minimum": "at the grid edge (no interior optimum on the grid)"
            if edge
            else "interior optimum",
            "curve": {"K": sw.K.tolist(), "norm": [float(x) for x in sw.norm]},
        }
    if isinstance(sc, DC8Scenario) and sc.design == "l1":
        sp = dc8_short_period()
        theta, lam = sp.thesis_uncertainty
        R = sp.thesis_baseline()
        grid = np.linspace(1, 400, 400)

        def k_min(lam_t, th):
            return l1_reference_threshold(sp.A, sp.B, sp.C, R, lam_t, th, grid).K_min

        return {
            "kind": "DC-8 augmented L1 (Thm 10.4.2, Figs. 10.1-10.2)",
            "K": float(sc.K),
            "K_min_Lambda_0.5_stated": k_min(-0.5, [-50, -50]),
            "K_min_Lambda_0.5_flipped_sign": k_min(0.5, [-50, -50]),
            "K_min_Lambda_1": k_min(0.0, [-50, -50]),
            "K_min_true_values_stated": k_min(-0.5, lam * np.asarray(theta)),
            "K_min_true_values_flipped_sign": k_min(0.5, lam * np.asarray(theta)),
        }
    raise ConfigError(describe_case(case, "an L1 case (pitch-*-l1 or aircraft-l1-*)"))
