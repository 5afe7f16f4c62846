"""MRAC with the Q-modification (thesis Sec. 6.2.7, Eq. (6.34)-(6.45), signs of spec E19/E20).

With ``Lambda = I`` the feed-forward and the uncertainty stack into one parameter over
``Psi = [r; psi(x)]`` with ``u = -theta_hat^T Psi`` (ideal ``theta~ = [-K_r^T; theta]``), and::

    e' = A_n e + B (theta_hat - theta~)^T Psi                          (e = x_n - x)
    c(t) = -B^+ [ e(t) - e(t - T_w) - int_{t-T_w}^t (A_n e - B u) ] = theta~^T q,  q = int Psi
    theta_hat' = -Gamma ( Psi e^T P B + k q (theta_hat^T q - c)^T )    (6.43-6.45, sign fixed)

The printed k-term sign is gradient *ascent* on ``|theta^T q - c|^2`` (E20). This is the thesis's
own error-based form; the memory term is the library's :class:`~adaptflight.laws.QModification`
(any scheme's law takes it, with the state-based data ``z = x``), here fed ``z = -e``,
``g = -A_n e`` and the held ``h = B u``. SISO input.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.mrac import siso_reference_model
from adaptflight.laws import AdaptiveLaw, QModification
from adaptflight.laws.features import identity
from adaptflight.laws.memory import memory_signals
from adaptflight.laws.validation import positive

__all__ = ["QModificationMRAC"]


@dataclass(frozen=True, kw_only=True)
class QModificationMRAC:
    """Parameters
    ----------
    A_n, B, K_r : array_like
        Reference model ``x_n' = A_n x_n + B K_r r`` (SISO input, ``Lambda = I``).
    gamma : float
        Adaptation gain.
    k : float
        Weight of the memory term (``k = 0`` is plain direct MRAC on the stacked parameter).
    window_samples : int
        ``T_w`` in controller periods.
    psi, Q, theta0, ts : as in :class:`~adaptflight.controllers.DirectMRAC` (``theta0`` is the
        stacked ``[K_r-part; theta]`` of shape ``(1 + N, 1)``).
    """

    A_n: object
    B: object
    K_r: object
    gamma: float
    k: float
    window_samples: int
    psi: Callable = identity
    Q: object = None
    theta0: object = None
    ts: float = 0.01

    def __post_init__(self):
        m = siso_reference_model(self.A_n, self.B, self.K_r, self.Q, self.ts)
        positive("gamma", self.gamma)
        law = AdaptiveLaw(
            gamma=self.gamma, memory=QModification(k=self.k, window_samples=self.window_samples)
        )
        object.__setattr__(self, "_m", m)
        object.__setattr__(self, "_law", law)
        object.__setattr__(self, "_Bp", np.linalg.pinv(m[1]))

    n_outputs = 1

    @property
    def P(self) -> np.ndarray:
        return self._m[3]

    def init(self, n_runs: int) -> dict:
        n = self._m[0].shape[0]
        N = 1 + self.psi(np.zeros((1, n))).shape[1]
        th0 = np.zeros((N, 1)) if self.theta0 is None else np.asarray(self.theta0, float)
        return {"x_n": np.zeros((n_runs, n)), "theta": self._law.init(n_runs, th0.reshape(N, 1))}

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        A, B, Kr, P, Phi, Gam, _ = self._m
        x = y
        e = state["x_n"] - x
        ePB = e @ (P @ B)
        Psi = np.concatenate([r, self.psi(x)], axis=1)
        th = state["theta"]["theta"]
        u = -np.einsum("rn,rnm->rm", Psi, th)
        ident = {"z": -e, "g": -e @ A.T, "h": u @ B.T, "Bp": self._Bp, "ts": self.ts}
        law_new = self._law.step(state["theta"], self.ts, Psi, ePB, e, {"ident": ident})
        new = {"x_n": state["x_n"] @ Phi.T + (r @ Kr.T @ B.T) @ Gam.T, "theta": law_new}
        n_runs = x.shape[0]
        sig = memory_signals(self._law, {**law_new, "theta": th})
        return new, u, {"e": e, "x_ref": state["x_n"], "theta": th.reshape(n_runs, -1), **sig}
