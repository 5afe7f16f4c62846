"""Validation and conversion of LTI inputs to plain ``(A, B, C, D)`` arrays."""

from __future__ import annotations

from typing import Any

import numpy as np

from adaptflight._lazy import control
from adaptflight.errors import DimensionError, ParameterError, describe

__all__ = ["as_ss", "as_tf_siso", "is_hurwitz", "minimal_siso", "spectral_abscissa"]


def _matrix(x: Any, name: str) -> np.ndarray:
    a = np.atleast_2d(np.asarray(x, dtype=float))
    if a.ndim != 2:
        raise DimensionError(describe(name, "a 2-D array", a.shape))
    if not np.all(np.isfinite(a)):
        raise ParameterError(describe(name, "finite (no NaN or inf entries)", a.tolist()))
    return a


def as_ss(sys: Any, name: str = "sys") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return the continuous-time realisation ``(A, B, C, D)`` of ``sys``.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or tuple
        A python-control system or a plain ``(A, B, C, D)`` tuple.
    name : str
        Name of the argument, used in error messages.

    Returns
    -------
    A, B, C, D : ndarray
        Shapes ``(n, n)``, ``(n, m)``, ``(l, n)``, ``(l, m)``.

    Raises
    ------
    ParameterError
        Improper transfer function, discrete-time system, NaN entries.
    DimensionError
        Shapes that do not fit together.
    """
    if isinstance(sys, tuple | list):
        if len(sys) != 4:
            raise ParameterError(describe(name, "an LTI system or an (A, B, C, D) tuple", sys))
        A, B, C, D = (
            _matrix(m, f"{name}[{k}] ({lbl})")
            for k, (m, lbl) in enumerate(zip(sys, "ABCD", strict=True))
        )
        if A.size == 0:
            A = np.zeros((0, 0))
    elif isinstance(sys, control.TransferFunction):
        _check_tf(sys, name)
        return as_ss(_tf_to_ss(sys), name)
    elif isinstance(sys, control.StateSpace):
        _check_continuous(sys, name)
        return as_ss((sys.A, sys.B, sys.C, sys.D), name)
    else:
        raise ParameterError(
            describe(
                name,
                "a control.StateSpace, control.TransferFunction or (A, B, C, D) tuple",
                type(sys).__name__,
            )
        )
    n = A.shape[0]
    if A.shape != (n, n):
        raise DimensionError(describe(f"{name} A", "square", A.shape))
    if n == 0:
        B = B.reshape(0, D.shape[1]) if B.size == 0 else B
        C = C.reshape(D.shape[0], 0) if C.size == 0 else C
    if B.shape[0] != n:
        raise DimensionError(describe(f"{name} B", f"of shape ({n}, m) to match A", B.shape))
    if C.shape[1] != n:
        raise DimensionError(describe(f"{name} C", f"of shape (l, {n}) to match A", C.shape))
    if D.shape != (C.shape[0], B.shape[1]):
        raise DimensionError(
            describe(
                f"{name} D", f"of shape ({C.shape[0]}, {B.shape[1]}) to match C and B", D.shape
            )
        )
    return A, B, C, D


def _check_tf(sys: control.TransferFunction, name: str) -> None:
    """A transfer function ``as_ss`` can realise: continuous time, finite coefficients, proper."""
    _check_continuous(sys, name)
    for i in range(sys.noutputs):
        for j in range(sys.ninputs):
            num = np.trim_zeros(np.atleast_1d(sys.num[i][j]), "f")
            den = np.trim_zeros(np.atleast_1d(sys.den[i][j]), "f")
            if not np.all(np.isfinite(num)) or not np.all(np.isfinite(den)):
                raise ParameterError(describe(name, "finite (no NaN or inf coefficients)", sys))
            if len(num) > len(den):
                raise ParameterError(
                    describe(
                        name,
                        "proper (numerator degree <= denominator degree)",
                        f"entry ({i}, {j}) of degree {len(num) - 1}/{len(den) - 1}",
                    )
                )


def _tf_to_ss(sys: control.TransferFunction):
    """Realise a (MIMO) transfer function entry by entry, without Slycot.

    The block-diagonal result is not minimal for MIMO systems; callers that need minimality
    (BIBO stability of a channel) reduce each channel themselves.
    """
    if sys.ninputs == 1 and sys.noutputs == 1:
        ss = control.tf2ss(sys)
        return ss.A, ss.B, ss.C, ss.D
    blocks = []
    D = np.zeros((sys.noutputs, sys.ninputs))
    for i in range(sys.noutputs):
        for j in range(sys.ninputs):
            e = control.tf2ss(control.tf(sys.num[i][j], sys.den[i][j]))
            D[i, j] = float(np.asarray(e.D).item())
            if e.A.shape[0]:
                blocks.append((i, j, np.asarray(e.A), np.asarray(e.B), np.asarray(e.C)))
    n = sum(b[2].shape[0] for b in blocks)
    A = np.zeros((n, n))
    B = np.zeros((n, sys.ninputs))
    C = np.zeros((sys.noutputs, n))
    k = 0
    for i, j, Ae, Be, Ce in blocks:
        r = Ae.shape[0]
        A[k : k + r, k : k + r] = Ae
        B[k : k + r, j] = Be[:, 0]
        C[i, k : k + r] = Ce[0]
        k += r
    return A, B, C, D


def _check_continuous(sys: Any, name: str) -> None:
    dt = getattr(sys, "dt", 0)
    if dt not in (0, None):
        raise ParameterError(describe(f"{name}.dt", "0 (a continuous-time system)", dt))


def as_tf_siso(sys: Any, name: str = "sys") -> tuple[np.ndarray, np.ndarray]:
    """Return numerator and denominator coefficients (highest power first) of a SISO system."""
    if isinstance(sys, control.TransferFunction):
        _check_tf(sys, name)  # what as_ss checks, without realising it (a tuning loop's 40 %)
        if (sys.ninputs, sys.noutputs) != (1, 1):
            raise DimensionError(describe(name, "SISO", (sys.noutputs, sys.ninputs)))
        num = np.trim_zeros(np.atleast_1d(np.asarray(sys.num[0][0], float)), "f")
        den = np.trim_zeros(np.atleast_1d(np.asarray(sys.den[0][0], float)), "f")
        return (num if num.size else np.zeros(1)), den
    A, B, C, D = as_ss(sys, name)
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise DimensionError(describe(name, "SISO", (C.shape[0], B.shape[1])))
    tf = control.ss2tf(control.ss(A, B, C, D))
    return as_tf_siso(tf, name)


def spectral_abscissa(A: np.ndarray) -> float:
    """Largest real part of the eigenvalues of ``A`` (``-inf`` for an empty matrix)."""
    if A.shape[0] == 0:
        return -np.inf
    return float(np.max(np.linalg.eigvals(A).real))


def is_hurwitz(A: np.ndarray) -> bool:
    """True if every eigenvalue of ``A`` has a strictly negative real part."""
    return spectral_abscissa(A) < 0.0


def _krylov_basis(A: np.ndarray, v: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of span{v, Av, A^2 v, ...} (Arnoldi with re-orthogonalisation)."""
    nv = np.linalg.norm(v)
    if nv == 0:
        return np.zeros((A.shape[0], 0))
    V = [v / nv]
    scale = max(1.0, np.linalg.norm(A, 2))
    for _ in range(A.shape[0] - 1):
        w = A @ V[-1]
        for _ in range(2):
            Vm = np.array(V).T
            w = w - Vm @ (Vm.T @ w)
        nw = np.linalg.norm(w)
        if nw <= tol * scale:
            break
        V.append(w / nw)
    return np.array(V).T


def minimal_siso(A: np.ndarray, b: np.ndarray, c: np.ndarray, tol: float = 1e-10):
    """Minimal realisation of ``c (sI - A)^{-1} b`` by orthogonal projections (no Slycot).

    The Krylov space of ``(A, b)`` is the controllable subspace and, in its coordinates, the
    Krylov space of ``(A^T, c^T)`` is the observable one; projecting on both keeps the
    transfer function and removes every hidden mode.
    """
    V = _krylov_basis(A, b, tol)
    A1, b1, c1 = V.T @ A @ V, V.T @ b, c @ V
    W = _krylov_basis(A1.T, c1, tol)
    return W.T @ A1 @ W, W.T @ b1, c1 @ W
