"""Augmentation of a black-box baseline controller (thesis Part III, Ch. 8-9).

The adaptive part sits in parallel to an untouched baseline: it sees only the baseline's output
``u_b`` and the measured state ``x``, never the baseline's gains or states, and adds ``u_a``::

    u = u_b + u_a                                            (Ch. 8, Fig. 9.1)

:class:`Augmented` is the composition; :class:`AugmentedMRAC` the adaptive part of Ch. 9 with the
observer-like reference model; :class:`LinearBaseline` a transfer-function baseline
``u_b = R(s) (r - C x)`` discretised exactly (e.g. the DC-8 baseline of Sec. 9.5).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np

from adaptflight.controllers.l1_pwc import pwc_gains
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws import AdaptiveLaw, interval_law
from adaptflight.laws._validate import gain_matrix, positive
from adaptflight.lti import as_ss, lyapunov, spectral_abscissa
from adaptflight.lti.discrete import DelayLine, DiscreteLTI, zoh_discretize
from adaptflight.validate import as_matrix, number

__all__ = [
    "ActuatorModel",
    "Augmented",
    "AugmentedL1",
    "AxisWise",
    "AugmentedL1Actuator",
    "AugmentedL1PiecewiseConstant",
    "AugmentedMRAC",
    "AugmentedMRACActuator",
    "LinearBaseline",
]


def _identity(x):
    return x


_S = control.tf("s")


def _predictor(A, B, L, Q, ts: float, what: str = "predictor") -> dict:
    """Validated observer/predictor of the augmented designs: ``A + L`` Hurwitz, ``P`` of
    ``(A + L)^T P + P (A + L) = -Q``, and its exact ZOH at ``ts`` (input ``I``)."""
    A = as_matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise DimensionError(describe("A", "square", A.shape))
    B = as_matrix("B", B, rows=n)
    # L must be n x n: a scalar would be broadcast to every entry, not put on the diagonal
    L = np.zeros((n, n)) if L is None else as_matrix("L", L, rows=n, cols=n)
    Q = None if Q is None else gain_matrix("Q", as_matrix("Q", Q, rows=n, cols=n))
    if not spectral_abscissa(A + L) < 0:
        raise ParameterError(
            describe("A + L", f"Hurwitz (the {what} must be stable)", (A + L).tolist())
        )
    positive("ts", ts)
    P = lyapunov(A + L, np.eye(n) if Q is None else Q)
    Phi, Gam = zoh_discretize(A + L, np.eye(n), ts)
    return dict(n=n, B=B, L=L, P=P, PB=P @ B, PhiT=Phi.T, GamT=Gam.T)


def _omega_bounds(bounds) -> tuple[float, float]:
    wl, wu = bounds
    if not 0 < wl < wu:
        raise ParameterError(describe("omega_bounds", "0 < low < high", bounds))
    return wl, wu


def _d_filter(D, K: float, omega_bounds, ts: float):
    """Validated ``D(s)`` of the augmented L1 filter and its ZOH ``(Phi, Gamma, C)``.

    ``C(s) = w K D/(1 + w K D)`` must be strictly proper, stable and have ``C(0) = 1`` for every
    ``w`` of the set (Eq. (10.8)-(10.9)); the set is sampled at 17 points, ends included.
    """
    A, B, C, Dd = as_ss(1.0 / _S if D is None else D, "D")
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise DimensionError(describe("D", "SISO", (C.shape[0], B.shape[1])))
    if np.any(Dd != 0) or A.shape[0] == 0:
        raise ParameterError(describe("D", "strictly proper (C(s) must be strictly proper)", D))
    for w in np.linspace(*omega_bounds, 17):
        Acl = A - w * K * B @ C
        if not spectral_abscissa(Acl) < 0:
            raise ParameterError(
                describe("D", f"such that C(s) is stable for omega = {w:g} (K = {K:g})", D)
            )
        c0 = float((-w * K * C @ np.linalg.solve(Acl, B))[0, 0])
        if abs(c0 - 1.0) > 1e-9:
            raise ParameterError(
                describe("D", f"with a pole at s = 0 so that C(0) = 1 (C(0) = {c0:.6g})", D)
            )
    Phi, Gam = zoh_discretize(A, B, ts)
    return Phi, Gam, C


@dataclass(frozen=True, kw_only=True)
class ActuatorModel:
    """Software copy of the nominal actuator: ``g_b = e^{-n ts s}/(tau s + 1) u_b`` (Eq. (12.64),
    (13.6)), the signal the quadrotor observers and laws use in place of ``u_b``.

    Exact ZOH of the lag driven by ``u_b`` delayed ``n`` ticks, as the command path applies it.
    The output at tick ``k`` is the model's state at ``k``. Parameters: ``tau`` (s),
    ``delay_samples`` ``n`` (int >= 0), ``ts`` (s); ``width`` the number of channels.
    """

    tau: float
    delay_samples: int = 1
    ts: float = 0.01
    width: int = 1

    def __post_init__(self):
        positive("tau", self.tau)
        positive("ts", self.ts)
        object.__setattr__(self, "_line", DelayLine(self.delay_samples, self.width))
        object.__setattr__(self, "_a", float(np.exp(-self.ts / self.tau)))

    def init(self, n_runs: int) -> dict:
        return {"line": self._line.init(n_runs), "m": np.zeros((n_runs, self.width))}

    def step(self, state: dict, u: np.ndarray) -> tuple[dict, np.ndarray]:
        line, ud = self._line.step(state["line"], u)
        m = state["m"]
        return {"line": line, "m": self._a * m + (1.0 - self._a) * ud}, m


@dataclass(frozen=True, kw_only=True)
class LinearBaseline:
    """``u_b = R(s) (r - C x)`` with a proper SISO ``R(s)``, discretised exactly (ZOH of the error).

    ``y`` is the measured state; ``C`` selects the regulated output.
    """

    R: object
    C: object
    ts: float = 0.001

    def __post_init__(self):
        positive("ts", self.ts)
        object.__setattr__(self, "_f", DiscreteLTI(self.R, self.ts))
        object.__setattr__(self, "_C", np.atleast_2d(np.asarray(self.C, float)))

    n_outputs = 1

    def init(self, n_runs: int):
        return {"x": self._f.init(n_runs)}

    def step(self, state, t, r, y):
        err = r - y @ self._C.T
        x, u = self._f.step(state["x"], err)
        return {"x": x}, u, {}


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
    """

    A: object
    B: object
    theta_law: AdaptiveLaw
    lambda_law: AdaptiveLaw
    L: object = None
    Q: object = None
    psi: Callable = _identity
    theta0: object = None
    lambda0: float = 0.0
    lambda_sign: float = 1.0
    P: object = None
    ts: float = 0.001

    def __post_init__(self):
        m = _predictor(self.A, self.B, self.L, self.Q, self.ts, "observer")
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
        object.__setattr__(self, "_m", dict(m, BT=B.T, th0=th0.reshape(N, 1)))

    @property
    def lyapunov_matrix(self) -> np.ndarray:
        """``P`` in use."""
        return self._m["P"]

    def init(self, n_runs: int) -> dict:
        m = self._m
        return {
            "x_hat": None,
            "theta": self.theta_law.init(n_runs, m["th0"]),
            "lambda": self.lambda_law.init(n_runs, [[self.lambda0]]),
        }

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
        new = {
            "theta": self.theta_law.step(state["theta"], self.ts, psi, ePB, e),
            "lambda": self.lambda_law.step(state["lambda"], self.ts, u_b, ePB, e),
            "x_hat": x_hat @ m["PhiT"] + (u_b @ m["BT"] - x @ m["L"].T) @ m["GamT"],
        }
        n_runs = x.shape[0]
        return new, u_a, {"x_hat": x_hat, "e": e, "theta": th.reshape(n_runs, -1), "lambda": lam}


