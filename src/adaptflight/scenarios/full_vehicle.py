"""The full 6-DOF vehicle with L1 augmentation on the three attitude axes (thesis Sec. 13.4).

Scenario FS1: climb to 1 m from t = 0; at ``t_loss`` (7 s) motor ``motor`` (1 [A]: the text says
the second, the captions the first) loses ``loss`` (50 %) of its thrust; 15 s. Baseline: the
position/velocity loops of :class:`~adaptflight.controllers.baseline.PositionController` (their
gains are not given by the thesis [A]) around the thesis's attitude cascade, untouched. With
``adaptive=True`` one L1 block per axis (Sec. 13.3 design, ``f(omega)`` neglected so the axes are
decoupled; X/Y with the X/Y bounds of Eq. (13.27), Z with the Z ones) augments the three moments
only; the thrust is not adapted. Sensor noise [A] (levels not given): 0.01 m, 0.02 m/s,
0.2 deg, 0.01 rad/s, white at 100 Hz.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from adaptflight.controllers import ActuatorModel, Allocated, Augmented, AxisWise
from adaptflight.controllers.allocation import WrenchAllocator
from adaptflight.controllers.baseline import AttitudeCascade3, PositionController
from adaptflight.errors import ParameterError, describe
from adaptflight.plants.quadrotor import Quadrotor6DOF, nominal_params
from adaptflight.scenarios.envelope import FAMILIES, ground_contact
from adaptflight.scenarios.outcome import CaseRun
from adaptflight.scenarios.pitch_designs import PitchDesign, adaptive_part
from adaptflight.signals import MotorLoss
from adaptflight.signals.events import PayloadAttach
from adaptflight.sim import CommandPath, Loop, Measurement, SimConfig, SimResult, simulate
from adaptflight.validate import integer, number, on_grid, one_of

__all__ = [
    "FULL_VEHICLE_METRIC_KEYS",
    "FullVehicleOutcome",
    "FullVehicleScenario",
    "full_vehicle_boundary",
    "full_vehicle_loop",
    "run_full_vehicle_family",
    "NOISE_STD",
    "full_vehicle_controller",
    "run_full_vehicle",
]


@functools.cache
def _thesis_motor() -> tuple[float, float]:
    """``(omega_max, thrust_curve)`` of the thesis vehicle file (assumed values, see it)."""
    from adaptflight.io import load_vehicle  # io sits below scenarios (architecture.md)

    v = load_vehicle("thesis")
    return float(v.omega_max), float(v.thrust_curve)


#: Measurement noise (1 sigma) of the 12 outputs [A].
NOISE_STD = np.array([0.01] * 3 + [0.02] * 3 + [math.radians(0.2)] * 3 + [0.01] * 3)


@dataclass(frozen=True, kw_only=True)
class FullVehicleScenario:
    """FS1 of Sec. 13.4.

    Parameters
    ----------
    adaptive : bool
        L1 augmentation on the three axes.
    noise : bool
        Sensor noise :data:`NOISE_STD` (seeded by ``seed``).
    motor : int
        Failing motor, 1-4.
    loss : float
        Thrust fraction lost, in [0, 1).
    t_loss, t_end : float
        Fault time and duration, s.
    altitude : float
        Commanded altitude, m.
    scheme : str
        Adaptive scheme per axis (``l1`` as the thesis; ``mrac`` or ``l1pwc`` also work).
    seed : int
        Noise seed.
    plant_rate : int
        RK4 rate of the 6-DOF plant, Hz (a multiple of the 100 Hz controller).
    law_substeps : int
        Sub-steps of each axis's predictor and laws per period (mrac, l1).
    gust : float
        Amplitude (m/s) of a 1-cosine gust toward North over ``gust_duration`` s from
        ``t_loss``, with aerodynamic drag on (coefficients of ``data/vehicles/thesis.toml``
        [aero], assumed: the thesis models none); 0 (default): no wind, no drag, the thesis.
    gust_duration : float
        s.
    payload_mass, payload_offset : float
        A payload (kg) hung ``payload_offset`` m ahead of the centre of gravity at ``t_loss``
        (:class:`~adaptflight.signals.events.PayloadAttach`); 0 (default): none.
    sensors : bool
        IMU noise and a Mahony estimator in the loop (the noise densities of
        :mod:`adaptflight.scenarios.autopilot`'s ``sensors``, at 100 Hz) [A]; default off.
    motor_limits : bool
        Motor speeds limited to ``[omega_min, omega_max]`` of ``data/vehicles/thesis.toml``
        (``omega_max`` assumed: the thesis gives none and its loop never saturates): the thesis
        mixer becomes a :class:`~adaptflight.controllers.allocation.WrenchAllocator` in front
        of per-motor commands, which reports the moments it could not deliver. Default off.
    saturation_feedback : {"both", "baseline", "augmentation", "none"}
        With ``motor_limits``, where the report goes: the baseline's rate PIDs (anti-windup on
        the delivered moments) and/or the augmentation (which then sees the delivered baseline
        share: the measured-deficiency hedge). ``none``: the limits act unseen, as in the
        plant's wrench mode.
    omega_min : float
        Idle speed with ``motor_limits``, rad/s.
    k_aw : float
        Back-calculation gain of the rate PIDs, 1/s (the thesis's ``T_f`` = 0.01 by default,
        which is too weak to matter; e.g. 10 to see the anti-windup act).
    """

    adaptive: bool = True
    noise: bool = False
    motor: int = 1
    loss: float = 0.5
    t_loss: float = 7.0
    t_end: float = 15.0
    altitude: float = 1.0
    scheme: str = "l1"
    seed: int = 0
    plant_rate: int = 1000
    law_substeps: int = 1
    gust: float = 0.0
    gust_duration: float = 2.0
    payload_mass: float = 0.0
    payload_offset: float = 0.05
    sensors: bool = False
    motor_limits: bool = False
    saturation_feedback: str = "both"
    omega_min: float = 0.0
    k_aw: float = 0.01

    def __post_init__(self):
        one_of("motor_limits", self.motor_limits, (True, False))
        one_of("saturation_feedback", self.saturation_feedback,
               ("both", "baseline", "augmentation", "none"))  # fmt: skip
        number("omega_min", self.omega_min, lo=0.0, hi=_thesis_motor()[0], hi_open=True,
               unit="rad/s")  # fmt: skip
        if self.omega_min > 0 and not self.motor_limits:
            raise ParameterError(
                describe("omega_min", "0 unless motor_limits is true", self.omega_min)
            )
        number("k_aw", self.k_aw, lo=0.0, hi=1e4, unit="1/s")
        number("payload_mass", self.payload_mass, lo=0.0, hi=100.0, unit="kg")
        number("payload_offset", self.payload_offset, lo=-2.0, hi=2.0, unit="m")
        one_of("sensors", self.sensors, (True, False))
        number("gust", self.gust, lo=0.0, hi=50.0, unit="m/s")
        number("gust_duration", self.gust_duration, lo=0.0, lo_open=True, hi=60.0, unit="s")
        integer("plant_rate", self.plant_rate, lo=100, hi=100_000)
        if self.plant_rate % 100:
            raise ParameterError(
                describe("plant_rate", "a multiple of the 100 Hz controller rate", self.plant_rate)
            )
        integer("law_substeps", self.law_substeps, lo=1, hi=10_000)
        if self.law_substeps != 1 and self.scheme == "l1pwc":
            raise ParameterError(
                describe(
                    "law_substeps", "1 for scheme 'l1pwc' (exact at the tick)", self.law_substeps
                )  # fmt: skip
            )
        one_of("adaptive", self.adaptive, (True, False))
        one_of("noise", self.noise, (True, False))
        one_of("scheme", self.scheme, ("l1", "mrac", "l1pwc"))
        one_of("motor", self.motor, (1, 2, 3, 4))
        number("loss", self.loss, lo=0.0, hi=1.0, hi_open=True)
        number("t_end", self.t_end, lo=0.0, lo_open=True, unit="s")
        number("t_loss", self.t_loss, lo=0.0, hi=self.t_end, hi_open=True, unit="s")
        number("altitude", self.altitude, lo=0.0, lo_open=True, hi=1000.0, unit="m")
        integer("seed", self.seed, lo=0)
        for name in ("t_loss", "t_end"):  # the 100 Hz tick grid
            on_grid(name, getattr(self, name), 0.01)

    # -- the scenario protocol (adaptflight.scenarios.outcome.CaseScenario) --------------------

    log_channels = 96

    def log_ticks(self) -> float:
        return 2 * self.t_end * 100

    def case_controller(self, design=None):
        return full_vehicle_controller(self)

    def refinements(self, design, factor: int) -> dict | None:
        """Overrides that run a case ``factor`` times finer (``run --check-rate``), or None
        when nothing in it depends on a step."""
        out = {"scenario.plant_rate": self.plant_rate * factor}
        if self.adaptive and self.scheme in ("mrac", "l1"):
            out["scenario.law_substeps"] = self.law_substeps * factor
        return out

    def export_signals(self) -> dict:
        """What the exported augmentation's inputs are, in this kind's units."""
        return {"u_b": "[T, L, M, N]: the cascade's thrust, N, and roll, pitch, yaw moments, "
                       "N m (FRD body axes); T is passed through",
                "x": "[p, q, r]: body rates, rad/s (FRD)"}  # fmt: skip

    def case_run(self, design=None, controller=None) -> CaseRun:
        """The fault's metrics (peak attitude error, altitude drop, drift...)."""
        out = run_full_vehicle(self, controller=controller)
        met = {k: v for k, v in out.metrics.items() if k != "status"}
        return CaseRun(met, out.result, (out.result.status,))

    #: The controller's loop rate, Hz (the unit of the ``delay`` family), and whether a failure
    #: boundary may sample vehicles (``n_mc``): the thesis vehicle has no uncertainty model.
    loop_rate = 100
    boundary_monte_carlo = False

    def boundary(self, scheme: str, family: str, metric: str, limit: float, lo: float,
                 hi: float, *, n_mc: int = 0, steps: int = 3):  # fmt: skip
        """The failure boundary of ``scheme`` (``baseline`` or an adaptive scheme) for
        ``family`` (:func:`full_vehicle_boundary`); ``n_mc`` must be 0."""
        if n_mc:
            raise ParameterError(describe("n_mc", "0 for the thesis vehicle's cases", n_mc))
        one = replace(self, adaptive=scheme != "baseline",
                      scheme=self.scheme if scheme == "baseline" else scheme)  # fmt: skip
        return full_vehicle_boundary(one, family, metric, limit, lo, hi, steps=steps)


