"""Compiled steps of the baseline controllers (numba), shared by the compiled tick loops
(:mod:`adaptflight.sim._lti_kernel`, :mod:`adaptflight.sim._six_dof_loop`)."""

from __future__ import annotations

from numba import njit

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
