"""The single-axis (pitch) scenarios S1-S4 of thesis Sec. 12.4 and the nominal rows of Ch. 13.

=====  =====================================  ================================  ===============
id     vehicle                                 reference                         disturbance
=====  =====================================  ================================  ===============
S1     nominal                                 10 deg step, unfiltered [A]      none
S2     worst case (Table 12.8)                 10 deg step, unfiltered [A]      none
S3     worst case                              30 deg pulse wave, prefiltered   load from 7 s
S4     worst case                              30 deg pulse wave, prefiltered   30 % thrust loss
                                                                                 of motor 1, 7 s
=====  =====================================  ================================  ===============

Metrics of S3/S4 compare ``Theta`` with the *desired response*: the same vehicle, the same
(nominal) controller, no disturbance (spec part 4 Sec. 9), simulated in the same batch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from adaptflight.controllers.baseline import CascadeAxisController
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.plants.quadrotor import QuadrotorParams, nominal_params, worst_case_params
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.scenarios.outcome import CaseRun
from adaptflight.signals import DisturbanceStep, MotorLoss, PulseWave, Step
from adaptflight.sim import CommandPath, Loop, SimConfig, SimResult, simulate
from adaptflight.sim.metrics import (
    OnlineAbsMax,
    OnlineDisturbanceMetrics,
    disturbance_metrics,
    overshoot,
    settling_time,
)
from adaptflight.validate import integer, number, on_grid, one_of

__all__ = [
    "CALIBRATED_LOAD",
    "PitchScenario",
    "ScenarioOutcome",
    "literal_load",
    "disturbance_event",
    "run_pitch",
    "run_pitch_batch",
    "sample_vehicles",
    "vehicle",
]

#: Load moment that reproduces the nominal row of Table 13.1 (spec part 4 Sec. 8), N m.
CALIBRATED_LOAD = -0.077


def literal_load(params: QuadrotorParams, mass: float = 0.5) -> float:
    """Pitch moment of ``mass`` kg on a rotor tip as printed in Eq. (12.66): ``-m g b/sqrt(2)``."""
    return -mass * params.g * params.arm / math.sqrt(2.0)


def vehicle(case: str) -> QuadrotorParams:
    """``nominal``, ``worst`` (Table 12.8 as printed) or ``worst-5sigma`` (I 0.029, A -0.034)."""
    if case == "nominal":
        return nominal_params()
    if case == "worst":
        return worst_case_params()
    if case == "worst-5sigma":
        w = worst_case_params()
        return w.with_(inertia=(0.029, 0.029, w.inertia[2]), damping=(-0.034, -0.034, w.damping[2]))
    raise ParameterError(describe("vehicle case", "'nominal', 'worst' or 'worst-5sigma'", case))


@dataclass(frozen=True, kw_only=True)
class PitchScenario:
    """A pitch-axis scenario (spec part 4 Sec. 8, 13).

    Attributes
    ----------
    name : str
    vehicle : str
        See :func:`vehicle`.
    reference : str
        ``step`` or ``pulse``.
    amplitude_deg : float
        Reference amplitude, deg.
    prefilter : bool
        Pass the reference through ``2 pi/(s + 2 pi)`` (Eq. (12.65)).
    disturbance : str or None
        ``load``, ``loss`` or None.
    load_moment_mode : str
        ``calibrated`` (-0.077 N m, reproduces Table 13.1) or ``literal`` (Eq. (12.66), -0.971 N m).
    loss_fraction : float
        Thrust lost by motor 1 in ``loss`` (0.3).
    t_dist, t_end : float
        Disturbance onset and duration, s.
    pulse_period, pulse_duty : float
        Pulse wave shape (figure-only in the thesis: [A] 10 s, 50 %).
    u_sat : float or None
        Moment saturation of the inner PID, N m.
    delay_samples : int
        Computation delay ``n`` (nominal 1).
    desired : {"self", "nominal"}
        The *desired response* of the disturbance metrics (undefined in the thesis, spec part 4
        Sec. 9): the same controller without the disturbance (``self``: the error is the
        disturbance's effect alone) or the nominal cascade without it (``nominal``: the error also
        holds the difference of the two controllers' undisturbed responses). Identical for the
        nominal controller. docs/reproduction.md gives the adaptive rows under both.
    """

    name: str
    vehicle: str = "nominal"
    reference: str = "step"
    amplitude_deg: float = 10.0
    prefilter: bool = False
    disturbance: str | None = None
    load_moment_mode: str = "calibrated"
    loss_fraction: float = 0.3
    t_dist: float = 7.0
    t_end: float = 10.0
    pulse_period: float = 10.0
    pulse_duty: float = 0.5
    u_sat: float | None = None
    delay_samples: int = 1
    desired: str = "self"

    def __post_init__(self):
        vehicle(self.vehicle)
        one_of("desired", self.desired, ("self", "nominal"))
        one_of("reference", self.reference, ("step", "pulse"))
        one_of("disturbance", self.disturbance, (None, "load", "loss"))
        one_of("load_moment_mode", self.load_moment_mode, ("calibrated", "literal"))
        one_of("prefilter", self.prefilter, (True, False))
        # the pitch model is linear about hover: beyond +-90 deg it means nothing
        number("amplitude_deg", self.amplitude_deg, lo=-90.0, hi=90.0, unit="deg")
        number("loss_fraction", self.loss_fraction, lo=0.0, hi=1.0, hi_open=True)
        number("t_end", self.t_end, lo=0.0, lo_open=True, unit="s")
        number("t_dist", self.t_dist, lo=0.0, unit="s")
        for name in ("t_end", "t_dist"):  # controller ticks are 0.01 s (Sec. 12.2.4)
            on_grid(name, getattr(self, name), 0.01)
        if self.disturbance is not None and not self.t_dist < self.t_end:
            raise ParameterError(describe("t_dist", f"before t_end = {self.t_end}", self.t_dist))
        number("pulse_period", self.pulse_period, lo=0.0, lo_open=True, unit="s")
        on_grid("pulse_period", self.pulse_period, 0.01)
        number("pulse_duty", self.pulse_duty, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
        if self.u_sat is not None:
            number("u_sat", self.u_sat, lo=0.0, lo_open=True, unit="N m")
        integer("delay_samples", self.delay_samples, lo=0, hi=100)

    def with_(self, **changes) -> PitchScenario:
        return replace(self, **changes)

    # -- the scenario protocol (adaptflight.scenarios.outcome.CaseScenario) --------------------

    #: Logged channels per run, an upper bound for the memory estimate.
    log_channels = 24

    def log_ticks(self) -> float:
        """Logged ticks of a case run: the disturbed run and its twin at 100 Hz."""
        return 2 * self.t_end * 100

    def case_controller(self, design=None):
        """The controller a case of this scenario flies (the baseline without a design)."""
        from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

        d = design or PitchDesign(scheme="baseline")
        return pitch_controller(d, prefilter=self.prefilter, u_sat=self.u_sat)

    def refinements(self, design, factor: int) -> dict | None:
        """Overrides that run a case ``factor`` times finer (``run --check-rate``), or None
        when nothing in it depends on a step."""
        # the exact plant and the thesis's fixed 100 Hz controller: only the laws' sub-steps
        if design is None or design.scheme not in ("mrac", "l1"):
            return None
        return {"design.law_substeps": design.law_substeps * factor}

    def export_signals(self) -> dict:
        """What the exported augmentation's inputs are, in this kind's units."""
        return {"u_b": "[M]: the baseline's pitch moment, N m",
                "x": "[q]: the pitch rate, rad/s (body axis, nose up positive)"}  # fmt: skip

    def case_run(self, design=None, controller=None) -> CaseRun:
        """Run the scenario with ``design``: the thesis metrics (Table 13.2) of the run."""
        from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

        d = design or PitchDesign(scheme="baseline")
        desired = None
        if d.scheme.startswith("backstepping") and self.desired == "nominal":
            desired = pitch_controller(d.with_(scheme="backstepping"), prefilter=self.prefilter)
        ctrl = self.case_controller(d) if controller is None else controller
        out = run_pitch(self, ctrl, desired=desired)
        met = {k: float(np.ravel(v)[0]) for k, v in out.metrics.items()}
        return CaseRun(met, out.result, (out.result.status,))

    #: The metrics of :meth:`run_batch` (the disturbance metrics of Table 13.2).
    batch_metric_keys = (
        "reaction_time_s", "max_error_deg", "mean_error_deg", "observer_error_max_rad_s",
    )  # fmt: skip

    def monte_carlo_reason(self) -> str | None:
        """None if a Monte Carlo of this scenario is defined, else why not."""
        if self.disturbance in ("load", "loss"):
            return None
        return f"a disturbance case (load or loss; this one is {self.disturbance!r})"

    def sample(self, n: int, rng: np.random.Generator) -> dict:
        """``n`` uncertain vehicles (:func:`sample_vehicles` of the scenario's vehicle)."""
        return sample_vehicles(rng, n, self.vehicle)

    def run_batch(self, design, vehicles: dict) -> dict:
        """The batch of ``vehicles`` (:meth:`sample`) with ``design``: ``{metric: (n,),
        "status": (n,)}``."""
        return run_pitch_batch(self, self.case_controller(design), vehicles)


@dataclass(frozen=True)
class ScenarioOutcome:
    """Result of :func:`run_pitch`: the simulation (run 0 disturbed, run 1 desired) and metrics."""

    scenario: PitchScenario
    result: SimResult
    metrics: dict


def _reference(sc: PitchScenario):
    amp = math.radians(sc.amplitude_deg)
    if sc.reference == "step":
        return Step(amplitude=amp)
    return PulseWave(period=sc.pulse_period, duty=sc.pulse_duty, amplitude=amp)


#: disturbance_metrics' keys -> the unit-keyed names every layer uses (API, CLI, campaigns)
_DIST_KEYS = {
    "reaction_time": "reaction_time_s",
    "max_error": "max_error_deg",
    "average_error": "mean_error_deg",
}


def disturbance_event(sc: PitchScenario, params: QuadrotorParams, on: np.ndarray):
    """The fault of a disturbance scenario, applied to the runs where ``on`` is 1 (``(n_runs,)``
    of 0/1): the load moment (calibrated or Eq. (12.66)) or the thrust loss of motor 1."""
    if sc.disturbance == "load":
        m = CALIBRATED_LOAD if sc.load_moment_mode == "calibrated" else literal_load(params)
        return DisturbanceStep(time=sc.t_dist, value=m * on)
    return MotorLoss(time=sc.t_dist, motor=1, fraction=sc.loss_fraction * on)


def run_pitch(
    sc: PitchScenario, controller=None, *, extra_delay_samples: int = 0, desired=None
) -> ScenarioOutcome:
    """Simulate a scenario with ``controller`` (default: the nominal cascade).

    For a disturbance scenario the batch holds two runs: run 0 with the disturbance, run 1 the
    same controller without it. The *desired response* is run 1 (``sc.desired = "self"``) or
    the nominal cascade, or the ``desired`` controller (e.g. an untouched backstepping baseline),
    without the disturbance (``sc.desired = "nominal"``).
    Metrics carry their unit in the key, as everywhere (``reaction_time_s``, ``max_error_deg``,
    ``mean_error_deg``; ``settling_time_s``, ``overshoot_pct`` without a disturbance); they are
    NaN if a run failed. ``observer_error_max_rad_s`` is ``sup |e|`` of an augmented
    controller's observer/predictor over the whole run (rad/s, run 0).
    """
    params = vehicle(sc.vehicle)
    nominal_ctrl = CascadeAxisController(
        u_sat=sc.u_sat, prefilter_bandwidth=2 * math.pi if sc.prefilter else None
    )
    if desired is not None:
        nominal_ctrl = desired
    if sc.desired == "self" and desired is not None:
        raise ParameterError(describe("desired", "None when scenario.desired = 'self'", desired))
    ctrl = nominal_ctrl if controller is None else controller
    cfg = SimConfig(t_end=sc.t_end)
    cmd = CommandPath(delay_samples=sc.delay_samples, extra_delay_samples=extra_delay_samples)
    plant = PitchAxisPlant(params=params)
    ref = _reference(sc)
    if sc.disturbance is None:
        res = simulate(Loop(plant=plant, controller=ctrl, reference=ref, command=cmd), cfg)
        th = np.degrees(res["y"][:, :, 0])
        amp = sc.amplitude_deg
        met = {
            "settling_time_s": settling_time(res.t, th, final=amp),
            "overshoot_pct": overshoot(th, final=amp),
        }
        return ScenarioOutcome(sc, res, _failed_nan(met, res.ok[0]))
    ev = disturbance_event(sc, params, np.array([1.0, 0.0]))
    res = simulate(
        Loop(plant=plant, controller=ctrl, reference=ref, command=cmd, events=(ev,)), cfg, n_runs=2
    )
    if sc.desired == "nominal" and (controller is not None or desired is not None):
        des = simulate(Loop(plant=plant, controller=nominal_ctrl, reference=ref, command=cmd), cfg)
        y_des = des["y"][0, :, 0]
    else:  # "self", or the nominal controller itself: run 1 of the batch
        y_des = res["y"][1, :, 0]
    met = disturbance_metrics(
        res.t, res["y"][:1, :, 0], y_des[None], sc.t_dist, scale=180 / math.pi
    )
    out = {_DIST_KEYS[k]: float(v[0]) for k, v in met.items()}
    if "e" in res.signals:
        out["observer_error_max_rad_s"] = float(np.nanmax(np.abs(res["e"][0])))
    # a failed desired response makes the error meaningless too (it may diverge identically)
    return ScenarioOutcome(sc, res, _failed_nan(out, bool(res.ok.all())))


def _failed_nan(metrics: dict, ok: bool) -> dict:
    """Metrics of a run that is not ok are NaN: a diverged run must never look good."""
    return metrics if ok else {k: float("nan") for k in metrics}


_VEHICLE_FIELDS = ("inertia", "damping", "tau_motor", "effectiveness")


def sample_vehicles(rng: np.random.Generator, n: int, case: str = "nominal") -> dict:
    """``n`` uncertain pitch axes for :func:`run_pitch_batch`, drawn from the thesis's model
    (Table 12.1, Sec. 12.3.3: 5-sigma truncated normals, uniform motor lag): per-run
    ``inertia``, ``damping``, ``tau_motor`` and ``effectiveness`` (the K_T ratio times the
    effectiveness of vehicle ``case``)."""
    from adaptflight.plants.uncertainty import UncertaintyModel

    draw = UncertaintyModel().sample(rng, n)
    return {
        "inertia": draw["inertia"][:, 1],
        "damping": draw["damping"][:, 1],
        "tau_motor": draw["tau_motor"],
        "effectiveness": draw["k_thrust_ratio"] * vehicle(case).effectiveness,
    }


def run_pitch_batch(
    sc: PitchScenario,
    controller=None,
    vehicles: dict | None = None,
    *,
    desired=None,
    n_runs: int | None = None,
) -> dict[str, np.ndarray]:
    """Metrics of a disturbance scenario for ``n`` runs at once (Monte Carlo, campaigns, grids).

    Parameters
    ----------
    sc : PitchScenario
        With ``disturbance`` "load" or "loss".
    controller : controller, optional
        Default the nominal cascade; its per-run parameters (if any) must have length ``n``.
    vehicles : dict of str -> ndarray (n,), optional
        Per-run pitch-axis ``inertia``, ``damping``, ``tau_motor``, ``effectiveness`` (missing
        ones from ``sc.vehicle``); default one vehicle for all runs.
    desired : controller, optional
        As in :func:`run_pitch` (with ``sc.desired = "nominal"``).
    n_runs : int, optional
        ``n`` when no per-run vehicle sets it (e.g. a gain grid); default the vehicles' length,
        else 1.

    Returns
    -------
    dict of str -> ndarray (n,)
        ``reaction_time_s``, ``max_error_deg``, ``mean_error_deg``, ``observer_error_max_rad_s``
        (rad/s, nan without an observer), all nan for a failed run, and ``status`` (a run fails
        if its disturbed or its desired run fails; the batch never raises for one run).
    """
    if sc.disturbance not in ("load", "loss"):
        raise ParameterError(
            describe("disturbance", "'load' or 'loss' for a batch", sc.disturbance)
        )
    vehicles = dict(vehicles or {})
    unknown = sorted(set(vehicles) - set(_VEHICLE_FIELDS))
    if unknown:
        raise ParameterError(describe("vehicles", f"keys among {_VEHICLE_FIELDS}", unknown))
    n = max((np.size(v) for v in vehicles.values()), default=n_runs or 1)
    if n_runs is not None and n_runs != n:
        raise DimensionError(describe("n_runs", f"the vehicles' length {n}", n_runs))
    veh = {k: np.broadcast_to(v, (n,)) for k, v in vehicles.items()}
    params = vehicle(sc.vehicle)
    nominal_ctrl = CascadeAxisController(
        u_sat=sc.u_sat, prefilter_bandwidth=2 * math.pi if sc.prefilter else None
    )
    ctrl = nominal_ctrl if controller is None else controller
    if desired is not None:
        nominal_ctrl = desired
    # "self": run i disturbed, run n + i its undisturbed twin (same vehicle); "nominal": the
    # disturbed runs only, the desired response from the nominal controller
    twins = not (sc.desired == "nominal" and (controller is not None or desired is not None))
    reps = 2 if twins else 1
    plant = PitchAxisPlant(params=params, **{k: np.tile(v, reps) for k, v in veh.items()})
    on = np.r_[np.ones(n), np.zeros(n)] if twins else np.ones(n)
    # metrics online: nothing is logged for the batch (memory O(n), not O(n * n_ticks))
    cfg = SimConfig(t_end=sc.t_end, log=())
    cmd = CommandPath(delay_samples=sc.delay_samples)
    ref = _reference(sc)
    loop = Loop(plant=plant, controller=ctrl, reference=ref, command=cmd)
    y_des = None
    if not twins:  # one desired run serves all when the vehicle is common
        n_des = n if veh else 1
        des = simulate(
            replace(loop, controller=nominal_ctrl), replace(cfg, log=("y",)), n_runs=n_des
        )
        y_des = des["y"][:, :, 0]
        ok_des = np.broadcast_to(des.ok, (n,))
        st_des = np.broadcast_to(des.status, (n,))
    online = (
        OnlineDisturbanceMetrics("dist", n=n, t0=sc.t_dist, scale=180 / math.pi, desired=y_des),
        OnlineAbsMax("obs", signal="e", n=n),
    )
    res = simulate(
        replace(loop, events=(disturbance_event(sc, params, on),)), cfg, n_runs=reps * n,
        metrics=online,
    )  # fmt: skip
    status = res.status[:n]
    if twins:
        ok_des, st_des = res.ok[n:], res.status[n:]
    ok = res.ok[:n] & ok_des
    dist = res.metrics["dist"]
    out = {
        key: np.where(ok, dist[:, j], np.nan)
        for j, key in enumerate(("reaction_time_s", "max_error_deg", "mean_error_deg"))
    }
    out["observer_error_max_rad_s"] = np.where(ok, res.metrics["obs"], np.nan)
    out["status"] = np.where(status != "ok", status, st_des).astype(str)
    return out
