"""Compiled steps of the augmented schemes (numba), shared by the compiled tick loops.

One run, one adaptive block, explicit state arrays; the parameters come from the blocks'
explicit layouts (:mod:`adaptflight.codegen.blocks`, the fields the C module is generated
from). :func:`adaptive_tick` is the compiled augmented L1 (Eq. (10.6)-(10.12)), MRAC
(Eq. (9.5)-(9.10), laws (9.45)/(9.46)) and L1 piecewise-constant (Eq. (13.65)-(13.72)) step of
the 6-DOF loops (:mod:`adaptflight.sim._six_dof_loop`, :mod:`adaptflight.sim._parts_kernel`).
The linear-plant loop (:mod:`adaptflight.sim._lti_kernel`) shares :func:`step_law` and
:func:`predict` but writes the step out (its module docstring says why).
"""

from __future__ import annotations

import numpy as np
from numba import njit

KIND_BASELINE, KIND_L1, KIND_MRAC, KIND_PWC = 0, 1, 2, 3

__all__ = []


@njit(cache=True, error_model="numpy", inline="always")
def step_law(th, y, h, g, c, tm, lo, hi, inner, eps, projected, dth):
    """``th += h dth``, ``dth = g y`` with the element-wise projection of
    :class:`IntervalProjection` (then contained in ``[lo, hi]``)."""
    for i in range(th.size):
        dth[i] = g[i] * y[i]
        if projected:
            d = th[i] - c[i]
            if abs(d) > inner[i]:
                tm2 = tm[i] * tm[i]
                f = ((1.0 + eps) * d * d - tm2) / (eps * tm2)
                if f > 0.0 and y[i] * d > 0.0:
                    dth[i] = dth[i] * (1.0 - f)
    for i in range(th.size):
        th[i] = th[i] + h * dth[i]
        if projected:
            th[i] = min(max(th[i], lo[i]), hi[i])


@njit(cache=True, error_model="numpy", inline="always")
def predict(aPhi, aGam, aB, aL, xa, x_from, dr, drive, out):
    """``out = Phi x_from + Gam (B dr - L xa)``: the exact ZOH of the predictor/observer."""
    na = xa.size
    for i in range(na):
        acc = dr * aB[i]
        for j in range(na):
            acc -= aL[i, j] * xa[j]
        drive[i] = acc
    for i in range(na):
        acc = 0.0
        for j in range(na):
            acc += aPhi[i, j] * x_from[j] + aGam[i, j] * drive[j]
        out[i] = acc


@njit(cache=True, error_model="numpy", inline="always")
def adaptive_work(N, nd):
    """The scratch ``work`` of :func:`adaptive_tick` for a single-state block with ``N``
    estimates and a filter of order ``nd``: ``(reg, yv, dth, ylam, dlam, tmpd, x_new,
    drive)``."""
    nw = max(N, 1)
    return (np.zeros(nw), np.zeros(nw), np.zeros(nw), np.zeros(1), np.zeros(1), np.zeros(nd),
            np.zeros(1), np.zeros(1))  # fmt: skip


