"""Concurrent-learning MRAC (thesis Sec. 6.2.10, Eq. (6.53)-(6.59), signs of the spec's E23).

Chowdhary-style form (spec Sec. 6.11 [A], ``Lambda = I``)::

    x' = A_n x + B (u + W^T phi(x)),   u = K_r r - W_hat^T phi(x),   e = x_n - x
    Delta_j = B^+ (x'_j - A_n x_j - B u_j)                     recorded points (6.56)
    e~_j    = W_hat^T phi(x_j) - Delta_j
    W_hat'  = -Gamma phi e^T P B - F_perp Gamma sum_j phi(x_j) e~_j^T            (6.57)-(6.59)

This is :class:`~adaptflight.controllers.DirectMRAC` with the fixed ``K_r`` and the library's
:class:`~adaptflight.laws.ConcurrentLearning` memory term (which any scheme's law takes, with a
centred difference or a Kalman smoother for ``x'_j``); kept as the thesis's named scheme.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.mrac import DirectMRAC
from adaptflight.errors import ParameterError, describe
from adaptflight.laws import AdaptiveLaw, CentredDifference, ConcurrentLearning
from adaptflight.laws.features import identity
from adaptflight.laws.memory import min_singular_value
from adaptflight.laws.validation import positive

__all__ = ["ConcurrentLearningMRAC", "min_singular_value"]


@dataclass(frozen=True, kw_only=True)
class ConcurrentLearningMRAC:
    """Parameters
    ----------
    A_n, B, K_r : array_like
        Reference model and input (SISO input, ``Lambda = I``).
    gamma : float or array_like
        Adaptation gain (scalar or SPD matrix).
    psi : callable
        Regressor ``phi(x)``.
    stack_size : int
        ``p``, the number of recorded points (> N for the rank condition).
    threshold : float
        Relative novelty ``|phi - phi_last|^2 / |phi|^2`` needed to record a point.
    derivative : CentredDifference or KalmanSmoother
        Estimate of ``x'_j`` at the recorded points.
    gain : CovarianceGain, optional
        Time-varying ``Gamma(t)`` (``gamma`` is then ``Gamma(0)``).
    ts : float
        Controller period, s.
    """

    A_n: object
    B: object
    K_r: object
    gamma: object
    psi: Callable = identity
    stack_size: int = 10
    threshold: float = 0.05
    derivative: object = CentredDifference()
    gain: object = None
    Q: object = None
    theta0: object = None
    ts: float = 0.01

    def __post_init__(self):
        if not np.ndim(self.gamma):
            positive("gamma", self.gamma)
        memory = ConcurrentLearning(
            stack_size=self.stack_size, threshold=self.threshold, derivative=self.derivative
        )
        direct = DirectMRAC(
            A_n=self.A_n,
            B=self.B,
            K_r=self.K_r,
            Q=self.Q,
            psi=self.psi,
            theta_law=AdaptiveLaw(gamma=self.gamma, memory=memory, gain=self.gain),
            theta0=self.theta0,
            kr0=np.atleast_2d(self.K_r).T,
            ts=self.ts,
        )
        if direct._m[1].shape[1] != 1:
            raise ParameterError(describe("B", "a single column (SISO input)", direct._m[1].shape))
        object.__setattr__(self, "_direct", direct)

    n_outputs = 1

    def init(self, n_runs: int) -> dict:
        return self._direct.init(n_runs)

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        return self._direct.step(state, t, r, y)
