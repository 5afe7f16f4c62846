"""MRAC with the Q-modification (thesis Sec. 6.2.7, Eq. (6.34)-(6.45), signs of spec E19/E20).

With ``Lambda = I`` the feed-forward and the uncertainty stack into one parameter over
``Psi = [r; psi(x)]`` with ``u = -theta_hat^T Psi`` (ideal ``theta~ = [-K_r^T; theta]``), and::

    e' = A_n e + B (theta_hat - theta~)^T Psi                          (e = x_n - x)
    c(t) = -B^+ [ e(t) - e(t - T_w) - int_{t-T_w}^t (A_n e - B u) ] = theta~^T q,  q = int Psi
    theta_hat' = -Gamma ( Psi e^T P B + k q (theta_hat^T q - c)^T )    (6.43-6.45, sign fixed)

The printed k-term sign is gradient *ascent* on ``|theta^T q - c|^2`` (E20). The window integrals
are kept over the last ``window_samples`` periods (trapezoid rule, ring buffers). SISO input.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.mrac import _identity, _siso_model
from adaptflight.errors import ParameterError, describe
from adaptflight.laws._validate import positive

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
    psi: Callable = _identity
    Q: object = None
    theta0: object = None
    ts: float = 0.01

    def __post_init__(self):
        m = _siso_model(self.A_n, self.B, self.K_r, self.Q, self.ts)
        positive("gamma", self.gamma)
        positive("k", self.k, allow_zero=True)
        if not (isinstance(self.window_samples, int) and self.window_samples >= 2):
            raise ParameterError(describe("window_samples", "an integer >= 2", self.window_samples))
        object.__setattr__(self, "_m", m)
        object.__setattr__(self, "_Bp", np.linalg.pinv(m[1]))

    n_outputs = 1

    @property
    def P(self) -> np.ndarray:
        return self._m[3]

    def init(self, n_runs: int) -> dict:
        n = self._m[0].shape[0]
        N = 1 + self.psi(np.zeros((1, n))).shape[1]
        th0 = np.zeros((N, 1)) if self.theta0 is None else np.asarray(self.theta0, float)
        W = self.window_samples
        return {
            "x_n": np.zeros((n_runs, n)),
            "theta": np.broadcast_to(th0.reshape(N, 1), (n_runs, N, 1)).copy(),
            "e_buf": np.zeros((n_runs, W + 1, n)),
            "g_buf": np.zeros((n_runs, W + 1, n)),
            "p_buf": np.zeros((n_runs, W + 1, N)),
            "k": 0,
        }

    def memory_term(self, state: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q (theta_hat^T q - c)^T`` ``(n_runs, N, 1)``, the residual ``theta_hat^T q - c`` and
        ``c`` ``(n_runs, 1)``, from the window buffers (zero until the window is full)."""
        W, ts = self.window_samples, self.ts
        kk = state["k"]
        if kk < W + 1:
            z = np.zeros((state["theta"].shape[0], 1))
            return np.zeros_like(state["theta"]), z, z
        i_new, i_old = (kk - 1) % (W + 1), kk % (W + 1)
        trap = np.full(W + 1, ts)
        trap[[i_new, i_old]] = ts / 2  # trapezoid over the W + 1 samples of the window
        q = np.einsum("k,rkn->rn", trap, state["p_buf"])
        g = np.einsum("k,rkn->rn", trap, state["g_buf"])
        de = state["e_buf"][:, i_new] - state["e_buf"][:, i_old]
        c = -(de - g) @ self._Bp.T  # (n_runs, 1)
        resid = np.einsum("rn,rnm->rm", q, state["theta"]) - c
        return q[:, :, None] * resid[:, None, :], resid, c

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        A, B, Kr, P, Phi, Gam, _ = self._m
        x = y
        e = state["x_n"] - x
        ePB = e @ (P @ B)
        Psi = np.concatenate([r, self.psi(x)], axis=1)
        th = state["theta"]
        u = -np.einsum("rn,rnm->rm", Psi, th)
        W = self.window_samples
        slot = state["k"] % (W + 1)
        bufs = {}
        for name, val in (("e_buf", e), ("g_buf", e @ A.T - u @ B.T), ("p_buf", Psi)):
            b = state[name].copy()
            b[:, slot] = val
            bufs[name] = b
        st_mem = {**state, **bufs, "k": state["k"] + 1}
        mem, resid, c = self.memory_term(st_mem)
        dth = -self.gamma * (Psi[:, :, None] * ePB[:, None, :] + self.k * mem)
        new = {
            "x_n": state["x_n"] @ Phi.T + (r @ Kr.T @ B.T) @ Gam.T,
            "theta": th + self.ts * dth,
            **bufs,
            "k": state["k"] + 1,
        }
        n_runs = x.shape[0]
        return (
            new,
            u,
            {
                "e": e,
                "x_ref": state["x_n"],
                "theta": th.reshape(n_runs, -1),
                "q_residual": resid,
                "c": c,
            },
        )
