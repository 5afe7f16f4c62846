"""The compiled steps of the autopilot baselines (numba):
:class:`~adaptflight.controllers.baseline.px4.PX4Multicopter` (:func:`px4_tick`: the position
loops, PX4's quaternion attitude controller, its rate controller with the gyro filters) and
:class:`~adaptflight.controllers.baseline.ardupilot.ArduCopter` (:func:`ardupilot_tick`: the
position loops, ArduPilot's thrust-heading attitude error through the square-root controller,
``AC_PID`` with its filters and slew limiter), one tick for every run on explicit state
arrays. The same equations as the numpy classes (which cite the autopilots' sources), in the
same order of operations; :mod:`adaptflight.sim.compiled_parts` calls them, tested against the
numpy steps on every registered PX4 and ArduPilot case.
"""

from __future__ import annotations

import math

import numpy as np

from adaptflight._numba import njit, sign
from adaptflight.controllers.baseline.kernel import position_loops_step

__all__ = ["N_SLEW", "NEVER_MS", "slew_init", "slew_modifier", "slew_modifiers"]

#: Per axis, the slew limiter's state (``SlewLimiter``'s members, ArduPilot
#: ``libraries/Filter/SlewLimiter.cpp`` @0057b570, ``N_EVENTS = 2``, ``WINDOW_MS = 300`` of
#: ``SlewLimiter.h``): 0 last sample, 1 filtered slew rate, 2/3 peak positive/negative slew rate,
#: 4/5 the times (ms) of those peaks, 6 oscillation slew rate, 7-8 / 9-10 the two positive /
#: negative exceedance times (ms), 11/12 their ring indices, 13/14 the "stored" flags.
N_SLEW = 15
#: The initial event and peak times: long before the run (the firmware's zeroed times with
#: ``millis()`` minutes after boot), so no old exceedance counts.
NEVER_MS = -1.0e9
_N_EVENTS = 2
_WINDOW_MS = 300.0


def slew_init(n_runs: int) -> np.ndarray:
    """The slew limiter's state of every run and axis before the first sample ``(n_runs, 3,
    N_SLEW)``: zeros, the peak and event times at :data:`NEVER_MS`."""
    s = np.zeros((n_runs, 3, N_SLEW))
    s[:, :, [4, 5, 7, 8, 9, 10]] = NEVER_MS
    return s


@njit(cache=True, error_model="numpy", inline="always")
def _qmul(p, q, out):
    pw, px, py, pz = p[0], p[1], p[2], p[3]
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    out[0] = pw * qw - px * qx - py * qy - pz * qz
    out[1] = pw * qx + px * qw + py * qz - pz * qy
    out[2] = pw * qy - px * qz + py * qw + pz * qx
    out[3] = pw * qz + px * qy - py * qx + pz * qw


@njit(cache=True, error_model="numpy", inline="always")
def _qconj(q, out):
    out[0] = q[0]
    for i in range(1, 4):
        out[i] = -q[i]


@njit(cache=True, error_model="numpy", inline="always")
def _qcanonical(q):
    if q[0] < 0:
        for i in range(4):
            q[i] = -q[i]


@njit(cache=True, error_model="numpy", inline="always")
def _qrotate(q, v, out):
    """``q v q^*`` (``quat_rotate``: ``t = 2 u x v``, ``v + w t + u x t``)."""
    w, u0, u1, u2 = q[0], q[1], q[2], q[3]
    t0 = 2.0 * (u1 * v[2] - u2 * v[1])
    t1 = 2.0 * (u2 * v[0] - u0 * v[2])
    t2 = 2.0 * (u0 * v[1] - u1 * v[0])
    out[0] = v[0] + w * t0 + (u1 * t2 - u2 * t1)
    out[1] = v[1] + w * t1 + (u2 * t0 - u0 * t2)
    out[2] = v[2] + w * t2 + (u0 * t1 - u1 * t0)


@njit(cache=True, error_model="numpy", inline="always")
def _qaxis_angle(q, out):
    """``quat_axis_angle``: the rotation vector of ``q``, angle wrapped into [-pi, pi]."""
    s = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    ang = 2.0 * math.atan2(s, q[0])
    if ang > math.pi:
        ang = ang - 2 * math.pi
    scale = ang / s if s > 1e-12 else 2.0
    for i in range(3):
        out[i] = q[1 + i] * scale


