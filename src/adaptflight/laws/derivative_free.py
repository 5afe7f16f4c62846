"""Derivative-free MRAC law (thesis Sec. 6.2.8, Eq. (6.46)) and pseudo-control hedging (6.86)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import positive

__all__ = ["DerivativeFreeLaw", "pseudo_control_hedge"]


@dataclass(frozen=True, kw_only=True)
class DerivativeFreeLaw:
    """``theta(t) = alpha_1 theta(t - T) - alpha_2 psi(x(t)) e^T(t) P B`` (Eq. (6.46), sign E21).

    An algebraic delay law, not an ODE: ``T`` is ``delay_samples`` controller periods and the
    history on ``[-T, 0]`` is ``theta0``. ``alpha_1`` is a scalar or ``(N, N)`` matrix with
    ``|alpha_1|_2 < 1`` (the thesis: ``alpha_1^T alpha_1 < k I``, ``0 < k < 1``); ``alpha_2 > 0``.
    With ``alpha_1 = I`` and ``alpha_2 = Gamma T`` it would be the Euler step of the standard law,
    which is why the printed minus on ``alpha_1`` is a slip. Same interface as
    :class:`~adaptflight.laws.AdaptiveLaw` (``init``, ``step``), so schemes accept it.
    """

    alpha_1: object
    alpha_2: float
    delay_samples: int

    def __post_init__(self):
        a1 = np.atleast_2d(np.asarray(self.alpha_1, float))
        if np.linalg.norm(a1, 2) >= 1:
            raise ParameterError(
                describe("alpha_1", "of spectral norm < 1", float(np.linalg.norm(a1, 2)))
            )
        positive("alpha_2", self.alpha_2)
        if not (isinstance(self.delay_samples, int) and self.delay_samples >= 1):
            raise ParameterError(describe("delay_samples", "an integer >= 1", self.delay_samples))

    def init(self, n_runs: int, theta0) -> dict:
        t0 = np.asarray(theta0, float)
        t0 = t0[:, None] if t0.ndim == 1 else t0
        t0 = np.broadcast_to(t0, (n_runs, *t0.shape[-2:])).copy()
        hist = np.broadcast_to(t0[:, None], (n_runs, self.delay_samples, *t0.shape[1:])).copy()
        return {"theta": t0, "hist": hist, "k": 0}

    def step(
        self, state: dict, ts: float, psi: np.ndarray, ePB: np.ndarray, e=None, ctx=None
    ) -> dict:
        th = state["theta"]
        if psi.shape != th.shape[:2]:
            raise DimensionError(describe("psi", f"of shape {th.shape[:2]}", psi.shape))
        hist, k = state["hist"].copy(), state["k"]
        i = k % self.delay_samples
        delayed = hist[:, i]  # theta(t - T)
        a1 = np.asarray(self.alpha_1, float)
        lag = a1 * delayed if a1.ndim == 0 else np.einsum("ij,rjk->rik", a1, delayed)
        new = lag - self.alpha_2 * psi[:, :, None] * ePB[:, None, :]
        hist[:, i] = new
        return {"theta": new, "hist": hist, "k": k + 1}


def pseudo_control_hedge(f_hat: Callable, x, xdot, u, g_u) -> np.ndarray:
    """``Delta v = f_hat(x, x', u) - f_hat(x, x', g_hat(u))`` (Eq. (6.86)): the pseudo-control the
    actuator did not deliver; subtract it from the reference model (6.87)."""
    return np.asarray(f_hat(x, xdot, u)) - np.asarray(f_hat(x, xdot, g_u))
