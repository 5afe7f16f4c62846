"""Classical MRAC schemes (thesis Ch. 4): direct MRAC (Sec. 4.2) and indirect MRAC (Sec. 4.3).

Working plant (Eq. (4.18)): ``x' = A_n x + B Lambda (u + theta^T psi(x))``, the full state measured.
Controllers are discrete (period ``ts``): the reference model / predictor is discretised exactly
(ZOH) and the adaptive laws take forward-Euler steps through :class:`~adaptflight.laws.AdaptiveLaw`,
so every option of the library (projection, dead zone, modifications, adaptive gain) applies.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws import AdaptiveLaw, IntervalProjection
from adaptflight.laws.features import identity
from adaptflight.laws.hedging import as_hedge
from adaptflight.laws.memory import memory_signals
from adaptflight.laws.validation import gain_matrix, positive
from adaptflight.lti import lyapunov, spectral_abscissa
from adaptflight.lti.discrete import zoh_discretize
from adaptflight.validate import as_matrix

__all__ = [
    "CompositeMRAC",
    "DirectMRAC",
    "IndirectMRAC",
    "SplitIndirectMRAC",
    "reference_model",
    "siso_reference_model",
]


def reference_model(A_n, B, K_r, Q, ts, L=None):
    A = as_matrix("A_n", A_n)
    n = A.shape[0]
    if A.shape != (n, n):
        raise DimensionError(describe("A_n", "square", A.shape))
    if not spectral_abscissa(A) < 0:
        raise ParameterError(
            describe("A_n", "Hurwitz (the reference model must be stable)", A.tolist())
        )
    Bm = as_matrix("B", B, rows=n)
    Kr = as_matrix("K_r", K_r)
    if Kr.shape[0] != Bm.shape[1]:
        raise DimensionError(describe("K_r", f"with {Bm.shape[1]} rows (one per input)", Kr.shape))
    Qm = np.eye(n) if Q is None else gain_matrix("Q", as_matrix("Q", Q, rows=n, cols=n))
    Lm = np.zeros((n, n)) if L is None else as_matrix("L", L, rows=n, cols=n)
    Ae = A + Lm
    if not spectral_abscissa(Ae) < 0:
        raise ParameterError(describe("A_n + L", "Hurwitz", Ae.tolist()))
    P = lyapunov(Ae, Qm)
    positive("ts", ts)
    Phi, Gam = zoh_discretize(Ae, np.eye(n), ts)
    return A, Bm, Kr, P, Phi, Gam, Lm


def siso_reference_model(A_n, B, K_r, Q, ts, L=None):
    """:func:`reference_model` for schemes with a single input."""
    m = reference_model(A_n, B, K_r, Q, ts, L)
    if m[1].shape[1] != 1:
        raise DimensionError(describe("B", "a single column (SISO input)", m[1].shape))
    return m


@dataclass(frozen=True, kw_only=True)
class DirectMRAC:
    """Direct MRAC (Eq. (4.19)-(4.31)), ``e = x_n - x``.

    ::

        x_n' = A_n x_n + B K_r r                      reference model (4.19)
        u    = -theta^T psi(x) + K_r_hat^T r          (4.23, dimension fix E2)
        theta'   = -Gamma_1 psi e^T P B               (4.30)
        K_r_hat' = +Gamma_2 r e^T P B                 (4.31)

    Parameters
    ----------
    A_n, B, K_r : array_like
        Reference model ``(n, n)`` Hurwitz, input matrix ``(n, m)``, command gain ``(m, n_r)``.
    theta_law : AdaptiveLaw
        Law (gain and options) of ``theta_hat (N, m)``.
    kr_law : AdaptiveLaw, optional
        Law of ``K_r_hat (n_r, m)``; ``None`` keeps ``K_r_hat = kr0`` fixed (e.g. the example of
        Sec. 6.1, ``u = -theta x + r``).
    psi : callable, optional
        Regressor ``psi(x) -> (n_runs, N)``; default ``x``.
    Q : array_like, optional
        Lyapunov weight (``P A_n + A_n^T P = -Q``); default identity.
    theta0, kr0 : array_like, optional
        Initial estimates (default 0).
    ts : float
        Controller period, s.
    L : array_like, optional
        Closed-loop reference model (CRM, Sec. 6.6, Eq. (6.103)):
        ``x_n' = A_n x_n + B K_r r + L e``, ``A_n + L`` Hurwitz; ``P`` then solves the Lyapunov
        equation of ``A_n + L``. Default: the open-loop model.
    hedge : callable, ControlDeficiencyHedge or PseudoControlHedge, optional
        Hedging of the reference model (Sec. 6.4): a static actuator model ``f(u)`` (e.g. a
        saturation; the model gets ``B (f(u) - u)``, Eq. (6.75)-(6.78)), an actuator model with
        a rate limit and dynamics ``C_act(s)`` (Eq. (6.81)-(6.82)), or pseudo-control hedging
        (Eq. (6.86)-(6.87)); see :mod:`adaptflight.laws.hedging`. It hides the actuator from the
        adaptation.

    Identification data for a ``memory`` term of ``theta_law`` (Q-modification, concurrent
    learning; Eq. (6.56) with ``Lambda = I``): ``z = x``, ``g = A_n x``, the held ``h = B f(u)``
    and ``B^+``.
    """

    A_n: object
    B: object
    K_r: object
    theta_law: AdaptiveLaw
    kr_law: AdaptiveLaw | None = None
    L: object = None
    hedge: object = None
    psi: Callable = identity
    Q: object = None
    theta0: object = None
    kr0: object = None
    ts: float = 0.01

    def __post_init__(self):
        object.__setattr__(
            self, "_m", reference_model(self.A_n, self.B, self.K_r, self.Q, self.ts, self.L)
        )
        object.__setattr__(self, "_Bp", np.linalg.pinv(self._m[1]))
        object.__setattr__(self, "_hedge", as_hedge("hedge", self.hedge))

    @property
    def P(self) -> np.ndarray:
        """Lyapunov matrix of ``A_n + L``."""
        return self._m[3]

    @property
    def n_outputs(self) -> int:
        return self._m[1].shape[1]

    def init(self, n_runs: int) -> dict:
        A, B, Kr, *_ = self._m
        n, m = B.shape
        N = self.psi(np.zeros((1, n))).shape[1]
        th0 = np.zeros((N, m)) if self.theta0 is None else self.theta0
        kr0 = np.zeros((Kr.shape[1], m)) if self.kr0 is None else self.kr0
        kr = (AdaptiveLaw(gamma=1.0) if self.kr_law is None else self.kr_law).init(n_runs, kr0)
        st = {"x_n": np.zeros((n_runs, n)), "theta": self.theta_law.init(n_runs, th0), "k_r": kr}
        if self._hedge is not None:
            st["hedge"] = self._hedge.init(n_runs, m)
        return st

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        return self._step(state, t, r, y, None)

    def _step(self, state, t, r, y, ctx):
        A, B, Kr, P, Phi, Gam, Lm = self._m
        x = y
        e = state["x_n"] - x
        ePB = e @ (P @ B)
        psi = self.psi(x)
        th, kr = state["theta"]["theta"], state["k_r"]["theta"]
        u = -np.einsum("rn,rnm->rm", psi, th) + np.einsum("rj,rjm->rm", r, kr)
        drive = r @ Kr.T @ B.T
        u_act = u
        if self._hedge is not None:  # the model's derivative gets the hedge term (6.77)
            h_state, h_drive, u_act = self._hedge.step(state["hedge"], u, x, B)
            drive = drive + h_drive
        if getattr(self.theta_law, "memory", None) is not None:
            ident = {"z": x, "g": x @ A.T, "h": u_act @ B.T, "Bp": self._Bp, "ts": self.ts}
            ctx = {**(ctx or {}), "ident": ident}
        new = {
            "theta": self.theta_law.step(state["theta"], self.ts, psi, ePB, e, ctx),
            "k_r": (
                state["k_r"]
                if self.kr_law is None
                else self.kr_law.step(state["k_r"], self.ts, -r, ePB, e)
            ),
            "x_n": state["x_n"] @ Phi.T + (drive - x @ Lm.T) @ Gam.T,
        }
        if self._hedge is not None:
            new["hedge"] = h_state
        n_runs = x.shape[0]
        return (
            new,
            u,
            {
                "x_ref": state["x_n"],
                "e": e,
                "theta": th.reshape(n_runs, -1),
                "k_r": kr.reshape(n_runs, -1),
                **memory_signals(self.theta_law, {**new["theta"], "theta": th}),
            },
        )

    def lyapunov_function(self, e, theta, kr, theta_true, kr_ideal, Lambda=1.0) -> np.ndarray:
        """``V = e^T P e + Tr(dtheta^T G1^-1 dtheta L) + Tr(dK^T G2^-1 dK L)`` (Eq. (4.26)), for
        constant scalar gains without options; arrays with the batch axis first."""
        P = self.P
        g1 = float(np.asarray(self.theta_law.gamma).ravel()[0])
        g2 = float(np.asarray(self.kr_law.gamma).ravel()[0])
        dth = theta - theta_true
        dk = kr - kr_ideal
        return np.einsum("...i,ij,...j->...", e, P, e) + Lambda * (
            np.sum(dth * dth, axis=(-2, -1)) / g1 + np.sum(dk * dk, axis=(-2, -1)) / g2
        )


@dataclass(frozen=True, kw_only=True)
class IndirectMRAC:
    """Indirect MRAC (Eq. (4.36)-(4.49)), ``e = x_hat - x``.

    ::

        x_hat' = A_n x_hat + B Lambda_hat (u + theta^T psi(x))       predictor (4.37)
        u      = -theta^T psi(x) + Lambda_hat^{-1} K_r r              (4.38)
        theta'      = -Gamma_theta psi e^T P B                        (4.47)
        Lambda_hat' = -Gamma_Lambda diag((B^T P e)_i (u + theta^T psi)_i)   (4.48, transposed: E6)

    ``Lambda_hat`` is diagonal; it must stay invertible, so it is projected onto
    ``[lambda_min, lambda_max]`` (an :class:`~adaptflight.laws.IntervalProjection`, [A]).

    Identification data for a ``memory`` term of ``theta_law``: ``z = x``, ``g = A_n x``, held
    ``h = B Lambda_hat u`` and ``Lambda_hat^-1 B^+``, i.e. Eq. (6.56) with the current
    ``Lambda_hat`` in place of the unknown ``Lambda`` ([A]; exact once ``Lambda_hat`` has settled,
    the gap spec Sec. 6.8 flags for unknown ``Lambda``).

    Parameters
    ----------
    A_n, B, K_r : array_like
    theta_law : AdaptiveLaw
    gamma_lambda : float or array_like (m,)
        Gain of ``Lambda_hat``.
    lambda_bounds : (float, float)
        Interval of each ``Lambda_hat_ii``; the lower bound must be > 0.
    lambda0 : float or array_like (m,)
        Initial ``Lambda_hat`` diagonal (default 1).
    psi, Q, theta0, ts : as in :class:`DirectMRAC`
    """

    A_n: object
    B: object
    K_r: object
    theta_law: AdaptiveLaw
    gamma_lambda: object = 1.0
    lambda_bounds: tuple[float, float] = (0.05, 20.0)
    lambda0: object = 1.0
    psi: Callable = identity
    Q: object = None
    theta0: object = None
    ts: float = 0.01
    eps: float = 0.1

    def __post_init__(self):
        object.__setattr__(self, "_m", reference_model(self.A_n, self.B, self.K_r, self.Q, self.ts))
        lo, hi = self.lambda_bounds
        if not (0 < lo < hi):
            raise ParameterError(describe("lambda_bounds", "0 < low < high", self.lambda_bounds))
        g = np.atleast_1d(np.asarray(self.gamma_lambda, float))
        if not np.all(g > 0):
            raise ParameterError(describe("gamma_lambda", "> 0", self.gamma_lambda))
        object.__setattr__(self, "_proj", IntervalProjection(low=lo, high=hi, eps=self.eps))
        object.__setattr__(self, "_Bp", np.linalg.pinv(self._m[1]))

    @property
    def P(self) -> np.ndarray:
        return self._m[3]

    @property
    def n_outputs(self) -> int:
        return self._m[1].shape[1]

    def init(self, n_runs: int) -> dict:
        A, B, *_ = self._m
        n, m = B.shape
        N = self.psi(np.zeros((1, n))).shape[1]
        th0 = np.zeros((N, m)) if self.theta0 is None else self.theta0
        lam = np.broadcast_to(np.asarray(self.lambda0, float), (m,))
        return {
            "x_hat": np.zeros((n_runs, n)),
            "theta": self.theta_law.init(n_runs, th0),
            "lambda": np.broadcast_to(lam, (n_runs, m)).copy(),
        }

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        A, B, Kr, P, Phi, Gam, _ = self._m
        x = y
        e = state["x_hat"] - x
        ePB = e @ (P @ B)
        psi = self.psi(x)
        th = state["theta"]["theta"]
        lam = state["lambda"]
        tpsi = np.einsum("rn,rnm->rm", psi, th)
        u = -tpsi + (r @ Kr.T) / lam
        v = u + tpsi
        ylam = (-v * ePB)[:, None, :]
        g = np.atleast_1d(np.asarray(self.gamma_lambda, float))
        dlam = self._proj.apply(lam[:, None, :], ylam, np.eye(1))[:, 0, :] * g
        lam_new = self._proj.contain((lam + self.ts * dlam)[:, None, :])[:, 0, :]
        ctx = None
        if getattr(self.theta_law, "memory", None) is not None:
            Bp = self._Bp[None] / lam[:, :, None]  # Lambda_hat^-1 B^+ per run
            ident = {"z": x, "g": x @ A.T, "h": (lam * u) @ B.T, "Bp": Bp, "ts": self.ts}
            ctx = {"ident": ident}
        new = {
            "theta": self.theta_law.step(state["theta"], self.ts, psi, ePB, e, ctx),
            "lambda": lam_new,
            "x_hat": state["x_hat"] @ Phi.T + ((lam * v) @ B.T) @ Gam.T,
        }
        n_runs = x.shape[0]
        return (
            new,
            u,
            {
                "x_hat": state["x_hat"],
                "e": e,
                "theta": th.reshape(n_runs, -1),
                "lambda": lam,
                **memory_signals(self.theta_law, {**new["theta"], "theta": th}),
            },
        )


@dataclass(frozen=True, kw_only=True)
class _PredictionTerm:
    """The filtered-predictor term of the composite law: ``-/+ gamma_f psi_f e_y^T``."""

    gamma_f: float
    sign: float

    def term(self, theta, psi, ePB, ctx):
        return -self.sign * self.gamma_f * ctx["psi_f"][:, :, None] * ctx["e_y"][:, None, :], True


@dataclass(frozen=True, kw_only=True)
class CompositeMRAC:
    """Composite (combined) MRAC (Sec. 4.4.2-4.4.3, Eq. (4.60)-(4.78)), corrected sign.

    Direct MRAC plus a filtered (algebraic) predictor, ``G(s) = l_f/(s + l_f)`` on ``x``, ``u``,
    ``psi``::

        Y   = B^+ ((x - x_f) l_f - A_n x_f)             known signal (4.67)
        e_y = Lambda_hat (u_f + theta^T psi_f) - Y      (4.69)-(4.70)
        theta'      = -Gamma_1 (psi e^T P B + gamma_f psi_f e_y^T)      (4.76 with E11's sign)
        K_r_hat'    = +Gamma_2 r e^T P B                                 (4.77)
        Lambda_hat' = -Gamma_L gamma_f (u_f + theta^T psi_f) e_y         (4.78, own gain)

    ``sign="thesis"`` keeps the printed minus of (4.76), which is gradient ascent on the
    prediction error and diverges (spec [R]); it exists only to reproduce that finding.
    ``gamma_f = 0`` is exactly :class:`DirectMRAC`. SISO input (``Lambda_hat`` scalar).
    """

    A_n: object
    B: object
    K_r: object
    gamma_theta: float
    gamma_kr: float
    gamma_lambda: float
    gamma_f: float = 1.0
    lambda_f: float = 10.0
    lambda_bounds: tuple[float, float] = (0.05, 20.0)
    lambda0: float = 1.0
    psi: Callable = identity
    Q: object = None
    theta0: object = None
    kr0: object = None
    sign: str = "corrected"
    ts: float = 0.01

    def __post_init__(self):
        m = siso_reference_model(self.A_n, self.B, self.K_r, self.Q, self.ts)
        if self.sign not in ("corrected", "thesis"):
            raise ParameterError(describe("sign", "'corrected' or 'thesis'", self.sign))
        positive("lambda_f", self.lambda_f)
        positive("gamma_f", self.gamma_f, allow_zero=True)
        s = 1.0 if self.sign == "corrected" else -1.0
        mods = (_PredictionTerm(gamma_f=self.gamma_f, sign=s),) if self.gamma_f > 0 else ()
        direct = DirectMRAC(
            A_n=self.A_n,
            B=self.B,
            K_r=self.K_r,
            Q=self.Q,
            psi=self.psi,
            theta_law=AdaptiveLaw(gamma=self.gamma_theta, modifications=mods),
            kr_law=AdaptiveLaw(gamma=self.gamma_kr),
            theta0=self.theta0,
            kr0=self.kr0,
            ts=self.ts,
        )
        lo, hi = self.lambda_bounds
        lam_law = AdaptiveLaw(
            gamma=self.gamma_lambda, projection=IntervalProjection(low=lo, high=hi, eps=0.1)
        )
        a = np.exp(-self.lambda_f * self.ts)
        object.__setattr__(self, "_parts", (direct, lam_law, a, np.linalg.pinv(m[1]), m))

    n_outputs = 1

    def init(self, n_runs: int) -> dict:
        direct, lam_law, *_ = self._parts
        n = direct._m[0].shape[0]
        N = self.psi(np.zeros((1, n))).shape[1]
        return {
            "direct": direct.init(n_runs),
            "lambda": lam_law.init(n_runs, [[self.lambda0]]),
            "x_f": np.zeros((n_runs, n)),
            "u_f": np.zeros((n_runs, 1)),
            "psi_f": np.zeros((n_runs, N)),
            "started": np.zeros((n_runs, 1)),
        }

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        direct, lam_law, a, Bp, m = self._parts
        A = m[0]
        x = y
        x_f = np.where(state["started"] > 0, state["x_f"], x)  # x_f(0) = x(0) (spec Sec. 4.5)
        psi = self.psi(x)
        Y = ((x - x_f) * self.lambda_f - x_f @ A.T) @ Bp.T
        th = state["direct"]["theta"]["theta"]
        lam = state["lambda"]["theta"][:, 0, :]
        v = state["u_f"] + np.einsum("rn,rnm->rm", state["psi_f"], th)
        e_y = lam * v - Y
        # the direct part; the predictor term enters its theta law through the context
        d_new, u, extras = direct._step(
            state["direct"], t, r, y, {"psi_f": state["psi_f"], "e_y": e_y}
        )
        lam_new = lam_law.step(state["lambda"], self.ts, (self.gamma_f * v), e_y)
        new = {
            "direct": d_new,
            "lambda": lam_new,
            "x_f": a * x_f + (1 - a) * x,
            "u_f": a * state["u_f"] + (1 - a) * u,
            "psi_f": a * state["psi_f"] + (1 - a) * psi,
            "started": np.ones_like(x[:, :1]),
        }
        return new, u, {**extras, "e_y": e_y, "lambda": lam}


@dataclass(frozen=True, kw_only=True)
class SplitIndirectMRAC:
    """Indirect MRAC with split laws (Sec. 4.3, Eq. (4.50)-(4.56)), ``e = x_hat - x``.

    ::

        x' = A_n x + B (u + theta_1 u + theta_2^T psi)
        theta_1 = Lambda - 1,  theta_2 = Lambda theta
        x_hat' = A_n x_hat + B (u + theta_1_hat u + theta_2_hat^T psi)      (4.53)
        theta_1_hat' = -Gamma_1 u e^T P B,  theta_2_hat' = -Gamma_2 psi e^T P B   (4.54)-(4.55)

    The control (4.56) is an algebraic loop in ``u`` (spec gap E8): ``solve="exact"`` uses
    ``u = (K_r r - theta_2_hat^T psi)/(1 + theta_1_hat)`` (``theta_1_hat`` projected so that
    ``1 + theta_1_hat >= lambda_min``), ``solve="previous_sample"`` uses the last ``u`` on the right
    (what a sampled implementation does, and no inverse). SISO input.
    """

    A_n: object
    B: object
    K_r: object
    theta1_law: AdaptiveLaw
    theta2_law: AdaptiveLaw
    psi: Callable = identity
    Q: object = None
    solve: str = "exact"
    ts: float = 0.01

    def __post_init__(self):
        m = siso_reference_model(self.A_n, self.B, self.K_r, self.Q, self.ts)
        if self.solve not in ("exact", "previous_sample"):
            raise ParameterError(describe("solve", "'exact' or 'previous_sample'", self.solve))
        object.__setattr__(self, "_m", m)

    n_outputs = 1

    @property
    def P(self) -> np.ndarray:
        return self._m[3]

    def init(self, n_runs: int) -> dict:
        n = self._m[0].shape[0]
        N = self.psi(np.zeros((1, n))).shape[1]
        return {
            "x_hat": np.zeros((n_runs, n)),
            "theta1": self.theta1_law.init(n_runs, [[0.0]]),
            "theta2": self.theta2_law.init(n_runs, np.zeros((N, 1))),
            "u_prev": np.zeros((n_runs, 1)),
        }

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        A, B, Kr, P, Phi, Gam, _ = self._m
        x = y
        e = state["x_hat"] - x
        ePB = e @ (P @ B)
        psi = self.psi(x)
        t1 = state["theta1"]["theta"][:, 0, :]
        t2psi = np.einsum("rn,rnm->rm", psi, state["theta2"]["theta"])
        cmd = r @ Kr.T - t2psi
        u = cmd / (1 + t1) if self.solve == "exact" else cmd - t1 * state["u_prev"]
        v = u + t1 * u + t2psi
        new = {
            "theta1": self.theta1_law.step(state["theta1"], self.ts, u, ePB, e),
            "theta2": self.theta2_law.step(state["theta2"], self.ts, psi, ePB, e),
            "x_hat": state["x_hat"] @ Phi.T + (v @ B.T) @ Gam.T,
            "u_prev": u,
        }
        n_runs = x.shape[0]
        return (
            new,
            u,
            {
                "x_hat": state["x_hat"],
                "e": e,
                "theta1": t1,
                "theta2": state["theta2"]["theta"].reshape(n_runs, -1),
            },
        )