@njit(cache=True, error_model="numpy", inline="always")
def _qfrom_euler(phi, theta, psi, out):
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    out[0] = cr * cp * cy + sr * sp * sy
    out[1] = sr * cp * cy - cr * sp * sy
    out[2] = cr * sp * cy + sr * cp * sy
    out[3] = cr * cp * sy - sr * sp * cy


@njit(cache=True, error_model="numpy", inline="always")
def _qfrom_two_vectors(s, d, out):
    """``quat_from_two_vectors``: the shortest rotation taking unit ``s`` to unit ``d``."""
    c0 = s[1] * d[2] - s[2] * d[1]
    c1 = s[2] * d[0] - s[0] * d[2]
    c2 = s[0] * d[1] - s[1] * d[0]
    dt = s[0] * d[0] + s[1] * d[1] + s[2] * d[2]
    out[0] = dt + math.sqrt(dt * dt + (c0 * c0 + c1 * c1 + c2 * c2))
    out[1], out[2], out[3] = c0, c1, c2
    if math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) < 1e-5 and dt < 0:
        out[0] = 0.0
        if abs(s[0]) < abs(s[2]):
            out[1], out[2], out[3] = 0.0, -s[2], s[1]
        else:
            out[1], out[2], out[3] = s[1], -s[0], 0.0
    nrm = math.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3])
    for i in range(4):
        out[i] = out[i] / nrm


