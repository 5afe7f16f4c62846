"""The compiled tick loop of the linear-plant family (numba): a linear plant advanced exactly
(its parameter events precomputed as segments), a linear, cascaded-PID or backstepping
baseline, the augmented L1, MRAC or L1 PWC (with the software actuator model and a state
selection), command delay and saturation, logging and the divergence rule of the engine.

The adaptive part is the one compiled step of each scheme
(:func:`adaptflight.controllers.augment.kernel.adaptive_tick`, inlined), on the parameter and
state rows packed by :mod:`adaptflight.controllers.augment.packing` from the same validated
numbers as the C module's fields, so the numpy step, the C step and this kernel read one
description of each controller. Runs are independent: the loop is run-outer, tick-inner.

One source, two kinds of compiled kernel: :data:`lti_loop` reads the loop's sizes and modes
from its arguments (one signature for every loop), and :func:`specialised` compiles the same
source with them fixed (:data:`SPEC_FIELDS`), so that LLVM unrolls the 1-3 trip loops of the
plant, the estimates and the filters and drops the branches of the other modes: 2.1x less time
per run-tick on the S4 campaign shape (4,000 runs with their twins on one thread, five
alternating pairs: 36.9 against 77.6 ns at best). Each fixed shape is a compile of its own
(about 50 s, cached on disk like the generic one); the caller chooses it only for big batches
(:mod:`adaptflight.sim.fused`).
"""

from __future__ import annotations

import numpy as np

from adaptflight._numba import njit, prange
from adaptflight.controllers.augment.kernel import (  # noqa: F401 (the kinds: the callers')
    KIND_BASELINE,
    KIND_L1,
    KIND_MRAC,
    KIND_PWC,
    adaptive_tick,
    commit_prediction,
    state_layout,
    work_size,
)
from adaptflight.controllers.baseline.kernel import backstepping_step
from adaptflight.controllers.baseline.kernel import pid_step as _pid
from adaptflight.sim._tick import next_slot, next_tick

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


#: the sizes and modes a specialised kernel fixes, in this order (see :func:`spec_of`)
SPEC_FIELDS = ("kind", "base_kind", "am_on", "pf_on", "m_mode", "n", "q", "n_y", "na", "N", "nd",
               "nb", "npf", "n_sub", "am_n")  # fmt: skip
_GENERIC = (-1,) * len(SPEC_FIELDS)