@dataclass(frozen=True, kw_only=True)
class Augmented:
    """``u = u_b + enabled(t) u_a``: a baseline controller and an adaptive augmentation in parallel.

    Parameters
    ----------
    baseline : controller
        Any controller of the engine protocol (``step(state, t, r, y)``); treated as a black box.
    adaptive : AugmentedMRAC-like
        ``step(state, u_b, x) -> (state, u_a, extras)``.
    state_of : callable, optional
        Map from the measurement ``y`` to the state the adaptive part uses (default ``y``).
    engage : (float, float), optional
        Augmentation active on ``[t_on, t_off)`` (default always). The adaptive part keeps running
        while disengaged, so switching only adds or removes ``u_a``: bumpless in the baseline.
    input_model : block, optional
        ``init(n_runs)``/``step(state, u_b) -> (state, g_b)``, e.g. :class:`ActuatorModel`: the
        adaptive part then receives ``g_b`` in place of ``u_b`` (the quadrotor designs of Ch. 13
        use the nominal actuator's output, Eq. (13.6)).
    channels : tuple of int, optional
        Baseline outputs the adaptive part sees and augments (default all), e.g. ``(1, 2, 3)``:
        the three moments of ``[T, L, M, N]`` (the thrust is not adapted, Sec. 13.4).
    """

    baseline: object
    adaptive: object
    state_of: Callable = _identity
    engage: tuple[float, float] | None = None
    input_model: object = None
    channels: tuple[int, ...] | None = None

    def __post_init__(self):
        for name in ("baseline", "adaptive"):
            part = getattr(self, name)
            if not (
                callable(getattr(part, "init", None)) and callable(getattr(part, "step", None))
            ):
                raise ParameterError(
                    describe(name, "a controller with init(n_runs) and step(...)", part)
                )
        if self.engage is not None:
            if not (isinstance(self.engage, tuple | list) and len(self.engage) == 2):
                raise ParameterError(describe("engage", "a pair (t_on, t_off) in s", self.engage))
            t_on = number("engage[0] (t_on)", self.engage[0], lo=0.0, unit="s")
            t_off = self.engage[1]
            if not (isinstance(t_off, int | float) and t_off > t_on and t_off == t_off):
                raise ParameterError(
                    describe(
                        "engage",
                        "(t_on, t_off) with 0 <= t_on < t_off (inf: never off)",
                        self.engage,
                    )  # fmt: skip
                )
        if self.channels is not None and not (
            isinstance(self.channels, tuple | list)
            and self.channels
            and all(
                isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in self.channels
            )  # fmt: skip
        ):
            raise ParameterError(
                describe("channels", "a non-empty tuple of input indices >= 0", self.channels)
            )

    @property
    def n_outputs(self) -> int:
        return getattr(self.baseline, "n_outputs", 1)

    def init(self, n_runs: int) -> dict:
        st = {"baseline": self.baseline.init(n_runs), "adaptive": self.adaptive.init(n_runs)}
        if self.input_model is not None:
            st["input"] = self.input_model.init(n_runs)
        return st

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        sb, u_b, eb = self.baseline.step(state["baseline"], t, r, y)
        new = {"baseline": sb}
        ch = None if self.channels is None else list(self.channels)
        g_b = u_b if ch is None else u_b[:, ch]
        if self.input_model is not None:
            new["input"], g_b = self.input_model.step(state["input"], g_b)
        new["adaptive"], u_a, ea = self.adaptive.step(state["adaptive"], g_b, self.state_of(y))
        on = 1.0
        if self.engage is not None:
            on = float(self.engage[0] - 1e-9 <= t < self.engage[1] - 1e-9)
        if ch is None:
            u = u_b + on * u_a
        else:
            u = u_b.copy()
            u[:, ch] += on * u_a
        return new, u, {**eb, **ea, "u_b": u_b, "u_a": u_a}


