"""Adaptive backstepping with tuning functions (thesis Sec. 6.7; the standard design of
Krstic, Kanellakopoulos and Kokotovic, the thesis's reference for backstepping).

Second-order strict-feedback plant with an unknown parameter entering *before* the input
(unmatched: the case Sec. 6.7 says MRAC cannot handle)::

    x1' = x2 + theta^T phi(x1)
    x2' = b u                       (b known, nonzero)

Tracking of ``y_d`` (a second-order reference filter of ``r``: ``y_d'' = w^2 (r - y_d) - 2 zeta
w y_d'``) with ``z1 = x1 - y_d``, ``z2 = x2 - alpha1``::

    alpha1 = -c1 z1 - theta_hat^T phi + y_d'
    tau    = (phi - (d alpha1/d x1) phi) stacked as phi z1 - (d alpha1/d x1) phi z2
    theta_hat' = Gamma tau
    b u    = -z1 - c2 z2 + (d alpha1/d x1)(x2 + theta_hat^T phi) + (d alpha1/d theta_hat) Gamma tau
             + c1 y_d' + y_d''

so that ``V = z1^2/2 + z2^2/2 + theta~^T Gamma^-1 theta~ / 2`` has ``V' = -c1 z1^2 - c2 z2^2``:
``z`` and ``theta_hat`` are bounded and ``z -> 0`` (the Lyapunov argument; tested on the sampled
controller at a fine rate).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import gain_matrix
from adaptflight.validate import number

__all__ = ["AdaptiveBackstepping"]


@dataclass(frozen=True, kw_only=True)
class AdaptiveBackstepping:
    """Parameters
    ----------
    phi : callable
        ``phi(x1) -> (n_runs, N)`` for ``x1`` of shape ``(n_runs,)``: the known regressor.
    dphi : callable
        Its derivative ``d phi / d x1``, same shapes.
    c1, c2 : float
        Error-dynamics gains, 1/s (> 0).
    gamma : float, array_like (N,) or (N, N)
        Adaptation gain (SPD).
    b : float
        Known input gain (nonzero).
    omega, zeta : float
        Reference filter natural frequency (rad/s) and damping.
    theta0 : array_like (N,), optional
        Initial estimate (default 0).
    ts : float
        Controller period, s (the laws are integrated by forward Euler at ``ts``).
    """

    phi: Callable
    dphi: Callable
    c1: float = 2.0
    c2: float = 2.0
    gamma: object = 1.0
    b: float = 1.0
    omega: float = 2.0
    zeta: float = 1.0
    theta0: object = None
    ts: float = 0.001

    def __post_init__(self):
        for name in ("c1", "c2", "omega", "zeta", "ts"):
            number(name, getattr(self, name), lo=0.0, lo_open=True)
        if number("b", self.b) == 0.0:
            raise ParameterError(describe("b", "nonzero (the input gain)", self.b))
        for name in ("phi", "dphi"):
            if not callable(getattr(self, name)):
                raise ParameterError(describe(name, "a callable of x1 (n_runs,)", None))
        probe = np.atleast_2d(np.asarray(self.phi(np.zeros(1)), float))
        N = probe.shape[1]
        dprobe = np.atleast_2d(np.asarray(self.dphi(np.zeros(1)), float))
        if probe.shape != (1, N) or dprobe.shape != (1, N):
            shapes = (probe.shape, dprobe.shape)
            raise DimensionError(describe("phi, dphi", "(n_runs, N) arrays of one N", shapes))
        G = gain_matrix("gamma", self.gamma, N)
        th0 = np.zeros(N) if self.theta0 is None else np.asarray(self.theta0, float).ravel()
        if th0.shape != (N,):
            raise DimensionError(describe("theta0", f"of shape ({N},)", th0.shape))
        object.__setattr__(self, "_m", {"N": N, "G": G, "th0": th0})

    n_outputs = 1

    def init(self, n_runs: int) -> dict:
        m = self._m
        return {
            "theta": np.broadcast_to(m["th0"], (n_runs, m["N"])).copy(),
            "yd": np.zeros((n_runs, 2)),  # [y_d, y_d']
        }

    def lyapunov(self, x: np.ndarray, state: dict, theta_true) -> np.ndarray:
        """``V`` of the design at the measurement ``x`` ``(n_runs, 2)`` and ``state``."""
        z1, z2, _, _ = self._errors(x, state)
        tt = np.asarray(theta_true, float) - state["theta"]
        Gi = np.linalg.inv(self._m["G"])
        return 0.5 * z1**2 + 0.5 * z2**2 + 0.5 * np.einsum("ri,ij,rj->r", tt, Gi, tt)

    def _errors(self, x, state):
        x1 = x[:, 0]
        yd, yd1 = state["yd"][:, 0], state["yd"][:, 1]
        ph = np.asarray(self.phi(x1), float)
        z1 = x1 - yd
        alpha1 = -self.c1 * z1 - np.sum(state["theta"] * ph, axis=1) + yd1
        return z1, x[:, 1] - alpha1, ph, alpha1

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        """``y = [x1, x2]`` ``(n_runs, 2)``; returns ``(state, u (n_runs, 1), extras)``."""
        if y.shape[1] != 2:
            raise DimensionError(describe("y", "(n_runs, 2): [x1, x2]", y.shape))
        th = state["theta"]
        yd, yd1 = state["yd"][:, 0], state["yd"][:, 1]
        yd2 = self.omega**2 * (r[:, 0] - yd) - 2.0 * self.zeta * self.omega * yd1
        z1, z2, ph, _ = self._errors(y, state)
        dph = np.asarray(self.dphi(y[:, 0]), float)
        da_dx1 = -self.c1 - np.sum(th * dph, axis=1)  # d alpha1 / d x1
        tau = ph * (z1 - da_dx1 * z2)[:, None]  # the second tuning function
        gtau = tau @ self._m["G"].T
        v = (-z1 - self.c2 * z2 + da_dx1 * (y[:, 1] + np.sum(th * ph, axis=1))
             - np.sum(ph * gtau, axis=1) + self.c1 * yd1 + yd2)  # fmt: skip
        u = (v / self.b)[:, None]
        new = {
            "theta": th + self.ts * gtau,
            "yd": np.stack([yd + self.ts * yd1, yd1 + self.ts * yd2], axis=1),
        }
        return new, u, {"z1": z1[:, None], "z2": z2[:, None], "theta_hat": th.copy(),
                        "y_d": yd[:, None]}  # fmt: skip
