"""The compiled tick loop of the thesis's full vehicle (numba): the 6-DOF multirotor advanced by
its compiled RK4 (:mod:`adaptflight.plants.quadrotor.six_dof_kernel`, the one implementation
of its dynamics), the position/velocity loops and the attitude cascade of
:class:`~adaptflight.controllers.baseline.PositionController`, optionally the per-axis
augmentation of the three moments (:func:`adaptflight.controllers.augment.kernel.adaptive_tick`,
the one compiled copy of each scheme) behind the software actuator model, command delay and
saturation, measurement noise, logging and the engine's divergence rule.

Runs are independent: each is simulated start to end by :func:`_run`; :func:`six_dof_loop`
spreads them over the cores (one call per simulation, so even a single run pays the thread
pool's wake-up once, not every tick as a per-tick kernel would).
"""

from __future__ import annotations

import math

import numpy as np

from adaptflight._numba import njit, prange
from adaptflight.controllers.augment.kernel import (
    KIND_BASELINE,
    KIND_L1,
    KIND_MRAC,
    adaptive_tick,
    commit_prediction,
    state_layout,
    work_size,
)
from adaptflight.controllers.baseline.kernel import pid_step, position_loops_step
from adaptflight.plants.quadrotor.six_dof_kernel import rk4_steps
from adaptflight.sim._tick import next_slot, next_tick

__all__ = []

# signal ids of the column offsets ``col`` (-1: not logged), in the engine's order
SIG_Y, SIG_YM, SIG_R, SIG_U, SIG_UAPP, SIG_X, SIG_D = 0, 1, 2, 3, 4, 5, 6
SIG_RF, SIG_WREF, SIG_ATT = 7, 8, 9
SIG_XHAT, SIG_E, SIG_EST1, SIG_EST2, SIG_EST3, SIG_EST4 = 10, 11, 12, 13, 14, 15
SIG_UB, SIG_UA = 16, 17
N_SIG = 18


@njit(cache=True, error_model="numpy", inline="always")
def _put(log, run, row, col, sig, vals, n):
    c = col[sig]
    if c >= 0:
        for i in range(n):
            log[run, row, c + i] = vals[i]


