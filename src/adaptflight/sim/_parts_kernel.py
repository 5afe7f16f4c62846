"""The compiled step of a per-axis augmentation (numba): every axis of every run, one call per
tick, through the one compiled copy of each scheme
(:func:`adaptflight.controllers.augment._kernel.adaptive_tick`). Called by
:class:`adaptflight.sim.compiled_parts.CompiledAxisWise`."""

from __future__ import annotations

import numpy as np
from numba import njit

from adaptflight.controllers.augment._kernel import adaptive_tick, adaptive_work

__all__ = []


@njit(cache=True, error_model="numpy")
def axes_tick(
    kind, n_sub, h, X, GBIN, xh_old, xh, started, p, lam, uas, xd, hp,
    aPhi, aGam, aB, aL, aPB, aM, ac, sgn,
    lg, lc, ltm, llo, lhi, linner, leps, lproj,
    mg, mc, mtm, mlo, mhi, minner, meps, mproj,
    K, a_c, mode_c, Dphi, Dgam, Dc, implicit, GB, c1, Ge, Gh,
    ua_out, xh0_out, e_out, zeta_out,
):  # fmt: skip
    """One tick of ``k`` single-state blocks of one ``kind`` for ``R`` runs.

    ``X``, ``GBIN`` ``(R, k)``: each axis's state and baseline command. State ``(R, k, .)``,
    updated in place: ``xh`` (written from ``xh_old``), ``started`` ``(R,)``, ``p``, ``lam``,
    ``uas``, ``xd``, ``hp``. Parameters: one row per axis (``aPhi`` ``(k, 1, 1)``, law arrays
    ``(k, N)``, scalars ``(k,)``). Out ``(R, k)``: ``u_a``, the tick-start prediction, the
    prediction error, ``zeta`` (PWC).
    """
    R, k = X.shape
    N = p.shape[2]
    nd = xd.shape[2]
    xa = np.zeros(1)
    xh0 = np.zeros(1)
    xs = np.zeros(1)
    e = np.zeros(1)
    zeta = np.zeros(1)
    out = (xh0, xs, e, zeta)
    work = adaptive_work(N, nd)
    for r in range(R):
        for a in range(k):
            xa[0] = X[r, a]
            zeta[0] = 0.0
            state = (p[r, a], lam[r, a], uas[r, a], xd[r, a], hp[r, a])
            prm = (
                aPhi[a],
                aGam[a],
                aB[a],
                aL[a],
                aPB[a],
                aM[a],
                ac[a],
                sgn[a],
                K[a],
                a_c[a],
                mode_c[a],
                Dphi[a],
                Dgam[a],
                Dc[a],
                implicit[a],
                GB[a],
                c1[a],
                Ge[a],
                Gh[a],
            )
            lprm = (lg[a], lc[a], ltm[a], llo[a], lhi[a], linner[a], leps[a], lproj[a])
            mprm = (mg[a], mc[a], mtm[a], mlo[a], mhi[a], minner[a], meps[a], mproj[a])
            ua = adaptive_tick(
                kind,
                n_sub[a],
                h[a],
                xa,
                GBIN[r, a],
                xh_old[r, a],
                started[r],
                state,
                prm,
                lprm,
                mprm,
                out,
                work,
            )
            xh[r, a, 0] = xs[0]
            ua_out[r, a] = ua
            xh0_out[r, a] = xh0[0]
            e_out[r, a] = e[0]
            zeta_out[r, a] = zeta[0]
        started[r] = True
