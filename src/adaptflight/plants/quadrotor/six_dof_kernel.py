"""The 6-DOF multirotor's derivative and its RK4 advance, compiled (numba): the one
implementation of the dynamics of :class:`~adaptflight.plants.quadrotor.Quadrotor6DOF`
(equations in its module docstring), hand-written cross products and rotation matrix, one run
per row. ``Quadrotor6DOF.derivative`` and ``.advance`` both call it.

Per-run parameters (``n`` runs, ``m`` rotors): ``mass (n,)``, ``inertia (n, 3)``,
``damping (n, 3)``, ``kt (n,)``, ``kq (n,)``, ``tau (n,)``, ``xy (n, m, 2)``, ``spin (m,)``,
``eff (n, m)``; ``g`` scalar; ``aero (n, 6)`` the coefficients of
:class:`~adaptflight.plants.quadrotor.aero.AeroParams` (all zero: no aerodynamics), ``wind
(n, 3)`` the earth-frame wind, m/s, held over the period, and ``pay (n, 4)`` a payload's mass
(kg) and body-frame offset (m): its weight's moment ``r x m_p g_B`` (the mass and the inertia
are already in ``mass`` and ``inertia``).
"""

from __future__ import annotations

import math

import numpy as np

from adaptflight._numba import njit, prange
from adaptflight.vehicle.rotation_kernel import t_be


# inlined where it is called: a call with 17 array arguments cost more than the derivative
@njit(cache=True, error_model="numpy", inline="always")
def _f(x, om_ref, d, mass, I, A, kt, kq, tau, xy, spin, eff, g, aero, wind, pay, out):
    m = om_ref.size
    u, v, w = x[3], x[4], x[5]
    phi, th, psi = x[6], x[7], x[8]
    p, q, r = x[9], x[10], x[11]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(th), math.sin(th)
    cp, sp = math.cos(psi), math.sin(psi)
    t00, t01, t02, t10, t11, t12, t20, t21, t22 = t_be(cf, sf, ct, st, cp, sp)
    # P_e' = T_BE^T V_b
    out[0] = t00 * u + t10 * v + t20 * w
    out[1] = t01 * u + t11 * v + t21 * w
    out[2] = t02 * u + t12 * v + t22 * w
    thrust = 0.0
    L = 0.0
    M = 0.0
    N = 0.0
    fx = 0.0
    fy = 0.0
    fz = 0.0
    has_aero = aero[0] + aero[1] + aero[2] + aero[3] + aero[4] + aero[5] > 0.0
    if has_aero:  # body airspeed v_a = V_b - T_BE wind
        ax = u - (t00 * wind[0] + t01 * wind[1] + t02 * wind[2])
        ay = v - (t10 * wind[0] + t11 * wind[1] + t12 * wind[2])
        az = w - (t20 * wind[0] + t21 * wind[1] + t22 * wind[2])
        sp_a = math.sqrt(ax * ax + ay * ay + az * az)
        fx -= sp_a * aero[0] * ax
        fy -= sp_a * aero[1] * ay
        fz -= sp_a * aero[2] * az
    for i in range(m):
        om = x[12 + i]
        o2 = eff[i] * om * om
        ti = kt * o2
        thrust += ti
        L -= xy[i, 1] * ti
        M += xy[i, 0] * ti
        N += kq * spin[i] * o2
        if has_aero:  # v_i = v_a + omega x r_i, r_i = (x_i, y_i, 0)
            xi, yi = xy[i, 0], xy[i, 1]
            vx = ax - r * yi
            vy = ay + r * xi
            vz = az + p * yi - q * xi
            hx = -om * aero[3] * vx
            hy = -om * aero[3] * vy
            hz = -om * aero[4] * vz
            fx += hx
            fy += hy
            fz += hz
            # r_i x H_i and the flapping moment Omega k_flap (v_i x e_z) = (v_y, -v_x, 0)
            L += yi * hz + om * aero[5] * vy
            M -= xi * hz + om * aero[5] * vx
            N += xi * hy - yi * hx
        out[12 + i] = (om_ref[i] - om) / tau
    if pay[0] > 0.0:  # the payload's weight at r: r x (m_p g T_BE e_z)
        gx, gy, gz = pay[0] * g * t02, pay[0] * g * t12, pay[0] * g * t22
        L += pay[2] * gz - pay[3] * gy
        M += pay[3] * gx - pay[1] * gz
        N += pay[1] * gy - pay[2] * gx
    # V_b' = -omega x V_b + (T_BE [0, 0, m g] + [0, 0, -sum T] + F_aero + F_d) / m
    out[3] = -(q * w - r * v) + (mass * g * t02 + fx + d[3]) / mass
    out[4] = -(r * u - p * w) + (mass * g * t12 + fy + d[4]) / mass
    out[5] = -(p * v - q * u) + (mass * g * t22 - thrust + fz + d[5]) / mass
    # alpha_e' = E^{-1} omega_b
    tt = st / ct
    out[6] = p + sf * tt * q + cf * tt * r
    out[7] = cf * q - sf * r
    out[8] = (sf * q + cf * r) / ct
    # omega_b' = I^{-1} (moments + A omega - omega x I omega + M_d)
    ix, iy, iz = I[0], I[1], I[2]
    out[9] = (L + A[0] * p - (q * iz * r - r * iy * q) + d[0]) / ix
    out[10] = (M + A[1] * q - (r * ix * p - p * iz * r) + d[1]) / iy
    out[11] = (N + A[2] * r - (p * iy * q - q * ix * p) + d[2]) / iz