@njit(cache=True, error_model="numpy")
def _run(
    run, seg_tick, mass, inertia, damping, kt, kq, tau, xy, spin, eff, g, aero, pay, chi_inv,
    stuck, dseg, om_lim, h_rk, substeps, X, XN, OM, WIND,
    r_all, noise, noisy, delays, dmax, sat, log_every, limit, ts,
    kpos, vel_pid, mass_n, g_n, tilt_max, outer_pid, inner_pid, ang_idx, rate_idx,
    kind, S, am_n, am_a, am_on, on, n_sub, hh, N, nd, prm, gains, st_init,
    col, log, status, failed_at,
):  # fmt: skip
    """Simulate run ``run`` over every tick (see :func:`six_dof_loop` for the arguments)."""
    n_ticks = r_all.shape[1]
    nx = X.shape[1]
    m = spin.size
    ri = run if r_all.shape[0] > 1 else 0
    k_ax = st_init.shape[0]
    n_st = st_init.shape[1]
    _, o_p, o_lam, _, _, _, _ = state_layout(1, N, nd)  # the estimates, lambda in a state row
    nw = max(N, 1)
    adaptive = kind != KIND_BASELINE
    dly = delays[run]
    # controller state (and its copy at the tick start, to undo a failed run's tick)
    pv = np.zeros((3, 2))
    po = np.zeros((3, 2))
    pi = np.zeros((3, 2))
    pv0 = np.zeros((3, 2))
    po0 = np.zeros((3, 2))
    pi0 = np.zeros((3, 2))
    ast = st_init.copy()  # each axis's state row (state_layout) and its tick-start copy
    ast0 = st_init.copy()
    out = np.zeros((k_ax, 4))  # x_hat at the tick start, x_hat+, e, zeta
    wk = np.zeros(work_size(1, N, nd))
    am_m = np.zeros(k_ax)
    am_m0 = np.zeros(k_ax)
    am_buf = np.zeros((am_n + 1, k_ax))
    started = False
    buf = np.zeros((dmax + 1, 4))
    # per-tick values and scratch
    y = np.zeros(12)
    ym = np.zeros(12)
    ve = np.zeros(3)
    acc3 = np.zeros(3)
    att = np.zeros(3)
    wref = np.zeros(3)
    ub = np.zeros(4)
    u = np.zeros(4)
    uapp = np.zeros(4)
    gb = np.zeros(k_ax)
    xa_all = np.zeros(k_ax)
    ua = np.zeros(k_ax)
    est = np.zeros(max(k_ax * nw, 1))
    rvec = np.zeros(4)
    work = np.empty((6, nx))  # the RK4's scratch, once per run
    alive = True
    seg = 0
    wa, wb = -1, -1  # the ring slots k % (am_n + 1), k % (dmax + 1), without a division
    for k in range(n_ticks):
        wa = next_slot(wa, am_n)
        wb, seg = next_tick(k, wb, dmax, seg, seg_tick)
        for i in range(12):
            y[i] = X[run, i]
            ym[i] = y[i] + (noise[run, k, i] if noisy else 0.0)
        for i in range(4):
            rvec[i] = r_all[ri, k, i]
        for i in range(3):
            pv0[i, 0], pv0[i, 1] = pv[i, 0], pv[i, 1]
            po0[i, 0], po0[i, 1] = po[i, 0], po[i, 1]
            pi0[i, 0], pi0[i, 1] = pi[i, 0], pi[i, 1]
        # -- position and velocity loops (PositionLoops)
        ub[0] = position_loops_step(ym, rvec, pv, kpos, vel_pid, mass_n, g_n, tilt_max, att,
                                    ve, acc3)  # fmt: skip
        # -- attitude cascade (AttitudeCascade3): angle PD -> rate PID
        for i in range(3):
            wref[i] = pid_step(att[i] - ym[ang_idx[i]], po[i], outer_pid[i, 0], outer_pid[i, 1],
                               outer_pid[i, 2], outer_pid[i, 3], outer_pid[i, 6],
                               outer_pid[i, 4], outer_pid[i, 5])  # fmt: skip
            ub[1 + i] = pid_step(wref[i] - ym[rate_idx[i]], pi[i], inner_pid[i, 0],
                                 inner_pid[i, 1], inner_pid[i, 2], inner_pid[i, 3],
                                 inner_pid[i, 6], inner_pid[i, 4], inner_pid[i, 5])  # fmt: skip
        for i in range(4):
            u[i] = ub[i]
        # -- the augmentation of the three moments, from the state at the tick start
        if adaptive:
            for a in range(k_ax):
                acc = 0.0
                for j in range(12):
                    acc += S[a, j] * ym[j]
                xa_all[a] = acc
                gb[a] = ub[1 + a]
                am_m0[a] = am_m[a]
            if am_on:  # software actuator: g_b = m_k; m+ = a m + (1 - a) u_b(k - n)
                for a in range(k_ax):
                    if am_n == 0:
                        ud = gb[a]
                    else:  # the DelayLine of the engine: write at k, read k - n
                        am_buf[wa, a] = gb[a]
                        ud = am_buf[next_slot(wa, am_n), a]  # slot (k - am_n) % (am_n + 1)
                    g_a = am_m[a]
                    am_m[a] = am_a * am_m[a] + (1.0 - am_a) * ud
                    gb[a] = g_a
            for a in range(k_ax):
                for i in range(n_st):
                    ast0[a, i] = ast[a, i]
                ua[a] = adaptive_tick(kind, n_sub[a], hh[a], 1, N, nd, xa_all, a, gb[a], started,
                                      ast, a, prm, a, gains, a, out, wk)  # fmt: skip
                u[1 + a] = ub[1 + a] + on[k] * ua[a]
        if sat > 0.0:
            for i in range(4):
                u[i] = min(max(u[i], -sat), sat)
        # command delay line (zero initial contents)
        for i in range(4):
            if dly == 0:
                uapp[i] = u[i]
            else:  # one ring of max(delays) + 1 for every run, as the engine's DelayLine
                buf[wb, i] = u[i]
                uapp[i] = buf[wb - dly if wb >= dly else wb - dly + dmax + 1, i]  # (k - dly) % .
        # -- log (the signals of the engine, before the plant advances)
        if log.shape[1] > 0 and k % log_every == 0:
            row = k // log_every
            _put(log, run, row, col, SIG_Y, y, 12)
            _put(log, run, row, col, SIG_YM, ym, 12)
            _put(log, run, row, col, SIG_R, rvec, 4)
            _put(log, run, row, col, SIG_U, u, 4)
            _put(log, run, row, col, SIG_UAPP, uapp, 4)
            _put(log, run, row, col, SIG_X, X[run], nx)
            _put(log, run, row, col, SIG_D, dseg[seg, run], 6)
            _put(log, run, row, col, SIG_RF, att, 3)
            _put(log, run, row, col, SIG_WREF, wref, 3)
            _put(log, run, row, col, SIG_ATT, att, 3)
            if adaptive:
                for j, sig in ((0, SIG_XHAT), (2, SIG_E)):
                    for a in range(k_ax):
                        est[a] = out[a, j]
                    _put(log, run, row, col, sig, est, k_ax)
                if kind == KIND_L1:  # omega, lambda, theta, sigma (one state per axis)
                    for j in range(4):
                        for a in range(k_ax):
                            est[a] = ast0[a, o_p + j]
                        _put(log, run, row, col, SIG_EST1 + j, est, k_ax)
                elif kind == KIND_MRAC:  # theta (axis-major), lambda
                    for a in range(k_ax):
                        for i in range(N):
                            est[a * N + i] = ast0[a, o_p + i]
                    _put(log, run, row, col, SIG_EST1, est, k_ax * N)
                    for a in range(k_ax):
                        est[a] = ast0[a, o_lam]
                    _put(log, run, row, col, SIG_EST2, est, k_ax)
                else:  # PWC: zeta
                    for a in range(k_ax):
                        est[a] = out[a, 3]
                    _put(log, run, row, col, SIG_EST1, est, k_ax)
                _put(log, run, row, col, SIG_UB, ub, 4)
                _put(log, run, row, col, SIG_UA, ua, k_ax)
        ok = alive
        if alive:
            # plant: Omega_ref of the wrench (the mixer inverse), RK4 with it held
            for i in range(m):
                sq = 0.0
                for j in range(4):
                    sq += chi_inv[seg, run, i, j] * uapp[j]
                om = math.sqrt(max(sq, 0.0))
                if om_lim[1] > 0.0:
                    om = min(om, om_lim[1])
                if om_lim[0] > 0.0:
                    om = max(om, om_lim[0])
                sk = stuck[seg, run, i]
                OM[run, i] = om if sk != sk else sk
            rk4_steps(run, X, OM, dseg[seg], mass[seg], inertia[seg], damping[seg], kt[seg],
                      kq[seg], tau[seg], xy[seg], spin, eff[seg], g, aero[seg], WIND, pay[seg],
                      h_rk, substeps, XN, work)  # fmt: skip
            finite = True
            big = False
            for i in range(nx):
                v = XN[run, i]
                if not np.isfinite(v):
                    finite = False
                elif abs(v) > limit:
                    big = True
            if finite and not big:
                for i in range(nx):
                    X[run, i] = XN[run, i]
                if adaptive:
                    for a in range(k_ax):
                        commit_prediction(1, N, nd, ast, a, out)
                    started = True
            else:  # frozen from here on (the engine's _mask keeps the tick-start state)
                status[run] = 2 if not finite else 1
                failed_at[run] = (k + 1) * ts
                alive = False
                ok = False
        if not ok:  # discard this tick's controller update
            for i in range(3):
                pv[i, 0], pv[i, 1] = pv0[i, 0], pv0[i, 1]
                po[i, 0], po[i, 1] = po0[i, 0], po0[i, 1]
                pi[i, 0], pi[i, 1] = pi0[i, 0], pi0[i, 1]
            if adaptive:
                for a in range(k_ax):
                    for i in range(n_st):
                        ast[a, i] = ast0[a, i]
                    am_m[a] = am_m0[a]


