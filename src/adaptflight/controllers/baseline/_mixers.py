"""The autopilots' mixer algorithms, compiled (numba), one run per row: PX4's sequential
desaturation (``ControlAllocationSequentialDesaturation.cpp`` @1bdcb16) and ArduPilot's
``AP_MotorsMatrix::output_armed_stabilizing`` (4.x). Scalar loops as the firmware writes them;
the configuration objects in :mod:`.px4` and :mod:`.ardupilot` validate and document them.
"""

from __future__ import annotations

import numpy as np

from adaptflight._numba import njit


@njit(cache=True, error_model="numpy", inline="always")
def _gain(vec, act, top):
    k_min = 0.0
    k_max = 0.0
    for i in range(act.size):
        if abs(vec[i]) < 0.2:  # do not desaturate with a weak actuator
            continue
        if act[i] < 0.0:
            k = (0.0 - act[i]) / vec[i]
            k_min = min(k_min, k)
            k_max = max(k_max, k)
        if act[i] > top:
            k = (top - act[i]) / vec[i]
            k_min = min(k_min, k)
            k_max = max(k_max, k)
    return k_min + k_max


@njit(cache=True, error_model="numpy", inline="always")
def _desaturate(act, vec, increase_only, top):
    g = _gain(vec, act, top)
    if increase_only and g < 0.0:
        return
    for i in range(act.size):
        act[i] += g * vec[i]
    g = 0.5 * _gain(vec, act, top)
    for i in range(act.size):
        act[i] += g * vec[i]


@njit(cache=True, error_model="numpy")
def px4_allocate(c, mix, airmode):
    """Actuator setpoints (n, m) of the normalised controls ``c`` (n, 6), unclipped."""
    n = c.shape[0]
    m = mix.shape[0]
    out = np.empty((n, m))
    for k in range(n):
        act = np.zeros(m)
        for i in range(m):
            for j in (0, 1, 3, 4, 5):
                act[i] += mix[i, j] * c[k, j]
        tz = mix[:, 5]
        yaw = mix[:, 2]
        if airmode == 2:
            for i in range(m):
                act[i] += mix[i, 2] * c[k, 2]
            _desaturate(act, tz, False, 1.0)
            _desaturate(act, yaw, False, 1.0)
        else:
            if airmode == 1:
                _desaturate(act, tz, False, 1.0)
            else:
                _desaturate(act, tz, True, 1.0)
                _desaturate(act, mix[:, 0], False, 1.0)
                _desaturate(act, mix[:, 1], False, 1.0)
            for i in range(m):  # mixYaw: yaw with 15 % headroom above full, then thrust down
                act[i] += mix[i, 2] * c[k, 2]
            _desaturate(act, yaw, False, 1.15)
            _desaturate(act, tz, True, 1.0)
        out[k] = act
    return out


@njit(cache=True, error_model="numpy")
def ardupilot_mix(rpy, throttle, avg_max, roll_f, pitch_f, yaw_f, thr_f, yaw_headroom):
    """``_thrust_rpyt_out`` (n, m) and the limit flags (n, 5: roll, pitch, yaw, throttle lower,
    throttle upper) of roll/pitch/yaw inputs ``rpy`` (n, 3), throttle and ``throttle_avg_max``
    (n,), with ``_throttle_thrust_max = 1`` and compensation gain 1."""
    n = rpy.shape[0]
    m = roll_f.size
    out = np.empty((n, m))
    lim = np.zeros((n, 5))
    for k in range(n):
        roll, pitch, yaw = rpy[k, 0], rpy[k, 1], rpy[k, 2]
        thr = throttle[k]
        if thr <= 0.0:
            thr = 0.0
            lim[k, 3] = 1.0
        if thr >= 1.0:
            thr = 1.0
            lim[k, 4] = 1.0
        tam = min(max(avg_max[k], thr), 1.0)
        best = min(0.5, tam)  # throttle giving the largest roll, pitch and yaw range
        rp_low = 1.0
        rp_high = -1.0
        o = np.empty(m)
        yaw_allowed = 1.0
        for i in range(m):
            o[i] = roll * roll_f[i] + pitch * pitch_f[i]
            rp_low = min(rp_low, o[i])
            rp_high = max(rp_high, o[i])
            if yaw_f[i] != 0.0:
                t = best + o[i]
                room = 1.0 - t if yaw * yaw_f[i] > 0.0 else t
                yaw_allowed = min(yaw_allowed, max(room, 0.0) / abs(yaw_f[i]))
        if rp_high - rp_low > 1.0 or tam < -rp_low:
            lim[k, 0] = 1.0
            lim[k, 1] = 1.0
        yaw_allowed = max(yaw_allowed, yaw_headroom)
        if abs(yaw) > yaw_allowed:
            yaw = min(max(yaw, -yaw_allowed), yaw_allowed)
            lim[k, 2] = 1.0
        rpy_low = 1.0
        rpy_high = -1.0
        for i in range(m):
            o[i] += yaw * yaw_f[i]
            rpy_low = min(rpy_low, o[i])
            rpy_high = max(rpy_high, o[i])
        scale = 1.0
        if rpy_high - rpy_low > 1.0:
            scale = 1.0 / (rpy_high - rpy_low)
        if tam + rpy_low < 0.0:
            scale = min(scale, -tam / rpy_low)
        rpy_high *= scale
        rpy_low *= scale
        best = -rpy_low
        adj = thr - best
        if scale < 1.0:
            lim[k, 0] = 1.0
            lim[k, 1] = 1.0
            lim[k, 2] = 1.0
            if adj > 0.0:
                lim[k, 4] = 1.0
            adj = 0.0
        elif adj < 0.0:  # throttle cannot be reduced to the demand
            adj = 0.0
        elif adj > 1.0 - (best + rpy_high):
            adj = 1.0 - (best + rpy_high)
            lim[k, 4] = 1.0
        for i in range(m):
            out[k, i] = (best + adj) * thr_f[i] + scale * o[i]
    return out, lim