@dataclass(frozen=True)
class AxisWise:
    """Independent single-input adaptive parts, one per channel (Sec. 13.4: one decoupled L1 per
    axis). Part ``i`` gets column ``i`` of ``u_b`` and of the state; extras are stacked by
    column in axis order.
    """

    parts: tuple

    def __post_init__(self):
        if len(self.parts) == 0:
            raise ParameterError(describe("parts", "at least one adaptive part", self.parts))

    def init(self, n_runs: int) -> dict:
        return {str(i): p.init(n_runs) for i, p in enumerate(self.parts)}

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        k = len(self.parts)
        if u_b.shape[1] != k or x.shape[1] != k:
            raise DimensionError(
                describe("u_b, x", f"with {k} columns (one per part)", (u_b.shape, x.shape))
            )
        new, ua, extras = {}, [], {}
        for i, p in enumerate(self.parts):
            new[str(i)], u_i, ex = p.step(state[str(i)], u_b[:, i : i + 1], x[:, i : i + 1])
            ua.append(u_i)
            for name, v in ex.items():
                extras.setdefault(name, []).append(v)
        stacked = {name: np.concatenate(v, axis=1) for name, v in extras.items()}
        return new, np.concatenate(ua, axis=1), stacked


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

    def __post_init__(self):
        pred = _predictor(self.A, self.B, self.L, self.Q, self.ts)
        n = pred["n"]
        if self.mode not in ("KD", "C"):
            raise ParameterError(describe("mode", "'KD' or 'C'", self.mode))
        if self.sign not in ("corrected", "printed"):
            raise ParameterError(describe("sign", "'corrected' or 'printed'", self.sign))
        positive("K", self.K)
        wl, wu = _omega_bounds(self.omega_bounds)
        g1, g2, g3, g4 = self.gammas
        law = interval_law(
            [
                (g1, wl, wu, 1),
                (g2, *self.lambda_bounds, 1),
                (g3, *self.theta_bounds, n),
                (g4, -self.sigma_bound, self.sigma_bound, 1),
            ],
            self.eps,
        )
        w0 = 0.5 * (wl + wu) if self.omega0 is None else self.omega0
        if not wl <= w0 <= wu:
            raise ParameterError(describe("omega0", f"inside omega_bounds [{wl}, {wu}]", w0))
        p0 = np.array(
            [w0, np.clip(0.0, *self.lambda_bounds)]
            + [float(np.clip(0.0, *self.theta_bounds))] * n
            + [0.0]
        )
        Dphi, Dgam, Dc = _d_filter(self.D, self.K, (wl, wu), self.ts)
        object.__setattr__(
            self,
            "_m",
            dict(
                pred,
                law=law,
                p0=p0,
                a=np.exp(-self.K * self.ts),
                DphiT=Dphi.T,
                DgamT=Dgam.T,
                DcT=Dc.T,
            ),
        )

    n_outputs = 1

    def init(self, n_runs: int) -> dict:
        m = self._m
        return {
            "x_hat": None,
            "p": m["law"].init(n_runs, m["p0"]),
            "u_a": np.zeros((n_runs, 1)),
            "x_D": np.zeros((n_runs, m["DphiT"].shape[0])),
        }

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        m = self._m
        x_hat = x if state["x_hat"] is None else state["x_hat"]
        e = x_hat - x
        ePB = e @ m["PB"]
        p = state["p"]["theta"][:, :, 0]  # [omega, lambda, theta..., sigma]
        u_a = state["u_a"]
        reg = np.concatenate([u_a, u_b, x, np.ones_like(u_a)], axis=1)
        eta = np.sum(p * reg, axis=1, keepdims=True)
        if self.sign == "corrected":
            p_new = m["law"].step(state["p"], self.ts, reg, ePB)
        else:  # printed (10.12): -Gamma Proj(., -e^T P B reg), the negated corrected rate
            rate = m["law"].rate(state["p"], reg, ePB)["theta"]
            p_new = {"theta": m["law"].projection.contain(state["p"]["theta"] - self.ts * rate)}
        x_D = state["x_D"]
        if self.mode == "KD":  # u_a = D(s)(-K eta), D exact for eta held over the period
            x_D = x_D @ m["DphiT"] - self.K * eta @ m["DgamT"]
            u_a_new = x_D @ m["DcT"]
        else:  # C(s) = K/(s + K), exact for its input held over the period
            v = -(eta - p[:, :1] * u_a) / p[:, :1]
            u_a_new = m["a"] * u_a + (1.0 - m["a"]) * v
        new = {
            "p": p_new,
            "u_a": u_a_new,
            "x_D": x_D,
            "x_hat": x_hat @ m["PhiT"] + ((u_b + eta) @ m["B"].T - x @ m["L"].T) @ m["GamT"],
        }
        n = m["n"]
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
            },
        )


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
    psi: Callable = _identity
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
        pred = _predictor(self.A, self.B, self.L, self.Q, self.ts)
        n = pred["n"]
        positive("K", self.K)
        positive("sigma_bound", self.sigma_bound)
        wl, wu = _omega_bounds(self.omega_bounds)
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