@njit(cache=True, error_model="numpy", parallel=False)
def derivative(x, om_ref, d, mass, I, A, kt, kq, tau, xy, spin, eff, g, aero, wind, pay):
    """``x'`` of every run, shape of ``x`` (n, 12 + m)."""
    out = np.empty_like(x)
    for k in range(x.shape[0]):
        _f(x[k], om_ref[k], d[k], mass[k], I[k], A[k], kt[k], kq[k], tau[k], xy[k], spin,
           eff[k], g, aero[k], wind[k], pay[k], out[k])  # fmt: skip
    return out


@njit(cache=True, error_model="numpy")
def rk4_steps(k, x, om_ref, d, mass, I, A, kt, kq, tau, xy, spin, eff, g, aero, wind, pay, h,
              substeps, out, work):  # fmt: skip
    """``substeps`` classical RK4 steps of run ``k`` into ``out[k]``; ``work`` ``(6, nx)``
    scratch (a caller that steps one run many times allocates it once)."""
    nx = x.shape[1]
    z, tmp = work[0], work[5]
    for j in range(nx):
        z[j] = x[k, j]
    for _ in range(substeps):
        for j in range(nx):
            tmp[j] = z[j]
        # the four stages through one call site, so the inlined derivative is compiled once
        for s in range(4):
            ks = work[1 + s]
            _f(tmp, om_ref[k], d[k], mass[k], I[k], A[k], kt[k], kq[k], tau[k], xy[k], spin,
               eff[k], g, aero[k], wind[k], pay[k], ks)  # fmt: skip
            if s < 3:
                c = 0.5 * h if s < 2 else h
                for j in range(nx):
                    tmp[j] = z[j] + c * ks[j]
        k1, k2, k3, k4 = work[1], work[2], work[3], work[4]
        for j in range(nx):
            z[j] = z[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    for j in range(nx):
        out[k, j] = z[j]


@njit(cache=True, error_model="numpy")
def _rk4_run(k, x, om_ref, d, mass, I, A, kt, kq, tau, xy, spin, eff, g, aero, wind, pay, h,
             substeps, out):  # fmt: skip
    """:func:`rk4_steps` with its own scratch."""
    rk4_steps(k, x, om_ref, d, mass, I, A, kt, kq, tau, xy, spin, eff, g, aero, wind, pay, h,
              substeps, out, np.empty((6, x.shape[1])))  # fmt: skip


@njit(cache=True, error_model="numpy", parallel=True)
def advance(x, om_ref, d, mass, I, A, kt, kq, tau, xy, spin, eff, g, aero, wind, pay, h,
            substeps):  # fmt: skip
    """``substeps`` classical RK4 steps of ``h`` with ``om_ref`` and ``d`` held, every run
    (runs in parallel: for large batches)."""
    out = np.empty_like(x)
    for k in prange(x.shape[0]):
        _rk4_run(k, x, om_ref, d, mass, I, A, kt, kq, tau, xy, spin, eff, g, aero, wind, pay, h,
                 substeps, out)  # fmt: skip
    return out


@njit(cache=True, error_model="numpy")
def advance_serial(x, om_ref, d, mass, I, A, kt, kq, tau, xy, spin, eff, g, aero, wind, pay, h,
                   substeps):  # fmt: skip
    """:func:`advance` on one thread: for a few runs, where waking the thread pool every tick
    costs more than it saves (and much more on a loaded machine). Same arithmetic per run."""
    out = np.empty_like(x)
    for k in range(x.shape[0]):
        _rk4_run(k, x, om_ref, d, mass, I, A, kt, kq, tau, xy, spin, eff, g, aero, wind, pay, h,
                 substeps, out)  # fmt: skip
    return out
