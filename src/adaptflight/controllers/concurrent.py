"""Concurrent-learning MRAC (thesis Sec. 6.2.10, Eq. (6.53)-(6.59), signs of the spec's E23).

Chowdhary-style form (spec Sec. 6.11 [A], ``Lambda = I``)::

    x' = A_n x + B (u + W^T phi(x)),   u = K_r r - W_hat^T phi(x),   e = x_n - x
    Delta_j = B^+ (x'_j - A_n x_j - B u_j)                     recorded points (6.56)
    e~_j    = W_hat^T phi(x_j) - Delta_j
    W_hat'  = -Gamma phi e^T P B - F_perp Gamma sum_j phi(x_j) e~_j^T            (6.57)-(6.59)
    F_perp  = I - Gamma phi phi^T Gamma / (phi^T Gamma^T Gamma phi)   (I when phi = 0)

The printed ``+`` on the history term is gradient ascent (E23). ``x'_j`` comes from a centred
difference of the measured state ([A]: the thesis suggests an optimal smoother off-line). The
history stack adds a point when it differs enough from the last one; a full stack keeps the set
that maximises its minimum singular value (Sec. 6.2.10, refs [8, 9, 11, 12]).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.mrac import DirectMRAC, _identity
from adaptflight.errors import ParameterError, describe
from adaptflight.laws import AdaptiveLaw
from adaptflight.laws._validate import positive

__all__ = ["ConcurrentLearningMRAC", "min_singular_value"]


def min_singular_value(X: np.ndarray) -> np.ndarray:
    """Smallest singular value of each stack ``X`` ``(..., p, N)`` (the rank condition that
    matters is rank = N, the regressor dimension, spec Sec. 6.11)."""
    return np.linalg.svd(X, compute_uv=False)[..., -1]


@dataclass(frozen=True)
class _HistoryTerm:
    def term(self, theta, psi, ePB, ctx):
        return ctx["history"], False


@dataclass(frozen=True, kw_only=True)
class ConcurrentLearningMRAC:
    """Parameters
    ----------
    A_n, B, K_r : array_like
        Reference model and input (SISO input, ``Lambda = I``).
    gamma : float
        Adaptation gain (scalar).
    psi : callable
        Regressor ``phi(x)``.
    stack_size : int
        ``p``, the number of recorded points (> N for the rank condition).
    threshold : float
        Relative novelty ``|phi - phi_last|^2 / |phi|^2`` needed to record a point.
    ts : float
        Controller period, s.
    """

    A_n: object
    B: object
    K_r: object
    gamma: float
    psi: Callable = _identity
    stack_size: int = 10
    threshold: float = 0.05
    Q: object = None
    theta0: object = None
    ts: float = 0.01

    def __post_init__(self):
        positive("gamma", self.gamma)
        positive("threshold", self.threshold)
        if not (isinstance(self.stack_size, int) and self.stack_size >= 1):
            raise ParameterError(describe("stack_size", "an integer >= 1", self.stack_size))
        direct = DirectMRAC(
            A_n=self.A_n,
            B=self.B,
            K_r=self.K_r,
            Q=self.Q,
            psi=self.psi,
            theta_law=AdaptiveLaw(gamma=self.gamma, modifications=(_HistoryTerm(),)),
            theta0=self.theta0,
            kr0=np.atleast_2d(self.K_r).T,
            ts=self.ts,
        )
        B = direct._m[1]
        if B.shape[1] != 1:
            raise ParameterError(describe("B", "a single column (SISO input)", B.shape))
        object.__setattr__(self, "_parts", (direct, np.linalg.pinv(B)))

    n_outputs = 1

    def init(self, n_runs: int) -> dict:
        direct, _ = self._parts
        n = direct._m[0].shape[0]
        N = self.psi(np.zeros((1, n))).shape[1]
        p = self.stack_size
        return {
            "direct": direct.init(n_runs),
            "X": np.zeros((n_runs, p, N)),
            "D": np.zeros((n_runs, p, 1)),
            "count": np.zeros((n_runs, 1)),
            "x_prev": np.zeros((n_runs, 2, n)),
            "u_prev": np.zeros((n_runs, 1)),
            "k": np.zeros((n_runs, 1)),
        }

    def _record(self, state, x):
        """Candidate point at the previous tick with a centred derivative estimate."""
        direct, Bp = self._parts
        A, B = direct._m[0], direct._m[1]
        x1, x2 = state["x_prev"][:, 1], state["x_prev"][:, 0]  # x_{k-1}, x_{k-2}
        xdot = (x - x2) / (2 * self.ts)
        delta = (xdot - x1 @ A.T - state["u_prev"] @ B.T) @ Bp.T
        return self.psi(x1), delta

    def _update_stack(self, state, phi, delta):
        X, D, count = state["X"], state["D"], state["count"][:, 0].astype(int)
        p = X.shape[1]
        n_runs = X.shape[0]
        last = X[np.arange(n_runs), np.maximum(count - 1, 0)]
        novel = (
            np.sum((phi - last) ** 2, axis=1)
            >= self.threshold * np.maximum(np.sum(phi * phi, axis=1), 1e-12)
        ) | (count == 0)
        novel &= state["k"][:, 0] >= 2  # needs two past samples for the derivative
        X, D = X.copy(), D.copy()
        room = novel & (count < p)
        idx = np.flatnonzero(room)
        X[idx, count[idx]] = phi[idx]
        D[idx, count[idx]] = delta[idx]
        full = np.flatnonzero(novel & (count >= p))
        if full.size:
            # try the new point in every slot; keep the best minimum singular value
            cand = np.repeat(X[full][:, None], p, axis=1)
            ar = np.arange(p)
            cand[:, ar, ar] = phi[full][:, None, :]
            sv = min_singular_value(cand)  # (n_full, p)
            best = np.argmax(sv, axis=1)
            better = sv[np.arange(full.size), best] > min_singular_value(X[full])
            rows = full[better]
            X[rows, best[better]] = phi[rows]
            D[rows, best[better]] = delta[rows]
        count = np.minimum(count + room, p)
        return X, D, count[:, None].astype(float)

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        direct, _ = self._parts
        x = y
        phi_c, delta_c = self._record(state, x)
        X, D, count = self._update_stack(state, phi_c, delta_c)
        W = state["direct"]["theta"]["theta"]  # (n_runs, N, 1)
        mask = (np.arange(X.shape[1])[None, :] < count)[:, :, None]
        err = (np.einsum("rpn,rnm->rpm", X, W) - D) * mask  # e~_j
        hist = np.einsum("rpn,rpm->rnm", X, err) * self.gamma  # Gamma sum_j phi_j e~_j^T
        phi = self.psi(x)
        nrm = np.sum(phi * phi, axis=1)[:, None, None]
        proj = np.where(nrm > 0, phi[:, :, None] * phi[:, None, :] / np.where(nrm > 0, nrm, 1), 0)
        Fperp = np.eye(phi.shape[1])[None] - proj  # scalar Gamma: I - phi phi^T/|phi|^2
        d_new, u, extras = direct._step(
            state["direct"], t, r, y, {"history": -np.einsum("rij,rjm->rim", Fperp, hist)}
        )
        new = {
            "direct": d_new,
            "X": X,
            "D": D,
            "count": count,
            "x_prev": np.stack([state["x_prev"][:, 1], x], axis=1),
            "u_prev": u,
            "k": state["k"] + 1,
        }
        return (
            new,
            u,
            {**extras, "stack_size": count, "stack_min_sv": min_singular_value(X)[:, None]},
        )
