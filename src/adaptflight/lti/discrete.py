"""Discrete-time building blocks: exact ZOH discretisation, discrete LTI filters, delay lines.

Each block is an immutable configuration with ``init(n_runs) -> state`` and
``step(state, u) -> (state, y)``; states are plain arrays with the batch axis first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight._lazy import scipy_linalg as sla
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
    E = sla.expm(M * T)
    return E[..., :n, :n], E[..., :n, n:]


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
