"""Compiled steps of the baseline controllers (numba), shared by the compiled tick loops
(:mod:`adaptflight.sim._lti_kernel`, :mod:`adaptflight.sim._six_dof_loop`) and the compiled
autopilot steps (:mod:`adaptflight.controllers.baseline.autopilot_kernel`)."""

from __future__ import annotations

import math

import numpy as np

from adaptflight._numba import njit
from adaptflight.vehicle.rotation_kernel import t_be

__all__ = []


@njit(cache=True, error_model="numpy", inline="always")
def pid_step(e, st, kp, ki, kd, tf, ts, sat, kaw):
    """One channel of :class:`~adaptflight.controllers.baseline.DiscretePID` (state
    ``st = [I, f]``, updated in place; ``sat <= 0``: no saturation); returns ``u``."""
    diff = e - st[1]
    v = kp * e + st[0] + (kd / tf) * diff
    u = v
    if sat > 0.0:
        u = min(max(v, -sat), sat)
    st[0] = st[0] + ts * (ki * e + kaw * (u - v))
    st[1] = st[1] + (ts / tf) * diff
    return u


@njit(cache=True, error_model="numpy", inline="always")
def backstepping_step(ang, w, r, st, kn, an, hn, am1, am2, ts, wb, sat, a_r, w_r, u):
    """One step of :class:`~adaptflight.controllers.baseline.BacksteppingAttitude`
    (Eq. (13.77)-(13.78)) on the three axes: angles ``ang``, rates ``w``, reference ``r``
    ``(3,)``; state ``st`` ``(7,)`` = ``[alpha_r (3), omega_r of the last tick (3), started]``,
    updated in place; ``wb <= 0``: no prefilter, ``sat <= 0``: no saturation. Writes the
    filtered reference ``a_r``, ``omega_r`` ``w_r`` and the moments ``u`` ``(3,)``."""
    da = np.empty(3)
    for i in range(3):
        if wb > 0.0:
            a_r[i] = st[i]
            da[i] = wb * (r[i] - a_r[i])
        else:
            a_r[i] = r[i]
            da[i] = 0.0
    at0, at1, at2 = ang[0] - a_r[0], ang[1] - a_r[1], ang[2] - a_r[2]
    sf, cf = math.sin(ang[0]), math.cos(ang[0])
    st_, ct = math.sin(ang[1]), math.cos(ang[1])
    tt = math.tan(ang[1])
    v0, v1, v2 = da[0] + am1 * at0, da[1] + am1 * at1, da[2] + am1 * at2
    # omega_r = E (alpha_r' + A_m1 alpha~), E of Eq. (11.7)
    w_r[0] = 1.0 * v0 + 0.0 * v1 + -st_ * v2
    w_r[1] = 0.0 * v0 + cf * v1 + sf * ct * v2
    w_r[2] = 0.0 * v0 + -sf * v1 + cf * ct * v2
    # (E^{-1})^T alpha~: the columns of E^{-1}
    g0 = 1.0 * at0 + 0.0 * at1 + 0.0 * at2
    g1 = sf * tt * at0 + cf * at1 + sf / ct * at2
    g2 = cf * tt * at0 + -sf * at1 + cf / ct * at2
    gy = (w[1] * w[2], w[0] * w[2], w[0] * w[1])  # f(omega) of Eq. (11.19)
    gs = (g0, g1, g2)
    for i in range(3):
        dw = st[6] * (w_r[i] - st[3 + i]) / ts
        inner = gs[i] + hn[i] * gy[i] - dw - am2 * (w[i] - w_r[i])
        ui = -an[i] * w[i] - inner / kn[i]
        if sat > 0.0:
            ui = min(max(ui, -sat), sat)
        u[i] = ui
    e = math.exp(-wb * ts) if wb > 0.0 else 0.0
    for i in range(3):
        st[i] = e * a_r[i] + (1 - e) * r[i] if wb > 0.0 else r[i]
        st[3 + i] = w_r[i]
    st[6] = 1.0


@njit(cache=True, error_model="numpy", inline="always")
def position_loops_step(y, r, pv, kpos, vel, mass, g, tilt_max, att, ve, acc):
    """One run of :class:`~adaptflight.controllers.baseline.PositionLoops`: ``y`` the 12
    rigid-body outputs, ``r = [N, E, D, psi]``; the velocity PIDs' state ``pv`` ``(3, 2)``
    (rows ``[kp, ki, kd, tf, sat, kaw, ts]`` in ``vel``, ``ts`` the PID's own period, s)
    updated in place. Writes the attitude
    references ``att`` (rad; ``ve``, ``acc`` scratch: the earth velocity, the commanded
    acceleration) and returns the collective thrust, N."""
    cf, sf = math.cos(y[6]), math.sin(y[6])
    ct, st = math.cos(y[7]), math.sin(y[7])
    cp, sp = math.cos(y[8]), math.sin(y[8])
    t00, t01, t02, t10, t11, t12, t20, t21, t22 = t_be(cf, sf, ct, st, cp, sp)
    ve[0] = t00 * y[3] + t10 * y[4] + t20 * y[5]  # T_BE^T V_b
    ve[1] = t01 * y[3] + t11 * y[4] + t21 * y[5]
    ve[2] = t02 * y[3] + t12 * y[4] + t22 * y[5]
    for i in range(3):
        ev = kpos[i] * (r[i] - y[i]) - ve[i]
        acc[i] = pid_step(ev, pv[i], vel[i, 0], vel[i, 1], vel[i, 2], vel[i, 3], vel[i, 6],
                          vel[i, 4], vel[i, 5])  # fmt: skip
    c, s = math.cos(r[3]), math.sin(r[3])
    att[1] = min(max(-(acc[0] * c + acc[1] * s) / g, -tilt_max), tilt_max)
    att[0] = min(max((-acc[0] * s + acc[1] * c) / g, -tilt_max), tilt_max)
    att[2] = r[3]
    tilt = max(math.cos(y[6]) * math.cos(y[7]), 0.2)
    return mass * (g - acc[2]) / tilt
