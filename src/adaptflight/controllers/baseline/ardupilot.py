"""ArduPilot copter's attitude and rate controllers and its motor mixer, as baselines.

The same equations as ArduPilot's public sources, written anew (ArduPilot/ardupilot, Copter 4.x:
``libraries/AC_AttitudeControl/AC_AttitudeControl.cpp`` (``attitude_controller_run_quat``,
``thrust_heading_rotation_angles``, ``update_ang_vel_target_from_att_error``),
``AC_AttitudeControl_Multi.h`` (default gains), ``libraries/AP_Math/control.cpp``
(``sqrt_controller``, ``inv_sqrt_controller``), ``libraries/AC_PID/AC_PID.cpp`` (``update_all``,
``update_i``, ``get_ff``), ``libraries/Filter/SlewLimiter.cpp`` (``modifier``),
``ArduCopter/Copter.cpp`` (``fast_loop``: the order of the loops), ``libraries/AP_Motors/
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

    ``libraries/AC_PID/AC_PID.cpp`` (``update_all``, ``update_i``, ``get_ff``) and
    ``libraries/Filter/SlewLimiter.cpp`` (``modifier``), ArduPilot master as read in 2026;
    defaults from ``AC_AttitudeControl_Multi.h`` @0074fbc9.

    Parameters (per axis roll, pitch, yaw; ArduPilot names)
    ----------
    p, i, d, ff : (float, float, float)
        ``P``, ``I``, ``D``, ``FF`` (defaults 0.135/0.135/0.0036/0 roll and pitch,
        0.18/0.018/0/0 yaw).
    imax : (float, float, float)
        ``IMAX`` (0.5).
    flt_t, flt_e, flt_d : (float, float, float)
        ``FLTT``, ``FLTE``, ``FLTD`` filter cutoffs, Hz, 0 = none (20/0/20 roll and pitch,
        20/2.5/20 yaw: ``AC_ATC_MULTI_RATE_RPY_FILT_HZ`` on every axis's D).
    smax : (float, float, float)
        ``SMAX`` slew-rate limit of the P+D output, 1/s (0 = off, the default).
    pdmax : (float, float, float)
        ``PDMX``: the largest ``|P + D|`` (0 = off, the default).
    d_ff : (float, float, float)
        ``D_FF``: the derivative feed-forward gain on the filtered target's rate of change
        (0 = off, the default).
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
    ``IMAX`` unless the mixer reports the axis limited and the step would grow it; the P+D
    output is ``Dmod (P error + D_gain D)``, scaled down to ``PDMX``, plus the integrator; the
    feed-forward ``FF target + D_FF d(target)/dt`` goes to the mixer separately (``roll_in_ff``).
    ``Dmod`` is ``SlewLimiter::modifier`` of the previous tick's P+D, as the firmware has it: a
    10 Hz filtered slew rate, peak tracking with a 300 ms window and a 1 s decay, two
    exceedance events of each sign needed within the window, never below 0.1.
    """

    p: tuple[float, float, float] = (0.135, 0.135, 0.18)
    i: tuple[float, float, float] = (0.135, 0.135, 0.018)
    d: tuple[float, float, float] = (0.0036, 0.0036, 0.0)
    ff: tuple[float, float, float] = (0.0, 0.0, 0.0)
    imax: tuple[float, float, float] = (0.5, 0.5, 0.5)
    flt_t: tuple[float, float, float] = (20.0, 20.0, 20.0)
    flt_e: tuple[float, float, float] = (0.0, 0.0, 2.5)
    flt_d: tuple[float, float, float] = (20.0, 20.0, 20.0)
    smax: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pdmax: tuple[float, float, float] = (0.0, 0.0, 0.0)
    d_ff: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate: int = 400
    gyro_filter: float = 0.0

    #: ``SlewLimiter``'s decay time constant, s (``AC_PID::Defaults.srtau``)
    slew_tau = 1.0

    def __post_init__(self):
        for name in ("p", "i", "d", "ff", "imax", "flt_t", "flt_e", "flt_d", "smax", "pdmax",
                     "d_ff"):  # fmt: skip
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
        for name in ("smax", "pdmax"):
            if min(getattr(self, name)) < 0:
                raise ParameterError(describe(name, ">= 0 (0 = off)", getattr(self, name)))

    @property
    def ts(self) -> float:
        return 1.0 / self.rate

    def filter_alphas(self, name: str) -> np.ndarray:
        """The smoothing factors ``(3,)`` of the filter cut-offs ``name`` (``flt_t``, ``flt_e``
        or ``flt_d``, Hz) at the loop rate (``AC_PID``'s ``calc_lowpass_alpha_dt``)."""
        return np.array([alpha_lowpass(f, self.ts) for f in getattr(self, name)])

    @property
    def slew_alpha(self) -> float:
        """The smoothing factor of ``SlewLimiter``'s 10 Hz slew-rate filter at the loop rate."""
        return alpha_lowpass(10.0, self.ts)

    @property
    def gyro_lowpass(self) -> Butterworth2:
        """The ``INS_GYRO_FILTER`` biquad at the loop rate (passes when 0)."""
        return Butterworth2(self.rate, self.gyro_filter)

    def init(self, n_runs: int) -> dict:
        from adaptflight.controllers.baseline.autopilot_kernel import slew_init

        z = np.zeros((n_runs, 3))
        return {
            "target": z.copy(), "error": z.copy(), "deriv": z.copy(), "integ": z.copy(),
            "pd_last": z.copy(), "slew": slew_init(n_runs), "reset": np.ones((n_runs, 1), bool),
            "gyro": np.zeros((n_runs, 2, 3)), "tick": np.zeros(n_runs),
        }  # fmt: skip

    def now_ms(self, tick: np.ndarray) -> np.ndarray:
        """``AP_HAL::millis()`` at loop tick ``tick`` (the run starts at 0 ms)."""
        return np.floor(tick * (1000.0 / self.rate) + 1e-9)

    def step(self, state: dict, target, measurement, limit):
        """``target``, ``measurement`` (n_runs, 3) rad/s (the raw gyro: the ``INS_GYRO_FILTER``
        low-pass is applied here); ``limit`` (n_runs, 3) bool (the mixer's
        ``limit.roll/pitch/yaw``). Returns ``(state, out (n_runs, 3), ff (n_runs, 3))``."""
        gyro, filtered = self.gyro_lowpass.step(state["gyro"], measurement)
        new, out, ff = self.update_all(state, target, filtered, limit)
        new["gyro"] = gyro
        return new, out, ff

    def update_all(self, state: dict, target, measurement, limit):
        """``AC_PID::update_all`` of the three axes on the already filtered ``measurement``
        (``get_gyro_latest()``); as :meth:`step` otherwise (the gyro filter's state is kept)."""
        dt = self.ts
        reset = state["reset"]
        a_t = self.filter_alphas("flt_t")
        tgt = np.where(reset, target, state["target"] + a_t * (target - state["target"]))
        e_new = state["error"] + self.filter_alphas("flt_e") * (
            (tgt - measurement) - state["error"]
        )
        err = np.where(reset, target - measurement, e_new)
        a_d = self.filter_alphas("flt_d")
        dd = state["deriv"] + a_d * ((err - state["error"]) / dt - state["deriv"])
        deriv = np.where(reset, 0.0, dd)
        t_rate = np.where(reset, 0.0, (tgt - state["target"]) / dt)  # for D_FF
        ki = np.asarray(self.i)
        integ = state["integ"]
        grow = ~limit | ((integ > 0) & (err < 0)) | ((integ < 0) & (err > 0))
        imax = np.asarray(self.imax)
        integ = np.where(
            ki > 0, np.where(grow, np.clip(integ + err * ki * dt, -imax, imax), integ), 0.0
        )
        slew = state["slew"]
        smax = np.asarray(self.smax)
        if np.any(smax > 0):
            from adaptflight.controllers.baseline.autopilot_kernel import slew_modifiers

            slew = slew.copy()
            now = self.now_ms(state["tick"])
            pd_last = np.ascontiguousarray(state["pd_last"])
            mod = slew_modifiers(slew, pd_last, dt, smax, self.slew_tau, self.slew_alpha, now)
        else:
            mod = np.ones_like(err)
        P = err * np.asarray(self.p) * mod
        D = deriv * np.asarray(self.d) * mod
        pdmax = np.asarray(self.pdmax)
        pd_abs = np.abs(P + D)
        cut = (pdmax > 0) & (pd_abs > pdmax)
        scale = np.where(cut, pdmax / np.where(cut, pd_abs, 1.0), 1.0)
        P, D = P * scale, D * scale
        new = {
            "target": tgt, "error": err, "deriv": deriv, "integ": integ, "pd_last": P + D,
            "slew": slew, "reset": np.zeros_like(reset), "gyro": state["gyro"],
            "tick": state["tick"] + 1,
        }  # fmt: skip
        ff = tgt * np.asarray(self.ff) + t_rate * np.asarray(self.d_ff)
        return new, P + D + integ, ff