@dataclass(frozen=True)
class FullVehicleOutcome:
    """``result`` and the metrics of Figs. 13.17-13.20.

    ``metrics``: ``position_error_max_m`` (sup ``||p_ref - p||_2`` over the run, Eq. (13.58)-
    (13.60)), ``altitude_drop_m`` (largest fall below the commanded altitude after the fault),
    ``horizontal_drift_m`` (largest North/East excursion after the fault), and with adaptation
    ``observer_error_max_rad_s`` (per axis p, q, r); with ``motor_limits``
    ``motor_saturation_pct`` (share of the ticks after the fault with an undelivered wrench).
    """

    scenario: FullVehicleScenario
    result: SimResult
    metrics: dict


def full_vehicle_controller(sc: FullVehicleScenario, imu_scale=1.0):
    """The controller of FS1: the position/attitude cascade, with the three-axis L1 if adaptive
    (behind the IMU and estimator with ``sensors``; ``imu_scale`` multiplies its noise, scalar or
    one per run)."""
    ctrl = _controller(sc)
    if not sc.sensors:
        return ctrl
    from adaptflight.controllers.estimation import Estimated, IMUModel, MahonyFilter

    scale = math.sqrt(100 / 250.0)  # the x500 SDF's per-sample sigma is at 250 Hz
    imu = IMUModel(gyro_noise=0.0008726646 * scale, accel_noise=0.00637 * scale,
                   gyro_bias_walk=1e-4, accel_bias_walk=1e-3, heading_noise=0.02,
                   scale=imu_scale)  # fmt: skip
    return Estimated(controller=ctrl, imu=imu, estimator=MahonyFilter(), ts=0.01)


