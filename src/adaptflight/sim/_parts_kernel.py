"""The compiled step of a per-axis augmentation (numba): every axis of every run, one call per
tick, through the one compiled copy of each scheme
(:func:`adaptflight.controllers.augment.kernel.adaptive_tick`). Called by
:class:`adaptflight.sim.compiled_parts.CompiledAxisWise`."""

from __future__ import annotations

import numpy as np

from adaptflight._numba import njit
from adaptflight.controllers.augment.kernel import adaptive_tick, commit_prediction, work_size

__all__ = []


@njit(cache=True, error_model="numpy")
def axes_tick(kind, n_sub, h, N, nd, X, GBIN, started, st, prm, gains, ua_out, out):
    """One tick of ``k`` single-state blocks of one ``kind`` for ``R`` runs.

    ``X``, ``GBIN`` ``(R, k)``: each axis's state and baseline command. ``st`` ``(R k, S)``
    the state rows (run-major), updated in place with the prediction committed, ``started``
    ``(R,)``. Parameters: one row per axis (``prm`` ``(k, P)``, ``gains`` ``(k, N + 1)``,
    ``n_sub``, ``h`` ``(k,)``). Out: ``ua_out`` ``(R, k)``, ``out`` ``(R k, 4)`` (the tick-start
    prediction, the advanced one, the error, zeta).
    """
    R, k = X.shape
    wk = np.zeros(work_size(1, N, nd))
    for r in range(R):
        for a in range(k):
            row = r * k + a
            ua_out[r, a] = adaptive_tick(kind, n_sub[a], h[a], 1, N, nd, X[r], a, GBIN[r, a],
                                         started[r], st, row, prm, a, gains, a, out,
                                         wk)  # fmt: skip
            commit_prediction(1, N, nd, st, row, out)  # the engine freezes failed runs itself
        started[r] = True