@njit(cache=True, error_model="numpy")
def px4_tick(
    y, r, kpos, vel, mass, g, tilt_max, ts, pv, att_gain, yaw_w, rate_max, divider,
    P, I, D, FF, int_lim, bg, bd, a_yaw, hover, k, gyro, dgyro, w_last, integ, yaw_tq, rate_sp,
    reset, landed, u_out, att_out,
):  # fmt: skip
    """One tick of every run of ``PX4Multicopter`` (tick ``k`` of the attitude divider).

    ``y`` ``(R, >= 12)`` (with the allocator's six saturation flags at 12:18 if present),
    ``r`` ``(R, 4)``. Position loops: ``kpos``, velocity PID rows ``vel`` ``(3, 7)``, nominal
    ``mass``, ``g``, ``tilt_max``, state ``pv`` ``(R, 3, 2)``. Attitude: ``att_gain`` (yaw
    divided by the yaw weight), ``yaw_w``, ``rate_max``. Rate: the parallel gains ``P, I, D,
    FF``, ``int_lim``, the gyro Butterworth's coefficients ``bg`` ``(b0, b1, b2, a1, a2)``, the
    D term's first-order smoothing factor ``bd`` ``(alpha,)``,
    the yaw torque low-pass ``a_yaw``, ``hover`` the thrust that holds ``m g`` (0..1); state
    ``gyro`` ``(R, 2, 3)``, ``dgyro`` ``(R, 3)``, ``w_last`` (the last filtered rate),
    ``integ`` ``(R, 3)``, ``yaw_tq`` ``(R,)``, the held ``rate_sp`` ``(R, 3)``, ``reset``
    ``(R,)`` (the filters start at this tick's sample): all updated in place; ``landed``
    ``(R,)`` holds the integrator (the land detector's gate). Out: ``u_out`` ``(R, 4)`` =
    ``[thrust (0..1), tau]``, ``att_out`` ``(R, 3)``.
    """
    R = y.shape[0]
    flags = y.shape[1] >= 18
    att = np.zeros(3)
    ve = np.zeros(3)
    acc = np.zeros(3)
    q = np.zeros(4)
    qd = np.zeros(4)
    qa = np.zeros(4)
    qb = np.zeros(4)
    qc = np.zeros(4)
    ez = np.zeros(3)
    ezd = np.zeros(3)
    tau = np.zeros(3)
    EZ = np.array([0.0, 0.0, 1.0])
    i400 = math.radians(400.0)
    for run in range(R):
        yr = y[run]
        thrust_n = position_loops_step(yr, r[run], pv[run], kpos, vel, mass, g, tilt_max,
                                       att, ve, acc)  # fmt: skip
        for i in range(3):
            att_out[run, i] = att[i]
        if k % divider == 0:  # PX4AttitudeControl.rate_setpoint
            _qfrom_euler(yr[6], yr[7], yr[8], q)
            _qfrom_euler(att[0], att[1], att[2], qd)
            _qrotate(q, EZ, ez)
            _qrotate(qd, EZ, ezd)
            _qfrom_two_vectors(ez, ezd, qa)
            if abs(qa[1]) > 1 - 1e-5 or abs(qa[2]) > 1 - 1e-5:
                for i in range(4):
                    qb[i] = qd[i]
            else:
                _qmul(qa, q, qb)  # qd_red
            _qconj(qb, qa)
            _qmul(qa, qd, qc)  # q_mix
            _qcanonical(qc)
            c0 = min(max(qc[0], -1.0), 1.0)
            c3 = min(max(qc[3], -1.0), 1.0)
            qa[0], qa[1], qa[2], qa[3] = math.cos(yaw_w * math.acos(c0)), 0.0, 0.0, math.sin(
                yaw_w * math.asin(c3))  # fmt: skip
            _qmul(qb, qa, qd)  # the yaw-weighted setpoint
            _qconj(q, qa)
            _qmul(qa, qd, qc)  # q_e
            _qcanonical(qc)
            _qrotate(qa, EZ, ez)  # the yaw-rate feed-forward axis (feed-forward 0)
            for i in range(3):
                v = 2.0 * qc[1 + i] * att_gain[i]
                v = v + ez[i] * 0.0
                rate_sp[run, i] = min(max(v, -rate_max[i]), rate_max[i])
        # PX4RateControl.step
        first = reset[run]
        if first:  # VehicleAngularVelocity::ResetFilters
            for i in range(3):
                seed = yr[9 + i] / (bg[0] + bg[1] + bg[2])
                gyro[run, 0, i], gyro[run, 1, i] = seed, seed
            reset[run] = False
        for i in range(3):
            w = yr[9 + i]
            d1, d2 = gyro[run, 0, i], gyro[run, 1, i]
            d0 = w - d1 * bg[3] - d2 * bg[4]
            gyro[run, 0, i], gyro[run, 1, i] = d0, d1
            w_f = bg[0] * d0 + bg[1] * d1 + bg[2] * d2
            if first:
                w_last[run, i] = w_f
                dgyro[run, i] = 0.0
            x = (w_f - w_last[run, i]) / ts  # the filtered rate's difference
            alpha = dgyro[run, i] + bd[0] * (x - dgyro[run, i])
            dgyro[run, i] = alpha
            sp = rate_sp[run, i]
            err = sp - w_f
            tau[i] = P[i] * err + integ[run, i] - D[i] * alpha + FF[i] * sp
            e_i = err
            if flags and yr[12 + i] > 0.5:
                e_i = min(e_i, 0.0)
            if flags and yr[15 + i] > 0.5:
                e_i = max(e_i, 0.0)
            f = e_i / i400
            i_factor = max(0.0, 1.0 - f * f)
            rate_i = integ[run, i] + i_factor * I[i] * e_i * ts
            if np.isfinite(rate_i) and not landed[run]:
                integ[run, i] = min(max(rate_i, -int_lim[i]), int_lim[i])
            w_last[run, i] = w_f
        yaw = yaw_tq[run] + a_yaw * (tau[2] - yaw_tq[run])
        yaw_tq[run] = yaw
        u_out[run, 0] = min(max(thrust_n * hover / (mass * g), 0.0), 1.0)
        u_out[run, 1] = tau[0]
        u_out[run, 2] = tau[1]
        u_out[run, 3] = yaw