def _controller(sc: FullVehicleScenario):
    fb = sc.saturation_feedback if sc.motor_limits else "none"
    base = PositionController(
        attitude=AttitudeCascade3(
            angle_index=(6, 7, 8), rate_index=(9, 10, 11), k_aw=sc.k_aw,
            deficiency_index=(13, 14, 15) if fb in ("both", "baseline") else None,  # y: T,L,M,N
        )
    )  # fmt: skip
    if sc.motor_limits:
        inner = _augmented(sc, base, fb in ("both", "augmentation"))
        return Allocated(controller=inner, allocator=_allocator(sc))
    return _augmented(sc, base, False)


def _allocator(sc: FullVehicleScenario):
    p = nominal_params()
    return WrenchAllocator(k_thrust=p.k_thrust, k_torque=p.k_torque, arm=p.arm,
                           omega_max=_thesis_motor()[0], omega_min=sc.omega_min,
                           thrust_curve=_thesis_motor()[1])  # fmt: skip


def _augmented(sc: FullVehicleScenario, base, feedback: bool):
    if not sc.adaptive:
        return base
    p = nominal_params()
    parts = tuple(
        adaptive_part(PitchDesign(scheme=sc.scheme, axis=a, law_substeps=sc.law_substeps))
        for a in ("x", "y", "z")
    )
    return Augmented(
        baseline=base,
        adaptive=AxisWise(parts),
        state_of=lambda y: y[:, 9:12],
        input_model=ActuatorModel(tau=p.tau_motor, delay_samples=1, ts=0.01, width=3),
        channels=(1, 2, 3),
        deficiency_of=(lambda y: y[:, 13:16]) if feedback else None,
    )


