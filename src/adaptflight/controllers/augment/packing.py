"""What the compiled step of the augmented schemes implements, and the packing of a block for it.

:func:`compiled_coverage` is the one answer to "can the compiled step run this block?", by
allow-list: every field of the block (and of its adaptive laws and their projections) is either
one the compiled step (:func:`adaptflight.controllers.augment.kernel.adaptive_tick`) implements,
with the values it implements, or must hold its default. An option nobody taught the compiled
step about (a new field of :class:`~adaptflight.laws.AdaptiveLaw`, a subclass with its own
step) is refused with its name, never packed and ignored. Every compiled path (the linear-plant
loop, the 6-DOF loop, the per-axis parts of the generic engine) asks it.

:func:`kernel_block` packs a covered :class:`~adaptflight.controllers.AugmentedL1`,
:class:`~adaptflight.controllers.AugmentedMRAC` or
:class:`~adaptflight.controllers.AugmentedL1PiecewiseConstant` into a parameter row, an initial
state row and the adaptation gains (one row per run for a gain grid), from the same validated
numbers the numpy step uses (the C module's fields are built from them too, and
``tests/test_conformance.py`` checks the two layouts agree value for value).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.augment import kernel as kern
from adaptflight.controllers.augment.l1 import AugmentedL1
from adaptflight.controllers.augment.l1_pwc import AugmentedL1PiecewiseConstant
from adaptflight.controllers.augment.mrac import AugmentedMRAC
from adaptflight.controllers.augment.predictor import affine_coefficients
from adaptflight.errors import ParameterError, describe
from adaptflight.laws import (
    AdaptiveLaw,
    DeadZone,
    EModification,
    IntervalProjection,
    SigmaModification,
)
from adaptflight.validate import unimplemented_options

__all__ = ["KernelBlock", "compiled_coverage", "kernel_block", "stack_blocks"]

_WHAT = "the compiled step"

#: The projection the compiled step implements, field by field.
_INTERVAL = {
    IntervalProjection: {
        "low": None,
        "high": None,
        "eps": None,
        "mode": lambda m: None if m == "estimate_in_prior" else f"{m!r} is not implemented",
    }
}


def _refusals(obj, spec, name: str) -> list[str]:
    return unimplemented_options(obj, spec, name, _WHAT)


def law_refusals(law, name: str, gain_grid: bool, mrac_options: bool = False) -> list[str]:
    """Why the compiled step cannot run the adaptive law ``law`` (``gain_grid``: the path packs
    a per-run gain grid, ``run_gamma``; ``mrac_options``: the law is one of the MRAC's, whose
    compiled step has the dead zone and the sigma- and e-modifications)."""
    if law is None:
        return []
    if type(law) is not AdaptiveLaw:
        return [f"{name}: {type(law).__name__} is not an AdaptiveLaw"]

    def gain(_):
        if type(law.projection) is not IntervalProjection and law.scalar_gain is None:
            return "a gain matrix (not a scalar) without interval projection is not implemented"
        return None

    spec = {
        "gamma": gain,
        "projection": _INTERVAL,
        "run_gamma": None if gain_grid else (lambda g: None if g is None else "a gain grid"),
    }
    out = []
    if mrac_options:
        spec["dead_zone"] = {DeadZone: {"e0": None, "delta": None}}
        spec["modifications"] = {SigmaModification: {"sigma": None}, EModification: {"sigma": None}}
        if len(law.modifications) > kern.MAX_MODS:
            out.append(f"{name}.modifications: {len(law.modifications)} modifications (at most "
                       f"{kern.MAX_MODS})")  # fmt: skip
    return _refusals(law, spec, name) + out


def _affine_reason(fn, n: int, identity: bool = False) -> str | None:
    """Why the map ``fn`` of ``n`` inputs is not affine (``identity``: not the identity)."""
    try:
        mc = affine_coefficients(fn, n)
    except Exception as exc:  # noqa: BLE001 - a user map that fails on probe inputs
        return f"could not be evaluated ({exc})"
    if identity:
        if mc is None or not (np.array_equal(mc[0], np.eye(n)) and not mc[1].any()):
            return "only the identity g_n(u_b) = u_b is implemented"
        return None
    return None if mc is not None else "not affine in its argument (M x + c)"


def _block_refusals(ad, gain_grid: bool) -> list[str]:
    if type(ad) is AugmentedL1:
        any_ = dict.fromkeys(
            ("A", "B", "K", "gammas", "omega_bounds", "lambda_bounds", "theta_bounds",
             "sigma_bound", "L", "Q", "eps", "omega0", "lambda0", "theta0", "ts", "mode", "D",
             "law_substeps", "law_integrator", "error_bound", "u_a_bound")
        )  # fmt: skip
        any_["sign"] = lambda s: None if s == "corrected" else f"{s!r} (only 'corrected')"
        return _refusals(ad, any_, "AugmentedL1") + law_refusals(
            ad._m["law"], "AugmentedL1 law", gain_grid
        )
    if type(ad) is AugmentedMRAC:
        n = ad._m["n"]
        implemented = dict.fromkeys(
            ("A", "B", "L", "Q", "P", "theta0", "lambda0", "lambda_sign", "ts", "error_bound")
        )
        implemented["psi"] = lambda fn: _affine_reason(fn, n)
        implemented["theta_law"] = implemented["lambda_law"] = None  # below
        # the C layout has one observer step per period; the compiled step follows it
        implemented["law_substeps"] = lambda k: None if k == 1 else f"{k} (only 1)"
        return (
            _refusals(ad, implemented, "AugmentedMRAC")
            + law_refusals(ad.theta_law, "AugmentedMRAC.theta_law", gain_grid, True)
            + law_refusals(ad.lambda_law, "AugmentedMRAC.lambda_law", gain_grid, True)
        )
    if type(ad) is AugmentedL1PiecewiseConstant:
        n = ad._m["n"]
        implemented = dict.fromkeys(("A", "B", "K", "L", "ts"))
        implemented["g"] = lambda fn: _affine_reason(fn, n, identity=True)
        return _refusals(ad, implemented, "AugmentedL1PiecewiseConstant")
    return [f"the adaptive part {type(ad).__name__} has no compiled step"]


def compiled_coverage(ad, *, gain_grid: bool = True) -> str | None:
    """None if the compiled step implements the adaptive block ``ad`` with every option it
    holds, else the reason (every option it does not implement, named). ``gain_grid``: whether
    the asking path packs a per-run gain grid (``run_gamma``)."""
    why = _block_refusals(ad, gain_grid)
    return "; ".join(why) if why else None


def _law_options(law, sc: np.ndarray, base: int) -> None:
    """The dead zone and the modifications of a covered MRAC law, into the scalars at ``base``
    (:data:`~adaptflight.controllers.augment.kernel.SC_LOPT` layout)."""
    dz = law.dead_zone
    if dz is not None:
        sc[base + kern.OPT_DZ] = 1.0
        sc[base + kern.OPT_E0] = dz.e0
        sc[base + kern.OPT_DELTA] = -1.0 if dz.delta is None else dz.delta
    for k, m in enumerate(law.modifications):
        kind = kern.MOD_SIGMA if type(m) is SigmaModification else kern.MOD_E
        sc[base + kern.OPT_MODS + 2 * k] = kind
        sc[base + kern.OPT_MODS + 2 * k + 1] = m.sigma


def _law_rows(law, N: int):
    """``(g (N,), projection (5, N) or None, eps)`` of a covered law."""
    proj = law.projection
    if type(proj) is IntervalProjection:
        rows = [np.broadcast_to(a, (N, 1))[:, 0] for a in proj.bounds((N, 1))]
        return law.gain_diagonal(N), np.stack(rows), float(proj.eps)
    return law.gain_diagonal(N), None, 1.0  # a scalar gain here (compiled_coverage)


@dataclass(frozen=True)
class KernelBlock:
    """An adaptive block as the compiled step reads it.

    Attributes
    ----------
    kind : int
        ``KIND_L1``, ``KIND_MRAC`` or ``KIND_PWC``
        (:mod:`adaptflight.controllers.augment.kernel`).
    n_sub : int
        Law sub-steps per controller period; ``h`` their length (s).
    na, N, nd : int
        States, estimates and L1 filter order.
    prm : ndarray, shape (P,)
        The parameter row (:func:`~adaptflight.controllers.augment.kernel.prm_layout`).
    st0 : ndarray, shape (S,)
        The initial state row (:func:`~adaptflight.controllers.augment.kernel.state_layout`).
    gains : ndarray, shape (N + 1,)
        ``[g_theta (N), g_lambda]``, the adaptation gains without a gain grid.
    laws : tuple
        The block's ``(theta law, lambda law or None)``, for :meth:`gain_rows`.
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
    laws: tuple

    def gain_rows(self, n_runs: int) -> np.ndarray:
        """The gains per run ``(n_runs, N + 1)`` for a gain grid (``run_gamma``), else
        ``(1, N + 1)``: the diagonal of each law's own per-run gain ``diag(run_gamma[i]) Gamma``
        (its ``init`` checks ``run_gamma`` against ``n_runs``)."""

        def rows(law, g):
            if law is None or law.run_gamma is None:
                return g[None, :]
            G = law.gain_batch(law.init(n_runs, np.zeros((g.size, 1))))
            return np.diagonal(G, axis1=1, axis2=2)

        g = rows(self.laws[0], self.gains[: self.N])
        m = rows(self.laws[1], self.gains[self.N :])
        R = max(g.shape[0], m.shape[0])
        return np.ascontiguousarray(
            np.concatenate([np.broadcast_to(g, (R, self.N)), np.broadcast_to(m, (R, 1))], axis=1)
        )


