"""Input time delays (thesis Sec. 6.5): finite spectrum assignment and the adaptive Posicast
controller, for the scalar plant ``x' = a x + b u(t - T)`` with ``T`` a whole number of periods.

Finite spectrum assignment (Eq. (6.88)-(6.96)) in sampled form: with the input held over each
period, the state ``T = n t_s`` ahead is known exactly from the last ``n`` controls::

    x_{k+n} = Phi^n x_k + sum_{j=0}^{n-1} Phi^{n-1-j} Gamma u_{k+j-n}      (the sampled (6.93))
    u_k     = -K_x x_{k+n} + K_r r_k                                         (6.94)

(the predicted loop is ``(a - b K_x)``: the printed condition ``a - K_x < 0`` misses ``b``, E25).
The adaptive Posicast controller (6.97)-(6.99) estimates ``lambda_1``, ``lambda_2(eta)`` on
``M`` nodes of ``[-T, 0]`` and ``K_r`` (sign of the ``K_r`` law as in (4.31), E26), against the
delayed reference model ``x_n' = a_m x_n + b_m r(t - T)`` [A].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.laws.validation import positive

__all__ = ["AdaptivePosicast", "FiniteSpectrumAssignment"]


def _check_delay(n):
    if not (isinstance(n, int) and n >= 1):
        raise ParameterError(describe("delay_samples", "an integer >= 1", n))


@dataclass(frozen=True, kw_only=True)
class FiniteSpectrumAssignment:
    """Known-model predictor feedback for ``x' = a x + b u(t - n t_s)``."""

    a: float
    b: float
    K_x: float
    K_r: float
    delay_samples: int
    ts: float = 0.01

    def __post_init__(self):
        _check_delay(self.delay_samples)
        positive("ts", self.ts)
        if not self.a - self.b * self.K_x < 0:
            raise ParameterError(
                describe(
                    "a - b K_x", "< 0 (stable predicted loop, E25)", self.a - self.b * self.K_x
                )
            )
        Phi = math.exp(self.a * self.ts)
        Gam = self.b * self.ts if self.a == 0 else self.b * (Phi - 1) / self.a
        n = self.delay_samples
        weights = np.array([Phi ** (n - 1 - j) * Gam for j in range(n)])  # on u_{k-n..k-1}
        object.__setattr__(self, "_p", (Phi**n, weights))

    n_outputs = 1

    def init(self, n_runs: int) -> dict:
        return {"u_hist": np.zeros((n_runs, self.delay_samples))}  # u_{k-n}, ..., u_{k-1}

    def predict(self, state: dict, x: np.ndarray) -> np.ndarray:
        """``x(t + T)`` from ``x(t)`` ``(n_runs, 1)`` and the stored controls."""
        phin, w = self._p
        return phin * x + (state["u_hist"] @ w)[:, None]

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        xp = self.predict(state, y)
        u = -self.K_x * xp + self.K_r * r
        hist = np.concatenate([state["u_hist"][:, 1:], u], axis=1)
        return {"u_hist": hist}, u, {"x_pred": xp}


@dataclass(frozen=True, kw_only=True)
class AdaptivePosicast:
    """Adaptive Posicast controller (Eq. (6.95), (6.97)-(6.99)), ``e = x_n - x``::

        u = -lambda_1 x - sum_i w_i lambda_2(eta_i) u(t + eta_i) + K_r r
        lambda_1'   = -G1 e P b x(t - T)
        lambda_2_i' = -G2 e P b u(t - T + eta_i)
        K_r'        = +G3 e P b r(t - T)

    Parameters
    ----------
    a_m, b_m : float
        Reference model (``a_m < 0``); ``P = 1/(2 |a_m|)`` (``Q = 1``).
    b_sign : float
        Known sign of ``b`` (the laws use ``P b`` with ``b`` replaced by its sign, as usual).
    gammas : (float, float, float)
    delay_samples : int
        ``T = n t_s``; the ``eta`` nodes are the ``n`` past samples (trapezoid weights).
    """

    a_m: float
    b_m: float
    b_sign: float
    gammas: tuple[float, float, float]
    delay_samples: int
    ts: float = 0.01

    def __post_init__(self):
        _check_delay(self.delay_samples)
        if not self.a_m < 0:
            raise ParameterError(describe("a_m", "< 0 (Hurwitz reference model)", self.a_m))
        for g in self.gammas:
            positive("gammas", g)
        if self.b_sign not in (-1, 1, -1.0, 1.0):
            raise ParameterError(describe("b_sign", "+1 or -1", self.b_sign))

    n_outputs = 1

    def init(self, n_runs: int) -> dict:
        n = self.delay_samples
        z = np.zeros((n_runs, 1))
        return {
            "l1": z.copy(),
            "l2": np.zeros((n_runs, n + 1)),
            "kr": z.copy(),
            "x_n": z.copy(),
            "u_hist": np.zeros((n_runs, n)),
            "x_hist": np.zeros((n_runs, n)),
            "r_hist": np.zeros((n_runs, n)),
        }

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        n, ts = self.delay_samples, self.ts
        x = y
        g1, g2, g3 = self.gammas
        w = np.full(n + 1, ts)
        w[0] = w[-1] = ts / 2  # trapezoid over eta in [-T, 0]
        uh = state["u_hist"]  # u(t - T), ..., u(t - ts)
        e = state["x_n"] - x
        ePb = e * self.b_sign / (2 * abs(self.a_m))
        # the integral over [-T, 0) uses the stored controls; the eta = 0 node is u itself,
        # so solve the scalar implicit equation for u
        past = np.sum(w[:-1] * state["l2"][:, :-1] * uh, axis=1, keepdims=True)
        lam0 = w[-1] * state["l2"][:, -1:]
        u = (-state["l1"] * x - past + state["kr"] * r) / (1 + lam0)
        x_d = state["x_hist"][:, :1]  # x(t - T)
        r_d = state["r_hist"][:, :1]
        # u(t - T + eta_i) for eta_i = -T, ..., 0 (6.98): stored controls, oldest first;
        # the one before the stored window counts as 0 (the loop starts at rest)
        u_lag = np.concatenate([np.zeros_like(u), uh], axis=1)[:, : n + 1]
        new = {
            "l1": state["l1"] - ts * g1 * ePb * x_d,
            "l2": state["l2"] - ts * g2 * ePb * u_lag,
            "kr": state["kr"] + ts * g3 * ePb * r_d,
            "x_n": math.exp(self.a_m * ts) * state["x_n"]
            + (math.exp(self.a_m * ts) - 1) / self.a_m * self.b_m * r_d,
            "u_hist": np.concatenate([uh[:, 1:], u], axis=1),
            "x_hist": np.concatenate([state["x_hist"][:, 1:], x], axis=1),
            "r_hist": np.concatenate([state["r_hist"][:, 1:], r], axis=1),
        }
        return new, u, {"e": e, "x_ref": state["x_n"], "lambda_1": state["l1"], "k_r": state["kr"]}