def _reference(sc: FullVehicleScenario):
    ref_d = -sc.altitude

    def reference(t):
        t = np.atleast_1d(t)
        return np.stack([0 * t, 0 * t, np.full(t.shape, ref_d), 0 * t], axis=1)

    return reference


def _world(sc: FullVehicleScenario, wind=None) -> dict:
    """Plant options of ``sc``: drag and a wind (``wind`` replaces the scenario's gust), the
    per-motor command input with ``motor_limits``."""
    world = {}
    if wind is None and sc.gust > 0:
        from adaptflight.signals.wind import OneMinusCosineGust

        wind = OneMinusCosineGust(time=sc.t_loss, duration=sc.gust_duration, amplitude=sc.gust)
    if wind is not None:
        from adaptflight.io import load_vehicle  # io sits below scenarios (architecture.md)

        world = {"aero": load_vehicle("thesis").aero, "wind": wind}
    if sc.motor_limits:  # per-motor commands from the allocator (the controller's last stage)
        w_max, curve = _thesis_motor()
        world.update(command="motors", omega_max=w_max, thrust_curve=curve,
                     omega_min=sc.omega_min)  # fmt: skip
    return world


def _events(sc: FullVehicleScenario, loss=None, payload=None) -> tuple:
    loss = sc.loss if loss is None else loss
    mass = sc.payload_mass if payload is None else payload
    ev = (MotorLoss(time=sc.t_loss, motor=sc.motor, fraction=loss),)
    if np.any(np.asarray(mass) > 0):
        ev += (PayloadAttach(time=sc.t_loss, mass=mass, offset=(sc.payload_offset, 0.0, 0.0)),)
    return ev


