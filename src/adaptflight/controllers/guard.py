"""Approximation-domain guard (thesis Sec. 5.3, Eq. (5.9)-(5.14)): blend a controller with a
sliding-mode term outside the domain ``|x| <= R`` where the network approximates the uncertainty.

::

    u = g(x) + K_r (1 - mu(x)) r + mu(x) u_smc,   u_smc = +K_smc sgn(B^T P e)

with ``mu`` the modulation function (0 inside ``delta R``, 1 outside ``R``) and ``e = x_n - x``
(the Ch. 4 convention: the sign of (5.10), written for ``x - x_ref``, flips; spec E13). The wrapped
controller supplies ``g(x) + K_r r`` and its error ``e`` (extras ``"e"``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.laws.features import ModulationFunction
from adaptflight.laws.validation import positive

__all__ = ["SlidingModeGuard"]


@dataclass(frozen=True, kw_only=True)
class SlidingModeGuard:
    """Parameters
    ----------
    controller : DirectMRAC-like
        Inner adaptive controller (``step`` returns extras with ``"e"``; attributes ``P`` and the
        input matrix ``B`` through ``controller.B``).
    modulation : ModulationFunction
        ``mu(x)`` of Eq. (5.14).
    k_smc : float
        ``K_smc`` of Eq. (5.12) (>= K_r,max r_max + eps_max).
    feedforward_gain : float
        ``K_r`` whose ``r`` term is faded out (``(1 - mu) K_r r``), Eq. (5.13).
    """

    controller: object
    modulation: ModulationFunction
    k_smc: float
    feedforward_gain: float

    def __post_init__(self):
        positive("k_smc", self.k_smc)
        if not hasattr(self.controller, "P"):
            raise ParameterError(
                describe("controller", "an MRAC with a Lyapunov matrix P", self.controller)
            )

    @property
    def n_outputs(self) -> int:
        return self.controller.n_outputs

    def init(self, n_runs: int):
        return self.controller.init(n_runs)

    def step(self, state, t, r, y):
        st, u_in, extras = self.controller.step(state, t, r, y)
        mu = self.modulation(y)[:, None]
        B = np.asarray(self.controller.B, float).reshape(y.shape[1], -1)
        s = np.sign(extras["e"] @ (self.controller.P @ B))
        u = u_in - mu * self.feedforward_gain * r + mu * self.k_smc * s
        return st, u, {**extras, "mu": mu}
