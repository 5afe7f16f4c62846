"""Augmented L1 piecewise constant (thesis Sec. 13.5 form, in the augmentation interface)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.augment.predictor import state_bound
from adaptflight.controllers.l1_pwc import pwc_gains
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.features import identity
from adaptflight.laws.validation import positive
from adaptflight.lti import spectral_abscissa
from adaptflight.lti.discrete import zoh_discretize

__all__ = ["AugmentedL1PiecewiseConstant"]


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
    zeta_bound : float or array_like (n,), optional
        ``|zeta_hat_i| <= zeta_bound_i`` (the thesis library's bound on the estimate). When it
        clips, ``h`` is reset to the value that gives the clipped estimate,
        ``h = G_h^-1 (zeta_hat - G_e e)`` (anti-windup): ``h`` cannot integrate an error the
        estimate may not follow, e.g. the predictor's excess over saturated motors.
    error_bound : float or array_like (n,), optional
        ``|x_hat_i - x_i| <= error_bound_i`` after each predictor update (the bound on the
        predictor state, relative to the last measurement).
    u_a_bound : float or array_like (n,), optional
        ``|u_a_i| <= u_a_bound_i``: the output of ``C(s)``, which is its state, so the clip is the
        filter's anti-windup.
    """

    A: object
    B: object
    K: float
    L: object
    g: Callable = identity
    ts: float = 0.01
    zeta_bound: object = None
    error_bound: object = None
    u_a_bound: object = None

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
        bounds = {name: state_bound(name, getattr(self, name), n)
                  for name in ("zeta_bound", "error_bound", "u_a_bound")}  # fmt: skip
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
                GhInv=np.linalg.inv(Gh),
                **bounds,
            ),
        )

    @property
    def bounded(self) -> bool:
        """Whether any of the bounds is set."""
        return any(getattr(self, k) is not None for k in ("zeta_bound", "error_bound", "u_a_bound"))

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
        zb = m["zeta_bound"]
        if zb is not None:
            clipped = np.clip(zeta, -zb, zb)
            hit = np.any(clipped != zeta, axis=1, keepdims=True)
            # anti-windup: the h that gives the clipped estimate (only where it clipped)
            h = np.where(hit, (clipped - e @ m["Ge"].T) @ m["GhInv"].T, h)
            zeta = clipped
        u_a = state["u_a"]
        drive = (self.g(u_b) + u_a + zeta) @ m["B"].T - x @ m["L"].T
        x_hat_new = x_hat @ m["PhiT"] + drive @ m["GamT"]
        if m["error_bound"] is not None:
            x_hat_new = np.clip(x_hat_new, x - m["error_bound"], x + m["error_bound"])
        u_a_new = m["a"] * u_a - (1.0 - m["a"]) * zeta  # C(s) exact for zeta held
        if m["u_a_bound"] is not None:
            u_a_new = np.clip(u_a_new, -m["u_a_bound"], m["u_a_bound"])
        new = {"x_hat": x_hat_new, "h": h, "u_a": u_a_new}
        return new, u_a, {"x_hat": x_hat, "e": e, "zeta": zeta}