@njit(cache=True, error_model="numpy", parallel=True)
def six_dof_loop(
    seg_tick, mass, inertia, damping, kt, kq, tau, xy, spin, eff, g, aero, pay, chi_inv,
    stuck, dseg, om_lim, h_rk, substeps, X, XN, OM, WIND,
    r_all, noise, noisy, delays, dmax, sat, log_every, limit, ts,
    kpos, vel_pid, mass_n, g_n, tilt_max, outer_pid, inner_pid, ang_idx, rate_idx,
    kind, S, am_n, am_a, am_on, on, n_sub, hh, N, nd, prm, gains, st_init,
    col, log, status, failed_at,
):  # fmt: skip
    """Simulate every run, in parallel (``run`` passed as int64: the parfor index is unsigned,
    and an unsigned index mixed with 0 types as a float).

    Plant: segment ``s`` (from tick ``seg_tick[s]``) has the per-run parameters ``mass[s]``
    ``(R,)``, ``inertia``/``damping`` ``(R, 3)``, ``kt``/``kq``/``tau`` ``(R,)``, ``xy``
    ``(R, m, 2)``, ``eff`` ``(R, m)``, ``aero`` ``(R, 6)``, ``pay`` ``(R, 4)``, the mixer
    inverse ``chi_inv`` ``(R, m, 4)``, the stuck speeds ``stuck`` ``(R, m)`` (NaN: free) and
    the disturbance ``dseg`` ``(R, 6)``; ``om_lim`` ``[omega_min, omega_max]`` (<= 0: none).
    ``X`` ``(R, 12 + m)`` the state (advanced in place), ``XN``/``OM``/``WIND`` scratch.
    Controller: the position loops (``kpos``, velocity PID rows ``[kp, ki, kd, tf, sat,
    kaw, ts]``, nominal mass and gravity, ``tilt_max``), the attitude cascade (``outer_pid``,
    ``inner_pid``, rows of the same form, the angle and rate indices of ``y``; each PID at its
    own period ``ts``, as its numpy step); the augmentation ``kind`` of the
    moments on ``x_a = S y_meas``, engaged by ``on[k]``: one single-state block per axis
    (``N`` estimates, filter order ``nd``), its parameter row ``prm[a]``, gains ``gains[a]``,
    initial state row ``st_init[a]``, ``n_sub[a]`` law sub-steps of ``hh[a]``.
    ``log`` ``(R, n_log, W)``: signal ``i`` at columns ``col[i]:`` (-1: not logged);
    ``status`` 0 ok, 1 diverged, 2 non-finite (``failed_at`` the time, s).
    """
    for run in prange(X.shape[0]):
        _run(
            np.int64(run), seg_tick, mass, inertia, damping, kt, kq, tau, xy, spin, eff, g,
            aero, pay, chi_inv, stuck, dseg, om_lim, h_rk, substeps, X, XN, OM, WIND,
            r_all, noise, noisy, delays, dmax, sat, log_every, limit, ts,
            kpos, vel_pid, mass_n, g_n, tilt_max, outer_pid, inner_pid, ang_idx, rate_idx,
            kind, S, am_n, am_a, am_on, on, n_sub, hh, N, nd, prm, gains, st_init,
            col, log, status, failed_at,
        )  # fmt: skip
