"""Augmented MRAC with the observer-like reference model (thesis Ch. 9, Sec. 9.4)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.augment.predictor import state_bound, validated_predictor
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws import AdaptiveLaw
from adaptflight.laws.features import identity
from adaptflight.laws.hedging import as_hedge
from adaptflight.laws.memory import memory_signals
from adaptflight.lti.discrete import DiscreteLTI
from adaptflight.validate import integer, positive

__all__ = ["AugmentedMRAC", "AugmentedMRACActuator"]


@dataclass(frozen=True, kw_only=True)
class AugmentedMRAC:
    """Augmented MRAC with an observer-like reference model (Eq. (9.5)-(9.26)).

    ::

        x_hat' = A x_hat + B u_b (+ L e),     e = x_hat - x             (9.5)/(9.6)
        u_a    = -lambda_hat u_b - theta_hat^T psi(x)                   (9.10)
        theta_hat'  = G1 Proj(theta_hat,  -(e^T P B) psi(x))            (9.45)
        lambda_hat' = G2 Proj(lambda_hat, -(e^T P B) u_b)               (9.46)

    ``lambda = 1 - 1/Lambda`` is the ideal ``lambda_hat``. ``P`` solves the Lyapunov equation of
    ``A + L`` (the thesis's correction [C] for the closed-loop observer). The proof as written needs
    ``Lambda > 0``; for a known negative sign pass ``lambda_sign = -1``.

    Parameters
    ----------
    A, B : array_like
        Nominal plant ``(n, n)``, ``(n, 1)``.
    theta_law, lambda_law : AdaptiveLaw
        Laws (gains, projections, any option of the library).
    L : array_like, optional
        Observer gain; ``A + L`` must be Hurwitz (required when ``A`` is not).
    psi : callable, optional
        Regressor (default ``x``).
    theta0, lambda0 : initial estimates (default 0); they must lie in the projection sets.
    P : array_like, optional
        Override of the Lyapunov matrix (only to reproduce a printed design such as the P of
        Sec. 9.5, which solves the transposed equation); default: solved from ``A + L`` and ``Q``.
    hedge : callable, ControlDeficiencyHedge or PseudoControlHedge, optional
        Hedging of the observer (Sec. 6.4, :mod:`adaptflight.laws.hedging`): it gets the
        modelled deficiency ``B (g_hat(u_b + u_a) - (u_b + u_a))`` of the total command (the
        actuator's gain taken as known, Eq. (6.72)), so the laws do not learn a saturating or
        slow actuator as uncertainty. ``u_b`` is the input the adaptive part sees.
    law_substeps : int
        Sub-steps per period of the observer and the laws, with ``x`` and ``u_b`` held over the
        period (as :class:`AugmentedL1`); ``u_a`` still changes once per period.
    error_bound : float or array_like (n,), optional
        ``|x_hat_i - x_i| <= error_bound_i`` after each observer update: the observer's state
        bound (the thesis library's bounded observer). Default: unbounded.

    Identification data for a ``memory`` term of ``theta_law`` (once per period): the plant
    ``x' = A x + B Lambda (u_b + u_a + theta^T psi)`` with ``Lambda = 1/(1 - lambda_hat)``
    ([A], the current estimate for the unknown ``Lambda``), i.e. ``z = x``,
    ``g = A x``, held ``h = B (u_b + u_a)/(1 - lambda_hat)`` and ``(1 - lambda_hat) B^+``.
    """

    A: object
    B: object
    theta_law: AdaptiveLaw
    lambda_law: AdaptiveLaw
    L: object = None
    Q: object = None
    psi: Callable = identity
    theta0: object = None
    lambda0: float = 0.0
    lambda_sign: float = 1.0
    P: object = None
    ts: float = 0.001
    law_substeps: int = 1
    hedge: object = None
    error_bound: object = None

    @property
    def law_ts(self) -> float:
        """Step of the observer and the laws, s (``ts / law_substeps``)."""
        return self.ts / self.law_substeps

    def __post_init__(self):
        integer("law_substeps", self.law_substeps, lo=1, hi=10_000)
        positive("ts", self.ts)
        object.__setattr__(self, "_hedge", as_hedge("hedge", self.hedge))
        m = validated_predictor(self.A, self.B, self.L, self.Q, self.law_ts, "observer")
        n, B = m["n"], m["B"]
        if B.shape[1] != 1:
            raise DimensionError(describe("B", f"of shape ({n}, 1)", B.shape))
        if self.P is not None:
            m["P"] = np.atleast_2d(np.asarray(self.P, float))
            m["PB"] = m["P"] @ B
        if self.lambda_sign not in (1, -1, 1.0, -1.0):
            raise ParameterError(describe("lambda_sign", "+1 or -1", self.lambda_sign))
        N = self.psi(np.zeros((1, n))).shape[1]
        th0 = np.zeros((N, 1)) if self.theta0 is None else np.asarray(self.theta0, float)
        for name, law, v in (
            ("theta0", self.theta_law, th0.reshape(N, 1)),
            ("lambda0", self.lambda_law, np.array([[self.lambda0]])),
        ):
            proj = law.projection
            if proj is not None and not np.array_equal(proj.contain(v[None]), v[None]):
                raise ParameterError(describe(name, "inside its projection set", v.ravel()))
        object.__setattr__(
            self, "_m", dict(m, BT=B.T, th0=th0.reshape(N, 1), Bp=np.linalg.pinv(B),
                             A=np.atleast_2d(np.asarray(self.A, float)),
                             error_bound=state_bound("error_bound", self.error_bound, n))
        )  # fmt: skip

    @property
    def lyapunov_matrix(self) -> np.ndarray:
        """``P`` in use."""
        return self._m["P"]

    def init(self, n_runs: int) -> dict:
        m = self._m
        st = {
            "x_hat": None,
            "theta": self.theta_law.init(n_runs, m["th0"]),
            "lambda": self.lambda_law.init(n_runs, [[self.lambda0]]),
        }
        if self._hedge is not None:
            st["hedge"] = self._hedge.init(n_runs, 1)
        return st

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        """``u_a`` from the baseline output ``u_b`` ``(n_runs, 1)`` and the state ``x``."""
        m = self._m
        x_hat = x if state["x_hat"] is None else state["x_hat"]  # x_hat(0) = x(0)
        e = x_hat - x
        ePB = (e @ m["PB"]) * self.lambda_sign
        psi = self.psi(x)
        th = state["theta"]["theta"]
        lam = state["lambda"]["theta"][:, 0, :]
        u_a = -lam * u_b - np.einsum("rn,rnm->rm", psi, th)
        h = self.law_ts
        s_th, s_lam, xh, e_k, ePB_k = state["theta"], state["lambda"], x_hat, e, ePB
        drive = u_b @ m["BT"] - x @ m["L"].T
        h_state, u_act = None, u_b + u_a
        if self._hedge is not None:  # the total command's deficiency (6.77), once per period
            h_state, h_drive, u_act = self._hedge.step(state["hedge"], u_b + u_a, x, m["B"])
            drive = drive + h_drive
        drive = drive @ m["GamT"]
        ctx = None
        if getattr(self.theta_law, "memory", None) is not None:  # the plant's data, once per period
            lam_s = 1.0 - lam  # 1/Lambda_hat, kept off zero
            lam_s = np.where(np.abs(lam_s) < 1e-6, 1e-6, lam_s)
            ident = {"z": x, "g": x @ m["A"].T, "h": (u_act / lam_s) @ m["BT"],
                     "Bp": m["Bp"][None] * lam_s[:, :, None], "ts": self.ts}  # fmt: skip
            ctx = {"ident": ident}
        for k in range(self.law_substeps):
            if k:
                e_k = xh - x
                ePB_k = (e_k @ m["PB"]) * self.lambda_sign
                ctx = None
            s_th, s_lam = (
                self.theta_law.step(s_th, h, psi, ePB_k, e_k, ctx),
                self.lambda_law.step(s_lam, h, u_b, ePB_k, e_k),
            )
            xh = xh @ m["PhiT"] + drive
            if m["error_bound"] is not None:  # the observer's state bound around x
                xh = np.minimum(np.maximum(xh, x - m["error_bound"]), x + m["error_bound"])
        new = {"theta": s_th, "lambda": s_lam, "x_hat": xh}
        if h_state is not None:
            new["hedge"] = h_state
        n_runs = x.shape[0]
        sig = memory_signals(self.theta_law, {**s_th, "theta": th})
        return new, u_a, {"x_hat": x_hat, "e": e, "theta": th.reshape(n_runs, -1), "lambda": lam,
                          **sig}  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class AugmentedMRACActuator:
    """Augmented MRAC with unmeasured actuator dynamics (Sec. 9.4, Eq. (9.27)-(9.33)).

    ::

        F_b    = F(s) u_b                (nominal actuator model, computed in software)
        x_hat' = A x_hat + B F_b (+ L e)                                   (9.31)
        u_a    = -theta_hat^T psi(x) - xi_hat                              (9.32)
        theta_hat' = G1 Proj(theta_hat, -(e^T P B) psi),  xi_hat' = G2 Proj(xi_hat, -(e^T P B))

    No ``lambda_hat``: the gain uncertainty lives in the actuator. Valid when the adaptation is
    slow next to the actuator (``F(s) u_a ~ u_a``, Eq. (9.29)); projection is mandatory (drift).
    """

    A: object
    B: object
    F: object
    theta_law: AdaptiveLaw
    xi_law: AdaptiveLaw
    L: object = None
    Q: object = None
    psi: Callable = identity
    ts: float = 0.001

    def __post_init__(self):
        if self.xi_law.projection is None or self.theta_law.projection is None:
            raise ParameterError(describe("theta_law/xi_law", "with a projection (Sec. 9.4)", None))
        base = AugmentedMRAC(
            A=self.A,
            B=self.B,
            theta_law=self.theta_law,
            lambda_law=AdaptiveLaw(gamma=1.0),
            L=self.L,
            Q=self.Q,
            psi=self.psi,
            ts=self.ts,
        )
        object.__setattr__(self, "_parts", (base, DiscreteLTI(self.F, self.ts)))

    def init(self, n_runs: int) -> dict:
        base, F = self._parts
        return {
            "base": base.init(n_runs),
            "xi": self.xi_law.init(n_runs, [[0.0]]),
            "F": F.init(n_runs),
        }

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        base, F = self._parts
        m = base._m
        f_state, F_b = F.step(state["F"], u_b)
        x_hat = x if state["base"]["x_hat"] is None else state["base"]["x_hat"]
        e = x_hat - x
        ePB = e @ m["PB"]
        psi = self.psi(x)
        th = state["base"]["theta"]["theta"]
        xi = state["xi"]["theta"][:, 0, :]
        u_a = -np.einsum("rn,rnm->rm", psi, th) - xi
        new_base = dict(state["base"])
        new_base["theta"] = self.theta_law.step(state["base"]["theta"], self.ts, psi, ePB, e)
        new_base["x_hat"] = x_hat @ m["PhiT"] + (F_b @ m["BT"] - x @ m["L"].T) @ m["GamT"]
        new = {
            "base": new_base,
            "xi": self.xi_law.step(state["xi"], self.ts, np.ones_like(u_b), ePB),
            "F": f_state,
        }
        n_runs = x.shape[0]
        return new, u_a, {"x_hat": x_hat, "e": e, "theta": th.reshape(n_runs, -1), "xi": xi}
