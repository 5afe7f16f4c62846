"""The compiled step of the augmented schemes (numba), the one copy every compiled tick loop runs.

:func:`adaptive_tick` is the augmented L1 (Eq. (10.6)-(10.12)), MRAC (Eq. (9.5)-(9.10), laws
(9.45)/(9.46)) and L1 piecewise-constant (Eq. (13.65)-(13.72)) step of one block for one
controller period, on explicit flat arrays: a parameter row (:func:`prm_layout`, packed by
:mod:`adaptflight.controllers.augment.packing` from the numbers the C module's fields hold), a
state row (:func:`state_layout`), an output row and one scratch vector. The
linear-plant loop (:mod:`adaptflight.sim._lti_kernel`), the 6-DOF loop
(:mod:`adaptflight.sim._six_dof_loop`) and the per-axis part of the generic engine
(:mod:`adaptflight.sim._parts_kernel`) inline it.

Why flat rows: numba cannot inline a call of more than 30 arguments (CPython 3.11 compiles it
to ``*args``), and every array argument or view costs an atomic reference count per tick, which
two threads sharing one parameter array contend for (through some fifty arrays the 10,000-run
campaign ran 3.7-10x slower). A handful of 2-D arrays indexed by row and offset costs neither.
"""

from __future__ import annotations

import math

from adaptflight._numba import njit

KIND_BASELINE, KIND_L1, KIND_MRAC, KIND_PWC = 0, 1, 2, 3

# the scalars at the end of a parameter row, in this order
SC_SGN, SC_K, SC_AC, SC_MODE_C, SC_IMPLICIT, SC_C1, SC_LEPS, SC_LPROJ, SC_MEPS, SC_MPROJ = range(10)
# then the options of each MRAC law (theta law at SC_LOPT, lambda law at SC_MOPT): a dead zone
# (on, e0, delta; delta < 0: the hard zone) and up to MAX_MODS modifications (kind, sigma)
SC_LOPT, SC_MOPT = 10, 17
OPT_DZ, OPT_E0, OPT_DELTA, OPT_MODS = 0, 1, 2, 3
MOD_NONE, MOD_SIGMA, MOD_E = 0, 1, 2
MAX_MODS = 2
# the bounded states: the predictor's bound on (the row's ``eb``), the L1 filter's output
# bound and on, ``Dc . Dc`` (its anti-windup)
SC_EB_ON, SC_UAB, SC_UAB_ON, SC_DCC = 24, 25, 26, 27
N_SCALARS = 28

__all__ = []


@njit(cache=True, error_model="numpy", inline="always")
def prm_layout(na, N, nd):
    """Offsets into a parameter row of a block with ``na`` states, ``N`` estimates and an L1
    filter of order ``nd``: ``(Phi, Gam, B, L, PB, M, c, Dphi, Dgam, Dc, GB, Ge, Gh, law,
    mlaw, scalars, eb, size)``.

    ``Phi``, ``Gam`` (``na x na``, row-major): the predictor's exact ZOH; ``B``, ``L``, ``PB``
    ``= P B``; ``M`` (``N x na``), ``c`` (``N``): the MRAC regressor ``psi = M x + c``;
    ``Dphi``, ``Dgam``, ``Dc``: the L1 filter ``D(s)``'s discrete realisation; ``GB = Gam B``;
    ``Ge``, ``Gh``: the PWC gains; ``law``: the estimates' projection ``c, tm, lo, hi, inner``
    (``N`` each), ``mlaw`` that of lambda (one each); the scalars ``SC_*``; ``eb`` (``na``): the
    predictor state's bound ``|x_hat - x|`` (used where ``SC_EB_ON``).
    """
    o_phi = 0
    o_gam = o_phi + na * na
    o_b = o_gam + na * na
    o_l = o_b + na
    o_pb = o_l + na * na
    o_m = o_pb + na
    o_c = o_m + N * na
    o_dphi = o_c + N
    o_dgam = o_dphi + nd * nd
    o_dc = o_dgam + nd
    o_gb = o_dc + nd
    o_ge = o_gb + na
    o_gh = o_ge + na * na
    o_law = o_gh + na * na
    o_mlaw = o_law + 5 * N
    o_sc = o_mlaw + 5
    o_eb = o_sc + N_SCALARS
    size = o_eb + na
    return (o_phi, o_gam, o_b, o_l, o_pb, o_m, o_c, o_dphi, o_dgam, o_dc, o_gb, o_ge, o_gh,
            o_law, o_mlaw, o_sc, o_eb, size)  # fmt: skip


