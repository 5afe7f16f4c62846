"""Three-axis cascaded attitude controller (thesis Sec. 12.2) and a hover controller for the 6-DOF.

The attitude cascade is the per-axis cascade of :mod:`cascade` with per-axis gains, batched as
three channels. The hover controller adds an altitude loop for the collective thrust; its gains
are not given by the thesis (its full simulator's position/velocity PIDs are external) [A].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.baseline.gains import THESIS_INNER_GAINS, THESIS_OUTER_GAINS, PIDGains
from adaptflight.controllers.baseline.pid import DiscretePID
from adaptflight.errors import ParameterError, describe
from adaptflight.lti.discrete import DiscreteLTI
from adaptflight.rigid_body import dcm_body_from_earth
from adaptflight.signals.references import prefilter_ss

__all__ = ["AttitudeCascade3", "HoverController"]

_AX = ("x", "y", "z")


@dataclass(frozen=True, kw_only=True)
class AttitudeCascade3:
    """Angle PD -> rate PID on roll, pitch and yaw.

    Parameters
    ----------
    outer, inner : tuple of 3 PIDGains
        Default Tables 12.3 / 12.2.
    ts : float
        Controller period, s.
    u_sat : float, optional
        Moment saturation per axis, N m.
    k_aw : float
        Anti-windup gain, 1/s.
    prefilter_bandwidth : float, optional
        Reference prefilter ``w/(s + w)`` on each angle, rad/s.
    angle_index, rate_index : tuple of 3 int
        Where the angles and body rates sit in the measurement vector (``(0, 1, 2)``,
        ``(3, 4, 5)`` for :class:`~adaptflight.plants.quadrotor.AttitudePlant3`).
    deficiency_index : tuple of 3 int, optional
        Where the moments the motors could not deliver sit in the measurement vector (the report
        of :class:`~adaptflight.controllers.allocation.WrenchAllocator` through
        :class:`~adaptflight.controllers.Allocated`, one tick old): the rate PIDs' anti-windup
        then acts on the delivered moments ``u - Delta``. Default: none, the thesis's
        loop, which sees only its own ``u_sat``.
    """

    outer: tuple[PIDGains, ...] = tuple(THESIS_OUTER_GAINS[a] for a in _AX)
    inner: tuple[PIDGains, ...] = tuple(THESIS_INNER_GAINS[a] for a in _AX)
    ts: float = 0.01
    u_sat: float | None = None
    k_aw: float = 0.01
    prefilter_bandwidth: float | None = None
    angle_index: tuple[int, int, int] = (0, 1, 2)
    rate_index: tuple[int, int, int] = (3, 4, 5)
    deficiency_index: tuple[int, int, int] | None = None

    n_outputs = 3

    def __post_init__(self):
        if len(self.outer) != 3 or len(self.inner) != 3:
            raise ParameterError(
                describe("outer/inner", "three PIDGains each", (len(self.outer), len(self.inner)))
            )
        pf = None
        if self.prefilter_bandwidth is not None:
            pf = DiscreteLTI(prefilter_ss(self.prefilter_bandwidth), self.ts)
        object.__setattr__(
            self,
            "_blocks",
            (
                DiscretePID(gains=tuple(self.outer), ts=self.ts),
                DiscretePID(gains=tuple(self.inner), ts=self.ts, u_sat=self.u_sat, k_aw=self.k_aw),
                pf,
            ),
        )

    @property
    def blocks(self) -> tuple:
        """``(outer PID, inner PID, prefilter DiscreteLTI or None)``, as the step runs them."""
        return self._blocks

    def init(self, n_runs: int) -> dict:
        outer, inner, pf = self._blocks
        st = {"outer": outer.init(n_runs), "inner": inner.init(n_runs)}
        if pf is not None:
            st["prefilter"] = np.zeros((n_runs, 3))
        return st

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        """``r``: angle references ``(n_runs, 3)``, rad. Returns moments ``(n_runs, 3)``."""
        outer, inner, pf = self._blocks
        new = {}
        if pf is not None:
            # the first-order SISO filter runs on each of the three channels
            xf, r_f = pf.step(state["prefilter"].reshape(-1, 1), r.reshape(-1, 1))
            new["prefilter"], r_f = xf.reshape(-1, 3), r_f.reshape(-1, 3)
        else:
            r_f = r
        ang = y[:, list(self.angle_index)]
        rates = y[:, list(self.rate_index)]
        new["outer"], w_ref, _ = outer.step(state["outer"], r_f - ang)
        d = None if self.deficiency_index is None else y[:, list(self.deficiency_index)]
        new["inner"], u, _ = inner.step(state["inner"], w_ref - rates, d)
        return new, u, {"r_f": r_f, "omega_ref": w_ref}


@dataclass(frozen=True, kw_only=True)
class HoverController:
    """Altitude hold and attitude cascade for :class:`~adaptflight.plants.quadrotor.Quadrotor6DOF`.

    Reference ``r = [altitude (m, up), roll, pitch, yaw (rad)]``; output ``[T, L, M, N]``::

        T = m (g + k_p (h_r - h) - k_d h') / (cos(phi) cos(theta))

    Parameters
    ----------
    mass, g : float
        Nominal mass (kg) and gravity used by the thrust law.
    k_p, k_d : float
        Altitude gains, 1/s^2 and 1/s ([A] 4 and 3: a well-damped 2 rad/s loop).
    attitude : AttitudeCascade3
        Angles at 6:9 and rates at 9:12 of the 6-DOF output.
    """

    mass: float = 1.5
    g: float = 9.81
    k_p: float = 4.0
    k_d: float = 3.0
    attitude: AttitudeCascade3 = AttitudeCascade3(angle_index=(6, 7, 8), rate_index=(9, 10, 11))

    n_outputs = 4

    def __post_init__(self):
        for name in ("mass", "g", "k_p", "k_d"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(describe(name, "a finite number >= 0", v))

    def init(self, n_runs: int) -> dict:
        return {"attitude": self.attitude.init(n_runs)}

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        ang = y[:, 6:9]
        T = dcm_body_from_earth(ang[:, 0], ang[:, 1], ang[:, 2])
        v_e = np.einsum("rji,rj->ri", T, y[:, 3:6])  # earth-frame velocity
        h, hdot = -y[:, 2], -v_e[:, 2]
        tilt = np.maximum(np.cos(ang[:, 0]) * np.cos(ang[:, 1]), 0.2)
        thrust = self.mass * (self.g + self.k_p * (r[:, 0] - h) - self.k_d * hdot) / tilt
        att, moments, extras = self.attitude.step(state["attitude"], t, r[:, 1:4], y)
        u = np.concatenate([thrust[:, None], moments], axis=1)
        return {"attitude": att}, u, extras