def _make_lti_loop(spec):
    """The tick loop with the sizes and modes ``spec`` fixed (-1: read from the arguments).

    The fixed values are the closure's constants: numba folds them (and keys its disk cache on
    them), so each ``spec`` compiles once per machine."""
    (s_kind, s_base, s_am_on, s_pf_on, s_m_mode, s_n, s_q, s_n_y, s_na, s_N, s_nd, s_nb, s_npf,
     s_n_sub, s_am_n) = spec  # fmt: skip

    @njit(cache=True, error_model="numpy", parallel=True)
    def lti_loop(
        seg_tick, PhiT, GamT, dseg, dlog, x0, Cy, r_all, on, delays, sat, log_every, limit, ts,
        hold,
        base_kind_, bPhi, bGam, bC, bD, bCsel, pf_on_, pfPhi, pfGam, pfC, pfD, pid, bs_axis, bs_p,
        bs_m, S, am_n_, am_a, am_on_,
        kind_, n_sub_, h, N_, nd_, prm, gains, st_init,
        log, status, failed_at,
        order, gstart, m_row, m_src, m_mode_, desired, k0, k1, m_t0, m_scale, m_ch, dist_out,
        obs_out, pk_ch, pk_off, pk_win, pk_out,
    ):  # fmt: skip
        """Simulate every run; ``log`` ``(n_runs, n_log, W)`` is filled in the engine's signal
        order; ``status`` 0 ok, 1 diverged, 2 non-finite (``failed_at`` the time, s).

        Plant: segment ``s`` (from tick ``seg_tick[s]``) has ``PhiT[s]`` ``(R or 1, n, n)``,
        ``GamT[s]`` ``(R or 1, 1 + q, n)``, the disturbance input ``dseg[s]`` ``(R, q)`` (with the
        plant's own offset) and the logged disturbance ``dlog[s]``.
        Baseline: ``BASE_LINEAR`` (``u_b = C_R x_R + D_R (r - C_sel y)``), ``BASE_BACKSTEPPING``
        (the three-axis backstepping on axis ``bs_axis`` of ``y = [angle, rate]``, the others at 0
        as ``SingleAxis`` embeds them; ``bs_p = [a_m1, a_m2, w_prefilter, u_sat, ts]`` (<= 0:
        none; ``ts`` the controller's own period),
        ``bs_m`` rows ``K_n, A_n, H_n``) or ``BASE_CASCADE``
        (prefilter, angle PD, rate PID; ``pid`` rows ``[kp, ki, kd, tf, sat, kaw, ts]``, each PID
        at its own period ``ts`` as its numpy step).
        Adaptive part (``kind``, :func:`adaptive_tick`): sees ``x_a = S y`` and ``g_b`` (``u_b``,
        or the actuator model ``am``: ``am_n``-tick delay and lag ``am_a``); ``N`` estimates, filter
        order ``nd``, the parameter row ``prm`` ``(1, P)``, the gains ``(R or 1, N + 1)`` (one row
        per run for a gain grid), the initial state row ``st_init`` ``(S,)``; ``n_sub`` law
        sub-steps of ``h``.

        The controller (baseline and adaptive part) steps on ticks ``0, hold, 2 hold, ...`` and
        its output and extras are held in between (:class:`HeldController`; a failed run's are
        held from its failure on when ``hold > 1``, as the engine masks them).

        Online metrics (:class:`OnlineDisturbanceMetrics`, :class:`OnlineAbsMax` of ``e``): runs
        are simulated in ``order``, in independent groups ``order[gstart[g]:gstart[g + 1]]`` (run
        in parallel); run ``r`` with ``m_src[r]`` stores ``y[m_ch]`` as the desired
        response of the next metric run (``m_mode`` 1: the twins), or ``desired[row or 0]`` is
        used (``m_mode`` 2); run ``r`` with ``m_row[r] >= 0`` accumulates, from tick ``k0`` (mean
        up to ``k1``), into ``dist_out[row] = [t_peak - t0, peak, mean]`` and ``obs_out[row]``.
        :class:`OnlinePeak` of ``y[pk_ch]`` (``pk_ch`` < 0: none): every run's ``max |y - pk_off|``
        over the ticks with ``pk_win[k]`` and its time into ``pk_out[run] = [peak, t_peak]``.
        """
        n_ticks = r_all.shape[1]
        n_r = r_all.shape[2]
        n_st = st_init.size
        dmax = 0
        for i in range(delays.size):
            dmax = max(dmax, delays[i])
        for g in prange(gstart.size - 1):  # groups are independent: a twin and its partner
            # the sizes and modes: a specialised kernel's constants, else the arguments' (an
            # arithmetic select, evaluated here in the parallel body so that LLVM folds it; a
            # conditional expression breaks numba 0.68's parfor lowering of tuple shapes)
            kind = kind_ * (s_kind < 0) + s_kind * (s_kind >= 0)
            base_kind = base_kind_ * (s_base < 0) + s_base * (s_base >= 0)
            am_on = (am_on_ * (s_am_on < 0) + s_am_on * (s_am_on >= 0)) != 0
            pf_on = (pf_on_ * (s_pf_on < 0) + s_pf_on * (s_pf_on >= 0)) != 0
            m_mode = m_mode_ * (s_m_mode < 0) + s_m_mode * (s_m_mode >= 0)
            n = x0.shape[1] * (s_n < 0) + s_n * (s_n >= 0)
            q = (GamT.shape[2] - 1) * (s_q < 0) + s_q * (s_q >= 0)
            n_y = Cy.shape[0] * (s_n_y < 0) + s_n_y * (s_n_y >= 0)
            na = S.shape[0] * (s_na < 0) + s_na * (s_na >= 0)
            N = N_ * (s_N < 0) + s_N * (s_N >= 0)
            nd = nd_ * (s_nd < 0) + s_nd * (s_nd >= 0)
            nb = bPhi.shape[0] * (s_nb < 0) + s_nb * (s_nb >= 0)
            npf = pfPhi.shape[0] * (s_npf < 0) + s_npf * (s_npf >= 0)
            n_sub = n_sub_ * (s_n_sub < 0) + s_n_sub * (s_n_sub >= 0)
            am_n = am_n_ * (s_am_n < 0) + s_am_n * (s_am_n >= 0)
            _, o_p, o_lam, _, _, _, _ = state_layout(na, N, nd)  # estimates, lambda
            scratch = np.zeros(n_ticks)
            for oi in range(gstart[g], gstart[g + 1]):
                run = order[oi]
                row_m = m_row[run]
                peak, t_peak, msum, mcount, obs = -1.0, np.nan, 0.0, 0, np.nan
                pk, pk_t = 0.0, np.nan  # OnlinePeak starts at 0, its time at NaN
                pi = run if PhiT.shape[1] > 1 else 0
                ri = run if r_all.shape[0] > 1 else 0
                dly = delays[run]
                x = x0[run].copy()
                xb = np.zeros(nb)
                xpf = np.zeros(npf)
                pst = np.zeros((2, 2))  # [outer, inner] x [I, f]
                st = np.zeros((1, n_st))  # the adaptive block's state row (and its tick-start copy)
                st[0, :] = st_init
                st0 = np.zeros((1, n_st))
                out = np.zeros((1, 4 * na))  # x_hat at the tick start, x_hat+, e, zeta
                wk = np.zeros(work_size(na, N, nd))
                gr = run if gains.shape[0] > 1 else 0  # per-run gains (a gain grid)
                started = False
                buf = np.zeros(dmax + 1)
                am_buf = np.zeros(am_n + 1)
                am_m = 0.0
                y = np.zeros(n_y)
                xa = np.zeros(na)
                tmpb = np.zeros(nb)
                tmpf = np.zeros(npf)
                x_new = np.zeros(n)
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
                alive = True
                seg = 0
                wa, wb = -1, -1  # the ring slots k % (am_n + 1), k % (dmax + 1), without a division
                hc = -1  # k % hold, the same way
                uc = 0.0  # the controller's output (held between its steps)
                ub = 0.0
                ua = 0.0
                r0 = 0.0
                r_f = 0.0
                w_ref = 0.0
                err = 0.0
                for k in range(n_ticks):
                    wb, seg = next_tick(k, wb, dmax, seg, seg_tick)
                    hc = next_slot(hc, hold - 1)
                    compute = hc == 0 and (alive or hold == 1)
                    for i in range(n_y):
                        acc = 0.0
                        for j in range(n):
                            acc += Cy[i, j] * x[j]
                        y[i] = acc
                    if compute:  # the controller steps (else its output is held)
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
                                              bs_p[1], bs_p[4], bs_p[2], bs_p[3], ar3, wr3,
                                              u3)  # fmt: skip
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
                            w_ref = _pid(r_f - y[0], pst[0], pid[0, 0], pid[0, 1], pid[0, 2],
                                         pid[0, 3], pid[0, 6], pid[0, 4], pid[0, 5])  # fmt: skip
                            ub = _pid(w_ref - y[1], pst[1], pid[1, 0], pid[1, 1], pid[1, 2],
                                      pid[1, 3], pid[1, 6], pid[1, 4], pid[1, 5])  # fmt: skip
                        ua = 0.0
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
                                wa = next_slot(wa, am_n)  # counts the controller's steps
                                if am_n == 0:
                                    ud = ub
                                else:  # the DelayLine of the engine: write at k, read k - n
                                    am_buf[wa] = ub
                                    ud = am_buf[next_slot(wa, am_n)]  # slot (k - am_n) % .
                                am_m = am_a * am_m + (1.0 - am_a) * ud
                            for i in range(n_st):
                                st0[0, i] = st[0, i]
                            ua = adaptive_tick(kind, n_sub, h, na, N, nd, xa, 0, gb, started, st, 0,
                                               prm, 0, gains, gr, out, wk)  # fmt: skip
                        uc = ub + on[k] * ua
                    u = uc
                    if sat > 0.0:
                        u = min(max(u, -sat), sat)
                    # command delay line (zero initial contents)
                    if dly == 0:
                        u_app = u
                    else:  # one ring of max(delays) + 1 for every run, as the engine's DelayLine
                        buf[wb] = u
                        u_app = buf[wb - dly if wb >= dly else wb - dly + dmax + 1]  # (k - dly) % .
                    if m_mode != 0 and m_src[run]:
                        scratch[k] = y[m_ch]
                    if pk_ch >= 0 and pk_win[k]:
                        v = abs(y[pk_ch] - pk_off)
                        if v > pk:
                            pk = v
                            pk_t = k * ts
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
                                ae = abs(out[0, 2 * na + i])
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
                                log[run, row, c + i] = out[0, i]
                                log[run, row, c + na + i] = out[0, 2 * na + i]
                            c += 2 * na
                            for i in range(N):
                                log[run, row, c + i] = st0[0, o_p + i]
                            c += N
                            if kind == KIND_PWC:
                                for i in range(na):
                                    log[run, row, c + i] = out[0, 3 * na + i]
                                c += na
                            if kind == KIND_MRAC:  # theta..., lambda
                                log[run, row, c] = st0[0, o_lam]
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
                            if compute:  # the controller's state stands
                                if base_kind == BASE_LINEAR:
                                    _zoh_advance(bPhi, bGam, xb, err, tmpb)
                                elif base_kind == BASE_CASCADE and pf_on:
                                    _zoh_advance(pfPhi, pfGam, xpf, r0, tmpf)
                                if kind != KIND_BASELINE:
                                    commit_prediction(na, N, nd, st, 0, out)
                                    started = True
                        else:  # frozen from here on (the engine's _mask keeps the tick-start state)
                            status[run] = 2 if not finite else 1
                            failed_at[run] = (k + 1) * ts
                            alive = False
                            ok = False
                    if not ok and compute:  # discard this tick's controller update
                        if base_kind == BASE_CASCADE:
                            for i in range(2):
                                pst[i, 0] = pst0[i, 0]
                                pst[i, 1] = pst0[i, 1]
                        elif base_kind == BASE_BACKSTEPPING:
                            for i in range(7):
                                bst[i] = bst0[i]
                        if kind != KIND_BASELINE:
                            for i in range(n_st):
                                st[0, i] = st0[0, i]
                            am_m = am_m0
                if row_m >= 0:
                    dist_out[row_m, 0] = t_peak - m_t0
                    dist_out[row_m, 1] = peak
                    dist_out[row_m, 2] = msum / max(mcount, 1)
                    obs_out[row_m] = obs
                if pk_ch >= 0:
                    pk_out[run, 0] = pk
                    pk_out[run, 1] = pk_t

    return lti_loop