# Inlined into its callers (numba IR), so the arrays it reads cost no call and no reference
# counting per tick: as a called function, the ~50 array arguments' increfs made the 10k
# campaign 10x slower. The arguments come in tuples because a call of more than 30 arguments
# compiles to a *args call in CPython 3.11+, which numba's inliner refuses.
@njit(cache=True, error_model="numpy", inline="always")
def adaptive_tick(kind, n_sub, h, xa, gb, xh, started, state, prm, lprm, mprm, out, work):
    """One controller period of the adaptive block ``kind``; returns ``u_a`` of this tick.

    Inputs: the state ``xa`` ``(na,)`` and ``gb`` (the baseline command it sees).
    ``state = (p, lam, uas, xd, hp)``, updated in place: the estimates ``p`` ``(N,)`` and
    ``lam`` ``(1,)`` (MRAC), the filter output ``uas`` ``(1,)`` and state ``xd`` ``(nd,)``
    (L1), the integral ``hp`` ``(na,)`` (PWC). The predictor state ``xh`` (read; ``started``
    False: ``x_hat = x`` at the first tick) advances into ``xs`` of ``out = (xh0, xs, e,
    zeta)``; ``xh0`` gets the tick-start prediction, ``e`` the prediction error and ``zeta``
    (PWC) the adaptive input, for the logs. The caller keeps what it needs to undo the tick.
    ``prm = (aPhi, aGam, aB, aL, aPB, aM, ac, sgn, K, a_c, mode_c, Dphi, Dgam, Dc, implicit,
    GB, c1, Ge, Gh)`` (the block's layout), ``lprm``/``mprm = (g, c, tm, lo, hi, inner, eps,
    projected)`` of the laws (``g`` ``(N,)``/``(1,)``), ``work`` the scratch ``(reg, yv, dth,
    ylam, dlam, tmpd, x_new, drive)``; ``n_sub`` sub-steps of ``h`` (law_substeps).
    """
    p, lam, uas, xd, hp = state
    (
        aPhi,
        aGam,
        aB,
        aL,
        aPB,
        aM,
        ac,
        sgn,
        K,
        a_c,
        mode_c,
        Dphi,
        Dgam,
        Dc,
        implicit,
        GB,
        c1,
        Ge,
        Gh,
    ) = prm
    lg, lc, ltm, llo, lhi, linner, leps, lproj = lprm
    mg, mc, mtm, mlo, mhi, minner, meps, mproj = mprm
    xh0, xs, e, zeta = out
    reg, yv, dth, ylam, dlam, tmpd, x_new, drive = work
    na = xa.size
    N = p.size
    nd = xd.size
    for i in range(na):
        xh0[i] = xh[i] if started else xa[i]
        xs[i] = xh0[i]
    ua = uas[0]
    if kind == KIND_PWC:  # Eq. (13.65)-(13.72), zeta held over the tick
        for i in range(na):
            e[i] = xh0[i] - xa[i]
            hp[i] = hp[i] - e[i]
        for i in range(na):
            acc = 0.0
            for j in range(na):
                acc += Ge[i, j] * e[j] + Gh[i, j] * hp[j]
            zeta[i] = acc
        predict(aPhi, aGam, aB, aL, xa, xh0, gb + uas[0] + zeta[0], drive, xs)
        uas[0] = a_c * uas[0] - (1.0 - a_c) * zeta[0]
        return ua
    for s in range(n_sub):
        ePB = 0.0
        for i in range(na):
            e_i = xs[i] - xa[i]
            if s == 0:
                e[i] = e_i
            ePB += e_i * aPB[i]
        if kind == KIND_L1:
            reg[0] = uas[0]
            reg[1] = gb
            for i in range(na):
                reg[2 + i] = xa[i]
            reg[N - 1] = 1.0
            eta = 0.0
            for i in range(N):
                eta += p[i] * reg[i]
            p_old0 = p[0]
            if implicit:  # x_hat+ at the old estimates, then s at the step's end
                predict(aPhi, aGam, aB, aL, xa, xs, gb + eta, drive, x_new)
                qg = 0.0
                for i in range(N):
                    qg += lg[i] * reg[i] * reg[i]
                s0 = 0.0
                for i in range(na):
                    s0 += (x_new[i] - xa[i]) * aPB[i]
                ePB = s0 / (1.0 + h * qg * c1)
            for i in range(N):
                yv[i] = -reg[i] * ePB
            step_law(p, yv, h, lg, lc, ltm, llo, lhi, linner, leps[0], lproj, dth)
            if implicit:
                eta_new = 0.0
                for i in range(N):
                    eta_new += p[i] * reg[i]
                for i in range(na):
                    x_new[i] = x_new[i] + (eta_new - eta) * GB[i]
            if mode_c:
                v = -(eta - p_old0 * uas[0]) / p_old0
                uas[0] = a_c * uas[0] + (1.0 - a_c) * v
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
                uas[0] = acc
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
            step_law(p, yv, h, lg, lc, ltm, llo, lhi, linner, leps[0], lproj, dth)
            step_law(lam, ylam, h, mg, mc, mtm, mlo, mhi, minner, meps[0], mproj, dlam)
            dr = gb
        if implicit and kind == KIND_L1:
            for i in range(na):
                xs[i] = x_new[i]
            continue
        predict(aPhi, aGam, aB, aL, xa, xs, dr, drive, x_new)
        for i in range(na):
            xs[i] = x_new[i]
    return ua
