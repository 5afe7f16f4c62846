"""Lyapunov equation in the convention of the adaptive-control literature."""

from __future__ import annotations

import numpy as np

from adaptflight._lazy import scipy_linalg as sla
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.lti._convert import spectral_abscissa

__all__ = ["lyapunov"]


def lyapunov(A, Q) -> np.ndarray:
    """Solve ``P A + A^T P = -Q`` for the symmetric positive definite ``P``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Hurwitz matrix.
    Q : array_like, shape (n, n)
        Symmetric positive definite weight.

    Returns
    -------
    P : ndarray, shape (n, n)

    Notes
    -----
    This is the equation the thesis states everywhere (e.g. Eq. (9.17), (13.24)). MATLAB's
    ``lyap(A, Q)`` solves ``A P + P A^T = -Q`` instead; the two coincide only for symmetric ``A``.
    The P printed in thesis Sec. 9.5 is the MATLAB solution (see docs/reproduction.md).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    for name, M in (("A", A), ("Q", Q)):
        if M.ndim != 2 or M.shape[0] != M.shape[1]:
            raise DimensionError(describe(name, "a square matrix", M.shape))
        if not np.all(np.isfinite(M)):
            raise ParameterError(describe(name, "finite (no NaN or inf entries)", M.tolist()))
    if Q.shape != A.shape:
        raise DimensionError(describe("Q", f"of shape {A.shape} like A", Q.shape))
    if not np.allclose(Q, Q.T, rtol=1e-12, atol=1e-14 * np.max(np.abs(Q), initial=1.0)):
        raise ParameterError(describe("Q", "symmetric", Q.tolist()))
    sa = spectral_abscissa(A)
    if not sa < 0:
        raise ParameterError(
            describe(
                "A",
                "Hurwitz (all eigenvalues with negative real part)",
                f"matrix with an eigenvalue of real part {sa:.6g}",
            )
        )
    P = sla.solve_continuous_lyapunov(A.T, -Q)
    return 0.5 * (P + P.T)
