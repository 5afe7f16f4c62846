"""Validation helpers shared by the adaptive-law components."""

from __future__ import annotations

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.validate import positive

__all__ = ["gain_matrix", "positive"]


def gain_matrix(name: str, gamma, N: int | None = None) -> np.ndarray:
    """A symmetric positive definite gain ``(N, N)`` from a scalar, a diagonal or a matrix."""
    try:
        g = np.asarray(gamma, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(describe(name, "numeric", gamma)) from None
    if g.ndim == 0:
        g = np.eye(1 if N is None else N) * float(g)
    elif g.ndim == 1:
        g = np.diag(g)
    if g.ndim != 2 or g.shape[0] != g.shape[1]:
        raise DimensionError(
            describe(name, "a scalar, a vector (diagonal) or a square matrix", np.shape(gamma))
        )
    if N is not None and g.shape[0] != N:
        raise DimensionError(describe(name, f"of size {N} (the number of regressors)", g.shape))
    if not np.all(np.isfinite(g)):
        raise ParameterError(describe(name, "finite", gamma))
    if not np.allclose(g, g.T, rtol=1e-12, atol=1e-14 * max(1.0, np.abs(g).max())):
        raise ParameterError(describe(name, "symmetric", gamma))
    if np.linalg.eigvalsh(g).min() <= 0:
        raise ParameterError(describe(name, "positive definite", gamma))
    return g
