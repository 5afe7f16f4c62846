"""L1 adaptive controller with uncertain input gain (thesis Sec. 7.2, Eq. (7.2)-(7.25)).

Plant ``x' = A_n x + B (omega u + theta^T x + sigma)``, full state measured, SISO input::

    x_hat' = A_n x_hat + B (omega_hat u + theta_hat^T x + sigma_hat) + L e,   e = x_hat - x   (7.3)
    omega_hat' = G1 Proj(omega_hat, -e^T P B u)                                              (7.7)
    theta_hat' = G2 Proj(theta_hat, -e^T P B x)                                              (7.8)
    sigma_hat' = G3 Proj(sigma_hat, -e^T P B)                                                (7.9)
    u(s) = -K D(s) eta_hat(s)                                                           (7.20)
    eta_hat = -K_g r + theta_hat^T x + omega_hat u + sigma_hat                          (7.21)

``P`` solves the Lyapunov equation of ``A_e = A_n + L`` (spec Sec. 0.3). ``D(s)`` is strictly proper
(default ``1/s``, so ``C(s) = omega K/(s + omega K)``), discretised exactly; the predictor is
discretised exactly with its inputs held, the laws take forward-Euler steps with projection
containment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight._lazy import control
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws import AdaptiveLaw, BallProjection, IntervalProjection
from adaptflight.laws.memory import memory_signals
from adaptflight.laws.validation import positive
from adaptflight.lti import as_ss, lyapunov, spectral_abscissa
from adaptflight.lti.discrete import DiscreteLTI, zoh_discretize

__all__ = ["L1InputGain"]


@dataclass(frozen=True, kw_only=True)
class L1InputGain:
    """L1 state-feedback controller of Sec. 7.2.

    Parameters
    ----------
    A_n, B, C : array_like
        Desired closed loop ``(n, n)`` (Hurwitz), input ``(n, 1)``, regulated output ``(1, n)``
        (used for the unit-DC-gain prefilter ``K_g = -1/(C A_n^-1 B)``).
    gamma : float or (float, float, float)
        Adaptation gains ``Gamma_1, Gamma_2, Gamma_3`` of omega, theta, sigma.
    K : float
        Filter gain (> 0).
    omega_bounds : (float, float)
        Projection interval ``Omega = [omega_l, omega_u]``, ``0 < omega_l``.
    theta_radius : float
        Radius of the ball ``Theta`` (centre ``theta_center``).
    sigma_bound : float
        ``Delta``: ``|sigma_hat| <= Delta``.
    D : control.TransferFunction, optional
        Strictly proper ``D(s)`` with a pole at 0 (default ``1/s``).
    L : array_like, optional
        Predictor error feedback ``(n, n)`` (default 0); ``A_n + L`` must be Hurwitz.
    Q : array_like, optional
        Lyapunov weight (default identity).
    eps : float
        Projection band (0, 1].
    omega0, theta0, sigma0 : initial estimates (default centre of Omega, 0, 0).
    ts : float
        Controller period, s.
    memory : QModification or ConcurrentLearning, optional
        Memory term of both laws, each fed the plant's data with the other law's estimates held
        ([A], a block Gauss-Seidel fit of ``x' = A_n x + B (omega u + theta^T x + sigma)``):
        ``g = A_n x``, held ``h = B (omega_hat u + sigma_hat)`` for ``theta_hat`` (regressor
        ``x``), ``g = A_n x + B theta_hat^T x`` for ``(omega_hat, sigma_hat)`` (regressor
        ``[u, 1]``); ``z = x``.
    theta_gain : CovarianceGain or KalmanGain, optional
        Time-varying gain of the ``theta_hat`` law (its ``Gamma_2`` is then ``Gamma(0)``).
    """

    A_n: object
    B: object
    C: object
    gamma: object
    K: float
    omega_bounds: tuple[float, float]
    theta_radius: float
    sigma_bound: float
    D: object = None
    L: object = None
    Q: object = None
    eps: float = 0.1
    theta_center: object = 0.0
    omega0: float | None = None
    theta0: object = None
    sigma0: float = 0.0
    ts: float = 0.001
    memory: object = None
    theta_gain: object = None

    def __post_init__(self):
        A = np.atleast_2d(np.asarray(self.A_n, float))
        n = A.shape[0]
        if A.shape != (n, n) or not spectral_abscissa(A) < 0:
            raise ParameterError(describe("A_n", "a square Hurwitz matrix", A.tolist()))
        B = np.asarray(self.B, float).reshape(n, -1)
        if B.shape[1] != 1:
            raise DimensionError(describe("B", f"of shape ({n}, 1) (SISO input)", B.shape))
        Cy = np.asarray(self.C, float).reshape(1, n)
        Lm = np.zeros((n, n)) if self.L is None else np.atleast_2d(np.asarray(self.L, float))
        Ae = A + Lm
        if not spectral_abscissa(Ae) < 0:
            raise ParameterError(describe("A_n + L", "Hurwitz", Ae.tolist()))
        Q = np.eye(n) if self.Q is None else self.Q
        P = lyapunov(Ae, Q)
        positive("K", self.K)
        positive("ts", self.ts)
        lo, hi = self.omega_bounds
        if not (0 < lo < hi):
            raise ParameterError(
                describe("omega_bounds", "0 < omega_l < omega_u", self.omega_bounds)
            )
        positive("theta_radius", self.theta_radius)
        positive("sigma_bound", self.sigma_bound)
        g = np.broadcast_to(np.asarray(self.gamma, float), (3,))
        D = control.tf([1.0], [1.0, 0.0]) if self.D is None else self.D
        Ad, Bd, Cd, Dd = as_ss(D, "D")
        if np.any(Dd != 0):
            raise ParameterError(describe("D", "strictly proper", D))
        Phi, Gam = zoh_discretize(Ae, np.eye(n), self.ts)
        kg = -1.0 / float((Cy @ np.linalg.solve(A, B)).item())
        # omega_hat and sigma_hat form one element-wise law on the regressor [u; 1] with the
        # diagonal gain diag(G1, G3) and the box Omega x [-Delta, Delta]: the same equations as
        # two scalar laws (7.7), (7.9); theta_hat keeps its ball (7.8)
        laws = (
            AdaptiveLaw(
                gamma=np.array([g[0], g[2]]),
                projection=IntervalProjection(
                    low=[lo, -self.sigma_bound], high=[hi, self.sigma_bound], eps=self.eps
                ),
                memory=self.memory,
            ),
            AdaptiveLaw(
                gamma=float(g[1]),
                projection=BallProjection(
                    radius=self.theta_radius, center=self.theta_center, eps=self.eps
                ),
                memory=self.memory,
                gain=self.theta_gain,
            ),
        )
        filt = DiscreteLTI((Ad, Bd, Cd, Dd), self.ts)
        object.__setattr__(
            self,
            "_m",
            dict(
                A=A,
                B=B,
                P=P,
                L=Lm,
                Phi=Phi,
                Gam=Gam,
                kg=kg,
                laws=laws,
                filt=filt,
                PB=P @ B,
                Bp=np.linalg.pinv(B),
                Cd=Cd,
                BGamT=B.T @ Gam.T,
                LGamT=Lm.T @ Gam.T,
                has_L=bool(np.any(Lm)),
                filt_mats=(filt.matrices[0].T.copy(), filt.matrices[1].T.copy()),
            ),
        )

    n_outputs = 1

    @property
    def P(self) -> np.ndarray:
        return self._m["P"]

    @property
    def K_g(self) -> float:
        """Unit-DC-gain prefilter ``-1/(C A_n^-1 B)``."""
        return self._m["kg"]

    def init(self, n_runs: int) -> dict:
        m = self._m
        n = m["A"].shape[0]
        lo, hi = self.omega_bounds
        w0 = 0.5 * (lo + hi) if self.omega0 is None else self.omega0
        th0 = np.zeros(n) if self.theta0 is None else self.theta0
        lws, lt = m["laws"]
        return {
            "x_hat": np.zeros((n_runs, n)),
            "omega_sigma": lws.init(n_runs, [w0, self.sigma0]),
            "theta": lt.init(n_runs, th0),
            "filter": m["filt"].init(n_runs),
        }

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        m = self._m
        x = y
        lws, lt = m["laws"]
        fstate = state["filter"]
        u = -self.K * (fstate @ m["Cd"].T)  # D strictly proper: u depends on the filter state only
        ws = state["omega_sigma"]["theta"]
        w, sg = ws[:, 0, :], ws[:, 1, :]
        th = state["theta"]["theta"][:, :, 0]
        v = (th * x).sum(axis=1, keepdims=True) + w * u + sg  # omega u + theta^T x + sigma
        eta = v - m["kg"] * r
        e = state["x_hat"] - x
        ePB = e @ m["PB"]
        Phi_f, Gam_f = m["filt_mats"]
        drive = v @ m["BGamT"]
        if m["has_L"]:
            drive = drive - x @ m["LGamT"]
        new = {
            "omega_sigma": lws.step(
                state["omega_sigma"],
                self.ts,
                np.concatenate((u, np.ones_like(u)), axis=1),
                ePB,
                e,
                self._ident(x, (th * x).sum(axis=1, keepdims=True), 0.0, (True, True)),
            ),
            "theta": lt.step(state["theta"], self.ts, x, ePB, e, self._ident(x, 0.0, w * u + sg)),
            "x_hat": state["x_hat"] @ m["Phi"].T + drive,
            "filter": fstate @ Phi_f + eta @ Gam_f,  # exact ZOH of D(s), eta held
        }
        return (
            new,
            u,
            {
                "x_hat": state["x_hat"],
                "e": e,
                "omega": w,
                "theta": th,
                "sigma": sg,
                "eta": eta,
                **memory_signals(lt, {**new["theta"], "theta": state["theta"]["theta"]}),
                **{
                    f"{k}_omega_sigma": v
                    for k, v in memory_signals(
                        lws, {**new["omega_sigma"], "theta": state["omega_sigma"]["theta"]}
                    ).items()
                },
            },
        )

    def _ident(self, x, smooth_input, held_input, psi_held=None):
        """A law's identification data, the other law's part of the input known (``None``
        without a memory term)."""
        m = self._m
        if self.memory is None:
            return None
        g = x @ m["A"].T + np.broadcast_to(smooth_input, (x.shape[0], 1)) @ m["B"].T
        h = np.broadcast_to(held_input, (x.shape[0], 1)) @ m["B"].T
        ident = {"z": x, "g": g, "h": h, "Bp": m["Bp"], "ts": self.ts, "psi_held": psi_held}
        return {"ident": ident}
