"""Backstepping attitude controller of thesis Sec. 13.7.1 (Eq. (13.73)-(13.85)).

::

    omega_r = E (alpha_r' + A_m1 alpha~)                                   (13.77)
    u = -A_n omega - K_n^{-1} [(E^{-1})^T alpha~ + H_n f(omega) - omega_r' - A_m2 omega~]   (13.78)

with ``alpha~ = alpha - alpha_r``, ``omega~ = omega - omega_r``. The reference and its derivative
come from the prefilter (``alpha_r' = w (r - alpha_r)`` is exact for a first-order filter);
``omega_r'`` is a backward difference at the controller period [A: the thesis used a numerical
derivative and reports its spikes]. It has no integral action, so a constant disturbance leaves a
steady-state error (Sec. 13.7.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.lti.discrete import saturate
from adaptflight.rigid_body import (
    AttitudeModel,
    euler_rate_matrix,
    euler_rate_matrix_inv,
    gyro_coupling,
)

__all__ = ["BacksteppingAttitude"]


@dataclass(frozen=True, kw_only=True)
class BacksteppingAttitude:
    """Nominal-model backstepping on the three attitude axes.

    Parameters
    ----------
    model : AttitudeModel
        Nominal model: ``K_n = 1/I``, ``A_n``, ``H_n`` (Eq. (12.51)-(12.53)); e.g.
        ``QuadrotorParams.attitude_model`` of the vehicle's design model.
    a_m1, a_m2 : float
        Diagonal design matrices ``A_m1 = a_m1 I``, ``A_m2 = a_m2 I`` (Eq. (13.85): -2.5, -5).
        Rule (13.84): ``|a_m1| < |a_m2| < min 1/tau = 10``.
    ts : float
        Controller period, s.
    prefilter_bandwidth : float, optional
        ``w`` of the reference filter, rad/s (``None``: the raw reference, ``alpha_r' = 0``).
    u_sat : float, optional
        Moment saturation, N m.
    angle_index, rate_index : tuple of 3 int
        Positions of the angles and rates in the measurement.
    """

    model: AttitudeModel
    a_m1: float = -2.5
    a_m2: float = -5.0
    ts: float = 0.01
    prefilter_bandwidth: float | None = 2 * math.pi
    u_sat: float | None = None
    angle_index: tuple[int, int, int] = (0, 1, 2)
    rate_index: tuple[int, int, int] = (3, 4, 5)

    n_outputs = 3

    def __post_init__(self):
        if not isinstance(self.model, AttitudeModel):
            raise ParameterError(describe("model", "an AttitudeModel", self.model))
        if not (self.a_m1 < 0 and self.a_m2 < 0):
            raise ParameterError(
                describe("a_m1, a_m2", "negative (Hurwitz A_m1, A_m2)", (self.a_m1, self.a_m2))
            )
        if self.prefilter_bandwidth is not None and not self.prefilter_bandwidth > 0:
            raise ParameterError(
                describe("prefilter_bandwidth", "None or > 0 (rad/s)", self.prefilter_bandwidth)
            )

    @property
    def satisfies_design_rule(self) -> bool:
        """Eq. (13.84) with ``lambda = min 1/tau = 10`` (tau in [0.05, 0.1])."""
        return abs(self.a_m1) < abs(self.a_m2) < 10.0

    def init(self, n_runs: int) -> dict:
        return {
            "alpha_r": np.zeros((n_runs, 3)),
            "w_r_prev": np.zeros((n_runs, 3)),
            "started": np.zeros((n_runs, 1)),
        }

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        m = self.model
        kn, an, hn = m.k_n, m.a_n, m.gyro
        ang = y[:, list(self.angle_index)]
        w = y[:, list(self.rate_index)]
        if self.prefilter_bandwidth is None:
            a_r, da_r = r, np.zeros_like(r)
            a_r_next = r
        else:
            wb = self.prefilter_bandwidth
            a_r = state["alpha_r"]
            da_r = wb * (r - a_r)
            e = math.exp(-wb * self.ts)  # exact ZOH step of the filter
            a_r_next = e * a_r + (1 - e) * r
        a_t = ang - a_r
        E = euler_rate_matrix(ang[:, 0], ang[:, 1])
        Ei = euler_rate_matrix_inv(ang[:, 0], ang[:, 1])
        w_r = np.einsum("rij,rj->ri", E, da_r + self.a_m1 * a_t)
        dw_r = state["started"] * (w_r - state["w_r_prev"]) / self.ts
        w_t = w - w_r
        inner = np.einsum("rji,rj->ri", Ei, a_t) + hn * gyro_coupling(w) - dw_r - self.a_m2 * w_t
        u = saturate(-an * w - inner / kn, self.u_sat)
        new = {"alpha_r": a_r_next, "w_r_prev": w_r, "started": np.ones_like(state["started"])}
        return new, u, {"r_f": a_r, "omega_ref": w_r}