def full_vehicle_loop(sc: FullVehicleScenario, controller=None, plant=None) -> Loop:
    """The closed loop of FS1 (``controller`` / ``plant`` replace the scenario's own)."""
    return Loop(
        plant=Quadrotor6DOF(params=nominal_params(), **_world(sc)) if plant is None else plant,
        controller=full_vehicle_controller(sc) if controller is None else controller,
        reference=_reference(sc),
        command=CommandPath(delay_samples=1),
        measurement=Measurement(noise_std=tuple(NOISE_STD) if sc.noise else 0.0),
        events=_events(sc),
    )


def _position_metrics(sc: FullVehicleScenario, res: SimResult, run: int) -> dict:
    ref_d = -sc.altitude
    pos = res["y"][run, :, :3]
    err = np.array([0.0, 0.0, ref_d]) - pos
    after = res.t >= sc.t_loss - 1e-9
    return {
        "position_error_max_m": float(np.linalg.norm(err, axis=1).max()),
        "altitude_drop_m": float(np.max(pos[after, 2] - ref_d)),
        "horizontal_drift_m": float(np.abs(pos[after, :2]).max()),
    }


_METRIC_SIGNALS = ("y", "e", "feedback")  # what the metrics of run_full_vehicle read


def run_full_vehicle(
    sc: FullVehicleScenario,
    log_every: int = 1,
    controller=None,
    plant=None,
    n_runs: int = 1,
    log: tuple[str, ...] | None = None,
) -> FullVehicleOutcome:
    """Simulate FS1 (RK4 at 1 kHz, controller at 100 Hz) and compute its metrics; ``controller``
    replaces the scenario's own (e.g. the same design compiled to C), ``plant`` its
    :class:`~adaptflight.plants.quadrotor.Quadrotor6DOF` (with per-run parameters for a Monte
    Carlo batch). With ``n_runs > 1`` the runs go in one batch (each with its own noise stream
    when ``noise`` or ``sensors``) and every metric is an array ``(n_runs,)`` (``status`` too,
    the observer error ``(n_runs, 3)``); with 1 they are scalars, as before. ``log`` names the
    signals kept in ``result`` (None: every one; the metrics' own ``y``, ``e`` and ``feedback``
    are always kept): a large batch that needs only the metrics passes ``()``, which saves
    most of the memory and some 40 % of the time."""
    integer("n_runs", n_runs, lo=1, hi=1_000_000)
    loop = full_vehicle_loop(sc, controller, plant)
    if log is not None:
        log = tuple(dict.fromkeys((*log, *_METRIC_SIGNALS)))
    cfg = SimConfig(t_end=sc.t_end, plant_rate=sc.plant_rate, log_every=log_every, log=log)
    seed = sc.seed if (sc.noise or n_runs > 1) else None
    res = ground_contact(simulate(loop, cfg, n_runs=n_runs, seed=seed))
    after = res.t >= sc.t_loss - 1e-9
    rows = []
    for i in range(n_runs):
        met = {**_position_metrics(sc, res, i), "status": str(res.status[i])}
        if sc.adaptive:
            met["observer_error_max_rad_s"] = np.abs(res["e"][i]).max(axis=0).tolist()
        if "feedback" in res.signals:  # ticks after the fault with an undelivered wrench
            short = np.abs(res["feedback"][i, after]).max(axis=1) > 1e-9
            met["motor_saturation_pct"] = float(100.0 * short.mean())
        rows.append(met)
    if n_runs == 1:
        return FullVehicleOutcome(sc, res, rows[0])
    return FullVehicleOutcome(sc, res, {k: np.array([r[k] for r in rows]) for k in rows[0]})


