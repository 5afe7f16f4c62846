"""One explicit representation of an adaptive block's parameters and state for the compiled
step (:func:`adaptflight.controllers.augment._kernel.adaptive_tick`), packed from the block's
export layout (:func:`adaptflight.codegen.blocks.block_of`, the fields the C module is generated
from): the numpy step, the C step and the compiled loops read one description of each
controller.

:func:`kernel_block` packs an :class:`~adaptflight.controllers.AugmentedL1` (corrected sign),
:class:`~adaptflight.controllers.AugmentedMRAC` (affine regressor, interval or no projection) or
:class:`~adaptflight.controllers.AugmentedL1PiecewiseConstant` into a parameter row, an initial
state row and the adaptation gains (one row per run for a gain grid).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["KernelBlock", "kernel_block", "stack_blocks"]


def _without_run_gamma(ad):
    """``ad`` with its laws' ``run_gamma`` removed (the per-run gains are packed apart,
    :meth:`KernelBlock.gain_rows`; the C layout has no gain grid)."""
    from adaptflight.controllers import AugmentedL1, AugmentedMRAC

    if isinstance(ad, AugmentedL1):  # gains (arrays for a grid) become the law's run_gamma
        if ad._m["law"].run_gamma is None:
            return ad
        return replace(ad, gammas=(1.0,) * len(ad.gammas))
    if not isinstance(ad, AugmentedMRAC):
        return ad
    laws = {k: getattr(ad, k) for k in ("theta_law", "lambda_law")}
    grid = {k: replace(law, run_gamma=None) for k, law in laws.items() if law.run_gamma is not None}
    return replace(ad, **grid) if grid else ad


def _gain_rows(law, g: np.ndarray, n_runs: int) -> np.ndarray:
    """Adaptation gains per run ``(n_runs or 1, N)``: ``g`` once, or for a gain grid the
    diagonal of the law's own per-run gain ``diag(run_gamma[i]) Gamma`` (its ``init`` checks
    ``run_gamma`` against ``n_runs``)."""
    if law is None or law.run_gamma is None:
        return g[None, :]
    G = law.gain_batch(law.init(n_runs, np.zeros((g.size, 1))))
    return np.diagonal(G, axis1=1, axis2=2)


def law_fields(ad) -> dict:
    """The parameter fields of the adaptive part (the layout the C module is generated from);
    a ParameterError names what the compiled step does not cover."""
    from adaptflight.codegen.blocks import ExportError, block_of

    ad = _without_run_gamma(ad)
    try:
        b = block_of(ad, for_export=False)
    except ExportError as exc:
        raise ParameterError(str(exc)) from None
    f = {fd.name: np.asarray(fd.values, float) for fd in b.params}
    unsupported = [k for k in f if k.split("_", 1)[-1].startswith(("dz", "sig", "tm2"))]
    if any(k.endswith("_G") for k in f) or unsupported:
        raise ParameterError(
            "the law has a modification, a dead zone, a gain matrix or a ball projection"
        )
    return f


def _law(f: dict, pfx: str, N: int):
    """``(g (N,), projection (5, N) or None, eps)`` of the law with field prefix ``pfx``."""
    g = f[f"{pfx}g"]
    g = np.full(N, g[0]) if g.size == 1 else g
    if f"{pfx}c" not in f:
        return g, None, 1.0
    keys = ("c", "tm", "lo", "hi", "inner")
    return g, np.stack([np.broadcast_to(f[f"{pfx}{k}"], (N,)) for k in keys]), f[f"{pfx}eps"][0]


@dataclass(frozen=True)
class KernelBlock:
    """An adaptive block as the compiled step reads it.

    Attributes
    ----------
    kind : int
        ``KIND_L1``, ``KIND_MRAC`` or ``KIND_PWC``
        (:mod:`adaptflight.controllers.augment._kernel`).
    n_sub : int
        Law sub-steps per controller period; ``h`` their length (s).
    na, N, nd : int
        States, estimates and L1 filter order.
    prm : ndarray, shape (P,)
        The parameter row (:func:`~adaptflight.controllers.augment._kernel.prm_layout`).
    st0 : ndarray, shape (S,)
        The initial state row (:func:`~adaptflight.controllers.augment._kernel.state_layout`).
    gains : ndarray, shape (N + 1,)
        ``[g_theta (N), g_lambda]``, the adaptation gains without a gain grid.
    source : object
        The block it was packed from (for :meth:`gain_rows`).
    """

    kind: int
    n_sub: int
    h: float
    na: int
    N: int
    nd: int
    prm: np.ndarray
    st0: np.ndarray
    gains: np.ndarray
    source: object

    def gain_rows(self, n_runs: int) -> np.ndarray:
        """The gains per run ``(n_runs, N + 1)`` for a gain grid (``run_gamma``), else
        ``(1, N + 1)``."""
        from adaptflight.controllers import AugmentedL1, AugmentedMRAC

        ad = self.source
        g, m = self.gains[None, : self.N], self.gains[None, self.N :]
        if isinstance(ad, AugmentedL1):
            g = _gain_rows(ad._m["law"], self.gains[: self.N], n_runs)
        elif isinstance(ad, AugmentedMRAC):
            g = _gain_rows(ad.theta_law, self.gains[: self.N], n_runs)
            m = _gain_rows(ad.lambda_law, self.gains[self.N :], n_runs)
        R = max(g.shape[0], m.shape[0])
        return np.ascontiguousarray(
            np.concatenate([np.broadcast_to(g, (R, self.N)), np.broadcast_to(m, (R, 1))], axis=1)
        )


def kernel_block(ad) -> KernelBlock:
    """Pack ``ad`` (see the module docstring); a ParameterError says what is not covered."""
    from adaptflight.controllers import AugmentedL1, AugmentedL1PiecewiseConstant, AugmentedMRAC
    from adaptflight.controllers.augment import _kernel as kern

    if not isinstance(ad, AugmentedL1 | AugmentedMRAC | AugmentedL1PiecewiseConstant):
        raise ParameterError(f"the adaptive part {type(ad).__name__} has no compiled step")
    f = law_fields(ad)
    Phi = np.atleast_2d(f["Phi"])
    na = Phi.shape[0]
    law, mlaw = (np.zeros(0), None, 1.0), (np.zeros(1), None, 1.0)
    sc = np.zeros(kern.N_SCALARS)
    sc[kern.SC_SGN] = 1.0
    p0, lam0 = np.zeros(0), 0.0
    if isinstance(ad, AugmentedL1PiecewiseConstant):
        kind, N, nd, n_sub, h = kern.KIND_PWC, 0, 0, 1, float(ad.ts)
        sc[kern.SC_AC] = f["a"][0]
    elif isinstance(ad, AugmentedL1):
        kind, N, n_sub, h = kern.KIND_L1, na + 3, int(ad.law_substeps), float(ad.law_ts)
        nd = np.atleast_2d(f["Dphi"]).shape[0]
        law = _law(f, "pl_", N)
        p0 = ad._m["p0"].astype(float)
        GB = np.atleast_2d(f["Gam"]) @ np.ravel(f["B"])
        sc[[kern.SC_K, kern.SC_AC, kern.SC_MODE_C, kern.SC_IMPLICIT, kern.SC_C1]] = (
            float(ad.K), f["a"][0], ad.mode == "C", ad.law_integrator == "implicit",
            float(np.ravel(f["PB"]) @ GB),
        )  # fmt: skip
    else:
        M = np.atleast_2d(f["M"])
        kind, N, nd = kern.KIND_MRAC, M.shape[0], 0
        n_sub, h = int(ad.law_substeps), float(ad.law_ts)
        law, mlaw = _law(f, "tl_", N), _law(f, "ll_", 1)
        p0, lam0 = ad._m["th0"][:, 0].astype(float), float(ad.lambda0)
        sc[kern.SC_SGN] = f["sgn"][0]
    o = kern.prm_layout.py_func(na, N, nd)
    prm = np.zeros(o[-1])

    def put(i, v):
        v = np.ravel(np.asarray(v, float))
        prm[o[i] : o[i] + v.size] = v

    put(0, Phi), put(1, f["Gam"]), put(2, f["B"]), put(3, f["L"])
    if kind != kern.KIND_PWC:
        put(4, f["PB"])
    if kind == kern.KIND_MRAC:
        put(5, f["M"]), put(6, f["c"])
    if kind == kern.KIND_L1:
        put(7, f["Dphi"]), put(8, f["Dgam"]), put(9, f["Dc"]), put(10, GB)
    if kind == kern.KIND_PWC:
        put(11, f["Ge"]), put(12, f["Gh"])
    for i, (_, proj, eps), flag, e in ((13, law, kern.SC_LPROJ, kern.SC_LEPS),
                                        (14, mlaw, kern.SC_MPROJ, kern.SC_MEPS)):  # fmt: skip
        sc[e] = eps
        if proj is not None:
            put(i, proj)
            sc[flag] = 1.0
    put(15, sc)
    s = kern.state_layout.py_func(na, N, nd)
    st0 = np.zeros(s[-1])
    st0[s[1] : s[1] + N] = p0
    st0[s[2]] = lam0
    gains = np.concatenate([law[0], mlaw[0]])
    return KernelBlock(kind, n_sub, h, na, N, nd, prm, st0, gains, ad)


def stack_blocks(blocks) -> dict:
    """The blocks of an axis-wise design, one row per axis: ``prm`` ``(k, P)``, ``gains``
    ``(k, N + 1)``, ``st0`` ``(k, S)``, ``n_sub`` and ``h`` ``(k,)``, and the common ``kind``,
    ``N``, ``nd``; the blocks must share kind and layout."""
    shapes = {(b.kind, b.na, b.N, b.nd) for b in blocks}
    if len(shapes) != 1:
        raise ParameterError(
            describe("AxisWise parts", "of one kind and layout (estimates, filter order)", shapes)
        )
    b0 = blocks[0]
    return {
        "kind": b0.kind, "N": b0.N, "nd": b0.nd,
        "prm": np.ascontiguousarray(np.stack([b.prm for b in blocks])),
        "gains": np.ascontiguousarray(np.stack([b.gains for b in blocks])),
        "st0": np.ascontiguousarray(np.stack([b.st0 for b in blocks])),
        "n_sub": np.array([b.n_sub for b in blocks], np.int64),
        "h": np.array([b.h for b in blocks], float),
    }  # fmt: skip