#: ``AC_ATTITUDE_THRUST_ERROR_ANGLE_RAD``: above it the heading correction fades out, and above
#: twice it the yaw rate target is the measured yaw rate (``attitude_controller_run_quat``).
THRUST_ERROR_ANGLE = math.radians(30.0)
#: ``AC_ATTITUDE_YAW_MAX_ERROR_ANGLE_RAD``: the largest heading error the controller acts on.
YAW_MAX_ERROR_ANGLE = math.radians(45.0)


def ang_vel_limit(w: np.ndarray, rate_max) -> np.ndarray:
    """``AC_AttitudeControl::ang_vel_limit``: with both roll and pitch limits set, the roll and
    pitch rates are scaled together onto the ellipse of semi-axes ``rate_max[:2]`` (the thrust
    vector's rate keeps its direction); otherwise each is clipped to its own limit; yaw is
    clipped. ``w`` (n_runs, 3) rad/s, ``rate_max`` (3,) rad/s, 0 = none."""
    lim = np.asarray(rate_max, float)
    out = np.array(w, float, copy=True)
    if lim[0] > 0 and lim[1] > 0:
        n = np.hypot(out[:, 0] / lim[0], out[:, 1] / lim[1])
        k = np.where(n > 1.0, 1.0 / np.where(n > 1.0, n, 1.0), 1.0)
        out[:, 0] *= k
        out[:, 1] *= k
    else:
        for i in (0, 1):
            if lim[i] > 0:
                out[:, i] = np.clip(out[:, i], -lim[i], lim[i])
    if lim[2] > 0:
        out[:, 2] = np.clip(out[:, 2], -lim[2], lim[2])
    return out


