"""The compiled tick loop of the LTI family (numba): LTI plant, linear baseline, augmented L1 or
MRAC, command delay and saturation, logging and the divergence rule of the engine.

The parameters come from the components' explicit layouts (:mod:`adaptflight.codegen.blocks`,
the same fields the C module is generated from), so the numpy step, the C step and this kernel
read one description of each controller. Runs are independent, so the loop is run-outer,
tick-inner; each run's state lives in a few small arrays.
"""

from __future__ import annotations

import numpy as np
from numba import njit

KIND_BASELINE, KIND_L1, KIND_MRAC = 0, 1, 2


@njit(cache=True, inline="always")
def _interval_rate(th, y, g, c, tm, inner, eps, dth):
    """``dth = g y`` with the element-wise projection of :class:`IntervalProjection`."""
    for i in range(th.size):
        dth[i] = g[i] * y[i]
        d = th[i] - c[i]
        if abs(d) > inner[i]:
            tm2 = tm[i] * tm[i]
            f = ((1.0 + eps) * d * d - tm2) / (eps * tm2)
            if f > 0.0 and y[i] * d > 0.0:
                dth[i] = dth[i] * (1.0 - f)


@njit(cache=True)
def _step_law(th, y, h, g, c, tm, lo, hi, inner, eps, projected, dth):
    if projected:
        _interval_rate(th, y, g, c, tm, inner, eps, dth)
    else:
        for i in range(th.size):
            dth[i] = g[i] * y[i]
    for i in range(th.size):
        th[i] = th[i] + h * dth[i]
        if projected:
            th[i] = min(max(th[i], lo[i]), hi[i])