@njit(cache=True, error_model="numpy")
def slew_modifier(s, sample, dt, smax, tau, a_f, now_ms):
    """``SlewLimiter::modifier(sample, dt)``: the gain multiplier in [0.1, 1] that holds the
    P+D output's oscillation slew rate to ``smax`` (1/s; <= 0: off, state untouched). ``s`` is
    one axis's state ``(N_SLEW,)`` (updated in place), ``tau`` the decay time constant (s,
    ``srtau`` = 1), ``a_f`` the 10 Hz slew-rate filter's smoothing factor, ``now_ms`` the time
    (integer ms, as ``AP_HAL::millis()``)."""
    if smax <= 0:
        return 1.0
    f = s[1] + a_f * ((sample - s[0]) / dt - s[1])
    s[1] = f
    s[0] = sample
    decay = min(dt, tau) / tau
    if s[13] == 0.0 and f > smax:  # a positive exceedance event
        k = int(s[11])
        k = 0 if k >= _N_EVENTS else k
        s[7 + k] = now_ms
        s[11] = k + 1
        s[13], s[14] = 1.0, 0.0
    if s[14] == 0.0 and f < -smax:  # a negative one
        k = int(s[12])
        k = 0 if k >= _N_EVENTS else k
        s[9 + k] = now_ms
        s[12] = k + 1
        s[14], s[13] = 1.0, 0.0
    oldest = min(now_ms, min(min(s[7], s[8]), min(s[9], s[10])))
    if f > s[2]:
        s[2] = min(f, 10.0 * smax)
        s[4] = now_ms
    elif now_ms - s[4] > _WINDOW_MS:
        s[2] *= 1.0 - decay
    if f < -s[3]:
        s[3] = min(-f, 10.0 * smax)
        s[5] = now_ms
    elif now_ms - s[5] > _WINDOW_MS:
        s[3] *= 1.0 - decay
    decayed = 0.5 * (s[2] + s[3])
    if now_ms - oldest > (_N_EVENTS + 1) * _WINDOW_MS:  # too few recent events: fade out
        decayed *= math.exp(-0.001 * (now_ms - oldest - (_N_EVENTS + 1) * _WINDOW_MS) / tau)
    attack = min(2.0 * decay, 1.0)
    osc = min((1.0 - attack) * s[6] + attack * decayed, decayed)
    s[6] = osc
    return smax / osc if osc > smax else 1.0


@njit(cache=True, error_model="numpy")
def slew_modifiers(state, samples, dt, smax, tau, a_f, now_ms):
    """:func:`slew_modifier` of every run and axis: ``state`` ``(R, 3, N_SLEW)`` in place,
    ``samples`` ``(R, 3)``, ``smax`` ``(3,)``, ``now_ms`` ``(R,)``; returns ``(R, 3)``."""
    out = np.ones(samples.shape)
    for run in range(samples.shape[0]):
        for i in range(3):
            out[run, i] = slew_modifier(state[run, i], samples[run, i], dt, smax[i], tau, a_f,
                                        now_ms[run])  # fmt: skip
    return out


@njit(cache=True, error_model="numpy", inline="always")
def inv_sqrt_controller(output, p, d_max):
    """ArduPilot's ``inv_sqrt_controller`` (``AP_Math/control.cpp``): the error at which the
    square-root controller of gain ``p`` and limit ``d_max`` outputs ``output``."""
    if d_max > 0 and p == 0:
        return output * output / (2.0 * d_max)
    if d_max <= 0:
        return output / p if p != 0 else 0.0
    if abs(output) < d_max / p:
        return output / p
    stop = 0.5 * d_max / (p * p) + output * output / (2.0 * d_max)
    return stop if output > 0 else -stop


@njit(cache=True, error_model="numpy", inline="always")
def _sqrt_controller(e, p, a, dt):
    """``ardupilot.sqrt_controller`` of one axis."""
    lin = e * p
    safe_p = p if p > 0 else 1.0
    ld = a / (safe_p * safe_p)
    root = sign(e) * math.sqrt(max(2.0 * a * (abs(e) - (ld / 2 if p > 0 else 0.0)), 0.0))
    if a <= 0:
        out = lin
    elif p <= 0 or abs(e) > ld:
        out = root
    else:
        out = lin
    if dt > 0:
        out = min(max(out, -abs(e) / dt), abs(e) / dt)
    return out


