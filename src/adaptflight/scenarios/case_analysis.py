"""Analyses of a named case: its time-delay margin by simulation and its L1 filter design.

Used by ``adaptflight tdm`` and ``adaptflight design l1-filter``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from adaptflight.analysis.augmentation import l1_reference_threshold
from adaptflight.analysis.autopilot_loops import rate_loop_margins
from adaptflight.analysis.delay_margin import DelayMarginResult, simulated_delay_margin
from adaptflight.plants import dc8_short_period
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.scenarios.autopilot import AutopilotScenario, autopilot_loop, sim_config
from adaptflight.scenarios.cases import Case, ConfigError
from adaptflight.scenarios.dc8 import DC8Scenario
from adaptflight.scenarios.pitch import PitchScenario, vehicle
from adaptflight.scenarios.pitch_designs import PitchDesign, l1_filter_design, pitch_controller
from adaptflight.signals import DisturbanceStep, Step
from adaptflight.sim import Loop, SimConfig

__all__ = [
    "RATE_TOLERANCE",
    "RateCheck",
    "autopilot_delay_margin",
    "case_delay_margin",
    "case_filter_design",
    "case_rate_loop_margins",
    "check_rate",
]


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
    if isinstance(case.scenario, AutopilotScenario):
        return {"nominal": autopilot_delay_margin(case.scenario, max_delay=max_delay)}
    if not isinstance(case.scenario, PitchScenario):
        raise ConfigError(
            describe_case(case, "a pitch case (pitch-*) or an autopilot case for the delay margin")
        )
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


def autopilot_delay_margin(
    sc: AutopilotScenario, *, max_delay: float = 0.06, t_end: float = 6.0, window: float = 2.0
) -> DelayMarginResult:
    """Time-delay margin of an autopilot case's controller by simulation: the vehicle takes off
    and holds its altitude with no fault, and at 1 s a constant 0.05 N m roll and pitch moment
    (it excites the attitude loops, which symmetry would otherwise leave at rest); every
    candidate extra command delay (multiples of the rate-loop period up to ``max_delay``) runs
    in one batch; a run is stable if it stays ``ok`` and its roll is within 1 deg of level over
    the last ``window`` s (the integrators trim the moment out)."""
    if not (isinstance(max_delay, int | float) and 0 < max_delay <= 0.5):
        raise ConfigError(f"max_delay: value {max_delay!r} is invalid (in (0, 0.5] s)")
    quiet = sc.with_(fault="none", t_end=t_end, t_fault=0.0)
    n = max(1, round(max_delay * quiet.rate))
    kick = tuple(DisturbanceStep(time=1.0, channel=c, value=0.05) for c in (0, 1))
    loop = replace(autopilot_loop(quiet), events=kick)
    return simulated_delay_margin(
        loop, sim_config(quiet), max_extra_samples=n, channel=6, target=0.0, window=window,
        tolerance=math.radians(1.0),
    )  # fmt: skip


def case_rate_loop_margins(case: Case) -> dict:
    """Margins of the linearised rate loops of an autopilot case's baseline (with the real
    command delay, hold and filters): ``analysis.autopilot_loops.rate_loop_margins``."""
    sc = case.scenario
    if not isinstance(sc, AutopilotScenario):
        raise ConfigError(describe_case(case, "an autopilot case (px4-*, ardupilot-*)"))
    v = sc.vehicle_model
    return rate_loop_margins(
        sc.baseline_parts[0], sc.torque_per_unit, inertia=v.inertia, damping=v.damping,
        tau_motor=v.tau_motor, delay_samples=1,
    )  # fmt: skip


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


#: Relative metric change above which a case is flagged as not converged in its step.
RATE_TOLERANCE = 0.02


def _refinements(case: Case, factor: int) -> dict[str, object] | None:
    """Overrides that run ``case`` ``factor`` times finer: the loop rate where the case has one
    (DC-8: controller and plant), else the law's sub-steps and the plant's integration rate;
    None when nothing in the case depends on a step (exact plant, exact law, fixed 100 Hz
    controller of the thesis)."""
    ask = getattr(case.scenario, "refinements", None)
    return None if ask is None else ask(case.design, factor)


@dataclass(frozen=True)
class RateCheck:
    """Metrics of a case at its own step and at ``factors`` times finer steps.

    ``runs`` maps the factor (1 = as registered) to ``(overrides, metrics)``; ``change`` gives per
    metric the largest relative change against factor 1; ``flagged`` the metrics above
    :data:`RATE_TOLERANCE`. ``reason`` says why a case has nothing to refine.
    """

    case_id: str
    runs: dict
    change: dict
    reason: str = ""

    @property
    def flagged(self) -> list[str]:
        return [k for k, v in self.change.items() if not v <= RATE_TOLERANCE]

    @property
    def converged(self) -> bool | None:
        return None if self.reason else not self.flagged


def _relative_change(v0, v) -> float | None:
    """Largest element-wise ``|v - v0| / |v0|``; inf when one value failed (NaN/None) and the
    other did not, 0 when both failed; None if not numeric."""
    a0 = np.asarray(v0, dtype=object).ravel()
    if a0.size == 0 or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in a0):
        return None
    a = np.asarray(v, dtype=object).ravel() if v is not None else np.array([None] * a0.size)
    worst = 0.0
    for x0, x in zip(a0, a, strict=False):
        fin = isinstance(x, int | float) and math.isfinite(x)
        if not math.isfinite(x0) and not fin:  # failed at both rates: consistent
            continue
        if not (fin and math.isfinite(x0)):
            return math.inf
        worst = max(worst, abs(x - x0) / max(abs(x0), 1e-12))
    return worst


def check_rate(case: Case, factors: tuple[int, ...] = (2, 4), base=None) -> RateCheck:
    """Rerun ``case`` at ``factors`` times its rates (``run --check-rate``) and report the change
    of every metric; a run that fails at one rate and not at another counts as an infinite
    change. ``base`` is :func:`run_case` of ``case`` when the caller already ran it (it is
    rerun if the case must change engine)."""
    from adaptflight.scenarios.cases import run_case, with_overrides

    if not factors or any(not isinstance(f, int) or f < 2 for f in factors):
        raise ConfigError(f"factors: value {factors!r} is invalid (integers >= 2)")
    if _refinements(case, 2) is None:
        return RateCheck(case.id, {}, {}, "nothing depends on a step: exact plant and law at the "
                         "thesis's fixed controller rate")  # fmt: skip
    if isinstance(case.scenario, DC8Scenario) and case.scenario.engine != "auto":
        # every factor on the same engine (the refinements run "auto")
        case = with_overrides(case, {"scenario.engine": "auto"}, origin="--check-rate")
        base = None
    base = run_case(case) if base is None else base
    runs = {1: ({}, base.metrics)}
    change: dict[str, float] = {}
    for f in factors:
        ov = _refinements(case, f)
        res = run_case(with_overrides(case, ov, origin="--check-rate"))
        runs[f] = (ov, res.metrics)
        for k, v0 in base.metrics.items():
            rel = _relative_change(v0, res.metrics.get(k))
            if rel is not None:
                change[k] = max(change.get(k, 0.0), rel)
    return RateCheck(case.id, runs, change)
