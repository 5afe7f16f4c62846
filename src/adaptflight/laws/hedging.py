"""Hedging the reference model against the actuator (thesis Sec. 6.4.1-6.4.2).

Two components with explicit state, used by the MRAC schemes' reference model and by the
augmented schemes' observer / predictor (``hedge=``):

* :class:`ControlDeficiencyHedge` -- the control deficiency ``Delta u = g_hat(u) - u`` of an
  actuator model ``g_hat``: a saturation (Eq. (6.79)), a rate limit, and linear dynamics
  ``C_act(s)`` (Eq. (6.81)-(6.82), ``Delta u = (C_act(s) - 1) u``), applied in that order. The
  reference model gets ``B Delta u`` (Eq. (6.77)), which hides the actuator from the adaptation
  (Eq. (6.78)).
* :class:`PseudoControlHedge` -- pseudo-control hedging (Eq. (6.86)-(6.87)): the reference model
  gets ``-Delta v = f_hat(x, g_hat(u)) - f_hat(x, u)`` for a model ``f_hat`` of the state
  derivative; with ``f_hat = A x + B u`` this is the control-deficiency hedge.

Both step once per controller period, with ``u`` the command of that period; ``step`` returns the
new state, the term added to the model's derivative ``(n_runs, n)`` and the modelled actuator
output ``g_hat(u)`` ``(n_runs, m)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight._limits import check_limit, limited
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import positive

__all__ = ["ControlDeficiencyHedge", "PseudoControlHedge", "as_hedge"]


@dataclass(frozen=True, kw_only=True)
class ControlDeficiencyHedge:
    """Actuator model ``g_hat`` and its deficiency ``Delta u = g_hat(u) - u``.

    Parameters
    ----------
    saturation : float or array_like (m,), optional
        ``|g| <= saturation`` (position limit, units of ``u``).
    rate_limit : float or array_like (m,), optional
        ``|g'| <= rate_limit`` (units of ``u`` per s); the limiter's output moves by at most
        ``rate_limit ts`` per period.
    dynamics : LTI-like, optional
        ``C_act(s)``: SISO, proper, stable, ``C_act(0) = 1``; applied to each input channel,
        discretised exactly (ZOH) at the controller period.
    ts : float
        Controller period, s.

    The model starts at rest at zero (the limiter's output and the state of ``C_act``), as an
    actuator that is off before the first command.
    """

    saturation: object = None
    rate_limit: object = None
    dynamics: object = None
    ts: float = 0.01

    def __post_init__(self):
        positive("ts", self.ts)
        for name in ("saturation", "rate_limit"):
            check_limit(name, getattr(self, name))
        mats = None
        if self.dynamics is not None:
            from adaptflight.lti import as_ss, spectral_abscissa
            from adaptflight.lti.discrete import zoh_discretize

            A, B, C, D = as_ss(self.dynamics, "dynamics")
            if B.shape[1] != 1 or C.shape[0] != 1:
                raise DimensionError(describe("dynamics", "SISO", (C.shape[0], B.shape[1])))
            if A.shape[0] and not spectral_abscissa(A) < 0:
                raise ParameterError(describe("dynamics", "stable", self.dynamics))
            dc = float((D - C @ np.linalg.solve(A, B))[0, 0]) if A.shape[0] else float(D[0, 0])
            if abs(dc - 1.0) > 1e-9:
                raise ParameterError(
                    describe("dynamics", f"with DC gain 1 (C_act(0) = {dc:.6g})", self.dynamics)
                )
            Phi, Gam = zoh_discretize(A, B, self.ts)
            mats = (Phi.T.copy(), Gam[:, 0].copy(), C[0].copy(), float(D[0, 0]))
        object.__setattr__(self, "_mats", mats)

    def init(self, n_runs: int, m: int) -> dict:
        nx = 0 if self._mats is None else self._mats[0].shape[0]
        return {"g": np.zeros((n_runs, m)), "xc": np.zeros((n_runs, m, nx))}

    def model(self, state: dict, u: np.ndarray) -> tuple[dict, np.ndarray]:
        """``(new_state, g_hat(u))`` for the command ``u`` ``(n_runs, m)`` of this period."""
        v = limited(u, state["g"], self.saturation, self.rate_limit, self.ts)
        new = {"g": v, "xc": state["xc"]}
        if self._mats is None:
            return new, v
        PhiT, gam, c, d = self._mats
        xc = state["xc"]
        out = xc @ c + d * v  # output with the state at the period's start (held input)
        new["xc"] = xc @ PhiT + v[:, :, None] * gam
        return new, out

    def step(self, state: dict, u: np.ndarray, x: np.ndarray, B: np.ndarray):
        """``(new_state, B Delta u, g_hat(u))``."""
        new, g = self.model(state, u)
        return new, (g - u) @ B.T, g


@dataclass(frozen=True, kw_only=True)
class PseudoControlHedge:
    """Pseudo-control hedging (Eq. (6.86)-(6.87)).

    Parameters
    ----------
    f_hat : callable
        ``f_hat(x, u) -> (n_runs, n)``, the model of the state derivative the controller inverts
        (for an MRAC reference model ``A_n x + B u``; any nonlinear model otherwise).
    actuator : ControlDeficiencyHedge
        The actuator model ``g_hat`` (or a measured actuator output, through the same object).
    """

    f_hat: Callable
    actuator: ControlDeficiencyHedge

    def __post_init__(self):
        if not callable(self.f_hat):
            raise ParameterError(describe("f_hat", "a callable f_hat(x, u)", self.f_hat))
        if not isinstance(self.actuator, ControlDeficiencyHedge):
            raise ParameterError(
                describe("actuator", "a ControlDeficiencyHedge", type(self.actuator).__name__)
            )

    def init(self, n_runs: int, m: int) -> dict:
        return self.actuator.init(n_runs, m)

    def delta_v(self, x: np.ndarray, u: np.ndarray, g: np.ndarray) -> np.ndarray:
        """``Delta v = f_hat(x, u) - f_hat(x, g_hat(u))`` (Eq. (6.86))."""
        return np.asarray(self.f_hat(x, u), float) - np.asarray(self.f_hat(x, g), float)

    def step(self, state: dict, u: np.ndarray, x: np.ndarray, B: np.ndarray):
        """``(new_state, -Delta v, g_hat(u))``: the model's derivative gets ``-Delta v``."""
        new, g = self.actuator.model(state, u)
        return new, -self.delta_v(x, u, g), g


@dataclass(frozen=True)
class _StaticHedge:
    """The legacy ``hedge=f`` of :class:`~adaptflight.controllers.DirectMRAC`: ``g_hat = f``."""

    f: Callable

    def init(self, n_runs: int, m: int) -> dict:
        return {}

    def step(self, state: dict, u: np.ndarray, x: np.ndarray, B: np.ndarray):
        g = np.asarray(self.f(u), float)
        return state, (g - u) @ B.T, g


def as_hedge(name: str, hedge):
    """A hedge object from ``None``, a callable ``f(u)`` or a hedge component."""
    if hedge is None:
        return None
    if isinstance(hedge, ControlDeficiencyHedge | PseudoControlHedge):
        return hedge
    if callable(hedge):
        return _StaticHedge(hedge)
    raise ParameterError(
        describe(name, "None, a callable f(u), ControlDeficiencyHedge or PseudoControlHedge",
                 hedge)
    )  # fmt: skip
