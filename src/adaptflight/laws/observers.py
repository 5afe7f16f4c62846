"""Observers, derivative estimators and signal norms (thesis App. 16 library; Sec. 17.1).

* :class:`LuenbergerObserver`: ``x_hat' = A x_hat + B u + L (y - C x_hat)``, discretised exactly
  (ZOH) at the controller period, or given directly in discrete time.
* :class:`DerivativeEstimator`: the Luenberger observer of an ``order``-th integrator chain driven
  by the measured signal; its states estimate the signal and its derivatives (the history stack
  of concurrent learning needs ``x'``, Sec. 6.2.10).
* :func:`signal_norm`: ``L_p`` norms of sampled signals (Def. 17.1.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import positive
from adaptflight.lti import spectral_abscissa
from adaptflight.lti.discrete import zoh_discretize

__all__ = ["DerivativeEstimator", "LuenbergerObserver", "signal_norm"]


@dataclass(frozen=True, kw_only=True)
class LuenbergerObserver:
    """Parameters
    ----------
    A, B, C : array_like
        Model ``(n, n)``, ``(n, m)``, ``(p, n)``.
    L : array_like
        Gain ``(n, p)``: ``A - L C`` Hurwitz (continuous) or Schur (``discrete=True``).
    ts : float
        Period, s.
    discrete : bool
        ``A, B`` already discrete (``x+ = A x + B u + L (y - C x)``).
    """

    A: object
    B: object
    C: object
    L: object
    ts: float = 0.01
    discrete: bool = False

    def __post_init__(self):
        A = np.atleast_2d(np.asarray(self.A, float))
        n = A.shape[0]
        B = np.asarray(self.B, float).reshape(n, -1)
        C = np.atleast_2d(np.asarray(self.C, float))
        L = np.asarray(self.L, float).reshape(n, C.shape[0])
        if C.shape[1] != n:
            raise DimensionError(describe("C", f"with {n} columns", C.shape))
        Ae = A - L @ C
        if self.discrete:
            if np.max(np.abs(np.linalg.eigvals(Ae))) >= 1:
                raise ParameterError(describe("A - L C", "Schur (discrete observer)", Ae.tolist()))
            Phi, Gam = Ae, np.hstack([B, L])
        else:
            if not spectral_abscissa(Ae) < 0:
                raise ParameterError(describe("A - L C", "Hurwitz", Ae.tolist()))
            positive("ts", self.ts)
            Phi, Gam = zoh_discretize(Ae, np.hstack([B, L]), self.ts)
        object.__setattr__(self, "_m", (Phi, Gam, C))

    def init(self, n_runs: int, x0=None) -> np.ndarray:
        n = self._m[0].shape[0]
        return (
            np.zeros((n_runs, n))
            if x0 is None
            else np.broadcast_to(np.asarray(x0, float), (n_runs, n)).copy()
        )

    def step(self, x_hat: np.ndarray, u: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Next estimate from ``u (n_runs, m)`` and ``y (n_runs, p)`` held over the period."""
        Phi, Gam, _ = self._m
        return x_hat @ Phi.T + np.concatenate([u, y], axis=1) @ Gam.T

    def output(self, x_hat: np.ndarray) -> np.ndarray:
        return x_hat @ self._m[2].T


@dataclass(frozen=True, kw_only=True)
class DerivativeEstimator:
    """Estimates of a signal and its first ``order`` derivatives, all observer poles at
    ``-bandwidth`` (binomial gains). Exact for polynomials of degree < order + 1 in steady state
    (the chain is a type-(order + 1) tracker)."""

    order: int = 1
    bandwidth: float = 50.0
    ts: float = 0.01

    def __post_init__(self):
        if not (isinstance(self.order, int) and 1 <= self.order <= 4):
            raise ParameterError(describe("order", "an integer in [1, 4]", self.order))
        positive("bandwidth", self.bandwidth)
        n = self.order + 1
        A = np.diag(np.ones(n - 1), 1)
        C = np.zeros((1, n))
        C[0, 0] = 1.0
        L = np.array([math.comb(n, k + 1) * self.bandwidth ** (k + 1) for k in range(n)])
        object.__setattr__(
            self, "_obs", LuenbergerObserver(A=A, B=np.zeros((n, 1)), C=C, L=L[:, None], ts=self.ts)
        )

    def init(self, n_runs: int) -> np.ndarray:
        return self._obs.init(n_runs)

    def step(self, state: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``y`` ``(n_runs, 1)``; the state is ``[y_hat, y_hat', ...]``."""
        return self._obs.step(state, np.zeros((y.shape[0], 1)), y)


def signal_norm(x, dt: float, p: float = 2) -> np.ndarray:
    """``||x||_Lp = (int |x(t)|^p dt)^(1/p)`` (2-norm of the vector at each time), or the
    ``L_inf`` norm ``max_i sup_t |x_i|`` for ``p = inf`` (Def. 17.1.1). ``x``: ``(..., n_t, n)``."""
    a = np.asarray(x, float)
    if a.ndim < 2:
        raise DimensionError(describe("x", "of shape (..., n_t, n)", a.shape))
    if p == math.inf:
        return np.abs(a).max(axis=(-2, -1))
    if not p >= 1:
        raise ParameterError(describe("p", ">= 1 or inf", p))
    mag = np.linalg.norm(a, axis=-1) ** p
    return (dt * (mag.sum(-1) - 0.5 * (mag[..., 0] + mag[..., -1]))) ** (1 / p)
