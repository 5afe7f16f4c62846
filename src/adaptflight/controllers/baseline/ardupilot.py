"""ArduPilot copter's attitude and rate controllers and its motor mixer, as baselines.

The same equations as ArduPilot's public sources, written anew (ArduPilot/ardupilot, Copter 4.x:
``libraries/AC_AttitudeControl/AC_AttitudeControl.cpp`` (``attitude_controller_run_quat``,
``thrust_heading_rotation_angles``, ``update_ang_vel_target_from_att_error``),
``AC_AttitudeControl_Multi.h`` (default gains), ``libraries/AP_Math/control.cpp``
(``sqrt_controller``), ``libraries/AC_PID/AC_PID.cpp`` (``update_all``, ``update_i``),
``libraries/Filter/SlewLimiter.cpp`` (the envelope form), ``libraries/AP_Motors/
AP_MotorsMatrix.cpp`` (``add_motor``, ``normalise_rpy_factors``,
``output_armed_stabilizing``) and ``AP_Motors_Thrust_Linearization.cpp``
(``apply_thrust_curve_and_volt_scaling``, battery compensation 1)).

Units are ArduPilot's: rate-controller outputs (roll/pitch/yaw "in") are fractions of the motor
range, the throttle is the normalised collective thrust, motor outputs are thrust-curve inputs in
[0, 1] (the ESC sees ``MOT_SPIN_MIN + (MOT_SPIN_MAX - MOT_SPIN_MIN) x``). The attitude target is
the commanded attitude itself (``ATC_RATE_FF_ENAB = 0``: no input shaping) [A]; the position
loops are this library's :class:`~adaptflight.controllers.baseline.PositionLoops` [A].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from adaptflight.controllers.baseline._axes import EZ, vec3
from adaptflight.controllers.baseline.filters import Butterworth2, alpha_lowpass
from adaptflight.controllers.baseline.position import PositionLoops
from adaptflight.errors import ParameterError, describe
from adaptflight.quaternion import (
    cross3,
    quat_axis_angle,
    quat_conj,
    quat_from_axis_angle,
    quat_from_euler,
    quat_mul,
    quat_rotate,
)
from adaptflight.validate import integer, number
from adaptflight.vehicle.geometry import RotorGeometry

__all__ = [
    "APAttitudeControl",
    "APMotorsMatrix",
    "APRatePID",
    "ArduCopter",
    "sqrt_controller",
]


def sqrt_controller(error, p, second_ord_lim, dt: float) -> np.ndarray:
    """ArduPilot's ``sqrt_controller``: linear ``p error`` near zero,
    ``sqrt(2 a (|e| - a/(2 p^2)))`` beyond ``a/p^2`` (so the commanded deceleration never
    exceeds ``a = second_ord_lim``), and never more than ``|error|/dt`` (no overshoot in one step).

    Parameters
    ----------
    error : array
        Angle error, rad.
    p : float or array
        Proportional gain, 1/s.
    second_ord_lim : float or array
        Acceleration limit, rad/s^2 (<= 0: the linear law).
    dt : float
        Step, s.
    """
    e = np.asarray(error, float)
    p = np.broadcast_to(np.asarray(p, float), e.shape)
    a = np.broadcast_to(np.asarray(second_ord_lim, float), e.shape)
    lin = e * p
    safe_p = np.where(p > 0, p, 1.0)
    ld = a / (safe_p * safe_p)
    root = np.sign(e) * np.sqrt(np.maximum(2.0 * a * (np.abs(e) - np.where(p > 0, ld / 2, 0)), 0))
    out = np.where(a <= 0, lin, np.where((p <= 0) | (np.abs(e) > ld), root, lin))
    if dt > 0:
        out = np.clip(out, -np.abs(e) / dt, np.abs(e) / dt)
    return out


@dataclass(frozen=True, kw_only=True)
class APRatePID:
    """ArduPilot's ``AC_PID`` on the three body rates (``ATC_RAT_RLL/PIT/YAW_*``).

    Parameters (per axis roll, pitch, yaw; ArduPilot names)
    ----------
    p, i, d, ff : (float, float, float)
        ``P``, ``I``, ``D``, ``FF`` (defaults 0.135/0.135/0.0036/0 roll and pitch,
        0.18/0.018/0/0 yaw: ``AC_AttitudeControl_Multi.h``).
    imax : (float, float, float)
        ``IMAX`` (0.5).
    flt_t, flt_e, flt_d : (float, float, float)
        ``FLTT``, ``FLTE``, ``FLTD`` filter cutoffs, Hz, 0 = none (20/0/20 roll and pitch,
        20/2.5/0 yaw).
    smax : (float, float, float)
        ``SMAX`` slew-rate limit of the P+D output, 1/s (0 = off, the default).
    rate : int
        Loop rate, Hz (``SCHED_LOOP_RATE``, default 400).
    gyro_filter : float
        ``INS_GYRO_FILTER``, Hz (0 = off, the default here; the firmware's default is 20): the
        second-order low-pass AP_InertialSensor applies to the gyro before the rate PID reads it
        (``get_gyro_latest()``; ``DigitalBiquadFilter``, the same biquad as PX4's
        ``LowPassFilter2p``). The firmware runs it at the gyro's sample rate; the model at the
        loop rate, which is what the rate PID samples.

    Notes
    -----
    Per tick, ``target += a_T (t - target)``, ``error += a_E ((target - y) - error)``,
    ``D += a_D ((error - error_last)/dt - D)``; the integrator grows by ``I error dt`` within
    ``IMAX`` unless the mixer reports the axis limited and the step would grow it; the output
    is ``Dmod (P error + D_gain D) + integrator`` and the feed-forward ``FF target`` (the
    ``roll_in_ff`` of the mixer). ``Dmod`` is the slew limiter's modifier of the previous tick's
    P+D (10 Hz filtered slew rate, 1 s envelope decay, never below 0.1).
    """

    p: tuple[float, float, float] = (0.135, 0.135, 0.18)
    i: tuple[float, float, float] = (0.135, 0.135, 0.018)
    d: tuple[float, float, float] = (0.0036, 0.0036, 0.0)
    ff: tuple[float, float, float] = (0.0, 0.0, 0.0)
    imax: tuple[float, float, float] = (0.5, 0.5, 0.5)
    flt_t: tuple[float, float, float] = (20.0, 20.0, 20.0)
    flt_e: tuple[float, float, float] = (0.0, 0.0, 2.5)
    flt_d: tuple[float, float, float] = (20.0, 20.0, 0.0)
    smax: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate: int = 400
    gyro_filter: float = 0.0

    def __post_init__(self):
        for name in ("p", "i", "d", "ff", "imax", "flt_t", "flt_e", "flt_d", "smax"):
            object.__setattr__(self, name, vec3(name, getattr(self, name)))
        integer("rate", self.rate, lo=1, hi=100_000)
        number("gyro_filter", self.gyro_filter, lo=0.0, hi=self.rate / 2, hi_open=True, unit="Hz")
        for name in ("flt_t", "flt_e", "flt_d"):
            if max(getattr(self, name)) >= self.rate / 2:
                raise ParameterError(
                    describe(
                        name,
                        f"below the Nyquist frequency {self.rate / 2:g} Hz",
                        getattr(self, name),
                    )
                )

    @property
    def ts(self) -> float:
        return 1.0 / self.rate

    def filter_alphas(self, name: str) -> np.ndarray:
        """The smoothing factors ``(3,)`` of the filter cut-offs ``name`` (``flt_t``, ``flt_e``
        or ``flt_d``, Hz) at the loop rate (``AC_PID``'s ``calc_lowpass_alpha_dt``)."""
        return np.array([alpha_lowpass(f, self.ts) for f in getattr(self, name)])

    def _alphas(self, name: str) -> np.ndarray:
        return self.filter_alphas(name)

    @property
    def gyro_lowpass(self) -> Butterworth2:
        """The ``INS_GYRO_FILTER`` biquad at the loop rate (passes when 0)."""
        return Butterworth2(self.rate, self.gyro_filter)

    def init(self, n_runs: int) -> dict:
        z = np.zeros((n_runs, 3))
        return {
            "target": z.copy(), "error": z.copy(), "deriv": z.copy(), "integ": z.copy(),
            "pd_last": z.copy(), "slew_last": z.copy(), "slew_f": z.copy(), "slew_pos": z.copy(),
            "slew_neg": z.copy(), "reset": np.ones((n_runs, 1), bool),
            "gyro": np.zeros((n_runs, 2, 3)),
        }  # fmt: skip

    def _slew_modifier(self, st: dict, sample: np.ndarray):
        smax = np.asarray(self.smax)
        dt, tau = self.ts, 1.0
        a = alpha_lowpass(10.0, dt)
        rate = (sample - st["slew_last"]) / dt
        f = st["slew_f"] + a * (rate - st["slew_f"])
        decay = 1.0 - min(dt, tau) / tau
        pos = np.where(f > st["slew_pos"], np.minimum(f, 10 * smax), st["slew_pos"] * decay)
        neg = np.where(f < -st["slew_neg"], np.minimum(-f, 10 * smax), st["slew_neg"] * decay)
        amp = np.minimum(pos, neg)
        on = smax > 0
        mod = np.where(on & (amp > smax), smax / np.maximum(amp, np.where(on, smax, 1.0)), 1.0)
        keep = np.broadcast_to(on, f.shape)
        return mod, {
            "slew_last": np.where(keep, sample, st["slew_last"]),
            "slew_f": np.where(keep, f, st["slew_f"]),
            "slew_pos": np.where(keep, pos, st["slew_pos"]),
            "slew_neg": np.where(keep, neg, st["slew_neg"]),
        }

    def step(self, state: dict, target, measurement, limit):
        """``target``, ``measurement`` (n_runs, 3) rad/s; ``limit`` (n_runs, 3) bool (the mixer's
        ``limit.roll/pitch/yaw``). Returns ``(state, out (n_runs, 3), ff (n_runs, 3))``."""
        dt = self.ts
        reset = state["reset"]
        gyro, measurement = self.gyro_lowpass.step(state["gyro"], measurement)
        tgt = np.where(
            reset, target, state["target"] + self._alphas("flt_t") * (target - state["target"])
        )
        e_new = state["error"] + self._alphas("flt_e") * ((tgt - measurement) - state["error"])
        err = np.where(reset, target - measurement, e_new)
        dd = state["deriv"] + self._alphas("flt_d") * ((err - state["error"]) / dt - state["deriv"])
        deriv = np.where(reset, 0.0, dd)
        ki = np.asarray(self.i)
        integ = state["integ"]
        grow = ~limit | ((integ > 0) & (err < 0)) | ((integ < 0) & (err > 0))
        imax = np.asarray(self.imax)
        integ = np.where(
            ki > 0, np.where(grow, np.clip(integ + err * ki * dt, -imax, imax), integ), 0.0
        )
        mod, slew = self._slew_modifier(state, state["pd_last"])
        P = err * np.asarray(self.p) * mod
        D = deriv * np.asarray(self.d) * mod
        new = {
            "target": tgt, "error": err, "deriv": deriv, "integ": integ, "pd_last": P + D,
            "reset": np.zeros_like(reset), "gyro": gyro, **slew,
        }  # fmt: skip
        return new, P + D + integ, tgt * np.asarray(self.ff)


@dataclass(frozen=True, kw_only=True)
class APAttitudeControl:
    """ArduPilot's quaternion attitude controller (angle P through the square-root controller).

    Parameters
    ----------
    p : (float, float, float)
        ``ATC_ANG_RLL_P``, ``ATC_ANG_PIT_P``, ``ATC_ANG_YAW_P`` (4.5 each), 1/s.
    accel_max : (float, float, float)
        ``ATC_ACCEL_R_MAX``, ``_P_MAX``, ``_Y_MAX`` in rad/s^2 (110000, 110000, 27000 cdeg/s^2).
        The square-root controller uses half of each, clipped to [40, 720] deg/s^2 (roll,
        pitch) and [10, 120] deg/s^2 (yaw); 0 = the linear law.
    rate_max : (float, float, float)
        ``ATC_RATE_R/P/Y_MAX`` in rad/s (0 = no limit, the default).
    rate : int
        Loop rate, Hz.
    """

    p: tuple[float, float, float] = (4.5, 4.5, 4.5)
    accel_max: tuple[float, float, float] = tuple(
        math.radians(v / 100) for v in (110000, 110000, 27000)
    )
    rate_max: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate: int = 400

    def __post_init__(self):
        for name in ("p", "accel_max", "rate_max"):
            object.__setattr__(self, name, vec3(name, getattr(self, name)))
        integer("rate", self.rate, lo=1, hi=100_000)

    @property
    def sqrt_accel(self) -> np.ndarray:
        """The square-root controller's acceleration limits, rad/s^2, shape (3,)."""
        r = math.radians
        a = np.asarray(self.accel_max) / 2
        lo = np.array([r(40.0), r(40.0), r(10.0)])
        hi = np.array([r(720.0), r(720.0), r(120.0)])
        return np.where(np.asarray(self.accel_max) > 0, np.clip(a, lo, hi), 0.0)

    def attitude_error(self, q: np.ndarray, qt: np.ndarray) -> np.ndarray:
        """``thrust_heading_rotation_angles``: the tilt error of the thrust vector (x, y) and the
        remaining heading error (z), rad, body frame, shape (n_runs, 3)."""
        ez = np.broadcast_to(EZ, q[:, 1:].shape)
        b = quat_rotate(q, ez)
        tgt = quat_rotate(qt, ez)
        cross = cross3(b, tgt)
        ang = np.arccos(np.clip(np.sum(b * tgt, axis=1), -1.0, 1.0))
        ln = np.linalg.norm(cross, axis=1)
        ok = (ln > 0) & (ang > 0)
        axis = np.where(ok[:, None], cross / np.where(ok, ln, 1.0)[:, None], ez)
        ang = np.where(ok, ang, 0.0)
        axis_b = quat_rotate(quat_conj(q), axis)
        corr = quat_from_axis_angle(axis_b, ang)
        rot = quat_axis_angle(corr)
        head = quat_mul(quat_mul(quat_conj(corr), quat_conj(q)), qt)
        return np.stack([rot[:, 0], rot[:, 1], quat_axis_angle(head)[:, 2]], axis=1)

    def rate_target(self, q: np.ndarray, qt: np.ndarray) -> np.ndarray:
        """Body-rate target (n_runs, 3) rad/s of attitude ``q`` and target ``qt``."""
        err = self.attitude_error(q, qt)
        w = sqrt_controller(err, np.asarray(self.p), self.sqrt_accel, 1.0 / self.rate)
        lim = np.asarray(self.rate_max)
        return np.where(lim > 0, np.clip(w, -lim, lim), w)


def _frame_factors(rotors: RotorGeometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``add_motor`` factors from the geometry (roll = cos(angle + 90 deg), pitch = cos(angle)
    of each arm's angle from forward, yaw = +1 CCW / -1 CW), normalised so the largest of each
    is 0.5 (``normalise_rpy_factors``)."""
    xy = rotors.xy
    ang = np.arctan2(xy[:, 1], xy[:, 0])
    roll, pitch, yaw = np.cos(ang + math.pi / 2), np.cos(ang), rotors.spin.copy()
    return tuple(0.5 * f / np.abs(f).max() for f in (roll, pitch, yaw))  # type: ignore[return-value]


@dataclass(frozen=True, kw_only=True)
class APMotorsMatrix:
    """ArduPilot's matrix mixer with thrust linearisation.

    Parameters
    ----------
    rotors : RotorGeometry
        Frame (``FRAME_CLASS``/``FRAME_TYPE``) as hub positions and spin directions.
    expo : float
        ``MOT_THST_EXPO`` in [-1, 1] (default 0.65).
    spin_min, spin_max : float
        ``MOT_SPIN_MIN`` (0.15), ``MOT_SPIN_MAX`` (0.95): the ESC range of the output.
    yaw_headroom : float
        ``MOT_YAW_HEADROOM`` / 1000 (default 0.2).
    throttle_hover : float
        ``MOT_THST_HOVER`` (0.35): the attitude controller's throttle-mix reference.
    thr_mix : float
        ``ATC_THR_MIX_MAX`` (0.5): ``throttle_avg_max = max(thr, thr (1 - mix) + hover mix)``.
    """

    rotors: RotorGeometry
    expo: float = 0.65
    spin_min: float = 0.15
    spin_max: float = 0.95
    yaw_headroom: float = 0.2
    throttle_hover: float = 0.35
    thr_mix: float = 0.5

    n_feedback = 3  # limit.roll, limit.pitch, limit.yaw

    def __post_init__(self):
        if not (isinstance(self.expo, int | float) and -1 <= self.expo <= 1):
            raise ParameterError(describe("expo", "in [-1, 1] (MOT_THST_EXPO)", self.expo))
        if not (0 <= self.spin_min < self.spin_max <= 1):
            raise ParameterError(
                describe(
                    "spin_min, spin_max",
                    "0 <= MOT_SPIN_MIN < MOT_SPIN_MAX <= 1",
                    (self.spin_min, self.spin_max),
                )
            )
        for name, lo, hi in (
            ("yaw_headroom", 0, 0.5),
            ("throttle_hover", 0.1, 0.8),
            ("thr_mix", 0, 1),
        ):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and lo <= v <= hi):
                raise ParameterError(describe(name, f"in [{lo}, {hi}]", v))
        object.__setattr__(self, "_factors", _frame_factors(self.rotors))

    @property
    def n_rotors(self) -> int:
        return self.rotors.n_rotors

    @property
    def factors(self) -> dict[str, np.ndarray]:
        r, p, y = self._factors
        return {"roll": r.copy(), "pitch": p.copy(), "yaw": y.copy()}

    def torque_per_unit(self, thrust_max: float, k_torque_over_k_thrust: float) -> np.ndarray:
        """Body torques (N m) of a unit roll, pitch and yaw input, with ``thrust_max`` (N) the
        rotor thrust at full output and ``K_Q/K_T`` (m) the yaw moment per thrust: the input
        gains of the rate-axis model in these units."""
        r, p, y = self._factors
        xy = self.rotors.xy
        spin = self.rotors.spin
        return np.array(
            [-(xy[:, 1] * r).sum(), (xy[:, 0] * p).sum(), k_torque_over_k_thrust * (spin * y).sum()]
        ) * thrust_max  # fmt: skip

    def thrust_to_output(self, thrust: np.ndarray) -> np.ndarray:
        """``apply_thrust_curve_and_volt_scaling`` (battery compensation 1): thrust fraction ->
        thrust-curve input in [0, 1]."""
        e = self.expo
        t = np.clip(thrust, 0.0, 1.0)
        if e == 0:
            return t
        return np.clip(((e - 1) + np.sqrt((1 - e) ** 2 + 4 * e * t)) / (2 * e), 0.0, 1.0)

    def init(self, n_runs: int) -> np.ndarray:
        return np.zeros((n_runs, self.n_feedback))

    def allocate(self, state: np.ndarray, v: np.ndarray):
        """``v = [throttle, roll, pitch, yaw]`` (n_runs, 4) -> ``(limit flags (n_runs, 3), motor
        outputs (n_runs, n_rotors), extras)``."""
        from adaptflight.controllers.baseline._mixers import ardupilot_mix

        r, p, y = self._factors
        thr = v[:, 0]
        avg_max = np.maximum(thr, thr * (1 - self.thr_mix) + self.throttle_hover * self.thr_mix)
        out, lim = ardupilot_mix(
            np.ascontiguousarray(v[:, 1:4]), np.ascontiguousarray(thr), avg_max, r, p, y,
            np.ones(self.n_rotors), float(self.yaw_headroom),
        )  # fmt: skip
        s = self.thrust_to_output(out)
        pwm = self.spin_min + (self.spin_max - self.spin_min) * s
        return lim[:, :3], s, {"thrust_rpyt": out, "actuator": pwm, "limit": lim}


@dataclass(frozen=True, kw_only=True)
class ArduCopter:
    """ArduPilot's attitude and rate loops behind this library's position loops: the baseline
    whose output (the roll/pitch/yaw inputs of the mixer) an augmentation adds to.

    ``r = [N, E, D (m), psi (rad)]``; ``y`` = 12 rigid-body outputs, then the mixer's 3 limit
    flags (:class:`~adaptflight.controllers.Allocated`). Output ``[throttle, roll, pitch, yaw]``
    (the feed-forward is added to the PID outputs, as ``roll_in + roll_in_ff`` in the mixer).

    Parameters
    ----------
    rate : APRatePID
    attitude : APAttitudeControl
    position : PositionLoops
        Outer loops at the rate loop's period.
    throttle_hover : float
        ``MOT_THST_HOVER``: the throttle that holds ``m g``.
    """

    rate: APRatePID = field(default_factory=APRatePID)
    attitude: APAttitudeControl = field(default_factory=APAttitudeControl)
    position: PositionLoops = field(default_factory=lambda: PositionLoops(ts=0.0025))
    throttle_hover: float = 0.35

    n_outputs = 4

    def __post_init__(self):
        if abs(self.position.ts - self.rate.ts) > 1e-12 or self.attitude.rate != self.rate.rate:
            raise ParameterError(
                describe(
                    "position.ts, attitude.rate",
                    f"the rate loop's {self.rate.rate} Hz",
                    (self.position.ts, self.attitude.rate),
                )
            )
        if not (isinstance(self.throttle_hover, int | float) and 0.1 <= self.throttle_hover <= 0.8):
            raise ParameterError(
                describe("throttle_hover", "in [0.1, 0.8] (MOT_THST_HOVER)", self.throttle_hover)
            )

    @property
    def ts(self) -> float:
        return self.rate.ts

    def init(self, n_runs: int) -> dict:
        return {"pos": self.position.init(n_runs), "rate": self.rate.init(n_runs)}

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        pos, att_ref, thrust_n = self.position.step(state["pos"], r, y)
        ang = y[:, 6:9]
        q = quat_from_euler(ang[:, 0], ang[:, 1], ang[:, 2])
        qt = quat_from_euler(att_ref[:, 0], att_ref[:, 1], att_ref[:, 2])
        w_t = self.attitude.rate_target(q, qt)
        limit = y[:, 12:15] > 0.5 if y.shape[1] >= 15 else np.zeros((y.shape[0], 3), bool)
        rs, out, ff = self.rate.step(state["rate"], w_t, y[:, 9:12], limit)
        g = self.position.mass * self.position.g
        throttle = np.clip(thrust_n / g * self.throttle_hover, 0.0, 1.0)
        u = np.concatenate([throttle[:, None], out + ff], axis=1)
        return {"pos": pos, "rate": rs}, u, {"attitude_ref": att_ref, "rate_sp": w_t}
