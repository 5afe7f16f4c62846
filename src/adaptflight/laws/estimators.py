"""Parameter estimators for algebraic error models (thesis Sec. 3.3.1-3.3.2).

Model ``y = theta^T phi`` (Eq. (3.6)-(3.8)); here ``e = y - y_hat`` (true minus estimate, the
opposite of Ch. 4). Batched: ``phi`` ``(n_runs, N)``, ``y`` ``(n_runs,)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import gain_matrix, positive

__all__ = ["GradientEstimator", "MITRule", "RecursiveLeastSquares", "batch_least_squares"]


def _check_gain(gamma) -> None:
    if np.ndim(gamma):
        gain_matrix("gamma", gamma)
    else:
        positive("gamma", gamma)


def _times_gain(gamma, g: np.ndarray) -> np.ndarray:
    """``Gamma g`` for rows ``g`` ``(n_runs, N)``; ``gamma`` a scalar, a diagonal or a matrix."""
    if not np.ndim(gamma):
        return gamma * g
    return g @ gain_matrix("gamma", gamma, g.shape[1]).T


def batch_least_squares(phi, y, *, weights=None) -> np.ndarray:
    """``theta = (sum phi phi^T)^{-1} sum phi y`` (Eq. (3.13) with the outer product: E3).

    Parameters
    ----------
    phi : array_like, shape (n_samples, N)
    y : array_like, shape (n_samples,) or (n_samples, p)
    weights : array_like (n_samples,), optional
        e.g. the forgetting weights ``e^{-beta (t - tau)}``.
    """
    P = np.asarray(phi, float)
    Y = np.asarray(y, float)
    if P.ndim != 2 or Y.shape[0] != P.shape[0]:
        raise DimensionError(
            describe("phi/y", "(n_samples, N) and (n_samples[, p])", (P.shape, Y.shape))
        )
    w = np.ones(P.shape[0]) if weights is None else np.asarray(weights, float)
    R = (P * w[:, None]).T @ P
    if np.linalg.matrix_rank(R) < P.shape[1]:
        raise ParameterError(
            describe(
                "phi",
                "exciting (sum phi phi^T of full rank)",
                f"rank {np.linalg.matrix_rank(R)} < {P.shape[1]}",
            )
        )
    return np.linalg.solve(R, (P * w[:, None]).T @ Y)


@dataclass(frozen=True, kw_only=True)
class GradientEstimator:
    """``theta' = Gamma phi e`` (Eq. (3.10)), forward Euler at ``ts``."""

    gamma: object
    ts: float = 0.01

    def __post_init__(self):
        _check_gain(self.gamma)
        positive("ts", self.ts)

    def init(self, n_runs: int, theta0) -> dict:
        t0 = np.broadcast_to(np.asarray(theta0, float), (n_runs, np.size(theta0)))
        return {"theta": t0.copy()}

    def step(self, state: dict, phi: np.ndarray, y: np.ndarray) -> dict:
        th = state["theta"]
        e = y - np.sum(th * phi, axis=1)
        return {"theta": th + self.ts * _times_gain(self.gamma, phi * e[:, None])}


@dataclass(frozen=True, kw_only=True)
class RecursiveLeastSquares:
    """Continuous RLS with forgetting, ``theta' = Pi phi e``, ``Pi' = beta Pi - Pi phi phi^T Pi``
    (the standard form the thesis lists as a modification of (3.11)-(3.13); spec Sec. 3.2 [A]).

    ``beta >= 0`` is the forgetting rate (thesis: weight ``e^{-(t - tau)}``, i.e. ``beta = 1``).
    Integrated exactly in information form per step: ``Pi^-1 += ts (phi phi^T - beta Pi^-1)``.
    """

    pi0: object
    beta: float = 0.0
    ts: float = 0.01

    def __post_init__(self):
        gain_matrix("pi0", self.pi0) if np.ndim(self.pi0) else positive("pi0", self.pi0)
        positive("beta", self.beta, allow_zero=True)
        positive("ts", self.ts)

    def init(self, n_runs: int, theta0) -> dict:
        t0 = np.broadcast_to(np.asarray(theta0, float), (n_runs, np.size(theta0))).copy()
        N = t0.shape[1]
        P0 = gain_matrix("pi0", self.pi0, N)
        return {"theta": t0, "pi": np.broadcast_to(P0, (n_runs, N, N)).copy()}

    def step(self, state: dict, phi: np.ndarray, y: np.ndarray) -> dict:
        th, Pi = state["theta"], state["pi"]
        e = y - np.sum(th * phi, axis=1)
        Pphi = np.einsum("rij,rj->ri", Pi, phi)
        th_new = th + self.ts * Pphi * e[:, None]
        info = np.linalg.inv(Pi)
        info = info + self.ts * (phi[:, :, None] * phi[:, None, :] - self.beta * info)
        Pi_new = np.linalg.inv(info)
        return {"theta": th_new, "pi": 0.5 * (Pi_new + np.swapaxes(Pi_new, 1, 2))}


@dataclass(frozen=True, kw_only=True)
class MITRule:
    """Sensitivity method (Eq. (3.2)-(3.3)): ``theta' = -Gamma e grad_theta e``.

    ``sensitivity(state, signals) -> (n_runs, N)`` supplies ``grad_theta e`` (the MIT rule uses the
    estimates inside it); there is no stability guarantee (Sec. 3.3.1).
    """

    gamma: object
    sensitivity: Callable
    ts: float = 0.01

    def __post_init__(self):
        _check_gain(self.gamma)
        if not callable(self.sensitivity):
            raise ParameterError(describe("sensitivity", "a callable", self.sensitivity))

    def init(self, n_runs: int, theta0) -> dict:
        return {
            "theta": np.broadcast_to(np.asarray(theta0, float), (n_runs, np.size(theta0))).copy()
        }

    def step(self, state: dict, e: np.ndarray, signals) -> dict:
        grad = np.asarray(self.sensitivity(state, signals))
        g = grad * e[:, None]
        return {"theta": state["theta"] - self.ts * _times_gain(self.gamma, g)}