@njit(cache=True, error_model="numpy", inline="always")
def state_layout(na, N, nd):
    """Offsets into a state row: ``(x_hat, p, lam, uas, xd, hp, size)``: the predictor state
    (``na``), the estimates (``N``), lambda (MRAC), the L1 filter's output and state (``nd``),
    the PWC integral (``na``)."""
    o_xh = 0
    o_p = na
    o_lam = o_p + N
    o_uas = o_lam + 1
    o_xd = o_uas + 1
    o_hp = o_xd + nd
    return o_xh, o_p, o_lam, o_uas, o_xd, o_hp, o_hp + na


@njit(cache=True, error_model="numpy", inline="always")
def work_size(na, N, nd):
    """Length of the scratch vector of :func:`adaptive_tick`; an output row is ``4 na`` long:
    the tick-start prediction, the advanced prediction, the error, zeta (PWC)."""
    return 3 * N + 2 + nd + 2 * na


@njit(cache=True, error_model="numpy", inline="always")
def commit_prediction(na, N, nd, st, sr, out):
    """Commit the advanced prediction of :func:`adaptive_tick` (``out[sr]``) into the state row
    ``st[sr]``: the caller does it once the tick stands (the plant step did not fail)."""
    o_xh = state_layout(na, N, nd)[0]
    for i in range(na):
        st[sr, o_xh + i] = out[sr, na + i]


@njit(cache=True, error_model="numpy", inline="always")
def _step_law(st, sr, o_th, n, wk, o_y, o_d, h, G, gr, o_g, prm, pr, o_law, eps, projected):
    """``th += h dth``, ``dth = g y`` with the element-wise projection of
    :class:`IntervalProjection` (then contained in ``[lo, hi]``); ``th`` is ``st[sr, o_th:]``,
    ``y`` and ``dth`` in the scratch, the gains ``G[gr, o_g:]``, the projection at ``o_law``."""
    for i in range(n):
        yi = wk[o_y + i]
        d_th = G[gr, o_g + i] * yi
        if projected:
            d = st[sr, o_th + i] - prm[pr, o_law + i]
            if abs(d) > prm[pr, o_law + 4 * n + i]:
                tm = prm[pr, o_law + n + i]
                tm2 = tm * tm
                f = ((1.0 + eps) * d * d - tm2) / (eps * tm2)
                if f > 0.0 and yi * d > 0.0:
                    d_th = d_th * (1.0 - f)
        wk[o_d + i] = d_th
    for i in range(n):
        v = st[sr, o_th + i] + h * wk[o_d + i]
        if projected:
            v = min(max(v, prm[pr, o_law + 2 * n + i]), prm[pr, o_law + 3 * n + i])
        st[sr, o_th + i] = v


@njit(cache=True, error_model="numpy", inline="always")
def _law_options(st, sr, o_th, n, wk, o_y, prm, pr, o_opt, e_norm, ePB):
    """The law's options on ``y = -psi e^T P B`` before the gain, in
    :meth:`~adaptflight.laws.AdaptiveLaw.rate`'s order: the dead zone ``y mu(|e|)``
    (Eq. (6.3)), then each modification, ``y - sigma theta`` (Eq. (6.6)) or
    ``y - sigma |e^T P B| theta`` (Eq. (6.9))."""
    if prm[pr, o_opt + OPT_DZ] != 0.0:
        e0 = prm[pr, o_opt + OPT_E0]
        delta = prm[pr, o_opt + OPT_DELTA]
        if delta < 0.0:
            mu = 1.0 if e_norm > e0 else 0.0
        else:
            mu = min(max((e_norm - delta * e0) / ((1.0 - delta) * e0), 0.0), 1.0)
        for i in range(n):
            wk[o_y + i] = wk[o_y + i] * mu
    for k in range(MAX_MODS):
        kind = prm[pr, o_opt + OPT_MODS + 2 * k]
        if kind == MOD_NONE:
            break
        sig = prm[pr, o_opt + OPT_MODS + 2 * k + 1]
        c = -sig if kind == MOD_SIGMA else -sig * abs(ePB)
        for i in range(n):
            wk[o_y + i] = wk[o_y + i] + c * st[sr, o_th + i]


@njit(cache=True, error_model="numpy", inline="always")
def _predict(prm, pr, o_phi, o_gam, o_b, o_l, na, xa, xo, x_from, fr, o_from, dr, wk, o_drv, o_to):
    """``wk[o_to:] = Phi x_from + Gam (B dr - L xa)``: the exact ZOH of the predictor/observer,
    ``x_from`` at ``[fr, o_from:]``, ``xa`` at ``xo``."""
    for i in range(na):
        acc = dr * prm[pr, o_b + i]
        for j in range(na):
            acc -= prm[pr, o_l + i * na + j] * xa[xo + j]
        wk[o_drv + i] = acc
    for i in range(na):
        acc = 0.0
        for j in range(na):
            acc += (prm[pr, o_phi + i * na + j] * x_from[fr, o_from + j]
                    + prm[pr, o_gam + i * na + j] * wk[o_drv + j])  # fmt: skip
        wk[o_to + i] = acc