#: The metrics a failure boundary of FS1 can bound (:func:`full_vehicle_boundary`).
FULL_VEHICLE_METRIC_KEYS = ("position_error_max_m", "altitude_drop_m", "horizontal_drift_m")


def run_full_vehicle_family(sc: FullVehicleScenario, family: str, intensities) -> dict:
    """Runs of FS1 with the disturbance ``family`` (the families of
    :data:`adaptflight.scenarios.envelope.FAMILIES`) at ``intensities``, one run each, in one
    batch. The family replaces the scenario's fault (``loss`` 0) and gust, from ``t_loss``,
    except ``delay`` (100 Hz ticks of extra command delay), which keeps the scenario's motor loss
    as the transient it must ride out; turbulence is carried by a 2 m/s mean wind [A].
    Returns ``{metric: (n,), "status": (n,)}``; a failed run has NaN metrics (it never aborts
    the batch)."""
    from adaptflight.signals.wind import DrydenTurbulence, OneMinusCosineGust, WindStep

    one_of("family", family, tuple(FAMILIES))
    x = np.asarray(intensities, float)
    n = x.size
    base = replace(sc, loss=0.0, gust=0.0, payload_mass=0.0)
    wind = None
    if family == "wind":
        wind = WindStep(time=sc.t_loss, speed=x)
    elif family == "gust":
        wind = OneMinusCosineGust(time=sc.t_loss, duration=sc.gust_duration, amplitude=x)
    elif family == "turbulence":
        wind = DrydenTurbulence(w20=10.0, mean_speed=2.0, altitude=sc.altitude, intensity=x)
    ctrl = None
    if family == "noise":
        base = replace(base, sensors=True)
        ctrl = full_vehicle_controller(base, imu_scale=x)
    loop = replace(
        full_vehicle_loop(base, ctrl, Quadrotor6DOF(params=nominal_params(),
                                                    **_world(base, wind))),
        events=_events(base, loss=x if family == "loss" else (sc.loss if family == "delay"
                                                                   else 0.0),
                       payload=x if family == "payload" else 0.0),
    )  # fmt: skip
    if family == "delay":
        loop = replace(loop, command=replace(loop.command, extra_delay_samples=x.astype(int)))
    cfg = SimConfig(t_end=sc.t_end, plant_rate=sc.plant_rate, log_every=1, log=("y",))
    res = ground_contact(simulate(loop, cfg, n_runs=n, seed=sc.seed))
    rows = [_position_metrics(sc, res, i) for i in range(n)]
    out = {k: np.array([r[k] for r in rows]) for k in FULL_VEHICLE_METRIC_KEYS}
    out["status"] = np.asarray(res.status, dtype=str)
    bad = out["status"] != "ok"
    for k in FULL_VEHICLE_METRIC_KEYS:
        out[k][bad] = np.nan
    return out


def full_vehicle_boundary(sc: FullVehicleScenario, family: str, metric: str, limit: float,
                          lo: float, hi: float, *, steps: int = 3, per_step: int = 4):  # fmt: skip
    """The largest intensity of ``family`` at which FS1's controller keeps ``metric`` at or below
    ``limit`` (and the run ``ok``): :func:`~adaptflight.analysis.boundary.failure_boundary`."""
    from adaptflight.analysis.boundary import failure_boundary

    if metric not in FULL_VEHICLE_METRIC_KEYS:
        raise ParameterError(describe("metric", f"one of {FULL_VEHICLE_METRIC_KEYS}", metric))
    number("limit", limit, lo=0.0, lo_open=True)

    def evaluate(xs):
        out = run_full_vehicle_family(sc, family, xs)
        ok = (out["status"] == "ok") & (np.nan_to_num(out[metric], nan=np.inf) <= limit)
        return ok.astype(float)

    return failure_boundary(evaluate, lo, hi, steps=steps, per_step=per_step,
                            integer=FAMILIES[family][2])  # fmt: skip