@njit(cache=True, error_model="numpy")
def ardupilot_tick(
    y, r, kpos, vel, mass, g, tilt_max, ts, pv, att_p, sqrt_acc, rate_max, heading_max,
    kp, ki, kd, kff, imax, a_t, a_e, a_d, smax, pdmax, kdff, a_slew, slew_tau, hover, gyro_b,
    tgt, err, deriv, integ, pd_last, slew, reset, gyro, tick, w_prev, att_prev, thr_prev,
    ffs_prev, u_out, att_out, w_out,
):  # fmt: skip
    """One tick of every run of ``ArduCopter`` (its ``step``, in Copter's ``fast_loop`` order).

    ``y`` ``(R, >= 12)`` (the mixer's three limit flags at 12:15 if present), ``r`` ``(R, 4)``;
    position loops as :func:`px4_tick`. Attitude: the angle gains ``att_p``, the square-root
    controller's limits ``sqrt_acc``, ``rate_max`` (0: none), the heading error limit
    ``heading_max`` (inf: none). Rate PID (``AC_PID``): ``kp, ki, kd, kff, imax``, the filters'
    smoothing factors ``a_t, a_e, a_d``, ``smax``, ``pdmax``, ``kdff``, the slew filter's
    ``a_slew`` and ``slew_tau``; its state (``(R, 3)`` each, ``slew`` ``(R, 3, N_SLEW)``,
    ``reset`` and ``tick`` ``(R,)``) updated in place. The gyro low-pass (``INS_GYRO_FILTER``):
    ``gyro_b`` = ``(b0, b1, b2, a1, a2)``, its delay elements ``gyro`` ``(R, 2, 3)``. The
    targets of the previous pass: ``w_prev``, ``att_prev`` ``(R, 3)``, ``thr_prev``,
    ``ffs_prev`` ``(R,)``, replaced by this pass's.
    Out: ``u_out`` ``(R, 4)`` = ``[throttle, roll, pitch, yaw]`` (PID plus feed-forward),
    ``att_out`` the attitude references, ``w_out`` the rate targets the PIDs tracked.
    """
    R = y.shape[0]
    flags = y.shape[1] >= 15
    att = np.zeros(3)
    ve = np.zeros(3)
    acc = np.zeros(3)
    q = np.zeros(4)
    qt = np.zeros(4)
    qa = np.zeros(4)
    qb = np.zeros(4)
    qc = np.zeros(4)
    b = np.zeros(3)
    bt = np.zeros(3)
    axis = np.zeros(3)
    axis_b = np.zeros(3)
    rot = np.zeros(3)
    rh = np.zeros(3)
    meas = np.zeros(3)
    wt = np.zeros(3)
    EZ = np.array([0.0, 0.0, 1.0])
    T30 = math.radians(30.0)  # APAttitudeControl: THRUST_ERROR_ANGLE
    for run in range(R):
        yr = y[run]
        for i in range(3):  # the INS_GYRO_FILTER biquad
            d0 = yr[9 + i] - gyro[run, 0, i] * gyro_b[3] - gyro[run, 1, i] * gyro_b[4]
            meas[i] = d0 * gyro_b[0] + gyro[run, 0, i] * gyro_b[1] + gyro[run, 1, i] * gyro_b[2]
            gyro[run, 1, i] = gyro[run, 0, i]
            gyro[run, 0, i] = d0
        thrust_n = position_loops_step(yr, r[run], pv[run], kpos, vel, mass, g, tilt_max,
                                       att, ve, acc)  # fmt: skip
        # APAttitudeControl.rotation_angles (thrust_vector_rotation_angles)
        _qfrom_euler(yr[6], yr[7], yr[8], q)
        _qfrom_euler(att[0], att[1], att[2], qt)
        _qrotate(q, EZ, b)
        _qrotate(qt, EZ, bt)
        c0 = b[1] * bt[2] - b[2] * bt[1]
        c1 = b[2] * bt[0] - b[0] * bt[2]
        c2 = b[0] * bt[1] - b[1] * bt[0]
        ang = math.acos(min(max(b[0] * bt[0] + b[1] * bt[1] + b[2] * bt[2], -1.0), 1.0))
        tilt = ang
        ln = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        if ln > 0 and ang > 0:
            axis[0], axis[1], axis[2] = c0 / ln, c1 / ln, c2 / ln
        else:
            axis[0], axis[1], axis[2] = 0.0, 0.0, 1.0
            ang = 0.0
        _qconj(q, qa)
        _qrotate(qa, axis, axis_b)
        h = ang / 2
        qb[0] = math.cos(h)  # corr = quat_from_axis_angle(axis_b, ang)
        for i in range(3):
            qb[1 + i] = math.sin(h) * axis_b[i]
        _qaxis_angle(qb, rot)
        _qconj(qb, qc)
        _qmul(qc, qa, qb)  # conj(corr) conj(q)
        _qmul(qb, qt, qc)  # ... q_t: the heading error
        _qaxis_angle(qc, rh)
        rot[2] = min(max(rh[2], -heading_max), heading_max)
        for i in range(3):  # APAttitudeControl.command
            wt[i] = _sqrt_controller(rot[i], att_p[i], sqrt_acc[i], ts)
        if rate_max[0] > 0 and rate_max[1] > 0:  # ang_vel_limit
            n = math.sqrt((wt[0] / rate_max[0]) ** 2 + (wt[1] / rate_max[1]) ** 2)
            if n > 1.0:
                wt[0] /= n
                wt[1] /= n
        else:
            for i in range(2):
                if rate_max[i] > 0:
                    wt[i] = min(max(wt[i], -rate_max[i]), rate_max[i])
        if rate_max[2] > 0:
            wt[2] = min(max(wt[2], -rate_max[2]), rate_max[2])
        ffs = 1.0
        if tilt > 2 * T30:
            wt[2] = meas[2]
        elif tilt > T30:
            ffs = 1.0 - (tilt - T30) / T30
            wt[2] = meas[2] * (1.0 - ffs) + wt[2] * ffs
        thr = min(max(thrust_n / (mass * g) * hover, 0.0), 1.0)
        rs = reset[run]
        if rs:  # the first pass: the targets are this pass's
            for i in range(3):
                w_prev[run, i] = wt[i]
                att_prev[run, i] = att[i]
            thr_prev[run] = thr
            ffs_prev[run] = ffs
        # APRatePID.update_all on the previous pass's targets
        now_ms = math.floor(tick[run] * ts * 1000.0 + 1e-9)
        for i in range(3):
            target = w_prev[run, i]
            w_out[run, i] = target
            att_out[run, i] = att_prev[run, i]
            t_old = tgt[run, i]
            t_new = target if rs else t_old + a_t[i] * (target - t_old)
            e_old = err[run, i]
            e_new = target - meas[i] if rs else e_old + a_e[i] * ((t_new - meas[i]) - e_old)
            d_new = 0.0 if rs else deriv[run, i] + a_d[i] * ((e_new - e_old) / ts - deriv[run, i])
            t_rate = 0.0 if rs else (t_new - t_old) / ts
            it = integ[run, i]
            if ki[i] > 0:
                lim = flags and yr[12 + i] > 0.5
                if (not lim) or (it > 0 and e_new < 0) or (it < 0 and e_new > 0):
                    it = min(max(it + e_new * ki[i] * ts, -imax[i]), imax[i])
            else:
                it = 0.0
            mod = slew_modifier(slew[run, i], pd_last[run, i], ts, smax[i], slew_tau, a_slew,
                                now_ms)  # fmt: skip
            P = e_new * kp[i] * mod
            D = d_new * kd[i] * mod
            pd = abs(P + D)
            if pdmax[i] > 0 and pd > pdmax[i]:  # PDMX
                P *= pdmax[i] / pd
                D *= pdmax[i] / pd
            tgt[run, i], err[run, i], deriv[run, i], integ[run, i] = t_new, e_new, d_new, it
            pd_last[run, i] = P + D
            fsc = ffs_prev[run] if i == 2 else 1.0
            u_out[run, 1 + i] = P + D + it + (t_new * kff[i] + t_rate * kdff[i]) * fsc
        u_out[run, 0] = thr_prev[run]
        reset[run] = False
        tick[run] += 1.0
        for i in range(3):  # this pass's targets, for the next
            w_prev[run, i] = wt[i]
            att_prev[run, i] = att[i]
        thr_prev[run] = thr
        ffs_prev[run] = ffs
