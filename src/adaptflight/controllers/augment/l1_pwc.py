"""Augmented L1 piecewise constant (thesis Sec. 13.5 form, in the augmentation interface)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.augment._common import _identity
from adaptflight.controllers.l1_pwc import pwc_gains
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws._validate import positive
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