def _clip_heading(err: np.ndarray, heading_max: float) -> None:
    """Clip the heading part ``err[:, 2]`` to ``heading_max`` (rad; inf: none), in place."""
    if math.isfinite(heading_max):
        err[:, 2] = np.clip(err[:, 2], -heading_max, heading_max)


@dataclass(frozen=True, kw_only=True)
class APAttitudeControl:
    """ArduPilot's quaternion attitude controller (angle P through the square-root controller),
    with ``ATC_RATE_FF_ENAB = 0`` (no input shaping: the target is the commanded attitude).

    ``libraries/AC_AttitudeControl/AC_AttitudeControl.cpp`` @5ecd6a1c:
    ``attitude_controller_run_quat``, ``thrust_heading_rotation_angles``,
    ``thrust_vector_rotation_angles``, ``update_ang_vel_target_from_att_error``,
    ``ang_vel_limit``.

    Parameters
    ----------
    p : (float, float, float)
        ``ATC_ANG_RLL_P``, ``ATC_ANG_PIT_P``, ``ATC_ANG_YAW_P`` (4.5 each), 1/s.
    accel_max : (float, float, float)
        ``ATC_ACCEL_R_MAX``, ``_P_MAX``, ``_Y_MAX`` in rad/s^2 (110000, 110000, 27000 cdeg/s^2).
        The square-root controller uses half of each, clipped to [40, 720] deg/s^2 (roll,
        pitch) and [10, 120] deg/s^2 (yaw); 0 = the linear law.
    rate_max : (float, float, float)
        ``ATC_RATE_R/P/Y_MAX`` in rad/s (0 = no limit, the default); roll and pitch together
        limit on an ellipse (:func:`ang_vel_limit`).
    rate : int
        Loop rate, Hz.

    Notes
    -----
    The heading error is limited to the error that saturates the yaw rate loop at zero yaw
    rate, ``min(inv_sqrt_controller(1/ATC_RAT_YAW_P, ATC_ANG_YAW_P, a_yaw), 45 deg)``
    (:meth:`heading_error_max`). When the thrust vector is more than 30 deg off its target the
    yaw rate target fades to the measured yaw rate, reaching it at 60 deg (the thrust vector is
    corrected first), and the yaw feed-forward is scaled by the same fraction
    (``_feedforward_scalar``) over 30-60 deg.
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

    def heading_error_max(self, rate_yaw_p: float) -> float:
        """The largest heading error acted on, rad (``thrust_heading_rotation_angles``): inf when
        ``rate_yaw_p`` (``ATC_RAT_YAW_P``) or ``ATC_ANG_YAW_P`` is 0 (no limit)."""
        from adaptflight.controllers.baseline.autopilot_kernel import inv_sqrt_controller

        p_yaw = float(self.p[2])
        if rate_yaw_p == 0 or p_yaw == 0:
            return math.inf
        a = min(max(float(self.accel_max[2]) / 2, math.radians(10.0)), math.radians(120.0))
        return min(inv_sqrt_controller(1.0 / rate_yaw_p, p_yaw, a), YAW_MAX_ERROR_ANGLE)

    def rotation_angles(self, q: np.ndarray, qt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``thrust_vector_rotation_angles``: the tilt error of the thrust vector (x, y) and the
        remaining heading error (z), rad, body frame, shape (n_runs, 3); and the angle between
        the thrust vectors (``thrust_error_angle``), rad, (n_runs,)."""
        ez = np.broadcast_to(EZ, q[:, 1:].shape)
        b = quat_rotate(q, ez)
        tgt = quat_rotate(qt, ez)
        cross = cross3(b, tgt)
        ang = np.arccos(np.clip(np.sum(b * tgt, axis=1), -1.0, 1.0))
        ln = np.linalg.norm(cross, axis=1)
        ok = (ln > 0) & (ang > 0)
        axis = np.where(ok[:, None], cross / np.where(ok, ln, 1.0)[:, None], ez)
        axis_b = quat_rotate(quat_conj(q), axis)
        corr = quat_from_axis_angle(axis_b, np.where(ok, ang, 0.0))
        rot = quat_axis_angle(corr)
        head = quat_mul(quat_mul(quat_conj(corr), quat_conj(q)), qt)
        err = np.stack([rot[:, 0], rot[:, 1], quat_axis_angle(head)[:, 2]], axis=1)
        return err, ang

    def attitude_error(self, q: np.ndarray, qt: np.ndarray, heading_max: float = math.inf):
        """``thrust_heading_rotation_angles``: :meth:`rotation_angles`' error with the heading
        part clipped to ``heading_max`` (rad), shape (n_runs, 3)."""
        err, _ = self.rotation_angles(q, qt)
        _clip_heading(err, heading_max)
        return err

    def command(self, q, qt, gyro_z, rate_yaw_p: float) -> tuple[np.ndarray, np.ndarray]:
        """``attitude_controller_run_quat``: the body-rate target (n_runs, 3) rad/s of attitude
        ``q`` and target ``qt`` with the measured yaw rate ``gyro_z`` (n_runs,) rad/s, and the
        yaw feed-forward's scalar (n_runs,)."""
        err, tilt = self.rotation_angles(q, qt)
        _clip_heading(err, self.heading_error_max(rate_yaw_p))
        w = sqrt_controller(err, np.asarray(self.p), self.sqrt_accel, 1.0 / self.rate)
        w = ang_vel_limit(w, self.rate_max)
        T = THRUST_ERROR_ANGLE
        s = np.where(tilt > T, 1.0 - (tilt - T) / T, 1.0)  # < 0 beyond 2T, where it is unused
        gz = np.broadcast_to(np.asarray(gyro_z, float), tilt.shape)
        blend = np.where(tilt > T, gz * (1 - s) + w[:, 2] * s, w[:, 2])
        w[:, 2] = np.where(tilt > 2 * T, gz, blend)
        return w, np.where(tilt > 2 * T, 1.0, s)

    def rate_target(self, q: np.ndarray, qt: np.ndarray, gyro_z=0.0, rate_yaw_p: float = 0.0):
        """Body-rate target (n_runs, 3) rad/s of :meth:`command`; by default without the
        heading limit (``rate_yaw_p`` 0) and at zero measured yaw rate."""
        return self.command(q, qt, gyro_z, rate_yaw_p)[0]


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
        return {
            "pos": self.position.init(n_runs), "rate": self.rate.init(n_runs),
            "rate_sp": np.zeros((n_runs, 3)), "attitude_ref": np.zeros((n_runs, 3)),
            "throttle": np.zeros(n_runs), "ff_scale": np.ones(n_runs),
        }  # fmt: skip

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        """One pass of Copter's ``fast_loop``, in its order: the rate PIDs on this tick's gyro
        and the targets the attitude and position controllers set on the previous pass
        (``rate_controller_run``, ``motors_output``), then those controllers on this tick's
        state for the next pass (``update_flight_mode``). On the first tick the targets are this
        tick's (the loop was already running on the same state)."""
        rst = state["rate"]
        gyro, meas = self.rate.gyro_lowpass.step(rst["gyro"], y[:, 9:12])
        pos, att_ref, thrust_n = self.position.step(state["pos"], r, y)
        ang = y[:, 6:9]
        q = quat_from_euler(ang[:, 0], ang[:, 1], ang[:, 2])
        qt = quat_from_euler(att_ref[:, 0], att_ref[:, 1], att_ref[:, 2])
        w_t, ff_scale = self.attitude.command(q, qt, meas[:, 2], float(self.rate.p[2]))
        g = self.position.mass * self.position.g
        throttle = np.clip(thrust_n / g * self.throttle_hover, 0.0, 1.0)
        first = rst["reset"][:, 0]
        used = {
            "rate_sp": np.where(first[:, None], w_t, state["rate_sp"]),
            "attitude_ref": np.where(first[:, None], att_ref, state["attitude_ref"]),
            "throttle": np.where(first, throttle, state["throttle"]),
            "ff_scale": np.where(first, ff_scale, state["ff_scale"]),
        }
        limit = y[:, 12:15] > 0.5 if y.shape[1] >= 15 else np.zeros((y.shape[0], 3), bool)
        rs, out, ff = self.rate.update_all(rst, used["rate_sp"], meas, limit)
        rs["gyro"] = gyro
        ff[:, 2] *= used["ff_scale"]  # _feedforward_scalar on the yaw feed-forward only
        u = np.concatenate([used["throttle"][:, None], out + ff], axis=1)
        new = {"pos": pos, "rate": rs, "rate_sp": w_t, "attitude_ref": att_ref,
               "throttle": throttle, "ff_scale": ff_scale}  # fmt: skip
        return new, u, {"attitude_ref": used["attitude_ref"], "rate_sp": used["rate_sp"]}