@njit(cache=True)
def lti_loop(
    PhiT, GamT, x0, Cy, r_all, on, delays, sat, log_every, limit,
    bPhi, bGam, bC, bD, bCsel,
    kind, n_sub, h, aPhi, aGam, aB, aL, aPB, aM, ac, sgn,
    lg, lc, ltm, llo, lhi, linner, leps, lproj,
    mg, mc, mtm, mlo, mhi, minner, meps, mproj,
    p0, lam0, K, a_c, mode_c, Dphi, Dgam, Dc, implicit, GB, c1,
    log, status, failed_at, ts,
):  # fmt: skip
    """Simulate every run; ``log`` ``(n_runs, n_log, W)`` is filled in the engine's signal
    order; ``status`` 0 ok, 1 diverged, 2 non-finite (``failed_at`` the time, s).

    ``PhiT``/``GamT`` ``(R or 1, n, n)``/``(R or 1, 1 + q, n)``; ``r_all`` ``(R or 1, K, n_r)``.
    ``kind``: 0 baseline alone, 1 augmented L1 (law ``l*``, element-wise over
    ``[omega, lambda, theta, sigma]``), 2 augmented MRAC (theta law ``l*``, lambda law ``m*``).
    ``implicit`` (L1): the law's error at the step's end (``AugmentedL1.law_integrator``), with
    ``GB = Gam B`` and ``c1 = (P B) . GB``.
    """
    n_runs = x0.shape[0]
    n = x0.shape[1]
    n_ticks = r_all.shape[1]
    n_r = r_all.shape[2]
    n_y = Cy.shape[0]
    nb = bPhi.shape[0]
    q = GamT.shape[1] - 1
    N = p0.size
    nd = Dphi.shape[0]
    dmax = 0
    for i in range(delays.size):
        dmax = max(dmax, delays[i])
    for run in range(n_runs):
        pi = run if PhiT.shape[0] > 1 else 0
        ri = run if r_all.shape[0] > 1 else 0
        dly = delays[run]
        x = x0[run].copy()
        xb = np.zeros(nb)
        xh = np.zeros(n)
        p = p0.copy()
        lam = np.zeros(1)
        lam[0] = lam0
        ua_s = 0.0
        xd = np.zeros(nd)
        started = False
        buf = np.zeros(dmax + 1)
        y = np.zeros(n_y)
        e = np.zeros(n)
        xh0 = np.zeros(n)
        reg = np.zeros(max(N, 1))
        yv = np.zeros(max(N, 1))
        dth = np.zeros(max(N, 1))
        ylam = np.zeros(1)
        dlam = np.zeros(1)
        p_log = np.zeros(max(N, 1))
        xd0 = np.zeros(nd)
        lam_log = lam0
        ua_s0 = 0.0
        xs = np.zeros(n)
        tmpb = np.zeros(nb)
        tmpd = np.zeros(nd)
        x_new = np.zeros(n)
        drive = np.zeros(n)
        alive = True
        for k in range(n_ticks):
            for i in range(n_y):
                acc = 0.0
                for j in range(n):
                    acc += Cy[i, j] * x[j]
                y[i] = acc
            # baseline: u_b = C_R x_R + D_R err, err = r - C_sel y
            err = r_all[ri, k, 0]
            for j in range(n_y):
                err -= bCsel[0, j] * y[j]
            ub = bD[0, 0] * err
            for j in range(nb):
                ub += bC[0, j] * xb[j]
            ua = 0.0
            # the adaptive part, from the state at the tick start (x = y: state_of identity)
            if kind != KIND_BASELINE:
                for i in range(n):
                    xh0[i] = xh[i] if started else y[i]
                for i in range(N):
                    p_log[i] = p[i]
                lam_log = lam[0]
                ua_s0 = ua_s
                for i in range(nd):
                    xd0[i] = xd[i]
                for i in range(n):
                    xs[i] = xh0[i]
                ua = ua_s
                for s in range(n_sub):
                    ePB = 0.0
                    for i in range(n):
                        e_i = xs[i] - y[i]
                        if s == 0:
                            e[i] = e_i
                        ePB += e_i * aPB[i]
                    if kind == KIND_L1:
                        reg[0] = ua_s
                        reg[1] = ub
                        for i in range(n):
                            reg[2 + i] = y[i]
                        reg[N - 1] = 1.0
                        eta = 0.0
                        for i in range(N):
                            eta += p[i] * reg[i]
                        p_old0 = p[0]
                        if implicit:  # x_hat+ at the old estimates, then s at the step's end
                            for i in range(n):
                                acc = (ub + eta) * aB[i]
                                for j in range(n):
                                    acc -= aL[i, j] * y[j]
                                drive[i] = acc
                            qg = 0.0
                            for i in range(N):
                                qg += lg[i] * reg[i] * reg[i]
                            s0 = 0.0
                            for i in range(n):
                                acc = 0.0
                                for j in range(n):
                                    acc += aPhi[i, j] * xs[j] + aGam[i, j] * drive[j]
                                x_new[i] = acc
                                s0 += (acc - y[i]) * aPB[i]
                            ePB = s0 / (1.0 + h * qg * c1)
                        for i in range(N):
                            yv[i] = -reg[i] * ePB
                        _step_law(p, yv, h, lg, lc, ltm, llo, lhi, linner, leps[0], lproj, dth)
                        if implicit:
                            eta_new = 0.0
                            for i in range(N):
                                eta_new += p[i] * reg[i]
                            for i in range(n):
                                x_new[i] = x_new[i] + (eta_new - eta) * GB[i]
                        if mode_c:
                            v = -(eta - p_old0 * ua_s) / p_old0
                            ua_s = a_c * ua_s + (1.0 - a_c) * v
                        else:
                            tmp = tmpd
                            for i in range(nd):
                                acc = 0.0
                                for j in range(nd):
                                    acc += Dphi[i, j] * xd[j]
                                tmp[i] = acc - K * eta * Dgam[i]
                            acc = 0.0
                            for i in range(nd):
                                xd[i] = tmp[i]
                                acc += Dc[i] * xd[i]
                            ua_s = acc
                        dr = ub + eta
                    else:  # MRAC: psi = M x + c, u_a = -lambda u_b - theta^T psi
                        ePB = ePB * sgn
                        for i in range(N):
                            acc = ac[i]
                            for j in range(n):
                                acc += aM[i, j] * y[j]
                            reg[i] = acc
                        if s == 0:
                            acc = -lam[0] * ub
                            for i in range(N):
                                acc -= p[i] * reg[i]
                            ua = acc
                        for i in range(N):
                            yv[i] = -reg[i] * ePB
                        ylam[0] = -ub * ePB
                        _step_law(p, yv, h, lg, lc, ltm, llo, lhi, linner, leps[0], lproj, dth)
                        _step_law(lam, ylam, h, mg, mc, mtm, mlo, mhi, minner, meps[0], mproj,
                                  dlam)  # fmt: skip
                        dr = ub
                    # predictor/observer: x_hat+ = Phi x_hat + Gam (B drive - L x)
                    if implicit and kind == KIND_L1:
                        for i in range(n):
                            xs[i] = x_new[i]
                        continue
                    for i in range(n):
                        acc = dr * aB[i]
                        for j in range(n):
                            acc -= aL[i, j] * y[j]
                        drive[i] = acc
                    for i in range(n):
                        acc = 0.0
                        for j in range(n):
                            acc += aPhi[i, j] * xs[j] + aGam[i, j] * drive[j]
                        x_new[i] = acc
                    for i in range(n):
                        xs[i] = x_new[i]
                started = True
            u = ub + on[k] * ua
            if sat > 0.0:
                u = min(max(u, -sat), sat)
            # command delay line (zero initial contents)
            if dly == 0:
                u_app = u
            else:
                slot = k % (dly + 1)
                u_app = buf[slot] if k >= dly else 0.0
                buf[slot] = u
            if k % log_every == 0:
                row = k // log_every
                c = 0
                for i in range(n_y):
                    log[run, row, c + i] = y[i]
                    log[run, row, c + n_y + i] = y[i]
                c += 2 * n_y
                for i in range(n_r):
                    log[run, row, c + i] = r_all[ri, k, i]
                c += n_r
                log[run, row, c] = u
                log[run, row, c + 1] = u_app
                c += 2
                for i in range(n):
                    log[run, row, c + i] = x[i]
                c += n + q  # d = 0
                if kind != KIND_BASELINE:
                    for i in range(n):
                        log[run, row, c + i] = xh0[i]
                        log[run, row, c + n + i] = e[i]
                    c += 2 * n
                    if kind == KIND_L1:  # omega, lambda, theta..., sigma
                        for i in range(N):
                            log[run, row, c + i] = p_log[i]
                        c += N
                    else:  # theta..., lambda
                        for i in range(N):
                            log[run, row, c + i] = p_log[i]
                        log[run, row, c + N] = lam_log
                        c += N + 1
                    log[run, row, c] = ub
                    log[run, row, c + 1] = ua
            ok = alive
            if alive:
                # plant: x+ = Phi x + Gam [u_app; d] (d = 0)
                finite = True
                big = False
                for i in range(n):
                    acc = GamT[pi, 0, i] * u_app
                    for j in range(n):
                        acc += PhiT[pi, j, i] * x[j]
                    x_new[i] = acc
                    if not np.isfinite(acc):
                        finite = False
                    elif abs(acc) > limit:
                        big = True
                if finite and not big:
                    for i in range(n):
                        x[i] = x_new[i]
                    # the baseline's state advances with the error of this tick
                    for i in range(nb):
                        acc = bGam[i, 0] * err
                        for j in range(nb):
                            acc += bPhi[i, j] * xb[j]
                        tmpb[i] = acc
                    for i in range(nb):
                        xb[i] = tmpb[i]
                    if kind != KIND_BASELINE:
                        for i in range(n):
                            xh[i] = xs[i]
                        started = True
                else:  # frozen from here on (the engine's _mask keeps the tick-start state)
                    status[run] = 2 if not finite else 1
                    failed_at[run] = (k + 1) * ts
                    alive = False
                    ok = False
            if not ok and kind != KIND_BASELINE:  # discard this tick's adaptive update
                for i in range(N):
                    p[i] = p_log[i]
                lam[0] = lam_log
                ua_s = ua_s0
                for i in range(nd):
                    xd[i] = xd0[i]