@dataclass(frozen=True, kw_only=True)
class AugmentedL1PiecewiseConstant:
    """Augmented L1 with the piecewise-constant law (the scheme of Sec. 13.5, Eq. (13.65)-(13.72)).

    Lumped uncertainty ``zeta`` (matched, input-gain error included) on ``x' = A x + B (g(u_b) +
    u_a + zeta)``; at every tick (period ``ts``) with ``zeta_hat`` held::

        x_hat'   = A x_hat + B g(u_b) + B (u_a + zeta_hat) + L e                         (13.67)
        h_k      = h_{k-1} - e_k,  h_0 = 0
        zeta_hat = -Phi^-1 e^{A_e ts} e_k + Phi^-1 h_k,  Phi = A_e^-1 (e^{A_e ts} - I) B   (13.70)
        u_a      = -C(s) zeta_hat,  C(s) = K/(s + K)                                     (13.72)

    ``A_e = A + L``. (13.71) prints ``+C(s) zeta_hat``: a sign slip (spec part 4 Sec. 10.4). No
    projection, no adaptation gain. ``B`` must be square and invertible (one input per state, as
    the quadrotor rate axes).

    Parameters
    ----------
    A, B : array_like
        ``(n, n)`` each, e.g. ``K_n A_n`` and ``K_n``.
    K : float
        Filter bandwidth, rad/s.
    L : array_like
        Predictor error feedback, ``A + L`` Hurwitz.
    g : callable, optional
        Nominal input map ``g_n(u_b)`` of the predictor (default identity).
    ts : float
        Controller period, s.
    """

    A: object
    B: object
    K: float
    L: object
    g: Callable = _identity
    ts: float = 0.01

    def __post_init__(self):
        A = np.atleast_2d(np.asarray(self.A, float))
        n = A.shape[0]
        B = np.atleast_2d(np.asarray(self.B, float))
        if B.shape != (n, n) or np.linalg.matrix_rank(B) != n:
            raise DimensionError(describe("B", f"square ({n}, {n}) and invertible", B.tolist()))
        L = np.atleast_2d(np.asarray(self.L, float))
        Ae = A + L
        if not spectral_abscissa(Ae) < 0:
            raise ParameterError(describe("A + L", "Hurwitz", Ae.tolist()))
        positive("K", self.K)
        positive("ts", self.ts)
        Ge, Gh = pwc_gains(Ae, B, self.ts)
        Pp, Gp = zoh_discretize(Ae, np.eye(n), self.ts)
        object.__setattr__(
            self,
            "_m",
            dict(
                n=n,
                B=B,
                L=L,
                Ge=Ge,
                Gh=Gh,
                PhiT=Pp.T,
                GamT=Gp.T,
                a=np.exp(-self.K * self.ts),
            ),
        )

    n_outputs = 1

    @property
    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """``(G_e, G_h)``, ``zeta_hat = G_e e + G_h h``: ``-Phi^-1 e^{A_e ts}``, ``Phi^-1``."""
        return self._m["Ge"], self._m["Gh"]

    def init(self, n_runs: int) -> dict:
        n = self._m["n"]
        return {"x_hat": None, "h": np.zeros((n_runs, n)), "u_a": np.zeros((n_runs, n))}

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        m = self._m
        x_hat = x if state["x_hat"] is None else state["x_hat"]
        e = x_hat - x
        h = state["h"] - e
        zeta = e @ m["Ge"].T + h @ m["Gh"].T
        u_a = state["u_a"]
        drive = (self.g(u_b) + u_a + zeta) @ m["B"].T - x @ m["L"].T
        new = {
            "x_hat": x_hat @ m["PhiT"] + drive @ m["GamT"],
            "h": h,
            "u_a": m["a"] * u_a - (1.0 - m["a"]) * zeta,  # C(s) exact for zeta held
        }
        return new, u_a, {"x_hat": x_hat, "e": e, "zeta": zeta}
