"""Augmented L1 with the observer-like predictor (thesis Ch. 10, Sec. 10.5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.augment.predictor import (
    d_filter,
    omega_bounds,
    state_bound,
    validated_predictor,
)
from adaptflight.errors import ParameterError, describe
from adaptflight.laws import interval_law
from adaptflight.laws.hedging import as_hedge
from adaptflight.laws.memory import memory_signals
from adaptflight.laws.validation import positive
from adaptflight.lti import as_ss
from adaptflight.lti.discrete import DiscreteLTI
from adaptflight.validate import integer, one_of

__all__ = ["AugmentedL1", "AugmentedL1Actuator"]


@dataclass(frozen=True, kw_only=True)
class AugmentedL1:
    """Augmented L1 with an observer-like predictor (Eq. (10.1)-(10.12), signs of the spec's [C]).

    ::

        x_hat' = A x_hat + B u_b + B (omega_hat u_a + lambda_hat u_b + theta_hat^T x + sigma_hat)
                 (+ L e)                                                             (10.6)
        u_a'   = -K eta,   eta = omega_hat u_a + lambda_hat u_b + theta_hat^T x + sigma_hat
                 (mode "KD": D(s) = 1/s; u_b itself is never filtered)              (10.7)-(10.9)
        u_a    = K/(s + K) [-(lambda_hat u_b + theta_hat^T x + sigma_hat)/omega_hat]
                 (mode "C": the filter C(s) = K/(s+K) printed in the example (10.26))
        p_hat' = G Proj(p_hat, -(e^T P B) [u_a, u_b, x, 1])   element-wise           (10.12)

    ``omega = Lambda``, ``lambda = Lambda - 1``, ``theta = Lambda theta_plant`` (Eq. (10.4)). The
    printed ``-Gamma Proj(., -e^T P B ...)`` is positive feedback with ``e = x_hat - x`` (it
    diverges); the form above matches Eq. (7.7)-(7.9). ``sign="printed"`` runs the printed law, to
    show that divergence (spec [C]); it is not a design option.

    Parameters
    ----------
    A, B : array_like
        Nominal plant.
    K : float
        Filter gain; the true filter is ``C(s) = omega K/(s + omega K)``.
    gammas : (float, float, float, float)
        ``Gamma_1..Gamma_4`` of omega, lambda, theta (all components), sigma.
    omega_bounds, lambda_bounds : (float, float)
    theta_bounds : (float, float)
        Interval of every component of ``theta``.
    sigma_bound : float
    L, Q, ts, eps : as in :class:`AugmentedMRAC`.
    D : LTI-like, optional
        ``D(s)`` of mode "KD" (default ``1/s``); strictly proper, with a pole at 0 so that
        ``C(0) = 1``, and ``C(s) = omega K D/(1 + omega K D)`` stable for every ``omega`` of the
        set (checked on 17 points of ``omega_bounds``, ends included) (Eq. (10.8)-(10.9)).
    mode : {"KD", "C"}
        Filter structure: ``u_a' = -K eta`` (true bandwidth ``omega K``) or ``C(s) = K/(s + K)``
        applied to ``-(lambda_hat u_b + theta_hat^T x + sigma_hat)/omega_hat`` (the thesis does
        not say which it implemented; spec Sec. 3.3).
    sign : {"corrected", "printed"}
        Sign of the adaptive laws (10.12).
    law_substeps : int
        Sub-steps per controller period of the predictor, the laws and the filter, with the
        measurement ``x`` and ``u_b`` held over the period: the fast
        predictor-law loop (per-tick gain ``Gamma u_a^2 ts``, see
        :func:`adaptflight.analysis.check_design`) is then integrated at ``ts/law_substeps``
        while the output still changes once per period. 1 is the plain sampled law.
    hedge : callable, ControlDeficiencyHedge or PseudoControlHedge, optional
        Hedging of the predictor (Sec. 6.4, :mod:`adaptflight.laws.hedging`): it gets the
        modelled deficiency ``B (g_hat(u_b + u_a) - (u_b + u_a))`` of the total command (with the
        actuator's gain taken as known, as Eq. (6.72)), so a saturating or slow actuator is not
        learnt as uncertainty. ``u_b`` is the input the adaptive part sees.
    omega0, lambda0, theta0 : initial estimates (default: the centre of ``omega_bounds``, 0 and
        0, clipped to their sets; ``theta0`` ``(n,)``), e.g. a warm start from a previous flight.
    memory : QModification or ConcurrentLearning, optional
        Memory term of the stacked law (Sec. 6.2.7 / 6.2.10), fed once per period with the plant's
        identification data ``B^+ (x' - A x - B u_b) = p^T [u_a, u_b, x, 1]`` (``z = x``,
        ``g = A x``, held ``h = B u_b``), exact in the parameterisation (10.4).
    law_integrator : {"euler", "implicit"}
        ``euler``: the forward-Euler law with the prediction error at the step's start (the
        thesis's sampled law). ``implicit``: the law uses the prediction error at the step's
        *end*, solved exactly through the law's rank-one coupling with the predictor
        (``s = P B . (x_hat+ - x)``, ``x_hat+`` containing ``B (eta + Delta eta)``, ``Delta eta =
        -ts psi^T Gamma psi s``: one scalar division); the fast predictor-law mode (per-tick gain
        ``Gamma psi^2 ts``) is then damped at any step and the loop converges at first order
        in the step to the continuous-time system (docs/reproduction.md).
    error_bound : float or array_like (n,), optional
        ``|x_hat_i - x_i| <= error_bound_i`` after each predictor update: the predictor's state
        bound (the thesis library's bounded observer), so it cannot wind up away from the
        measurement whatever the estimates do. Default: unbounded.
    u_a_bound : float, optional
        ``|u_a| <= u_a_bound``: the filter's output clipped, its state ``x_D`` moved back along
        ``D``'s output vector to that output (anti-windup; with ``D = 1/s`` and mode "C" the
        state is ``u_a`` itself). Default: unbounded.
    """

    A: object
    B: object
    K: float
    gammas: tuple[float, float, float, float]
    omega_bounds: tuple[float, float]
    lambda_bounds: tuple[float, float]
    theta_bounds: tuple[float, float]
    sigma_bound: float = 1.0
    L: object = None
    Q: object = None
    eps: float = 0.1
    omega0: float | None = None
    ts: float = 0.001
    mode: str = "KD"
    sign: str = "corrected"
    D: object = None
    law_substeps: int = 1
    law_integrator: str = "euler"
    memory: object = None
    lambda0: float = 0.0
    theta0: object = None
    hedge: object = None
    error_bound: object = None
    u_a_bound: float | None = None

    @property
    def law_ts(self) -> float:
        """Step of the predictor, laws and filter, s (``ts / law_substeps``)."""
        return self.ts / self.law_substeps

    def __post_init__(self):
        integer("law_substeps", self.law_substeps, lo=1, hi=10_000)
        one_of("law_integrator", self.law_integrator, ("euler", "implicit"))
        if self.law_integrator == "implicit" and self.sign != "corrected":
            raise ParameterError(
                describe("law_integrator", "'euler' with sign = 'printed'", self.law_integrator)
            )
        positive("ts", self.ts)
        h = self.law_ts
        pred = validated_predictor(self.A, self.B, self.L, self.Q, h)
        n = pred["n"]
        if self.mode not in ("KD", "C"):
            raise ParameterError(describe("mode", "'KD' or 'C'", self.mode))
        if self.sign not in ("corrected", "printed"):
            raise ParameterError(describe("sign", "'corrected' or 'printed'", self.sign))
        positive("K", self.K)
        wl, wu = omega_bounds(self.omega_bounds)
        g1, g2, g3, g4 = self.gammas
        law = interval_law(
            [
                (g1, wl, wu, 1),
                (g2, *self.lambda_bounds, 1),
                (g3, *self.theta_bounds, n),
                (g4, -self.sigma_bound, self.sigma_bound, 1),
            ],
            self.eps,
            memory=self.memory,
        )
        w0 = 0.5 * (wl + wu) if self.omega0 is None else self.omega0
        if not wl <= w0 <= wu:
            raise ParameterError(describe("omega0", f"inside omega_bounds [{wl}, {wu}]", w0))
        th0 = np.zeros(n) if self.theta0 is None else np.asarray(self.theta0, float).ravel()
        if th0.shape != (n,):
            raise ParameterError(describe("theta0", f"of shape ({n},)", np.shape(self.theta0)))
        p0 = np.concatenate(
            [[w0, np.clip(self.lambda0, *self.lambda_bounds)],
             np.clip(th0, *self.theta_bounds), [0.0]]
        )  # fmt: skip
        Dphi, Dgam, Dc = d_filter(self.D, self.K, (wl, wu), h)
        object.__setattr__(self, "_hedge", as_hedge("hedge", self.hedge))
        object.__setattr__(
            self,
            "_m",
            dict(
                pred,
                law=law,
                p0=p0,
                a=np.exp(-self.K * h),
                DphiT=Dphi.T,
                DgamT=Dgam.T,
                DcT=Dc.T,
                GamB=(pred["GamT"].T @ pred["B"])[:, 0],
                Anom=np.atleast_2d(np.asarray(self.A, float)),
                Bp=np.linalg.pinv(pred["B"]),
                held=np.array([True, True] + [False] * n + [False]),  # u_a, u_b are held
                c1=float(pred["PB"][:, 0] @ (pred["GamT"].T @ pred["B"])[:, 0]),
                error_bound=state_bound("error_bound", self.error_bound, n),
                u_a_bound=state_bound("u_a_bound", self.u_a_bound, 1),
                Dcc=float(Dc[0] @ Dc[0]),
            ),
        )

    n_outputs = 1

    def init(self, n_runs: int) -> dict:
        m = self._m
        st = {
            "x_hat": None,
            "p": m["law"].init(n_runs, m["p0"]),
            "u_a": np.zeros((n_runs, 1)),
            "x_D": np.zeros((n_runs, m["DphiT"].shape[0])),
        }
        if self._hedge is not None:
            st["hedge"] = self._hedge.init(n_runs, 1)
        return st

    def _substep(self, x_hat, p_state, u_a, x_D, u_b, x, ctx=None, h_drive=None):
        """One step of ``law_ts``: returns the advanced (x_hat, p_state, u_a, x_D), and e, p."""
        m = self._m
        e = x_hat - x
        ePB = e @ m["PB"]
        p = p_state["theta"][:, :, 0]  # [omega, lambda, theta..., sigma]
        reg = np.concatenate([u_a, u_b, x, np.ones_like(u_a)], axis=1)
        eta = np.sum(p * reg, axis=1, keepdims=True)
        h = self.law_ts
        implicit = self.law_integrator == "implicit"
        # the predictor advanced with the estimates of the step's start (exact ZOH)
        drive = (u_b + eta) @ m["B"].T - x @ m["L"].T
        if h_drive is not None:
            drive = drive + h_drive
        x_hat_0 = x_hat @ m["PhiT"] + drive @ m["GamT"]
        if implicit:  # the prediction error at the step's end, through the law's coupling
            q = m["law"].quadratic_gain(reg)[:, None]
            ePB = ((x_hat_0 - x) @ m["PB"]) / (1.0 + h * q * m["c1"])
        if self.sign == "corrected":
            p_new = m["law"].step(p_state, h, reg, ePB, e, ctx)
        else:  # printed (10.12): -Gamma Proj(., -e^T P B reg), the negated corrected rate
            rate = m["law"].rate(p_state, reg, ePB)["theta"]
            p_new = {"theta": m["law"].projection.contain(p_state["theta"] - h * rate)}
        if self.mode == "KD":  # u_a = D(s)(-K eta), D exact for eta held over the step
            x_D = x_D @ m["DphiT"] - self.K * eta @ m["DgamT"]
            u_a_new = x_D @ m["DcT"]
        else:  # C(s) = K/(s + K), exact for its input held over the step
            v = -(eta - p[:, :1] * u_a) / p[:, :1]
            u_a_new = m["a"] * u_a + (1.0 - m["a"]) * v
        if implicit:  # ... and corrected by the estimates' change over the step
            eta_new = np.sum(p_new["theta"][:, :, 0] * reg, axis=1, keepdims=True)
            x_hat_0 = x_hat_0 + (eta_new - eta) * m["GamB"]
        if m["u_a_bound"] is not None:  # anti-windup: the filter state gives the clipped output
            b = m["u_a_bound"]
            clipped = np.minimum(np.maximum(u_a_new, -b), b)
            if self.mode == "KD":
                x_D = x_D - ((u_a_new - clipped) / m["Dcc"]) * m["DcT"][:, 0]
            u_a_new = clipped
        if m["error_bound"] is not None:  # the predictor's state bound around the measurement
            b = m["error_bound"]
            x_hat_0 = np.minimum(np.maximum(x_hat_0, x - b), x + b)
        return x_hat_0, p_new, u_a_new, x_D, e, p

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        x_hat = x if state["x_hat"] is None else state["x_hat"]
        u_a = state["u_a"]
        xh, p_state, ua, x_D = x_hat, state["p"], u_a, state["x_D"]
        m = self._m
        ctx, h_drive, h_state = None, None, None
        if self._hedge is not None:  # the total command's deficiency, once per period
            h_state, h_drive, _ = self._hedge.step(state["hedge"], u_b + u_a, x, m["B"])
        if self.memory is not None:  # the plant's data, once per period
            ident = {
                "z": x,
                "g": x @ m["Anom"].T,
                "h": u_b @ m["B"].T + (0.0 if h_drive is None else h_drive),
                "Bp": m["Bp"],
                "ts": self.ts,
                "psi_held": m["held"],
            }
            ctx = {"ident": ident}
        for k in range(self.law_substeps):
            xh, p_state, ua, x_D, e_k, p_k = self._substep(
                xh, p_state, ua, x_D, u_b, x, ctx if k == 0 else None, h_drive
            )
            if k == 0:
                e, p = e_k, p_k
        new = {"p": p_state, "u_a": ua, "x_D": x_D, "x_hat": xh}
        if h_state is not None:
            new["hedge"] = h_state
        n = self._m["n"]
        return (
            new,
            u_a,
            {
                "x_hat": x_hat,
                "e": e,
                "omega": p[:, :1],
                "lambda": p[:, 1:2],
                "theta": p[:, 2 : 2 + n],
                "sigma": p[:, 2 + n :],
                **memory_signals(self._m["law"], {**p_state, "theta": state["p"]["theta"]}),
            },
        )


@dataclass(frozen=True, kw_only=True)
class AugmentedL1Actuator:
    """Augmented L1 with unmeasured actuator dynamics (Sec. 10.5, Eq. (10.17)-(10.23)).

    Plant ``x' = A x + B (u + theta^T x)``, ``u = F(s) (u_a + u_b) + xi``; the actuator's effect on
    ``u_a`` is lumped into ``omega(t) u_a`` and its modelling error and ``xi`` into ``sigma``::

        F_b    = F(s) u_b                (nominal actuator model, computed in software)
        x_hat' = A x_hat + B F_b + B (omega_hat u_a + theta_hat^T x + sigma_hat) (+ L e)   (10.20)
        u_a'   = -K eta,   eta = omega_hat u_a + theta_hat^T x + sigma_hat                (10.21)
        p_hat' = G Proj(p_hat, -(e^T P B) [u_a, x, 1])     element-wise                    (10.23)

    (10.23) with its printed typos corrected (the projected arguments of the theta and sigma laws)
    and the sign of Sec. 10.4 (spec [C]). ``C(s) = K M(s)/(s + K M(s))`` must be strictly proper
    for every admissible actuator ``M``: true with ``D = 1/s`` and a strictly proper ``F``.

    Parameters
    ----------
    A, B : array_like
        Nominal plant ``(n, n)``, ``(n, 1)``.
    F : LTI-like
        Nominal actuator model (SISO, DC gain 1 expected).
    K : float
        Filter gain.
    gammas : (float, float, float)
        ``Gamma_1..Gamma_3`` of omega, theta (all components), sigma.
    omega_bounds, theta_bounds : (float, float)
    sigma_bound : float
        Must cover the actuator modelling error as well as ``xi``.
    L, Q, eps, ts : as in :class:`AugmentedL1`.
    """

    A: object
    B: object
    F: object
    K: float
    gammas: tuple[float, float, float]
    omega_bounds: tuple[float, float]
    theta_bounds: tuple[float, float]
    sigma_bound: float = 1.0
    L: object = None
    Q: object = None
    eps: float = 0.1
    ts: float = 0.001

    def __post_init__(self):
        pred = validated_predictor(self.A, self.B, self.L, self.Q, self.ts)
        n = pred["n"]
        positive("K", self.K)
        positive("sigma_bound", self.sigma_bound)
        wl, wu = omega_bounds(self.omega_bounds)
        if np.any(as_ss(self.F, "F")[3] != 0):
            raise ParameterError(
                describe("F", "strictly proper (C(s) must be strictly proper, Sec. 10.5)", self.F)
            )
        g1, g2, g3 = self.gammas
        law = interval_law(
            [
                (g1, wl, wu, 1),
                (g2, *self.theta_bounds, n),
                (g3, -self.sigma_bound, self.sigma_bound, 1),
            ],
            self.eps,
        )
        p0 = np.array([0.5 * (wl + wu)] + [float(np.clip(0.0, *self.theta_bounds))] * n + [0.0])
        object.__setattr__(
            self,
            "_m",
            dict(pred, law=law, p0=p0, F=DiscreteLTI(self.F, self.ts)),
        )

    n_outputs = 1

    def init(self, n_runs: int) -> dict:
        m = self._m
        return {
            "x_hat": None,
            "p": m["law"].init(n_runs, m["p0"]),
            "u_a": np.zeros((n_runs, 1)),
            "F": m["F"].init(n_runs),
        }

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        m = self._m
        f_state, F_b = m["F"].step(state["F"], u_b)
        x_hat = x if state["x_hat"] is None else state["x_hat"]
        e = x_hat - x
        p = state["p"]["theta"][:, :, 0]  # [omega, theta..., sigma]
        u_a = state["u_a"]
        reg = np.concatenate([u_a, x, np.ones_like(u_a)], axis=1)
        eta = np.sum(p * reg, axis=1, keepdims=True)
        new = {
            "p": m["law"].step(state["p"], self.ts, reg, e @ m["PB"]),
            "u_a": u_a - self.ts * self.K * eta,  # D = 1/s with eta held over the period
            "x_hat": x_hat @ m["PhiT"] + ((F_b + eta) @ m["B"].T - x @ m["L"].T) @ m["GamT"],
            "F": f_state,
        }
        n = m["n"]
        return (
            new,
            u_a,
            {
                "x_hat": x_hat,
                "e": e,
                "omega": p[:, :1],
                "theta": p[:, 1 : 1 + n],
                "sigma": p[:, 1 + n :],
            },
        )
