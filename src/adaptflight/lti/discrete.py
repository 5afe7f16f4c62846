"""Discrete-time building blocks: exact ZOH discretisation, discrete LTI filters, delay lines.

Each block is an immutable configuration with ``init(n_runs) -> state`` and
``step(state, u) -> (state, y)``; states are plain arrays with the batch axis first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.lti._convert import as_ss

__all__ = ["DelayLine", "DiscreteLTI", "saturate", "zoh_discretize"]


def zoh_discretize(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of ``x' = A x + B u`` with ``u`` held over ``T``.

    Parameters
    ----------
    A : ndarray, shape (..., n, n)
    B : ndarray, shape (..., n, m)
    T : float
        Hold time, s.

    Returns
    -------
    Phi : ndarray, shape (..., n, n)
        ``e^{A T}``.
    Gamma : ndarray, shape (..., n, m)
        ``int_0^T e^{A s} ds B``.

    Notes
    -----
    One matrix exponential of the augmented ``[[A, B], [0, 0]] T`` (Van Loan), batched over the
    leading axes, so it is exact for singular ``A`` too.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = A.shape[-1], B.shape[-1]
    lead = np.broadcast_shapes(A.shape[:-2], B.shape[:-2])
    M = np.zeros((*lead, n + m, n + m))
    M[..., :n, :n] = A
    M[..., :n, n:] = B
    # one algorithm for one matrix and for a stack (one per run), so run i of a batch is the
    # single run i exactly; the stack in one vectorised call
    E = expm_batched(M * T)
    return E[..., :n, :n], E[..., :n, n:]


# Pade(13) coefficients and the scaling threshold theta_13 (Higham 2005, SIAM J. Matrix Anal.
# Appl. 26(4), Table 2.3 / Algorithm 2.3)
_B13 = (
    64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
    129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
    40840800.0, 960960.0, 16380.0, 182.0, 1.0,
)  # fmt: skip
_THETA13 = 5.371920351148152


def expm_batched(A: np.ndarray) -> np.ndarray:
    """``e^A`` for a stack ``(..., n, n)`` in one vectorised call: scaling and squaring with the
    degree-13 Pade approximant (Higham 2005), each matrix scaled by its own ``2^-s``.

    Agrees with :func:`scipy.linalg.expm` to about 1e-15 (normwise, relative) and avoids its
    per-matrix overhead (a Monte Carlo batch holds one matrix per run).
    """
    A = np.asarray(A, dtype=float)
    shape = A.shape
    n = shape[-1]
    X = A.reshape(-1, n, n)
    norm1 = np.abs(X).sum(axis=1).max(axis=1)
    with np.errstate(divide="ignore"):
        s = np.maximum(0, np.ceil(np.log2(np.where(norm1 > 0, norm1, 1.0) / _THETA13)))
    s = s.astype(int)
    X = X / (2.0**s)[:, None, None]
    b = _B13
    eye = np.broadcast_to(np.eye(n), X.shape)
    X2 = X @ X
    X4 = X2 @ X2
    X6 = X4 @ X2
    U = X @ (
        X6 @ (b[13] * X6 + b[11] * X4 + b[9] * X2) + b[7] * X6 + b[5] * X4 + b[3] * X2 + b[1] * eye
    )
    V = X6 @ (b[12] * X6 + b[10] * X4 + b[8] * X2) + b[6] * X6 + b[4] * X4 + b[2] * X2 + b[0] * eye
    R = np.linalg.solve(V - U, V + U)
    for j in range(int(s.max(initial=0))):
        sel = s > j
        R[sel] = R[sel] @ R[sel]
    return R.reshape(shape)


def saturate(u: np.ndarray, limit: float | np.ndarray | None) -> np.ndarray:
    """Clip ``u`` to ``[-limit, limit]`` (no-op for ``None``)."""
    if limit is None:
        return u
    return np.clip(u, -limit, limit)


@dataclass(frozen=True)
class DelayLine:
    """Delay of exactly ``n`` samples: the output at tick ``k`` is the input of tick ``k - n``.

    ``n`` is an integer, or an integer array ``(n_runs,)`` giving each run its own delay (a
    time-delay-margin search runs all candidate delays in one batch). The initial contents are
    zero (the loop starts at rest). State: a ring buffer ``(n_runs, max(n) + 1, width)`` and the
    tick counter.
    """

    n: object
    width: int

    def __post_init__(self):
        n = np.asarray(self.n)
        if not (np.issubdtype(n.dtype, np.integer) and n.ndim <= 1 and np.all(n >= 0)):
            raise ParameterError(describe("delay samples n", "integers >= 0", self.n))
        if not (isinstance(self.width, int | np.integer) and self.width >= 1):
            raise ParameterError(describe("width", "an integer >= 1", self.width))

    def init(self, n_runs: int) -> dict:
        n = np.asarray(self.n)
        if n.ndim == 1 and n.shape != (n_runs,):
            raise ParameterError(
                describe("delay samples n", f"a scalar or of shape ({n_runs},)", n.shape)
            )
        size = int(n.max(initial=0)) + 1
        return {"buf": np.zeros((n_runs, size, self.width)), "k": 0}

    def step(self, state: dict, u: np.ndarray) -> tuple[dict, np.ndarray]:
        n = np.asarray(self.n)
        if n.ndim == 0 and n == 0:
            return state, u
        buf, k = state["buf"].copy(), state["k"]  # explicit state: never write into the input
        size = buf.shape[1]
        buf[:, k % size] = u
        if n.ndim == 0:
            y = buf[:, (k - int(n)) % size].copy()
        else:
            y = buf[np.arange(buf.shape[0]), (k - n) % size].copy()
        return {"buf": buf, "k": k + 1}, y


@dataclass(frozen=True)
class DiscreteLTI:
    """A continuous SISO/MIMO filter discretised exactly (ZOH) at the tick period ``ts``.

    Used for the reference prefilter ``2 pi/(s + 2 pi)`` (Eq. (12.65)) and other linear blocks.
    ``x_{k+1} = Phi x_k + Gamma u_k``, ``y_k = C x_k + D u_k``.
    """

    sys: object
    ts: float

    def __post_init__(self):
        if not (isinstance(self.ts, int | float) and math.isfinite(self.ts) and self.ts > 0):
            raise ParameterError(describe("ts", "a finite number > 0 (s)", self.ts))
        A, B, C, D = as_ss(self.sys, "sys")
        Phi, Gam = zoh_discretize(A, B, self.ts)
        object.__setattr__(self, "_mats", (Phi, Gam, C, D))

    @property
    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(Phi, Gam, C, D)``: the exact ZOH at ``ts`` and the output map (what every path that
        steps this block reads)."""
        return self._mats

    def init(self, n_runs: int, u0: np.ndarray | None = None) -> np.ndarray:
        """State ``(n_runs, n)``; with ``u0`` the filter starts in steady state for ``u0``."""
        Phi, Gam, _, _ = self._mats
        n = Phi.shape[0]
        if u0 is None or n == 0:
            return np.zeros((n_runs, n))
        xs = np.linalg.solve(np.eye(n) - Phi, Gam @ np.atleast_1d(u0))
        return np.broadcast_to(xs, (n_runs, n)).copy()

    def step(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Phi, Gam, C, D = self._mats
        y = x @ C.T + u @ D.T
        return x @ Phi.T + u @ Gam.T, y