@njit(cache=True, error_model="numpy", inline="always")
def adaptive_tick(kind, n_sub, h, na, N, nd, xa, xo, gb, started, st, sr, prm, pr, G, gr, out, wk):
    """One controller period of the adaptive block ``kind``; returns ``u_a`` of this tick.

    ``xa[xo:xo + na]``: the block's state; ``gb``: the baseline command it sees. The state row
    ``st[sr]`` (:func:`state_layout`) is updated in place except the predictor state, which
    the caller commits (:func:`commit_prediction`) when the tick stands; ``started`` False:
    ``x_hat = x`` at the first tick. ``out[sr]`` also gets the tick-start prediction, the
    error and zeta (PWC), for the logs. The caller keeps a copy of
    the state row to undo the tick. ``prm[pr]``: the parameter row (:func:`prm_layout`);
    ``G[gr]``: the adaptation gains ``[g_theta (N), g_lambda]`` (one row per run for a gain
    grid); ``n_sub`` sub-steps of ``h`` (law_substeps); ``wk``: scratch (:func:`work_size`).
    """
    (o_phi, o_gam, o_b, o_l, o_pb, o_m, o_c, o_dphi, o_dgam, o_dc, o_gb, o_ge, o_gh, o_law,
     o_mlaw, o_sc, o_eb, _) = prm_layout(na, N, nd)  # fmt: skip
    o_xh, o_p, o_lam, o_uas, o_xd, o_hp, _ = state_layout(na, N, nd)
    o_reg, o_yv, o_dth, o_ylam, o_dlam = 0, N, 2 * N, 3 * N, 3 * N + 1
    o_tmpd = 3 * N + 2
    o_xnew = o_tmpd + nd
    o_drv = o_xnew + na
    o_xh0, o_xs, o_e, o_z = 0, na, 2 * na, 3 * na
    for i in range(na):
        x0 = st[sr, o_xh + i] if started else xa[xo + i]
        out[sr, o_xh0 + i] = x0
        out[sr, o_xs + i] = x0
    uas = st[sr, o_uas]
    ua = uas
    a_c = prm[pr, o_sc + SC_AC]
    if kind == KIND_PWC:  # Eq. (13.65)-(13.72), zeta held over the tick
        for i in range(na):
            e_i = out[sr, o_xh0 + i] - xa[xo + i]
            out[sr, o_e + i] = e_i
            st[sr, o_hp + i] = st[sr, o_hp + i] - e_i
        for i in range(na):
            acc = 0.0
            for j in range(na):
                acc += (prm[pr, o_ge + i * na + j] * out[sr, o_e + j]
                        + prm[pr, o_gh + i * na + j] * st[sr, o_hp + j])  # fmt: skip
            out[sr, o_z + i] = acc
        z0 = out[sr, o_z]
        _predict(prm, pr, o_phi, o_gam, o_b, o_l, na, xa, xo, out, sr, o_xh0, gb + uas + z0, wk,
                 o_drv, o_xnew)  # fmt: skip
        for i in range(na):
            out[sr, o_xs + i] = wk[o_xnew + i]
        st[sr, o_uas] = a_c * uas - (1.0 - a_c) * z0
        return ua
    implicit = prm[pr, o_sc + SC_IMPLICIT] != 0.0
    for s in range(n_sub):
        ePB = 0.0
        e2 = 0.0
        for i in range(na):
            e_i = out[sr, o_xs + i] - xa[xo + i]
            if s == 0:
                out[sr, o_e + i] = e_i
            ePB += e_i * prm[pr, o_pb + i]
            e2 += e_i * e_i
        if kind == KIND_L1:
            uas = st[sr, o_uas]
            wk[o_reg] = uas
            wk[o_reg + 1] = gb
            for i in range(na):
                wk[o_reg + 2 + i] = xa[xo + i]
            wk[o_reg + N - 1] = 1.0
            eta = 0.0
            for i in range(N):
                eta += st[sr, o_p + i] * wk[o_reg + i]
            p_old0 = st[sr, o_p]
            if implicit:  # x_hat+ at the old estimates, then s at the step's end
                _predict(prm, pr, o_phi, o_gam, o_b, o_l, na, xa, xo, out, sr, o_xs, gb + eta,
                         wk, o_drv, o_xnew)  # fmt: skip
                qg = 0.0
                for i in range(N):
                    qg += G[gr, i] * wk[o_reg + i] * wk[o_reg + i]
                s0 = 0.0
                for i in range(na):
                    s0 += (wk[o_xnew + i] - xa[xo + i]) * prm[pr, o_pb + i]
                ePB = s0 / (1.0 + h * qg * prm[pr, o_sc + SC_C1])
            for i in range(N):
                wk[o_yv + i] = -wk[o_reg + i] * ePB
            _step_law(st, sr, o_p, N, wk, o_yv, o_dth, h, G, gr, 0, prm, pr, o_law,
                      prm[pr, o_sc + SC_LEPS], prm[pr, o_sc + SC_LPROJ] != 0.0)  # fmt: skip
            if implicit:
                eta_new = 0.0
                for i in range(N):
                    eta_new += st[sr, o_p + i] * wk[o_reg + i]
                for i in range(na):
                    wk[o_xnew + i] = wk[o_xnew + i] + (eta_new - eta) * prm[pr, o_gb + i]
            if prm[pr, o_sc + SC_MODE_C] != 0.0:
                v = -(eta - p_old0 * uas) / p_old0
                st[sr, o_uas] = a_c * uas + (1.0 - a_c) * v
            else:
                K = prm[pr, o_sc + SC_K]
                for i in range(nd):
                    acc = 0.0
                    for j in range(nd):
                        acc += prm[pr, o_dphi + i * nd + j] * st[sr, o_xd + j]
                    wk[o_tmpd + i] = acc - K * eta * prm[pr, o_dgam + i]
                acc = 0.0
                for i in range(nd):
                    st[sr, o_xd + i] = wk[o_tmpd + i]
                    acc += prm[pr, o_dc + i] * wk[o_tmpd + i]
                st[sr, o_uas] = acc
            if prm[pr, o_sc + SC_UAB_ON] != 0.0:  # the output bound; the state gives it back
                y = st[sr, o_uas]
                b = prm[pr, o_sc + SC_UAB]
                yc = y
                if yc < -b:
                    yc = -b
                if yc > b:
                    yc = b
                if prm[pr, o_sc + SC_MODE_C] == 0.0:
                    back = (y - yc) / prm[pr, o_sc + SC_DCC]
                    for i in range(nd):
                        st[sr, o_xd + i] = st[sr, o_xd + i] - back * prm[pr, o_dc + i]
                st[sr, o_uas] = yc
            dr = gb + eta
        else:  # MRAC: psi = M x + c, u_a = -lambda g_b - theta^T psi
            ePB = ePB * prm[pr, o_sc + SC_SGN]
            for i in range(N):
                acc = prm[pr, o_c + i]
                for j in range(na):
                    acc += prm[pr, o_m + i * na + j] * xa[xo + j]
                wk[o_reg + i] = acc
            if s == 0:
                acc = -st[sr, o_lam] * gb
                for i in range(N):
                    acc -= st[sr, o_p + i] * wk[o_reg + i]
                ua = acc
            for i in range(N):
                wk[o_yv + i] = -wk[o_reg + i] * ePB
            wk[o_ylam] = -gb * ePB
            e_norm = math.sqrt(e2)
            _law_options(st, sr, o_p, N, wk, o_yv, prm, pr, o_sc + SC_LOPT, e_norm, ePB)
            _law_options(st, sr, o_lam, 1, wk, o_ylam, prm, pr, o_sc + SC_MOPT, e_norm, ePB)
            _step_law(st, sr, o_p, N, wk, o_yv, o_dth, h, G, gr, 0, prm, pr, o_law,
                      prm[pr, o_sc + SC_LEPS], prm[pr, o_sc + SC_LPROJ] != 0.0)  # fmt: skip
            _step_law(st, sr, o_lam, 1, wk, o_ylam, o_dlam, h, G, gr, N, prm, pr, o_mlaw,
                      prm[pr, o_sc + SC_MEPS], prm[pr, o_sc + SC_MPROJ] != 0.0)  # fmt: skip
            dr = gb
        if not (implicit and kind == KIND_L1):
            _predict(prm, pr, o_phi, o_gam, o_b, o_l, na, xa, xo, out, sr, o_xs, dr, wk, o_drv,
                     o_xnew)  # fmt: skip
        if prm[pr, o_sc + SC_EB_ON] != 0.0:  # the predictor's state bound around x
            for i in range(na):
                lo = xa[xo + i] - prm[pr, o_eb + i]
                hi = xa[xo + i] + prm[pr, o_eb + i]
                v = wk[o_xnew + i]
                if v < lo:
                    v = lo
                if v > hi:
                    v = hi
                wk[o_xnew + i] = v
        for i in range(na):
            out[sr, o_xs + i] = wk[o_xnew + i]
    return ua
