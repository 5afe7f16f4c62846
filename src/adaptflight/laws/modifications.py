"""Robustness modifications of the adaptive law (thesis Sec. 6.2) and the dead zone.

Each modification adds a term to the law's "y" (the argument of the projection), in the error
conventions of the direct MRAC (``e = x_n - x``). ``term(theta, psi, ePB, ctx)`` returns
``(term, scaled)``: ``scaled=True`` means the term is multiplied by the gain ``Gamma`` like the base
gradient (sigma-, e-, optimal modification), ``False`` that it enters ``theta'`` directly (ALR).
Shapes: ``theta`` ``(n_runs, N, m)``, ``psi`` ``(n_runs, N)``, ``ePB`` ``(n_runs, m)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import positive
from adaptflight.lti.lyapunov import lyapunov

__all__ = [
    "AdaptiveLoopRecovery",
    "KModification",
    "DeadZone",
    "EModification",
    "OptimalModification",
    "SigmaModification",
]


@dataclass(frozen=True, kw_only=True)
class DeadZone:
    """Stop adapting for small errors (Eq. (6.3)-(6.5)).

    Parameters
    ----------
    e0 : float
        Radius of the dead zone; from Eq. (6.2), ``e0 = 2 lambda_max(P) d_max / lambda_min(Q)``
        (see :meth:`from_disturbance_bound`).
    delta : float, optional
        ``None`` for the hard zone (6.3); ``delta`` in (0, 1) for the Lipschitz ramp (6.4)
        ``mu = clip((|e| - delta e0)/((1 - delta) e0), 0, 1)``.
    """

    e0: float
    delta: float | None = None

    def __post_init__(self):
        positive("e0", self.e0)
        if self.delta is not None and not (0 < self.delta < 1):
            raise ParameterError(describe("delta", "None or in (0, 1)", self.delta))

    @classmethod
    def from_disturbance_bound(cls, P, Q, d_max: float, delta: float | None = None) -> DeadZone:
        """``e0`` of Eq. (6.2) from the Lyapunov pair and the disturbance bound ``d_max``."""
        positive("d_max", d_max)
        lp = np.linalg.eigvalsh(np.atleast_2d(P)).max()
        lq = np.linalg.eigvalsh(np.atleast_2d(Q)).min()
        return cls(e0=2 * lp * d_max / lq, delta=delta)

    def factor(self, e_norm: np.ndarray) -> np.ndarray:
        """``mu(|e|)`` in [0, 1], shape ``(n_runs,)``."""
        if self.delta is None:
            return (e_norm > self.e0).astype(float)
        return np.clip((e_norm - self.delta * self.e0) / ((1 - self.delta) * self.e0), 0.0, 1.0)


@dataclass(frozen=True, kw_only=True)
class SigmaModification:
    """Leakage ``theta' = -Gamma (psi e^T P B + sigma theta)`` (Eq. (6.6))."""

    sigma: float

    def __post_init__(self):
        positive("sigma", self.sigma)

    def term(self, theta, psi, ePB, ctx):
        return -self.sigma * theta, True


@dataclass(frozen=True, kw_only=True)
class EModification:
    """``theta' = -Gamma (psi e^T P B + sigma |e^T P B| theta)`` (Eq. (6.9))."""

    sigma: float

    def __post_init__(self):
        positive("sigma", self.sigma)

    def term(self, theta, psi, ePB, ctx):
        return -self.sigma * np.linalg.norm(ePB, axis=1)[:, None, None] * theta, True


