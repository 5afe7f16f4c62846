"""Shared parts of the augmented schemes: the validated observer/predictor, the omega set and
the D(s) filter."""

from __future__ import annotations

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import gain_matrix, positive
from adaptflight.lti import as_ss, lyapunov, spectral_abscissa
from adaptflight.lti.discrete import zoh_discretize
from adaptflight.validate import as_matrix

__all__ = [
    "affine_coefficients",
    "d_filter",
    "omega_bounds",
    "state_bound",
    "validated_predictor",
]


def state_bound(name: str, value, n: int):
    """A bound of an internal state as ``(n,)`` of finite numbers > 0 (a scalar is one for
    every component), or None (unbounded)."""
    if value is None:
        return None
    try:
        b = np.broadcast_to(np.asarray(value, float), (n,)) if np.size(value) in (1, n) else None
    except (TypeError, ValueError):  # not numbers
        b = None
    if b is None or not np.all(np.isfinite(b) & (b > 0)):
        raise ParameterError(
            describe(name, f"None or finite numbers > 0 (a scalar or {n} values)", value)
        )
    return b.copy()


def validated_predictor(A, B, L, Q, ts: float, what: str = "predictor") -> dict:
    """Validated observer/predictor of the augmented designs: ``A + L`` Hurwitz, ``P`` of
    ``(A + L)^T P + P (A + L) = -Q``, and its exact ZOH at ``ts`` (input ``I``)."""
    A = as_matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise DimensionError(describe("A", "square", A.shape))
    B = as_matrix("B", B, rows=n)
    # L must be n x n: a scalar would be broadcast to every entry, not put on the diagonal
    L = np.zeros((n, n)) if L is None else as_matrix("L", L, rows=n, cols=n)
    Q = None if Q is None else gain_matrix("Q", as_matrix("Q", Q, rows=n, cols=n))
    if not spectral_abscissa(A + L) < 0:
        raise ParameterError(
            describe("A + L", f"Hurwitz (the {what} must be stable)", (A + L).tolist())
        )
    positive("ts", ts)
    P = lyapunov(A + L, np.eye(n) if Q is None else Q)
    Phi, Gam = zoh_discretize(A + L, np.eye(n), ts)
    return dict(n=n, B=B, L=L, P=P, PB=P @ B, PhiT=Phi.T, GamT=Gam.T)


def omega_bounds(bounds) -> tuple[float, float]:
    wl, wu = bounds
    if not 0 < wl < wu:
        raise ParameterError(describe("omega_bounds", "0 < low < high", bounds))
    return wl, wu


def d_filter(D, K: float, omega_bounds, ts: float):
    """Validated ``D(s)`` of the augmented L1 filter and its ZOH ``(Phi, Gamma, C)``.

    ``C(s) = w K D/(1 + w K D)`` must be strictly proper, stable and have ``C(0) = 1`` for every
    ``w`` of the set (Eq. (10.8)-(10.9)); the set is sampled at 17 points, ends included.
    """
    # the default D(s) = 1/s as its realisation (python-control's own), without importing it
    default = (np.array([[-0.0]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)))
    A, B, C, Dd = as_ss(default if D is None else D, "D")
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise DimensionError(describe("D", "SISO", (C.shape[0], B.shape[1])))
    if np.any(Dd != 0) or A.shape[0] == 0:
        raise ParameterError(describe("D", "strictly proper (C(s) must be strictly proper)", D))
    for w in np.linspace(*omega_bounds, 17):
        Acl = A - w * K * B @ C
        if not spectral_abscissa(Acl) < 0:
            raise ParameterError(
                describe("D", f"such that C(s) is stable for omega = {w:g} (K = {K:g})", D)
            )
        c0 = float((-w * K * C @ np.linalg.solve(Acl, B))[0, 0])
        if abs(c0 - 1.0) > 1e-9:
            raise ParameterError(
                describe("D", f"with a pole at s = 0 so that C(0) = 1 (C(0) = {c0:.6g})", D)
            )
    Phi, Gam = zoh_discretize(A, B, ts)
    return Phi, Gam, C


def affine_coefficients(fn, n: int):
    """``(M, c)`` with ``fn(x) = M x + c`` for ``x`` of shape ``(1, n)``, identified by probing
    (the basis vectors, then checked at three random points); None if ``fn`` is not affine."""
    c = np.asarray(fn(np.zeros((1, n))), float)[0]
    M = np.stack([np.asarray(fn(np.eye(n)[j : j + 1]), float)[0] - c for j in range(n)], 1)
    rng = np.random.default_rng(0)
    for _ in range(3):
        x = rng.normal(size=(1, n)) * 3.0
        if not np.allclose(np.asarray(fn(x), float)[0], M @ x[0] + c, rtol=1e-12, atol=1e-12):
            return None
    return M, c
