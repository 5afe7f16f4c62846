"""The base adaptive law of the library (thesis Eq. (16.1)-(16.5)) with composable options.

::

    theta' = Proj_Gamma( theta,  mu(|e|) (-psi e^T P B) + sum_i y_i )          P, DZ, RM
    Gamma  = constant, or Gamma(t) from a gain law                              K

Options: ``projection`` (P), ``dead_zone`` (DZ), ``modifications`` (RM, any additive term),
``gain`` (K, a time-varying gain such as :class:`~adaptflight.laws.CovarianceGain` or
:class:`KalmanGain`) and ``memory`` (a term fitted to recorded data of the plant:
:class:`~adaptflight.laws.QModification` or :class:`~adaptflight.laws.ConcurrentLearning`, with
the identification data the scheme supplies in ``ctx["ident"]``; see
:mod:`adaptflight.laws.memory`). The discrete
step is forward Euler at the controller period followed by the projection's containment, so the
estimate can never leave its set.

Shapes: ``theta`` ``(n_runs, N, m)``; ``psi`` ``(n_runs, N)``; ``ePB`` (the row ``e^T P B``)
``(n_runs, m)``; ``e`` ``(n_runs, n)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.projection import IntervalProjection
from adaptflight.laws.validation import gain_matrix, positive

__all__ = ["AdaptiveLaw", "CovarianceGain", "KalmanGain", "interval_law"]


@dataclass(frozen=True, kw_only=True)
class CovarianceGain:
    """Covariance adaptive gain with forgetting (Eq. (6.66)-(6.71))::

        Gamma' = alpha_1 Gamma - alpha_2 Gamma psi psi^T Gamma,  alpha_1 = alpha_10 (1 - |Gamma|/K)

    (spectral norm), so ``|Gamma|`` stays bounded by ``K`` (ref. [19] of the thesis).
    """

    alpha_10: float
    k_alpha: float
    alpha_2: float

    def __post_init__(self):
        positive("alpha_10", self.alpha_10)
        positive("k_alpha", self.k_alpha)
        positive("alpha_2", self.alpha_2, allow_zero=True)

    def effective(self, G: np.ndarray) -> np.ndarray:
        return G

    def rate(self, G: np.ndarray, psi: np.ndarray, e=None, ePB=None) -> np.ndarray:
        norm = np.linalg.norm(G, ord=2, axis=(1, 2))
        a1 = self.alpha_10 * (1 - norm / self.k_alpha)
        Gp = np.einsum("rij,rj->ri", G, psi)
        return a1[:, None, None] * G - self.alpha_2 * Gp[:, :, None] * Gp[:, None, :]


@dataclass(frozen=True, kw_only=True)
class KalmanGain:
    """Kalman-filter adaptive gain of the e- or sigma-modification (Sec. 6.3.1, Eq. (6.65))::

        theta' = -S R^-1 (psi e^T P B + sigma |e| theta)
        S'     = -sigma |e| S R^-1 S + Q_K

    The law's ``gamma`` is ``S(0)``; ``R`` and ``Q_K`` are ``(N, N)`` SPD (scalars allowed). Uses
    ``|e|`` as printed in (6.65) (``use_ePB=True`` switches to ``|e^T P B|`` of (6.9)).
    ``modification="sigma"`` is the same construction on the sigma-modification, the "any added
    term" of Eq. (6.60)-(6.64): ``|e|`` replaced by 1, so ``S`` tends to ``sqrt(Q_K R/sigma)``.
    """

    sigma: float
    q_k: object
    r: object = 1.0
    use_ePB: bool = False
    modification: str = "e"

    def __post_init__(self):
        positive("sigma", self.sigma)
        if self.modification not in ("e", "sigma"):
            raise ParameterError(describe("modification", "'e' or 'sigma'", self.modification))
        for name in ("q_k", "r"):
            v = getattr(self, name)
            gain_matrix(name, v) if np.ndim(v) else positive(name, v)

    def _mats(self, N):
        Q = gain_matrix("q_k", self.q_k, N)
        R = gain_matrix("r", self.r, N)
        return Q, np.linalg.inv(R)

    def _size(self, e, ePB):
        if self.modification == "sigma":
            return np.ones(ePB.shape[0])
        return np.linalg.norm(ePB if self.use_ePB else e, axis=1)

    def effective(self, S: np.ndarray) -> np.ndarray:
        return S @ self._mats(S.shape[1])[1]

    def leakage(self, theta, e, ePB):
        return -self.sigma * self._size(e, ePB)[:, None, None] * theta

    def rate(self, S: np.ndarray, psi: np.ndarray, e=None, ePB=None) -> np.ndarray:
        Q, Ri = self._mats(S.shape[1])
        size = self._size(e, ePB)
        return -self.sigma * size[:, None, None] * (S @ Ri @ S) + Q


@dataclass(frozen=True, kw_only=True)
class AdaptiveLaw:
    """``theta' = Proj_Gamma(theta, -mu psi e^T P B + modifications)``.

    Parameters
    ----------
    gamma : float, array_like (N,) or (N, N)
        Adaptation gain (symmetric positive definite); with ``gain`` it is ``Gamma(0)``.
    projection : BallProjection or IntervalProjection, optional
    dead_zone : DeadZone, optional
    modifications : tuple
        Terms with ``term(theta, psi, ePB, ctx) -> (y, scaled)``.
    gain : CovarianceGain or KalmanGain, optional
        Time-varying gain law.
    memory : QModification or ConcurrentLearning, optional
        Memory term (Sec. 6.2.7 / 6.2.10); needs a scheme that supplies ``ctx["ident"]``.
    run_gamma : array_like (n_runs,) or (n_runs, N), optional
        Per-run positive multiplier of a scalar or diagonal ``gamma`` (a gain sweep run as one
        batch): run ``i`` adapts with ``diag(run_gamma[i]) gamma``. Exact for element-wise
        (interval) projection or none, where ``Proj_Gamma`` is ``Gamma`` times the unit-gain
        projection component by component.
    """

    gamma: object
    projection: object = None
    dead_zone: object = None
    modifications: tuple = ()
    gain: object = None
    run_gamma: object = None
    memory: object = None

    def __post_init__(self):
        g = gain_matrix("gamma", self.gamma) if np.ndim(self.gamma) else None
        if g is None:
            positive("gamma", self.gamma)
        # validated once; a scalar gain stays a float (the cheap path of the hot loop)
        object.__setattr__(self, "_g", float(self.gamma) if g is None else g)
        object.__setattr__(self, "_cache", {})
        from adaptflight.laws.projection import IntervalProjection

        if (
            isinstance(self.projection, IntervalProjection)
            and g is not None
            and not np.allclose(g, np.diag(np.diag(g)))
        ):
            raise ParameterError(
                describe("gamma", "diagonal with an IntervalProjection", self.gamma)
            )
        if self.run_gamma is not None:
            rg = np.asarray(self.run_gamma, float)
            if rg.ndim not in (1, 2) or not np.all(np.isfinite(rg) & (rg > 0)):
                raise ParameterError(
                    describe(
                        "run_gamma",
                        "finite numbers > 0 of shape (n_runs,) or (n_runs, N)",
                        self.run_gamma,
                    )
                )
            if (
                self.gain is not None
                or not (self.projection is None or isinstance(self.projection, IntervalProjection))
                or (g is not None and not np.allclose(g, np.diag(np.diag(g))))
            ):
                raise ParameterError(
                    describe(
                        "run_gamma",
                        "used with a constant diagonal gamma and an IntervalProjection or none",
                        self.run_gamma,
                    )
                )
            object.__setattr__(self, "_rg", rg.reshape(rg.shape[0], -1, 1))
        if self.gain is not None and isinstance(self.projection, IntervalProjection):
            raise ParameterError(
                describe("gain", "None with an IntervalProjection (the element-wise projection is "
                         "defined for a constant diagonal Gamma; use a BallProjection)",
                         type(self.gain).__name__)
            )  # fmt: skip
        if self.memory is not None and not all(
            hasattr(self.memory, a) for a in ("init", "observe", "term")
        ):
            raise ParameterError(
                describe("memory", "None, QModification(...) or ConcurrentLearning(...)",
                         self.memory)
            )  # fmt: skip
        for m in self.modifications:
            if not (hasattr(m, "term") or hasattr(m, "update")):
                raise ParameterError(
                    describe("modifications", "objects with term() or update()", m)
                )

    def _projection_gain(self, N: int):
        """The gain in the form the projection takes: a float, the diagonal (element-wise
        projection) or the matrix; cached per regressor size."""
        key = ("proj", N)
        g = self._cache.get(key)
        if g is None:
            g = self._g
            if not isinstance(g, float):
                g = self._gamma(N)
                if isinstance(self.projection, IntervalProjection):
                    g = np.diag(g).copy()
            self._cache[key] = g
        return g

    @property
    def scalar_gain(self) -> float | None:
        """The gain as a float when ``gamma`` is a scalar, else None (a vector or matrix)."""
        return self._g if isinstance(self._g, float) else None

    def gain_diagonal(self, N: int) -> np.ndarray:
        """The diagonal ``(N,)`` of the constant gain: the scalar ``N`` times, or the diagonal of
        :meth:`gain_matrix` (what the element-wise projection and the per-estimate compiled and
        C laws use)."""
        g = self.scalar_gain
        return np.full(N, g) if g is not None else np.diag(self.gain_matrix(N)).copy()

    def gain_matrix(self, N: int) -> np.ndarray:
        """The constant gain as the ``(N, N)`` matrix ``Gamma`` (a scalar times the identity,
        a diagonal or the matrix given); validated once per ``N``."""
        return self._gamma(N)

    def _gamma(self, N: int) -> np.ndarray:
        G = self._cache.get(N)
        if G is None:
            G = gain_matrix("gamma", self.gamma, N)
            self._cache[N] = G
        return G

    def init(self, n_runs: int, theta0) -> dict:
        """State ``{"theta": (n_runs, N, m)[, "gamma": (n_runs, N, N)]}``; ``theta0`` is ``(N,)``,
        ``(N, m)`` or per run ``(n_runs, N, m)``."""
        t0 = np.asarray(theta0, dtype=float)
        if t0.ndim == 1:
            t0 = t0[:, None]
        if t0.ndim == 2:
            t0 = np.broadcast_to(t0, (n_runs, *t0.shape))
        if t0.ndim != 3 or t0.shape[0] != n_runs:
            raise DimensionError(
                describe("theta0", f"of shape (N,), (N, m) or ({n_runs}, N, m)", np.shape(theta0))
            )
        N = t0.shape[1]
        G = self._gamma(N)
        if self.run_gamma is not None and (
            self._rg.shape[0] != n_runs or self._rg.shape[1] not in (1, N)
        ):
            raise DimensionError(
                describe(
                    "run_gamma",
                    f"of shape ({n_runs},) or ({n_runs}, {N})",
                    np.shape(self.run_gamma),
                )
            )
        if self.projection is not None:
            self.projection.check_shape(t0.shape[1:])
        st = {"theta": t0.copy()}
        stateful = {
            str(i): m.init(t0) for i, m in enumerate(self.modifications) if hasattr(m, "update")
        }
        if stateful:
            st["mods"] = stateful
        if self.gain is not None:
            st["gamma"] = np.broadcast_to(G, (n_runs, N, N)).copy()
        if self.memory is not None:
            st["memory"] = self.memory.init(n_runs, N, t0.shape[2])
            st["memory"]["ts"] = None  # the data period, set by the first observation
        return st

    def gain_batch(self, state: dict) -> np.ndarray:
        """The adaptation gain in use, per run ``(n_runs, N, N)`` (``run_gamma`` included)."""
        theta = state["theta"]
        n_runs, N = theta.shape[:2]
        if self.gain is not None:
            G = self.gain.effective(state["gamma"])
        else:
            G = np.broadcast_to(self._gamma(N), (n_runs, N, N))
        if self.run_gamma is not None:
            G = G * self._rg  # diag(run_gamma) Gamma (Gamma diagonal)
        return G

    def rate(
        self,
        state: dict,
        psi: np.ndarray,
        ePB: np.ndarray,
        e: np.ndarray | None = None,
        ctx: dict | None = None,
    ) -> dict:
        """Time derivatives of the state (``theta`` and, with a gain law, ``gamma``)."""
        theta = state["theta"]
        N = theta.shape[1]
        if psi.shape != theta.shape[:2]:
            raise DimensionError(
                describe("psi", f"of shape {theta.shape[:2]} (n_runs, N)", psi.shape)
            )
        y = -psi[:, :, None] * ePB[:, None, :]
        if self.dead_zone is not None:
            if e is None:
                raise DimensionError(describe("e", "given with a dead zone", None))
            y = y * self.dead_zone.factor(np.linalg.norm(e, axis=1))[:, None, None]
        direct = None  # terms that enter theta' without Gamma (none: skip the add)
        if self.memory is not None:
            ms = state["memory"]
            if ms["ts"] is None:
                raise ParameterError(
                    describe("memory", "used in a scheme that supplies identification data "
                             "(ctx['ident'], e.g. DirectMRAC's theta_law)", self.memory)
                )  # fmt: skip
            term, scaled = self.memory.term(theta, psi, ms, self.gain_batch(state), ms["ts"])
            if term is not None and scaled:
                y = y + term
            elif term is not None:
                direct = term
        for i, m in enumerate(self.modifications):
            if hasattr(m, "update"):  # stateful terms enter theta' directly (K-modification)
                t_ = m.term_with(theta, state["mods"][str(i)], ctx["ts"])
                direct = t_ if direct is None else direct + t_
                continue
            term, scaled = m.term(theta, psi, ePB, ctx)
            if scaled:
                y = y + term
            else:
                direct = term if direct is None else direct + term
        out = {}
        if self.gain is not None:
            if hasattr(self.gain, "leakage"):
                if e is None:
                    raise DimensionError(describe("e", "given with a KalmanGain", None))
                y = y + self.gain.leakage(theta, e, ePB)
            G = self.gain.effective(state["gamma"])
            if self.projection is not None:
                dth = np.stack(
                    [
                        self.projection.apply(theta[i : i + 1], y[i : i + 1], G[i])[0]
                        for i in range(theta.shape[0])
                    ]
                )
            else:
                dth = np.einsum("rij,rjk->rik", G, y)
            out["gamma"] = self.gain.rate(state["gamma"], psi, e, ePB)
        elif self.projection is not None:
            dth = self.projection.apply(theta, y, self._projection_gain(N))
        elif isinstance(self._g, float):
            dth = self._g * y
        else:
            dth = np.einsum("ij,rjk->rik", self._g, y)
        if self.run_gamma is not None:
            dth = dth * self._rg
        out["theta"] = dth if direct is None else dth + direct
        return out

    def quadratic_gain(self, psi: np.ndarray) -> np.ndarray:
        """``psi^T Gamma psi`` per run ``(n_runs,)`` (``run_gamma`` included): the loop gain of
        the law through a scalar prediction error, for an implicit step of the coupled law."""
        if self.gain is not None:
            raise ParameterError(
                describe("gain", "None (a constant Gamma) for an implicit law step", self.gain)
            )
        gp = psi @ self._gamma(psi.shape[1]).T
        if self.run_gamma is not None:
            gp = gp * self._rg[:, :, 0]
        return np.sum(psi * gp, axis=1)

    def step(
        self,
        state: dict,
        ts: float,
        psi: np.ndarray,
        ePB: np.ndarray,
        e: np.ndarray | None = None,
        ctx: dict | None = None,
    ) -> dict:
        """Forward-Euler step of ``ts`` seconds; the projection's set is never left.

        With a ``memory`` term, ``ctx["ident"]`` (a dict of ``z``, ``g``, the held ``h``, ``Bp``,
        the data period ``ts`` and optionally ``psi_held``; :mod:`adaptflight.laws.memory`) is
        recorded first; the law's sub-steps within one period pass it once."""
        ident = None if ctx is None else ctx.get("ident")
        if self.memory is not None and ident is not None:
            ms = self.memory.observe(state["memory"], psi, ident)
            ms["ts"] = float(ident["ts"])
            state = {**state, "memory": ms}
        if "mods" in state:
            ctx = {**(ctx or {}), "ts": ts}
        r = self.rate(state, psi, ePB, e, ctx)
        new = {k: state[k] + ts * r[k] for k in r}
        if "memory" in state:
            new["memory"] = state["memory"]
        if "mods" in state:
            new["mods"] = {
                key: self.modifications[int(key)].update(ms, state["theta"], ts)
                for key, ms in state["mods"].items()
            }
        if self.projection is not None:
            new["theta"] = self.projection.contain(new["theta"])
        if "gamma" in new:
            new["gamma"] = 0.5 * (new["gamma"] + np.swapaxes(new["gamma"], 1, 2))
        return new