@dataclass(frozen=True, kw_only=True)
class OptimalModification:
    """Nguyen's optimal control modification (Eq. (6.11))::

        theta' = -Gamma psi (e^T P - sigma psi^T theta B^T P A_n^{-1}) B

    i.e. the term ``+sigma psi psi^T theta (B^T P A_n^{-1} B)``, a damping proportional to the
    excitation (the symmetric part of ``B^T P A_n^{-1} B`` is negative definite).

    Parameters
    ----------
    sigma : float
        > 0 (Nguyen: (0, 1]); see :meth:`sigma_max` (Eq. (6.13)).
    A_n, B, Q : array_like
        Reference model, input matrix and Lyapunov weight (``P A_n + A_n^T P = -Q``).
    """

    sigma: float
    A_n: object
    B: object
    Q: object = None

    def __post_init__(self):
        positive("sigma", self.sigma)
        A = np.atleast_2d(np.asarray(self.A_n, float))
        B = np.asarray(self.B, float).reshape(A.shape[0], -1)
        Q = np.eye(A.shape[0]) if self.Q is None else np.atleast_2d(np.asarray(self.Q, float))
        P = lyapunov(A, Q)
        M = B.T @ P @ np.linalg.solve(A, B)
        object.__setattr__(self, "_M", M)
        object.__setattr__(self, "_mats", (A, B, Q, P))

    def term(self, theta, psi, ePB, ctx):
        pt = np.einsum("rn,rnm->rm", psi, theta)  # psi^T theta, (n_runs, m)
        return self.sigma * psi[:, :, None] * (pt @ self._M)[:, None, :], True

    def sigma_max(self, theta_bound: float) -> float:
        """Eq. (6.13): ``lambda_min(Q) lambda_min(B^T A_n^-T Q A_n^-1 B) /
        (|B^T P A_n^-1 B|^2 theta_0^2)`` (spectral norm), ``theta_0 = max |theta|``."""
        positive("theta_bound", theta_bound)
        A, B, Q, P = self._mats
        AiB = np.linalg.solve(A, B)
        num = np.linalg.eigvalsh(Q).min() * np.linalg.eigvalsh(AiB.T @ Q @ AiB).min()
        return float(num / (np.linalg.norm(self._M, 2) ** 2 * theta_bound**2))


@dataclass(frozen=True, kw_only=True)
class AdaptiveLoopRecovery:
    """``theta' = -Gamma psi e^T P B - k psi_x psi_x^T theta`` (Eq. (6.51)).

    Needs the regressor Jacobian ``psi_x = d psi/d x`` of shape ``(n_runs, N, n)`` in the context
    (``ctx["psi_x"]``); the term is not multiplied by ``Gamma``.
    """

    k: float

    def __post_init__(self):
        positive("k", self.k)

    def term(self, theta, psi, ePB, ctx):
        if ctx is None or "psi_x" not in ctx:
            raise DimensionError(describe("ctx['psi_x']", "given for adaptive loop recovery", None))
        J = ctx["psi_x"]
        return -self.k * np.einsum("rik,rjk,rjm->rim", J, J, theta), False


@dataclass(frozen=True, kw_only=True)
class KModification:
    """Stiffness term ``theta' = -Gamma psi e^T P B - sigma theta - k int_{t-T}^t theta``
    (Eq. (6.27)).

    ``sigma`` and ``k`` are not multiplied by ``Gamma`` (as printed). The window integral
    ``z = int_{t-T}^t theta`` is kept exactly for the piecewise-constant (sampled) estimate with a
    ring buffer of ``window_samples`` past values (``T = window_samples ts``); the history
    before ``t = 0`` is ``theta(0)`` ([A]: constant history, ``z(0) = T theta(0)``). The law keeps
    its state under ``"mods"``.
    """

    sigma: float
    k: float
    window_samples: int

    def __post_init__(self):
        positive("sigma", self.sigma, allow_zero=True)
        positive("k", self.k)
        if not (isinstance(self.window_samples, int) and self.window_samples >= 1):
            raise ParameterError(describe("window_samples", "an integer >= 1", self.window_samples))

    def init(self, theta: np.ndarray, ts: float | None = None) -> dict:
        buf = np.repeat(theta[:, None], self.window_samples, axis=1)
        return {"buf": buf, "i": 0, "z": None}

    def term_with(self, theta, mstate, ts):
        z = mstate["z"] if mstate["z"] is not None else self.window_samples * ts * theta
        return -self.sigma * theta - self.k * z

    def update(self, mstate, theta, ts):
        z = mstate["z"] if mstate["z"] is not None else self.window_samples * ts * theta
        buf = mstate["buf"].copy()
        i = mstate["i"] % self.window_samples
        oldest = buf[:, i].copy()
        buf[:, i] = theta
        return {"buf": buf, "i": mstate["i"] + 1, "z": z + ts * (theta - oldest)}
