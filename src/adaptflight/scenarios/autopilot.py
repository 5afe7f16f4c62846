"""The controllers people fly: PX4- and ArduPilot-tuned quadrotors, alone and augmented.

A scenario takes a vehicle file (:mod:`adaptflight.io.vehicle`; shipped ``x500``) and an
autopilot parameter file (shipped ``px4_x500.params`` / ``ardupilot_x500.param``), builds the
autopilot's baseline and allocator from them (:func:`adaptflight.io.px4_baseline`,
:func:`~adaptflight.io.ardupilot_baseline`), and flies the 6-DOF vehicle with motor-command input
at the autopilot's own rates (PX4: rate loop at ``IMU_GYRO_RATEMAX``, attitude every
``attitude_divider`` ticks; ArduPilot: ``SCHED_LOOP_RATE``). With ``scheme`` the thesis's
augmentations (one decoupled block per axis, Sec. 13.4) add ``u_a`` to the torque setpoint before
the allocation, each designed on the vehicle's rate-axis model in the autopilot's units
(``input_scale`` = torque per unit setpoint from the allocator's geometry).

Faults at ``t_fault``: ``motor_loss`` (motor ``motor`` keeps ``1 - loss`` of its thrust),
``motor_stop``, ``motor_stuck``, or ``payload`` (:class:`~adaptflight.signals.PayloadAttach`:
``payload_mass`` kg hung ``payload_offset`` m ahead of the centre of gravity: the mass, the
inertia and the weight's moment ``r x m_p g_B`` change).
These are our own cases, not the thesis's: their numbers are in docs/reproduction.md as results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from adaptflight.controllers import ActuatorModel, Allocated, Augmented, AxisWise
from adaptflight.controllers.sensor_faults import FaultedSensors, SensorFault
from adaptflight.errors import ConfigError, ParameterError, describe
from adaptflight.io import ardupilot_baseline, load_vehicle, px4_baseline, read_params
from adaptflight.io.params import ParamFileError
from adaptflight.plants.quadrotor import nominal_params
from adaptflight.scenarios.envelope import FAMILIES, ground_contact
from adaptflight.scenarios.outcome import CaseRun
from adaptflight.scenarios.pitch_designs import L1_GAMMAS, MRAC_GAMMAS, PitchDesign, adaptive_part
from adaptflight.signals import MotorLoss
from adaptflight.signals.events import MotorStuck, PayloadAttach
from adaptflight.signals.wind import DrydenTurbulence, OneMinusCosineGust, WindStep
from adaptflight.sim import CommandPath, Loop, SimConfig, SimResult, simulate
from adaptflight.validate import integer, number, one_of

__all__ = [
    "AutopilotOutcome",
    "AutopilotScenario",
    "AUTOPILOT_METRIC_KEYS",
    "FAMILIES",
    "autopilot_boundary",
    "run_family_batch",
    "autopilot_controller",
    "autopilot_loop",
    "axis_design",
    "params_file",
    "run_autopilot",
    "run_autopilot_batch",
]

AUTOPILOTS = ("px4", "ardupilot")
AP_SCHEMES = ("baseline", "l1", "l1pwc", "mrac")
FAULTS = ("motor_loss", "motor_stop", "motor_stuck", "payload", "none")
#: The sensor faults of :class:`AutopilotScenario` and their default sizes: (kind, default).
SENSOR_FAULT_DEFAULTS = {
    "gyro_stuck": ("stuck", 0.0),
    "gyro_bias": ("bias", 0.2),  # rad/s
    "gyro_scale": ("scale", 2.0),
    "gyro_dropout": ("dropout", 0.1),  # s of every 0.5 s
    "attitude_drift": ("drift", 0.05),  # rad/s
}
_SHIPPED_PARAMS = {"px4": "px4_x500.params", "ardupilot": "ardupilot_x500.param"}
#: Input-effectiveness range the augmentation's projection bounds are built on (Eq. (13.11):
#: ``alpha2 = 1 - 1/lambda``) [A]: half to 1.5 times the nominal torque per unit.
LAMBDA_RANGE = (0.5, 1.5)
#: ``alpha1`` bound in the controller's units per rad/s [A] (the x500 has no rate damping).
ALPHA1_HALF_WIDTH = 0.02


def _stamp(ref: str) -> tuple:
    """What identifies a file's contents for the memos below: its modification time and size
    (``()`` for a shipped name, or a path that does not exist: the reader then raises)."""
    try:
        st = Path(ref).stat()
    except (OSError, ValueError):
        return ()
    return (st.st_mtime_ns, st.st_size)


# Every registered autopilot case parses the same two parameter files and vehicle: once per
# process instead of 32 times (50 ms of 'adaptflight list'). The results are frozen objects;
# an edited file has a new stamp, so it is read again. Errors are not cached.
@lru_cache(maxsize=64)
def _vehicle(ref: str, stamp: tuple):
    return load_vehicle(ref)


@lru_cache(maxsize=64)
def _baseline_parts(autopilot, path, stamp, vehicle, vehicle_stamp, attitude_divider):
    pf = read_params(path)
    v = _vehicle(vehicle, vehicle_stamp)
    if autopilot == "px4":
        return px4_baseline(pf, v, attitude_divider=attitude_divider)
    return ardupilot_baseline(pf, v)


@dataclass(frozen=True, kw_only=True)
class AutopilotScenario:
    """A fault case of an autopilot-tuned quadrotor.

    Parameters
    ----------
    autopilot : {"px4", "ardupilot"}
    scheme : {"baseline", "l1", "l1pwc", "mrac"}
        Augmentation of the three torque setpoints (``baseline``: none).
    fault : {"motor_loss", "payload", "none"}
    vehicle : str
        A shipped vehicle (``x500``, ``thesis``) or a vehicle TOML path.
    params_file : str, optional
        Autopilot parameter file (``.params``, ``.ulg``, ``.param``); default the shipped one.
    motor, loss : int, float
        Failing motor (1-based) and the thrust fraction it loses.
    payload_mass, payload_offset : float
        kg, and m ahead of the centre of gravity.
    t_fault, t_end : float
        s.
    altitude : float
        Hover altitude, m.
    attitude_divider : int
        PX4 attitude loop every this many rate ticks (4: 250 Hz over 1 kHz).
    plant_rate_factor : int
        RK4 steps per rate-loop tick.
    law_substeps : int
        Sub-steps of each axis's predictor/observer and laws (l1, mrac).
    aero : bool
        The vehicle file's aerodynamics (frame and rotor drag); forced on by a wind.
    wind : {"none", "constant", "gust", "turbulence"}
        From ``t_fault``: a steady ``wind_speed`` (m/s, toward North); a 1-cosine gust of
        ``gust_amplitude`` over ``gust_duration``; or from the start Dryden turbulence of 20-ft
        wind ``w20`` carried by a mean wind ``wind_speed``. Faults and wind combine.

    sensors : bool
        IMU noise and bias random walks with a Mahony attitude estimator in the loop
        (:class:`~adaptflight.controllers.estimation.Estimated`): the controllers see estimated
        attitude and measured rates. Noise densities of the x500's Gazebo IMU (gyro 0.05 deg/s
        and accelerometer 0.65 mg per sample at 250 Hz, ``x500_base/model.sdf``), scaled to the
        loop rate; bias walks gyro 1e-4 rad/s/sqrt(s), accel 1e-3 m/s^2/sqrt(s) [A]; heading
        reference 0.02 rad [A]; filter k_p 1, k_i 0.05, k_heading 0.5 [A].
    estimate_bounds : bool
        Scheme l1pwc: bound each axis's piecewise-constant estimate and augmentation, with the
        anti-windup of ``h`` (:attr:`PitchDesign.pwc_bounds`), so saturated motors cannot wind
        them up.
    failure_detection : float, optional
        PX4 only: ``detection`` s after a ``motor_stop`` the allocator drops the motor from its
        effectiveness (``CA_FAILURE_MODE`` 1; an ideal detector with this latency [A]).
    sensor_fault : {"none", "gyro_stuck", "gyro_bias", "gyro_scale", "gyro_dropout",
        "attitude_drift"}
        From ``t_fault`` the controllers' measurement of axis ``sensor_fault_axis`` goes wrong
        (:class:`~adaptflight.controllers.sensor_faults.FaultedSensors`): the gyro holds its
        value, gains a bias (rad/s), a scale factor, stops updating in bursts (s of every 0.5 s),
        or the attitude estimate drifts (rad/s: an estimator diverging).
    sensor_fault_value : float, optional
        The fault's size (default :data:`SENSOR_FAULT_DEFAULTS`).
    sensor_fault_axis : {"x", "y", "z"}
    design_b_factor : float
        The augmentation's design assumes ``design_b_factor`` times the vehicle's input gain
        (a design mismatched to the vehicle; 1: matched).
    extra_delay : int
        Extra command delay, rate-loop ticks (e.g. beyond the delay margin).
    assurance : bool
        Runtime assurance on the augmentation: monitors and fallback
        (:func:`scenario_assurance`, thresholds calibrated on
        the scenario's own nominal and design-fault flights).

    Notes
    -----
    ``fault`` also takes ``motor_stop`` (motor ``motor`` stops: zero speed) and ``motor_stuck``
    (it keeps the speed it has at ``t_fault``, whatever it is commanded).
    """

    autopilot: str = "px4"
    scheme: str = "baseline"
    fault: str = "motor_loss"
    vehicle: str = "x500"
    params_file: str | None = None
    motor: int = 1
    loss: float = 0.3
    payload_mass: float = 0.5
    payload_offset: float = 0.05
    t_fault: float = 4.0
    t_end: float = 10.0
    altitude: float = 1.0
    attitude_divider: int = 4
    plant_rate_factor: int = 2
    law_substeps: int = 1
    aero: bool = False
    wind: str = "none"
    wind_speed: float = 5.0
    gust_amplitude: float = 8.0
    gust_duration: float = 2.0
    w20: float = 10.0
    failure_detection: float | None = None
    sensors: bool = False
    estimate_bounds: bool = False
    sensor_fault: str = "none"
    sensor_fault_value: float | None = None
    sensor_fault_axis: str = "x"
    design_b_factor: float = 1.0
    extra_delay: int = 0
    assurance: bool = False

    def __post_init__(self):
        one_of("sensor_fault", self.sensor_fault, ("none", *SENSOR_FAULT_DEFAULTS))
        one_of("sensor_fault_axis", self.sensor_fault_axis, ("x", "y", "z"))
        if self.sensor_fault_value is not None:
            number("sensor_fault_value", self.sensor_fault_value, lo=-100.0, hi=100.0)
        number("design_b_factor", self.design_b_factor, lo=0.01, hi=100.0)
        integer("extra_delay", self.extra_delay, lo=0, hi=10_000)
        one_of("assurance", self.assurance, (True, False))
        if self.assurance and self.scheme == "baseline":
            raise ParameterError(
                describe("assurance", "false for scheme 'baseline' (nothing to supervise)", True)
            )
        one_of("autopilot", self.autopilot, AUTOPILOTS)
        one_of("scheme", self.scheme, AP_SCHEMES)
        one_of("fault", self.fault, FAULTS)
        one_of("aero", self.aero, (True, False))
        one_of("sensors", self.sensors, (True, False))
        one_of("estimate_bounds", self.estimate_bounds, (True, False))
        if self.estimate_bounds and self.scheme != "l1pwc":
            raise ParameterError(
                describe("estimate_bounds", f"false for scheme {self.scheme!r} (l1pwc only)",
                         True)
            )  # fmt: skip
        one_of("wind", self.wind, ("none", "constant", "gust", "turbulence"))
        number("wind_speed", self.wind_speed, lo=0.0, hi=50.0, unit="m/s")
        number("gust_amplitude", self.gust_amplitude, lo=0.0, hi=50.0, unit="m/s")
        number("gust_duration", self.gust_duration, lo=0.0, lo_open=True, hi=60.0, unit="s")
        number("w20", self.w20, lo=0.0, lo_open=True, hi=50.0, unit="m/s")
        if self.failure_detection is not None:
            number("failure_detection", self.failure_detection, lo=0.0, hi=10.0, unit="s")
            if self.autopilot != "px4" or self.fault != "motor_stop":
                raise ParameterError(
                    describe("failure_detection", "None unless autopilot 'px4' with fault "
                             "'motor_stop' (PX4's CA_FAILURE_MODE)", self.failure_detection)
                )  # fmt: skip
        if self.wind == "turbulence" and not self.wind_speed > 0:
            raise ParameterError(
                describe(
                    "wind_speed", "> 0 with turbulence (it carries the field)", self.wind_speed
                )
            )
        integer("motor", self.motor, lo=1, hi=12)
        number("loss", self.loss, lo=0.0, hi=1.0)
        number("payload_mass", self.payload_mass, lo=0.0, hi=100.0, unit="kg")
        number("payload_offset", self.payload_offset, lo=-2.0, hi=2.0, unit="m")
        number("t_end", self.t_end, lo=0.0, lo_open=True, hi=600.0, unit="s")
        number("t_fault", self.t_fault, lo=0.0, hi=self.t_end, hi_open=True, unit="s")
        number("altitude", self.altitude, lo=0.0, lo_open=True, hi=1000.0, unit="m")
        integer("attitude_divider", self.attitude_divider, lo=1, hi=100)
        integer("plant_rate_factor", self.plant_rate_factor, lo=1, hi=100)
        integer("law_substeps", self.law_substeps, lo=1, hi=1000)
        if self.law_substeps != 1 and self.scheme not in ("l1", "mrac"):
            raise ParameterError(
                describe("law_substeps", f"1 for scheme {self.scheme!r}", self.law_substeps)
            )
        if self.motor > self.vehicle_model.n_rotors:
            raise ParameterError(
                describe("motor", f"in 1..{self.vehicle_model.n_rotors}", self.motor)
            )
        self.baseline_parts  # noqa: B018 - parse and map the parameter file now, not mid-run
        for name in ("t_fault", "t_end"):
            k = getattr(self, name) * self.rate
            if abs(k - round(k)) > 1e-9 * max(1.0, k):
                raise ParameterError(
                    describe(
                        name, f"a multiple of the {self.rate} Hz loop period", getattr(self, name)
                    )
                )

    @cached_property
    def vehicle_model(self):
        return _vehicle(self.vehicle, _stamp(self.vehicle))

    @property
    def params_path(self) -> str:
        """The parameter file: ``params_file`` or the shipped one of the autopilot."""
        return (
            self.params_file if self.params_file is not None else str(params_file(self.autopilot))
        )

    @cached_property
    def baseline_parts(self):
        """``(baseline, allocator, MappingReport)`` mapped from the parameter file."""
        path = self.params_path
        return _baseline_parts(self.autopilot, path, _stamp(path), self.vehicle,
                               _stamp(self.vehicle), self.attitude_divider)  # fmt: skip

    def parameter_report(self):
        """The :class:`~adaptflight.io.MappingReport` of the parameter file: every parameter
        used, defaulted, read but not modelled, outside the loops, and the warnings."""
        return self.baseline_parts[2]

    @property
    def rate(self) -> int:
        """The rate loop's rate, Hz."""
        return self.baseline_parts[0].rate.rate

    @property
    def torque_per_unit(self) -> np.ndarray:
        """Body torque (N m) per unit torque setpoint, (3,)."""
        alloc = self.baseline_parts[1]
        if self.autopilot == "px4":
            return alloc.torque_per_unit
        v = self.vehicle_model
        return alloc.torque_per_unit(v.thrust_max, v.k_torque / v.k_thrust)

    def with_(self, **changes) -> AutopilotScenario:
        return replace(self, **changes)

    # -- the scenario protocol (adaptflight.scenarios.outcome.CaseScenario) --------------------

    log_channels = 128

    def log_ticks(self) -> float:
        return self.t_end * self.rate

    def case_controller(self, design=None):
        return autopilot_controller(self)

    def refinements(self, design, factor: int) -> dict | None:
        """Overrides that run a case ``factor`` times finer (``run --check-rate``), or None
        when nothing in it depends on a step."""
        # the firmware's rates are fixed; the plant's integration rate is not
        out = {"scenario.plant_rate_factor": self.plant_rate_factor * factor}
        if self.scheme in ("mrac", "l1"):
            out["scenario.law_substeps"] = self.law_substeps * factor
        return out

    def export_signals(self) -> dict:
        """What the exported augmentation's inputs are, in this kind's units: the firmware's
        normalised setpoints (one unit of torque is ``torque_per_unit`` N m)."""
        alloc = self.baseline_parts[1]
        per = getattr(alloc, "torque_per_unit", None)
        per = per if isinstance(per, np.ndarray) else None  # ArduPilot's needs the motor model
        unit = (
            ""
            if per is None
            else " (1 unit = " + " / ".join(f"{v:.4g}" for v in per) + " N m on this vehicle)"
        )
        fw = (
            "PX4's vehicle_thrust/torque_setpoint"
            if self.autopilot == "px4"
            else "ArduPilot's motors roll/pitch/yaw/throttle"
        )
        return {"u_b": f"[T, L, M, N]: {fw}, normalised: thrust 0..1, torques -1..1{unit}; "
                       "T is passed through",
                "x": "[p, q, r]: body rates, rad/s (FRD), the rate loop's own input",
                "normalised": True}  # fmt: skip

    def case_run(self, design=None, controller=None) -> CaseRun:
        out = run_autopilot(self, controller)
        return CaseRun(dict(out.metrics), out.result, (out.result.status,))

    def monte_carlo_reason(self) -> str | None:
        return None

    boundary_monte_carlo = True

    @property
    def loop_rate(self) -> int:
        """The rate loop's rate, Hz (the unit of the ``delay`` family)."""
        return self.rate

    def boundary(self, scheme: str, family: str, metric: str, limit: float, lo: float,
                 hi: float, *, n_mc: int = 0, steps: int = 3):  # fmt: skip
        """The failure boundary of ``scheme`` for ``family`` (:func:`autopilot_boundary`)."""
        return autopilot_boundary(self.with_(scheme=scheme), family, metric, limit, lo, hi,
                                  n_mc=n_mc, steps=steps)  # fmt: skip

    @property
    def batch_metric_keys(self) -> tuple:
        return AUTOPILOT_METRIC_KEYS

    def sample(self, n: int, rng: np.random.Generator) -> dict:
        """``n`` vehicles of the scenario's vehicle model (``Vehicle.sample``)."""
        return self.vehicle_model.sample(n, rng)

    def run_batch(self, design, vehicles: dict) -> dict:
        n = len(np.asarray(next(iter(vehicles.values()))))
        return run_autopilot_batch(self, vehicles, n)


def axis_design(sc: AutopilotScenario, axis: str, scheme: str | None = None) -> PitchDesign:
    """The per-axis adaptive design of ``sc`` on its vehicle's rate-axis model.

    Bounds from Eq. (13.11) over :data:`LAMBDA_RANGE` (``alpha2 = 1 - 1/lambda``), ``alpha1``
    within :data:`ALPHA1_HALF_WIDTH`, ``|sigma| <= 1.022`` (full authority, Eq. (13.28) with
    ``u_sat = 1`` normalised) [A]. Adaptation gains: the thesis's (Eq. (13.29), Table 13.4
    calibration) at the same adaptation bandwidth, ``Gamma (K_thesis / K_n)^2`` [D]: the error
    dynamics see ``Gamma P B^2``, and ``K_n`` of the x500 in PX4 units is 6.8 times the thesis's
    ``1/I_yy``, so the thesis's gains unscaled make the MRAC loop unstable at once.
    """
    k = "xyz".index(axis)
    lo, hi = LAMBDA_RANGE
    s = scheme or sc.scheme
    kn = float(sc.torque_per_unit[k]) / sc.vehicle_model.inertia[k]
    scale = (1.0 / nominal_params().inertia[k] / kn) ** 2
    base = {"mrac": MRAC_GAMMAS, "l1": L1_GAMMAS}.get(s)
    return PitchDesign(
        gammas=None if base is None else tuple(g * scale for g in base),
        scheme=s, axis=axis, params=sc.vehicle_model.params,
        ts=1.0 / sc.rate, input_scale=float(sc.torque_per_unit[k]) * sc.design_b_factor,
        u_sat=1.0,
        alpha1_bounds=(-ALPHA1_HALF_WIDTH, ALPHA1_HALF_WIDTH),
        alpha2_bounds=(1 - 1 / lo, 1 - 1 / hi), law_substeps=sc.law_substeps,
        pwc_bounds=sc.estimate_bounds and s == "l1pwc",
    )  # fmt: skip


def autopilot_controller(sc: AutopilotScenario, scheme: str | None = None, imu_scale=1.0,
                         assurance=None):  # fmt: skip
    """``Allocated(baseline [+ augmentation], allocator)`` of ``sc`` (``imu_scale``: the
    sensors' noise multiplier, scalar or one per run, with ``sensors``; ``assurance``: an
    :class:`~adaptflight.controllers.Assurance` on the augmentation, default the scenario's
    calibrated one when ``sc.assurance``)."""
    base, alloc, _ = sc.baseline_parts
    scheme = scheme or sc.scheme
    if assurance is None and sc.assurance and scheme != "baseline":
        assurance = scenario_assurance(sc.with_(scheme=scheme))
    inner = base
    if scheme != "baseline":
        parts = tuple(adaptive_part(axis_design(sc, a, scheme)) for a in "xyz")
        inner = Augmented(
            baseline=base,
            adaptive=AxisWise(parts),
            state_of=lambda y: y[:, 9:12],
            input_model=ActuatorModel(
                tau=sc.vehicle_model.tau_motor, delay_samples=1, ts=1.0 / sc.rate, width=3
            ),
            channels=(1, 2, 3),
            assurance=assurance,
        )
    if sc.sensors:
        from adaptflight.controllers.estimation import Estimated, IMUModel, MahonyFilter

        scale = math.sqrt(sc.rate / 250.0)  # the SDF's per-sample sigma is at 250 Hz
        imu = IMUModel(gyro_noise=0.0008726646 * scale, accel_noise=0.00637 * scale,
                       gyro_bias_walk=1e-4, accel_bias_walk=1e-3, heading_noise=0.02,
                       scale=imu_scale)  # fmt: skip
        inner = Estimated(controller=inner, imu=imu, estimator=MahonyFilter(), ts=1.0 / sc.rate)
    if sc.sensor_fault != "none":
        inner = FaultedSensors(controller=inner, faults=(sensor_fault_of(sc),))
    reconf = None
    if sc.failure_detection is not None:
        t = sc.t_fault + sc.failure_detection
        reconf = (round(t * sc.rate) / sc.rate, replace(alloc, failed=(sc.motor,)))
    return Allocated(controller=inner, allocator=alloc, reconfigure=reconf)


#: Runtime assurance of the autopilot cases: the monitors at this multiple of the calibration
#: flights' peaks (:func:`scenario_assurance`).
ASSURANCE_MARGIN = 2.0
#: IMU noise streams per calibration flight.
CALIBRATION_RUNS = 4
#: The fallback policy of the autopilot cases' assurance (:class:`~adaptflight.controllers.
#: Assurance`'s settings): trip after 20 ms over a threshold, at once on a body rate that
#: repeats for 30 ms while the baseline's torque changes (stale); ramps of 0.1 s; re-engage
#: after 2 s below half the thresholds, the estimates restarted while off; the second trip
#: latches (one second chance per flight). Chosen on 24-run trials with another seed than the
#: safety table's (docs/reproduction.md).
ASSURANCE_POLICY = {
    "trip_time": 0.02, "stale_time": 0.03, "ramp_time": 0.1, "reengage_time": 2.0,
    "clear_ratio": 0.5, "while_off": "reset", "max_trips": 2,
}  # fmt: skip


def _design_of(sc: AutopilotScenario) -> AutopilotScenario:
    """``sc`` with only what its monitors' calibration depends on: no fault, no sensor fault, a
    matched design, no extra delay, no wind, no sensors, no assurance (the calibration flights
    set their own wind, sensors and faults)."""
    return sc.with_(fault="none", sensor_fault="none", design_b_factor=1.0, extra_delay=0,
                    assurance=False, wind="none", sensors=False, loss=0.3,
                    payload_mass=0.5)  # fmt: skip


def calibration_flights(sc: AutopilotScenario) -> tuple[AutopilotScenario, ...]:
    """The flights the design must fly, on which the monitors are calibrated: ``sc``'s vehicle
    hovering in Dryden turbulence with the x500's IMU noise and estimator, without a fault,
    with its 30 % motor loss and with its 0.5 kg payload (the faults the augmentation is for)."""
    quiet = _design_of(sc).with_(wind="turbulence", sensors=True)
    return (quiet, quiet.with_(fault="motor_loss"), quiet.with_(fault="payload"))


def calibration_peaks(sc: AutopilotScenario) -> dict:
    """The largest ``|e|`` (per axis), ``|u_a|`` (per axis) and estimate rate (1/s) of
    :func:`calibration_flights` after the first second (the start-up), over
    :data:`CALIBRATION_RUNS` noise streams each."""
    from adaptflight.controllers.augment.assurance import ESTIMATE_KEYS

    e_pk, ua_pk, rate_pk = 0.0, 0.0, 0.0
    for fl in calibration_flights(sc):
        res = ground_contact(simulate(autopilot_loop(fl), sim_config(fl), n_runs=CALIBRATION_RUNS))
        if not all(st == "ok" for st in res.status):
            raise ConfigError(
                f"scenario: the calibration flight ({fl.fault}, turbulence, IMU noise) of "
                f"{sc.autopilot} {sc.scheme} is not ok ({set(res.status)}): no thresholds"
            )
        after = res.t >= 1.0
        e_pk = np.maximum(e_pk, np.abs(res["e"][:, after]).max(axis=(0, 1)))
        ua_pk = np.maximum(ua_pk, np.abs(res["u_a"][:, after]).max(axis=(0, 1)))
        est = np.concatenate([res[k] for k in ESTIMATE_KEYS if k in res.signals], axis=2)
        rate = np.abs(np.diff(est[:, after], axis=1)).max() * fl.rate
        rate_pk = max(rate_pk, float(rate))
    return {"e": e_pk, "u_a": ua_pk, "estimate_rate": rate_pk}


def scenario_assurance(sc: AutopilotScenario):
    """The runtime assurance of ``sc``'s augmentation: monitors at :data:`ASSURANCE_MARGIN`
    times :func:`calibration_peaks` (a calibrated bound, not a guarantee of the design: the
    decoupled per-axis designs of these cases carry no L1 performance bound), ``|u_a|`` within
    the normalised authority 1; the policy :data:`ASSURANCE_POLICY`."""
    return _scenario_assurance(_design_of(sc))


@lru_cache(maxsize=32)
def _scenario_assurance(key: AutopilotScenario):
    from adaptflight.controllers import Assurance

    return Assurance.calibrated(
        1.0 / key.rate, calibration_peaks(key), margin=ASSURANCE_MARGIN, authority=1.0,
        origin="the scenario's calibration flights (hover in Dryden turbulence with IMU noise: "
               "nominal, 30 % motor loss, 0.5 kg payload)",
        **ASSURANCE_POLICY,
    )  # fmt: skip


def sensor_fault_of(sc: AutopilotScenario, value=None) -> SensorFault:
    """The :class:`SensorFault` of ``sc`` (``value`` per run replaces its size)."""
    kind, default = SENSOR_FAULT_DEFAULTS[sc.sensor_fault]
    k = "xyz".index(sc.sensor_fault_axis)
    size = default if sc.sensor_fault_value is None else sc.sensor_fault_value
    return SensorFault(kind=kind, time=sc.t_fault, channels=((6 if kind == "drift" else 9) + k,),
                       value=size if value is None else value)  # fmt: skip


def _events(sc: AutopilotScenario) -> tuple:
    if sc.fault == "motor_loss":
        return (MotorLoss(time=sc.t_fault, motor=sc.motor, fraction=sc.loss),)
    if sc.fault == "motor_stop":
        return (MotorStuck(time=sc.t_fault, motor=sc.motor, speed=0.0),)
    if sc.fault == "motor_stuck":
        return (MotorStuck(time=sc.t_fault, motor=sc.motor),)
    if sc.fault == "payload":
        return (
            PayloadAttach(
                time=sc.t_fault, mass=sc.payload_mass, offset=(sc.payload_offset, 0.0, 0.0)
            ),
        )
    return ()


def _wind(sc: AutopilotScenario, intensity=None):
    """The wind model of ``sc`` (``intensity`` per run replaces its magnitude)."""
    if sc.wind == "constant":
        return WindStep(time=sc.t_fault, speed=sc.wind_speed if intensity is None else intensity)
    if sc.wind == "gust":
        amp = sc.gust_amplitude if intensity is None else intensity
        return OneMinusCosineGust(time=sc.t_fault, duration=sc.gust_duration, amplitude=amp)
    if sc.wind == "turbulence":
        return DrydenTurbulence(
            w20=sc.w20, mean_speed=sc.wind_speed, altitude=sc.altitude,
            intensity=1.0 if intensity is None else intensity,
        )  # fmt: skip
    return None


def autopilot_loop(sc: AutopilotScenario, controller=None, **plant_overrides) -> Loop:
    """The closed loop of ``sc`` (``controller`` replaces the scenario's own)."""
    ref_d = -sc.altitude
    wind = plant_overrides.pop("wind", _wind(sc))
    aero = sc.aero or wind is not None

    def reference(t):
        t = np.atleast_1d(t)
        return np.stack([0 * t, 0 * t, np.full(t.shape, ref_d), 0 * t], axis=1)

    return Loop(
        plant=sc.vehicle_model.plant(aero=aero, wind=wind, **plant_overrides),
        controller=autopilot_controller(sc) if controller is None else controller,
        reference=reference,
        command=CommandPath(delay_samples=1, extra_delay_samples=sc.extra_delay),
        events=_events(sc),
    )


def sim_config(sc: AutopilotScenario, **changes) -> SimConfig:
    return SimConfig(
        t_end=sc.t_end, controller_rate=sc.rate,
        plant_rate=sc.rate * sc.plant_rate_factor, **changes,
    )  # fmt: skip


@dataclass(frozen=True)
class AutopilotOutcome:
    """``result`` and the metrics (units in the keys; NaN for a run that is not ``ok``):

    ``max_tilt_error_deg`` (largest roll/pitch error from the attitude reference after the
    fault), ``mean_tilt_error_deg``, ``recovery_time_s`` (last time after the fault the tilt
    error exceeds 1 deg, from the fault), ``max_yaw_error_deg``, ``altitude_drop_m``,
    ``horizontal_drift_m``, ``motor_saturation_pct`` (share of ticks after the fault with a
    motor command at 0 or 1).
    """

    scenario: AutopilotScenario
    result: SimResult
    metrics: dict


def autopilot_metrics(sc: AutopilotScenario, res: SimResult, run: int = 0) -> dict:
    t = res.t
    after = t >= sc.t_fault - 1e-9
    y = res["y"][run]
    ref = res["attitude_ref"][run]
    tilt = np.degrees(np.hypot(*(y[:, 6:8] - ref[:, :2]).T))
    yaw = np.degrees(np.abs(np.angle(np.exp(1j * (y[:, 8] - ref[:, 2])))))
    over = np.nonzero(after & (tilt > 1.0))[0]
    u = res["u"][run]
    sat = ((u <= 1e-9) | (u >= 1 - 1e-9)).any(axis=1)
    met = {
        "max_tilt_error_deg": float(tilt[after].max()),
        "mean_tilt_error_deg": float(tilt[after].mean()),
        "recovery_time_s": float(t[over[-1]] - sc.t_fault) if over.size else 0.0,
        "max_yaw_error_deg": float(yaw[after].max()),
        "altitude_drop_m": float(np.max(y[after, 2] + sc.altitude)),
        "horizontal_drift_m": float(np.abs(y[after, :2]).max()),
        "motor_saturation_pct": float(100.0 * sat[after].mean()),
    }
    if str(res.status[run]) != "ok":
        met = dict.fromkeys(met, math.nan)
    return met


def run_autopilot(sc: AutopilotScenario, controller=None, log_every: int = 1) -> AutopilotOutcome:
    """Simulate ``sc`` and compute its metrics; ``controller`` replaces its own (e.g. the same
    design compiled to C). A run that comes back to the ground is ``crashed`` (as FS1)."""

    loop = autopilot_loop(sc, controller)
    res = ground_contact(simulate(loop, sim_config(sc, log_every=log_every)))
    return AutopilotOutcome(sc, res, autopilot_metrics(sc, res))


def params_file(autopilot: str) -> Path:
    """The shipped parameter file of ``autopilot``."""
    one_of("autopilot", autopilot, AUTOPILOTS)
    return Path(
        str(resources.files("adaptflight").joinpath(f"data/params/{_SHIPPED_PARAMS[autopilot]}"))
    )


#: The metrics of :func:`autopilot_metrics`, in order (campaign columns).
AUTOPILOT_METRIC_KEYS = (
    "max_tilt_error_deg",
    "mean_tilt_error_deg",
    "recovery_time_s",
    "max_yaw_error_deg",
    "altitude_drop_m",
    "horizontal_drift_m",
    "motor_saturation_pct",
)
#: Log decimation of batched runs (metrics on the 100 Hz grid of a 1 kHz loop).
BATCH_LOG_EVERY = 10


def run_autopilot_batch(sc: AutopilotScenario, vehicles: dict, n_runs: int) -> dict:
    """``n_runs`` runs of ``sc`` in one batch, with per-run vehicle parameters ``vehicles``
    (``Vehicle.sample``: ``mass``, ``inertia``, ``tau_motor``, ``k_thrust``). The logs keep
    ``y``, ``attitude_ref`` and ``u`` every :data:`BATCH_LOG_EVERY` ticks, so memory stays
    bounded; metrics are computed on that grid. Returns ``{metric: (n_runs,), "status": ...}``;
    a failed run has NaN metrics and its status (it never aborts the batch)."""
    return _run_batch(sc, autopilot_loop(sc, **vehicles), n_runs)


def _run_batch(sc: AutopilotScenario, loop: Loop, n_runs: int) -> dict:
    """Simulate ``loop`` (``n_runs`` runs at ``sc``'s rates) with the bounded logs of
    :data:`BATCH_LOG_EVERY` and return every run's metrics and status."""

    every = max(1, min(BATCH_LOG_EVERY, sc.rate // 100))
    cfg = sim_config(sc, log_every=every, log=("y", "attitude_ref", "u"))
    res = ground_contact(simulate(loop, cfg, n_runs=n_runs))
    rows = [autopilot_metrics(sc, res, i) for i in range(n_runs)]
    out = {k: np.array([r[k] for r in rows]) for k in AUTOPILOT_METRIC_KEYS}
    out["status"] = np.asarray(res.status, dtype=str)
    return out


# -- log replay in shadow mode -----------------------------------------------------------------

_DESIGN_KEYS = {"scheme", "autopilot", "vehicle", "design"}


def load_replay_design(path) -> dict:
    """A replay design file (TOML)::

        scheme = "l1"            # l1, l1pwc or mrac
        autopilot = "px4"        # the log's autopilot (PX4 ULog)
        vehicle = "x500"         # a shipped vehicle or a vehicle TOML path
        [design]                 # optional PitchDesign fields, e.g. K = 9.0, L = -50.0

    validated (unknown keys, bad values named with the file) before anything runs.
    """
    from adaptflight.validate import read_toml_file

    data = read_toml_file(path, ConfigError)
    extra = sorted(set(data) - _DESIGN_KEYS)
    if extra:
        raise ConfigError(f"{path}: {extra[0]}: unknown key; allowed: {sorted(_DESIGN_KEYS)}")
    scheme = data.get("scheme", "l1")
    if scheme not in ("l1", "l1pwc", "mrac"):
        raise ConfigError(f"{path}: scheme must be 'l1', 'l1pwc' or 'mrac'; got {scheme!r}")
    if data.get("autopilot", None) not in (None, "px4", "ardupilot"):
        raise ConfigError(
            f"{path}: autopilot must be 'px4' (a ULog) or 'ardupilot' (a DataFlash log); got "
            f"{data['autopilot']!r}"
        )
    design = data.get("design", {})
    if not isinstance(design, dict):
        raise ConfigError(f"{path}: design must be a table; got {design!r}")
    vehicle = data.get("vehicle", "x500")
    if not isinstance(vehicle, str):
        raise ConfigError(f"{path}: vehicle must be a name or a path; got {vehicle!r}")
    # the vehicle and the design's fields checked now, before any log is read
    try:
        load_vehicle(vehicle)
    except (OSError, ParameterError) as exc:
        raise ConfigError(f"{path}: vehicle {vehicle!r}: {exc}") from None
    try:
        sc = AutopilotScenario(autopilot=data.get("autopilot") or "px4", scheme=scheme,
                               vehicle=vehicle)  # fmt: skip
        over = {k: v for k, v in design.items() if k != "law_substeps"}
        axis_design(sc, "x").with_(**over)
    except (TypeError, ParameterError) as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return {"scheme": scheme, "vehicle": vehicle, "design": design,
            "autopilot": data.get("autopilot")}  # fmt: skip


#: The most law steps (samples x law sub-steps) a shadow replay runs: about 80 s at the measured
#: 80 us per step of the three-axis replay (the 31 s PX4 log at 10 kHz is 3.1e5 and takes 24 s).
REPLAY_MAX_STEPS = 1_000_000


def replay_log(log_path, design: dict, rate: int | None = None) -> dict:
    """Shadow replay of ``design`` (:func:`load_replay_design`) over a PX4 ULog or an ArduPilot
    DataFlash log and the rate-axis identification of the same signals. The torque scale comes
    from the log's own parameters (``CA_ROTOR*``, or the vehicle file for logs before control
    allocation).

    Only where the vehicle flew (:attr:`RateLog.flying`: armed and not landed): the longest
    flying segment is replayed and identified (``"segment"``: its start, s, and length); a log
    where it never flew is refused -- a shadow ``u_a`` on the ground would be meaningless."""
    from adaptflight.analysis.replay import identify_rate_axis, shadow_replay
    from adaptflight.analysis.sampled import check_design
    from adaptflight.io.flight_logs import read_flight_log

    whole, autopilot = read_flight_log(log_path, rate)
    if design.get("autopilot") not in (None, autopilot):
        raise ConfigError(
            f"design: autopilot {design['autopilot']!r}, but {log_path} is a {autopilot} log"
        )
    segs = whole.flying_segments()
    if not segs or max(b - a for a, b in segs) < 10:
        raise ParamFileError(
            f"{log_path}: the vehicle does not fly in this log for 10 samples or more "
            f"({whole.flying_source}: flying {100 * float(np.mean(whole.flying)):.0f} % of "
            f"{whole.duration:.1f} s): nothing to replay"
        )
    i0, i1 = max(segs, key=lambda s: s[1] - s[0])
    log = whole.segment(i0, i1)
    sc = AutopilotScenario(
        autopilot=autopilot,
        scheme=design["scheme"],
        vehicle=design["vehicle"],
        params_file=str(log_path),
    )
    over = dict(design["design"])
    # a log is often recorded far below the loop rate: sub-step the law until it is stable as
    # sampled at the log's rate (check_design), unless the file sets law_substeps itself
    tries = [over.pop("law_substeps")] if "law_substeps" in over else [1, 2, 4, 8, 16, 32, 64]
    if design["scheme"] == "l1pwc":
        tries = tries[:1]
    for m in tries:
        parts = []
        for a in "xyz":
            d = axis_design(sc, a).with_(ts=1.0 / log.rate)
            try:
                d = d.with_(**over, **({"law_substeps": m} if design["scheme"] != "l1pwc" else {}))
            except (TypeError, ParameterError) as exc:
                raise ConfigError(f"design: {exc}") from None
            parts.append(adaptive_part(d))
        check = check_design(AxisWise(tuple(parts)))
        if check.passed:
            break
    work = log.t.size * max(int(getattr(p, "law_substeps", 1)) for p in parts)
    if work > REPLAY_MAX_STEPS:  # a work bound, checked before the replay runs
        raise ConfigError(
            f"{log_path}: replaying {log.duration:.1f} s at {log.rate} Hz with "
            f"{work // log.t.size} law sub-step(s) is {work:.2e} law steps, more than "
            f"{REPLAY_MAX_STEPS:.0e} (about 80 us each: minutes); pass a lower --rate"
        )
    im = ActuatorModel(tau=sc.vehicle_model.tau_motor, delay_samples=1, ts=1.0 / log.rate, width=3)
    rep = shadow_replay(AxisWise(tuple(parts)), log.t, log.rates, log.torque_sp, im)
    fits = [
        identify_rate_axis(log.rates, log.torque_sp, log.rate, k, thrust=log.thrust)
        for k in range(3)
    ]
    v = sc.vehicle_model
    design_gain = [float(sc.torque_per_unit[k]) / v.inertia[k] for k in range(3)]
    segment = {"start_s": float(whole.t[i0]), "duration_s": log.duration,
               "flying_fraction": float(np.mean(whole.flying)), "source": whole.flying_source,
               "segments": len(segs), "log_duration_s": whole.duration}  # fmt: skip
    return {
        "log": log, "replay": rep, "fits": fits, "design_gain": design_gain, "scenario": sc,
        "law_substeps": m, "sampled_check": check, "segment": segment,
    }  # fmt: skip


# -- failure boundary ---------------------------------------------------------------------------


def run_family_batch(sc: AutopilotScenario, family: str, intensities, vehicles: dict | None = None):
    """Runs of ``sc`` with the disturbance ``family`` at ``intensities`` (one run each; with
    ``vehicles``, per-run vehicle parameters of the same length). The family replaces the
    scenario's fault and wind. Returns the metrics dict of :func:`run_autopilot_batch`."""
    one_of("family", family, tuple(FAMILIES))
    x = np.asarray(intensities, float)
    n = x.size
    base = sc.with_(fault="none", wind="none")
    if family in ("wind", "gust", "turbulence"):
        base = base.with_(wind="constant" if family == "wind" else family, aero=True)
        loop = autopilot_loop(base, wind=_wind(base, x), **(vehicles or {}))
    elif family == "noise":
        base = base.with_(sensors=True)
        ctrl = autopilot_controller(base, imu_scale=x)
        loop = autopilot_loop(base, controller=ctrl, **(vehicles or {}))
    else:
        loop = autopilot_loop(base, **(vehicles or {}))
        if family == "loss":
            loop = replace(loop, events=(MotorLoss(time=sc.t_fault, motor=sc.motor, fraction=x),))
        elif family == "payload":
            ev = (PayloadAttach(time=sc.t_fault, mass=x, offset=(sc.payload_offset, 0.0, 0.0)),)
            loop = replace(loop, events=ev)
        else:  # delay
            loop = replace(loop, command=replace(loop.command, extra_delay_samples=x.astype(int)))
    # the metrics read only t_fault and the altitude, which the family does not change
    return _run_batch(sc, loop, n)


def autopilot_boundary(
    sc: AutopilotScenario, family: str, metric: str, limit: float, lo: float, hi: float, *,
    n_mc: int = 0, quantile: float = 0.95, seed: int = 0, steps: int = 3, per_step: int = 4,
):  # fmt: skip
    """The largest intensity of ``family`` at which ``sc``'s controller keeps ``metric`` at or
    below ``limit`` (and the run ``ok``): :func:`~adaptflight.analysis.boundary.failure_boundary`.
    With ``n_mc`` sampled vehicles (``Vehicle.sample``) per intensity, the intensity that
    ``quantile`` of them survive."""
    from adaptflight.analysis.boundary import failure_boundary

    if metric not in AUTOPILOT_METRIC_KEYS:
        raise ParameterError(describe("metric", f"one of {AUTOPILOT_METRIC_KEYS}", metric))
    number("limit", limit, lo=0.0, lo_open=True)
    integer("n_mc", n_mc, lo=0, hi=10_000)
    integ = FAMILIES[family][2] if family in FAMILIES else False

    def evaluate(xs):
        m = max(n_mc, 1)
        runs = np.repeat(xs, m)
        veh = None
        if n_mc:
            veh = sc.vehicle_model.sample(runs.size, np.random.default_rng(seed))
        out = run_family_batch(sc, family, runs, veh)
        ok = (out["status"] == "ok") & (np.nan_to_num(out[metric], nan=np.inf) <= limit)
        return ok.reshape(xs.size, m).mean(axis=1)

    return failure_boundary(
        evaluate, lo, hi, steps=steps, per_step=per_step,
        quantile=quantile if n_mc else 1.0, integer=integ,
    )  # fmt: skip