def interval_law(blocks, eps: float = 0.1, memory=None) -> AdaptiveLaw:
    """One element-wise projected law over stacked parameter groups.

    Parameters
    ----------
    blocks : iterable of (gamma, low, high, count)
        Per group: its gain (a float, or an array ``(n_runs,)`` giving each run its own gain, a
        gain sweep in one batch), its interval and its number of components.
    eps : float
        Projection tolerance.
    memory : QModification or ConcurrentLearning, optional
        Memory term of the stacked law.
    """
    lo, hi, cols = [], [], []
    for g, low, high, count in blocks:
        if not low <= high:
            raise ParameterError(describe("bounds", "an interval with low <= high", (low, high)))
        lo += [low] * count
        hi += [high] * count
        cols += [np.asarray(g, float)] * count
    n_runs = max((c.size for c in cols if c.ndim == 1), default=0)
    proj = IntervalProjection(low=lo, high=hi, eps=eps)
    if n_runs == 0:
        return AdaptiveLaw(gamma=np.array([float(c) for c in cols]), projection=proj, memory=memory)
    run = np.column_stack([np.broadcast_to(c, (n_runs,)) for c in cols])
    return AdaptiveLaw(gamma=np.ones(len(cols)), projection=proj, run_gamma=run, memory=memory)
