"""The compiled tick loop of the linear-plant family (numba): a linear plant advanced exactly
(its parameter events precomputed as segments), a linear, cascaded-PID or backstepping
baseline, the augmented L1, MRAC or L1 PWC (with the software actuator model and a state
selection), command delay and saturation, logging and the divergence rule of the engine.

The parameters of the adaptive parts come from their explicit layouts
(:mod:`adaptflight.codegen.blocks`, the fields the C module is generated from), so the numpy
step, the C step and this kernel read one description of each controller. Runs are
independent: the loop is run-outer, tick-inner.

The adaptive step is written out here rather than calling
:func:`adaptflight.controllers.augment._kernel.adaptive_tick` (the copy the 6-DOF loops use):
through that function the 10,000-run campaign ran 3.7x slower (the per-tick reference counting
of its ~50 array arguments, which numba cannot inline as a call of more than 30 arguments).
Both copies are held to the numpy step at round-off on every registered case (tests).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from adaptflight.controllers.augment._kernel import (  # noqa: F401 (the kinds: the callers')
    KIND_BASELINE,
    KIND_L1,
    KIND_MRAC,
    KIND_PWC,
)
from adaptflight.controllers.augment._kernel import predict as _predict
from adaptflight.controllers.augment._kernel import step_law as _step_law
from adaptflight.controllers.baseline._kernel import backstepping_step
from adaptflight.controllers.baseline._kernel import pid_step as _pid

BASE_LINEAR, BASE_CASCADE, BASE_BACKSTEPPING = 0, 1, 2


@njit(cache=True, error_model="numpy", inline="always")
def _zoh_advance(Phi, Gam, x, u, tmp):
    """``x <- Phi x + Gam u`` in place (a SISO DiscreteLTI's state; ``tmp`` scratch)."""
    for i in range(x.size):
        acc = Gam[i, 0] * u
        for j in range(x.size):
            acc += Phi[i, j] * x[j]
        tmp[i] = acc
    for i in range(x.size):
        x[i] = tmp[i]


@njit(cache=True, error_model="numpy", parallel=True)
def lti_loop(
    seg_tick, PhiT, GamT, dseg, dlog, x0, Cy, r_all, on, delays, sat, log_every, limit, ts,
    base_kind, bPhi, bGam, bC, bD, bCsel, pf_on, pfPhi, pfGam, pfC, pfD, pid, bs_axis, bs_p, bs_m,
    S, am_n, am_a, am_on,
    kind, n_sub, h, aPhi, aGam, aB, aL, aPB, aM, ac, sgn,
    lg, lc, ltm, llo, lhi, linner, leps, lproj,
    mg, mc, mtm, mlo, mhi, minner, meps, mproj,
    p0, lam0, K, a_c, mode_c, Dphi, Dgam, Dc, implicit, GB, c1, Ge, Gh,
    log, status, failed_at,
    order, gstart, m_row, m_src, m_mode, desired, k0, k1, m_t0, m_scale, m_ch, dist_out, obs_out,
):  # fmt: skip
    """Simulate every run; ``log`` ``(n_runs, n_log, W)`` is filled in the engine's signal
    order; ``status`` 0 ok, 1 diverged, 2 non-finite (``failed_at`` the time, s).

    Plant: segment ``s`` (from tick ``seg_tick[s]``) has ``PhiT[s]`` ``(R or 1, n, n)``,
    ``GamT[s]`` ``(R or 1, 1 + q, n)``, the disturbance input ``dseg[s]`` ``(R, q)`` (with the
    plant's own offset) and the logged disturbance ``dlog[s]``.
    Baseline: ``BASE_LINEAR`` (``u_b = C_R x_R + D_R (r - C_sel y)``), ``BASE_BACKSTEPPING``
    (the three-axis backstepping on axis ``bs_axis`` of ``y = [angle, rate]``, the others at 0
    as ``SingleAxis`` embeds them; ``bs_p = [a_m1, a_m2, w_prefilter, u_sat]`` (<= 0: none),
    ``bs_m`` rows ``K_n, A_n, H_n``) or ``BASE_CASCADE``
    (prefilter, angle PD, rate PID; ``pid`` rows ``[kp, ki, kd, tf, sat, kaw]``).
    Adaptive part (``kind``): sees ``x_a = S y`` and ``g_b`` (``u_b``, or the actuator model
    ``am``: ``am_n``-tick delay and lag ``am_a``). Law gains ``lg``/``mg`` are ``(R or 1, N)``:
    one row per run for a gain grid. ``implicit`` (L1): the law's error at the
    step's end, with ``GB = Gam B`` and ``c1 = (P B) . GB``. ``KIND_PWC``: the augmented L1
    piecewise-constant law (one input), ``zeta = Ge e + Gh h``, filter pole ``a_c``.

    Online metrics (:class:`OnlineDisturbanceMetrics`, :class:`OnlineAbsMax` of ``e``): runs
    are simulated in ``order``, in independent groups ``order[gstart[g]:gstart[g + 1]]`` (run
    in parallel); run ``r`` with ``m_src[r]`` stores ``y[m_ch]`` as the desired
    response of the next metric run (``m_mode`` 1: the twins), or ``desired[row or 0]`` is
    used (``m_mode`` 2); run ``r`` with ``m_row[r] >= 0`` accumulates, from tick ``k0`` (mean
    up to ``k1``), into ``dist_out[row] = [t_peak - t0, peak, mean]`` and ``obs_out[row]``.
    """
    n = x0.shape[1]
    n_ticks = r_all.shape[1]
    n_r = r_all.shape[2]
    n_y = Cy.shape[0]
    na = S.shape[0]
    nb = bPhi.shape[0]
    npf = pfPhi.shape[0]
    q = GamT.shape[2] - 1
    N = p0.size
    nd = Dphi.shape[0]
    n_seg = seg_tick.size
    dmax = 0
    for i in range(delays.size):
        dmax = max(dmax, delays[i])
    for g in prange(gstart.size - 1):  # groups are independent: a twin and its partner
        scratch = np.zeros(n_ticks)
        for oi in range(gstart[g], gstart[g + 1]):
            run = order[oi]
            row_m = m_row[run]
            peak, t_peak, msum, mcount, obs = -1.0, np.nan, 0.0, 0, np.nan
            pi = run if PhiT.shape[1] > 1 else 0
            lgr = lg[run] if lg.shape[0] > 1 else lg[0]  # per-run gains (a gain grid)
            mgr = mg[run] if mg.shape[0] > 1 else mg[0]
            ri = run if r_all.shape[0] > 1 else 0
            dly = delays[run]
            x = x0[run].copy()
            xb = np.zeros(nb)
            xpf = np.zeros(npf)
            pst = np.zeros((2, 2))  # [outer, inner] x [I, f]
            xh = np.zeros(na)
            p = p0.copy()
            lam = np.zeros(1)
            lam[0] = lam0
            ua_s = 0.0
            xd = np.zeros(nd)
            started = False
            buf = np.zeros(dmax + 1)
            am_buf = np.zeros(am_n + 1)
            am_m = 0.0
            y = np.zeros(n_y)
            xa = np.zeros(na)
            e = np.zeros(na)
            xh0 = np.zeros(na)
            xs = np.zeros(na)
            reg = np.zeros(max(N, 1))
            yv = np.zeros(max(N, 1))
            dth = np.zeros(max(N, 1))
            ylam = np.zeros(1)
            dlam = np.zeros(1)
            p_log = np.zeros(max(N, 1))
            xd0 = np.zeros(nd)
            tmpd = np.zeros(nd)
            tmpb = np.zeros(nb)
            tmpf = np.zeros(npf)
            x_new = np.zeros(max(n, na))
            drive = np.zeros(na)
            lam_log = lam0
            ua_s0 = 0.0
            pst0 = np.zeros((2, 2))
            bst = np.zeros(7)  # backstepping: alpha_r, omega_r of the last tick, started
            bst0 = np.zeros(7)
            ang3 = np.zeros(3)
            w3 = np.zeros(3)
            r3 = np.zeros(3)
            ar3 = np.zeros(3)
            wr3 = np.zeros(3)
            u3 = np.zeros(3)
            am_m0 = 0.0
            hp = np.zeros(na)
            hp0 = np.zeros(na)
            zeta = np.zeros(na)
            alive = True
            seg = 0
            for k in range(n_ticks):
                while seg + 1 < n_seg and seg_tick[seg + 1] <= k:
                    seg += 1
                for i in range(n_y):
                    acc = 0.0
                    for j in range(n):
                        acc += Cy[i, j] * x[j]
                    y[i] = acc
                # -- baseline
                r0 = r_all[ri, k, 0]
                r_f = r0
                w_ref = 0.0
                err = 0.0
                if base_kind == BASE_LINEAR:
                    err = r0
                    for j in range(n_y):
                        err -= bCsel[0, j] * y[j]
                    ub = bD[0, 0] * err
                    for j in range(nb):
                        ub += bC[0, j] * xb[j]
                elif base_kind == BASE_BACKSTEPPING:
                    for i in range(7):
                        bst0[i] = bst[i]
                    ang3[bs_axis] = y[0]
                    w3[bs_axis] = y[1]
                    r3[bs_axis] = r0
                    backstepping_step(ang3, w3, r3, bst, bs_m[0], bs_m[1], bs_m[2], bs_p[0],
                                      bs_p[1], ts, bs_p[2], bs_p[3], ar3, wr3, u3)  # fmt: skip
                    ub = u3[bs_axis]
                    r_f = ar3[bs_axis]
                    w_ref = wr3[bs_axis]
                else:
                    if pf_on:
                        r_f = pfD[0, 0] * r0
                        for j in range(npf):
                            r_f += pfC[0, j] * xpf[j]
                    for i in range(2):
                        pst0[i, 0] = pst[i, 0]
                        pst0[i, 1] = pst[i, 1]
                    w_ref = _pid(r_f - y[0], pst[0], pid[0, 0], pid[0, 1], pid[0, 2], pid[0, 3],
                                 ts, pid[0, 4], pid[0, 5])  # fmt: skip
                    ub = _pid(w_ref - y[1], pst[1], pid[1, 0], pid[1, 1], pid[1, 2], pid[1, 3],
                              ts, pid[1, 4], pid[1, 5])  # fmt: skip
                ua = 0.0
                lam_log = lam[0]
                # -- the adaptive part, from the state at the tick start
                if kind != KIND_BASELINE:
                    for i in range(na):
                        acc = 0.0
                        for j in range(n_y):
                            acc += S[i, j] * y[j]
                        xa[i] = acc
                    gb = ub
                    am_m0 = am_m
                    if am_on:  # software actuator: g_b = m_k; m+ = a m + (1 - a) u_b(k - n)
                        gb = am_m
                        if am_n == 0:
                            ud = ub
                        else:  # the DelayLine of the engine: write at k, read k - n
                            am_buf[k % (am_n + 1)] = ub
                            ud = am_buf[(k - am_n) % (am_n + 1)]
                        am_m = am_a * am_m + (1.0 - am_a) * ud
                    for i in range(na):
                        xh0[i] = xh[i] if started else xa[i]
                        xs[i] = xh0[i]
                    for i in range(N):
                        p_log[i] = p[i]
                    ua_s0 = ua_s
                    for i in range(nd):
                        xd0[i] = xd[i]
                    ua = ua_s
                    if kind == KIND_PWC:  # Eq. (13.65)-(13.72), zeta held over the tick
                        for i in range(na):
                            e[i] = xh0[i] - xa[i]
                            hp0[i] = hp[i]
                            hp[i] = hp[i] - e[i]
                        for i in range(na):
                            acc = 0.0
                            for j in range(na):
                                acc += Ge[i, j] * e[j] + Gh[i, j] * hp[j]
                            zeta[i] = acc
                        _predict(aPhi, aGam, aB, aL, xa, xh0, gb + ua_s + zeta[0], drive, xs)
                        ua_s = a_c * ua_s - (1.0 - a_c) * zeta[0]
                    for s in range(n_sub if kind != KIND_PWC else 0):
                        ePB = 0.0
                        for i in range(na):
                            e_i = xs[i] - xa[i]
                            if s == 0:
                                e[i] = e_i
                            ePB += e_i * aPB[i]
                        if kind == KIND_L1:
                            reg[0] = ua_s
                            reg[1] = gb
                            for i in range(na):
                                reg[2 + i] = xa[i]
                            reg[N - 1] = 1.0
                            eta = 0.0
                            for i in range(N):
                                eta += p[i] * reg[i]
                            p_old0 = p[0]
                            if implicit:  # x_hat+ at the old estimates, then s at the step's end
                                _predict(aPhi, aGam, aB, aL, xa, xs, gb + eta, drive, x_new)
                                qg = 0.0
                                for i in range(N):
                                    qg += lgr[i] * reg[i] * reg[i]
                                s0 = 0.0
                                for i in range(na):
                                    s0 += (x_new[i] - xa[i]) * aPB[i]
                                ePB = s0 / (1.0 + h * qg * c1)
                            for i in range(N):
                                yv[i] = -reg[i] * ePB
                            _step_law(p, yv, h, lgr, lc, ltm, llo, lhi, linner, leps[0], lproj, dth)
                            if implicit:
                                eta_new = 0.0
                                for i in range(N):
                                    eta_new += p[i] * reg[i]
                                for i in range(na):
                                    x_new[i] = x_new[i] + (eta_new - eta) * GB[i]
                            if mode_c:
                                v = -(eta - p_old0 * ua_s) / p_old0
                                ua_s = a_c * ua_s + (1.0 - a_c) * v
                            else:
                                for i in range(nd):
                                    acc = 0.0
                                    for j in range(nd):
                                        acc += Dphi[i, j] * xd[j]
                                    tmpd[i] = acc - K * eta * Dgam[i]
                                acc = 0.0
                                for i in range(nd):
                                    xd[i] = tmpd[i]
                                    acc += Dc[i] * xd[i]
                                ua_s = acc
                            dr = gb + eta
                        else:  # MRAC: psi = M x + c, u_a = -lambda g_b - theta^T psi
                            ePB = ePB * sgn
                            for i in range(N):
                                acc = ac[i]
                                for j in range(na):
                                    acc += aM[i, j] * xa[j]
                                reg[i] = acc
                            if s == 0:
                                acc = -lam[0] * gb
                                for i in range(N):
                                    acc -= p[i] * reg[i]
                                ua = acc
                            for i in range(N):
                                yv[i] = -reg[i] * ePB
                            ylam[0] = -gb * ePB
                            _step_law(p, yv, h, lgr, lc, ltm, llo, lhi, linner, leps[0], lproj, dth)
                            _step_law(lam, ylam, h, mgr, mc, mtm, mlo, mhi, minner, meps[0], mproj,
                                      dlam)  # fmt: skip
                            dr = gb
                        if implicit and kind == KIND_L1:
                            for i in range(na):
                                xs[i] = x_new[i]
                            continue
                        _predict(aPhi, aGam, aB, aL, xa, xs, dr, drive, x_new)
                        for i in range(na):
                            xs[i] = x_new[i]
                u = ub + on[k] * ua
                if sat > 0.0:
                    u = min(max(u, -sat), sat)
                # command delay line (zero initial contents)
                if dly == 0:
                    u_app = u
                else:  # one ring of max(delays) + 1 for every run, as the engine's DelayLine
                    buf[k % (dmax + 1)] = u
                    u_app = buf[(k - dly) % (dmax + 1)]
                if m_mode != 0 and m_src[run]:
                    scratch[k] = y[m_ch]
                if row_m >= 0:
                    if m_mode != 0 and k >= k0:
                        if m_mode == 1:
                            y_des = scratch[k]
                        else:
                            y_des = desired[row_m if desired.shape[0] > 1 else 0, k]
                        v = abs(m_scale * (y_des - y[m_ch]))
                        if v > peak:
                            peak = v
                            t_peak = k * ts
                        if k < k1:
                            msum += v
                            mcount += 1
                    if kind != KIND_BASELINE:
                        for i in range(na):
                            ae = abs(e[i])
                            if not ae <= obs:  # fmax: NaN never wins, the first value does
                                if obs != obs or ae > obs:
                                    obs = ae
                if log.shape[1] > 0 and k % log_every == 0:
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
                    c += n
                    for i in range(q):
                        log[run, row, c + i] = dlog[seg, run, i]
                    c += q
                    if base_kind != BASE_LINEAR:
                        log[run, row, c] = r_f
                        log[run, row, c + 1] = w_ref
                        c += 2
                    if kind != KIND_BASELINE:
                        for i in range(na):
                            log[run, row, c + i] = xh0[i]
                            log[run, row, c + na + i] = e[i]
                        c += 2 * na
                        for i in range(N):
                            log[run, row, c + i] = p_log[i]
                        c += N
                        if kind == KIND_PWC:
                            for i in range(na):
                                log[run, row, c + i] = zeta[i]
                            c += na
                        if kind == KIND_MRAC:  # theta..., lambda
                            log[run, row, c] = lam_log
                            c += 1
                        log[run, row, c] = ub
                        log[run, row, c + 1] = ua
                ok = alive
                if alive:
                    # plant: x+ = Phi x + Gam [u_app; d]
                    finite = True
                    big = False
                    for i in range(n):
                        acc = GamT[seg, pi, 0, i] * u_app
                        for j in range(q):
                            acc += GamT[seg, pi, 1 + j, i] * dseg[seg, run, j]
                        for j in range(n):
                            acc += PhiT[seg, pi, j, i] * x[j]
                        x_new[i] = acc
                        if not np.isfinite(acc):
                            finite = False
                        elif abs(acc) > limit:
                            big = True
                    if finite and not big:
                        for i in range(n):
                            x[i] = x_new[i]
                        if base_kind == BASE_LINEAR:
                            _zoh_advance(bPhi, bGam, xb, err, tmpb)
                        elif base_kind == BASE_CASCADE and pf_on:
                            _zoh_advance(pfPhi, pfGam, xpf, r0, tmpf)
                        if kind != KIND_BASELINE:
                            for i in range(na):
                                xh[i] = xs[i]
                            started = True
                    else:  # frozen from here on (the engine's _mask keeps the tick-start state)
                        status[run] = 2 if not finite else 1
                        failed_at[run] = (k + 1) * ts
                        alive = False
                        ok = False
                if not ok:  # discard this tick's controller update
                    if base_kind == BASE_CASCADE:
                        for i in range(2):
                            pst[i, 0] = pst0[i, 0]
                            pst[i, 1] = pst0[i, 1]
                    elif base_kind == BASE_BACKSTEPPING:
                        for i in range(7):
                            bst[i] = bst0[i]
                    if kind != KIND_BASELINE:
                        for i in range(N):
                            p[i] = p_log[i]
                        lam[0] = lam_log
                        ua_s = ua_s0
                        am_m = am_m0
                        if kind == KIND_PWC:
                            for i in range(na):
                                hp[i] = hp0[i]
                        for i in range(nd):
                            xd[i] = xd0[i]
            if row_m >= 0:
                dist_out[row_m, 0] = t_peak - m_t0
                dist_out[row_m, 1] = peak
                dist_out[row_m, 2] = msum / max(mcount, 1)
                obs_out[row_m] = obs