#: the generic kernel: sizes and modes from the arguments, one signature for every loop
lti_loop = _make_lti_loop(_GENERIC)
_SPECIALISED: dict = {}


def spec_of(args) -> tuple:
    """The :data:`SPEC_FIELDS` of the kernel arguments ``args`` (in :data:`lti_loop`'s order): the
    sizes read from the arrays' shapes, the modes and counts from the scalar arguments."""
    a = dict(zip(_ARG_NAMES, args, strict=True))
    sizes = {"n": a["x0"].shape[1], "q": a["GamT"].shape[2] - 1, "n_y": a["Cy"].shape[0],
             "na": a["S"].shape[0], "nb": a["bPhi"].shape[0],
             "npf": a["pfPhi"].shape[0]}  # fmt: skip
    return tuple(int(sizes[f]) if f in sizes else int(a[f + "_"]) for f in SPEC_FIELDS)


def specialised(spec: tuple):
    """The kernel with :data:`SPEC_FIELDS` fixed to ``spec`` (compiled on first use, then
    loaded from numba's disk cache); the same source and arguments as :data:`lti_loop`."""
    if spec not in _SPECIALISED:
        _SPECIALISED[spec] = _make_lti_loop(tuple(int(v) for v in spec))
    return _SPECIALISED[spec]


_ARG_NAMES = lti_loop.py_func.__code__.co_varnames[: lti_loop.py_func.__code__.co_argcount]