def _without_grid(law):
    return law if law.run_gamma is None else dataclasses.replace(law, run_gamma=None)


def kernel_block(ad) -> KernelBlock:
    """Pack ``ad`` (see the module docstring); a ParameterError gives
    :func:`compiled_coverage`'s reason when the compiled step does not implement it."""
    why = compiled_coverage(ad)
    if why:
        raise ParameterError(why)
    m = ad._m
    Phi = m["PhiT"].T
    na = Phi.shape[0]
    law, mlaw = (np.zeros(0), None, 1.0), (np.zeros(1), None, 1.0)
    sc = np.zeros(kern.N_SCALARS)
    sc[kern.SC_SGN] = 1.0
    p0, lam0 = np.zeros(0), 0.0
    laws = (None, None)
    # the single input's column (the PWC scheme keeps its square B)
    B = m["B"] if type(ad) is AugmentedL1PiecewiseConstant else m["B"][:, 0]
    if type(ad) is AugmentedL1PiecewiseConstant:
        kind, N, nd, n_sub, h = kern.KIND_PWC, 0, 0, 1, float(ad.ts)
        sc[kern.SC_AC] = m["a"]
    elif type(ad) is AugmentedL1:
        kind, N, n_sub, h = kern.KIND_L1, na + 3, int(ad.law_substeps), float(ad.law_ts)
        nd = m["DphiT"].shape[0]
        law = _law_rows(_without_grid(m["law"]), N)
        laws = (m["law"], None)
        p0 = m["p0"].astype(float)
        GB = m["GamT"].T @ B
        sc[[kern.SC_K, kern.SC_AC, kern.SC_MODE_C, kern.SC_IMPLICIT, kern.SC_C1]] = (
            float(ad.K), m["a"], ad.mode == "C", ad.law_integrator == "implicit",
            float(m["PB"][:, 0] @ GB),
        )  # fmt: skip
        if m["u_a_bound"] is not None:  # the filter's output bound and its anti-windup
            sc[[kern.SC_UAB_ON, kern.SC_UAB, kern.SC_DCC]] = 1.0, m["u_a_bound"][0], m["Dcc"]
    else:
        M, c = affine_coefficients(ad.psi, m["n"])
        kind, N, nd = kern.KIND_MRAC, M.shape[0], 0
        n_sub, h = int(ad.law_substeps), float(ad.law_ts)
        law = _law_rows(_without_grid(ad.theta_law), N)
        mlaw = _law_rows(_without_grid(ad.lambda_law), 1)
        laws = (ad.theta_law, ad.lambda_law)
        p0, lam0 = m["th0"][:, 0].astype(float), float(ad.lambda0)
        sc[kern.SC_SGN] = float(ad.lambda_sign)
        _law_options(ad.theta_law, sc, kern.SC_LOPT)
        _law_options(ad.lambda_law, sc, kern.SC_MOPT)
    o = kern.prm_layout.py_func(na, N, nd)
    prm = np.zeros(o[-1])

    def put(i, v):
        v = np.ravel(np.asarray(v, float))
        prm[o[i] : o[i] + v.size] = v

    put(0, Phi), put(1, m["GamT"].T), put(2, B), put(3, m["L"])
    if kind != kern.KIND_PWC:
        put(4, m["PB"][:, 0])
    if kind == kern.KIND_MRAC:
        put(5, M), put(6, c)
    if kind == kern.KIND_L1:
        put(7, m["DphiT"].T), put(8, m["DgamT"].T[:, 0]), put(9, m["DcT"].T[0]), put(10, GB)
    if kind == kern.KIND_PWC:
        put(11, m["Ge"]), put(12, m["Gh"])
    for i, (_, proj, eps), flag, e in ((13, law, kern.SC_LPROJ, kern.SC_LEPS),
                                        (14, mlaw, kern.SC_MPROJ, kern.SC_MEPS)):  # fmt: skip
        sc[e] = eps
        if proj is not None:
            put(i, proj)
            sc[flag] = 1.0
    eb = m.get("error_bound") if kind != kern.KIND_PWC else None
    if eb is not None:  # the predictor / observer state bound around the measurement
        sc[kern.SC_EB_ON] = 1.0
        put(16, eb)
    put(15, sc)
    s = kern.state_layout.py_func(na, N, nd)
    st0 = np.zeros(s[-1])
    st0[s[1] : s[1] + N] = p0
    st0[s[2]] = lam0
    gains = np.concatenate([law[0], mlaw[0]])
    return KernelBlock(kind, n_sub, h, na, N, nd, prm, st0, gains, laws)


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
