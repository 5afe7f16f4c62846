"""Position and velocity loops around the attitude cascade, for the full 6-DOF vehicle (Sec. 13.4).

The thesis's full simulator (its ref. [24]) has position and velocity PID loops whose gains are
not given [A]. This design keeps the usual bandwidth separation below the attitude loop (outer
crossover 1.51 rad/s, Table 12.5)::

    v_ref  = k_pos (p_ref - p)                           earth frame (NED), per axis
    a_cmd  = PI_v (v_ref - v)                            m/s^2
    theta_ref = -(a_N cos psi + a_E sin psi) / g,  phi_ref = (-a_N sin psi + a_E cos psi) / g
    T      = m (g - a_D) / (cos phi cos theta)           collective thrust, N

Horizontal: ``k_pos = 0.3`` 1/s, velocity PI ``0.6 + 0.05/s`` (crossover ~0.6 rad/s, 2.5x
below the attitude loop's 1.51 rad/s); vertical: ``k_pos = 2.0``, PI ``4.0 + 1.0/s`` (thrust acts
directly, only the motor lag in the way: a 1 m climb overshoots 0.2 %); tilt commands limited
to 0.35 rad. Reference ``r = [N, E, D (m), psi (rad)]``; output ``[T, L, M, N]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.baseline.attitude3 import AttitudeCascade3
from adaptflight.controllers.baseline.gains import PIDGains
from adaptflight.controllers.baseline.pid import DiscretePID
from adaptflight.errors import ParameterError, describe
from adaptflight.rigid_body import dcm_body_from_earth

__all__ = ["PositionController", "PositionLoops"]

# the module docstring's gains [A]
_K_POS = (0.3, 0.3, 2.0)
_VELOCITY = (PIDGains(k_p=0.6, k_i=0.05), PIDGains(k_p=0.6, k_i=0.05), PIDGains(k_p=4.0, k_i=1.0))


@dataclass(frozen=True, kw_only=True)
class PositionLoops:
    """The position and velocity loops alone (module docstring): ``r = [N, E, D, psi]`` and the
    12 rigid-body outputs in, attitude references ``(phi, theta, psi)`` (rad) and the collective
    thrust (N) out. The outer stage of :class:`PositionController` and of the autopilot
    baselines (:mod:`~adaptflight.controllers.baseline.px4`, ``.ardupilot``), whose own position
    controllers are outside this library [A].

    Parameters: as :class:`PositionController` (``mass``, ``g``, ``k_pos``, ``velocity``,
    ``tilt_max``, ``ts``).
    """

    mass: float = 1.5
    g: float = 9.81
    k_pos: tuple[float, float, float] = _K_POS
    velocity: tuple[PIDGains, PIDGains, PIDGains] = _VELOCITY
    tilt_max: float = 0.35
    ts: float = 0.01

    def __post_init__(self):
        for name in ("mass", "g", "tilt_max", "ts"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(describe(name, "a finite number > 0", v))
        if len(self.k_pos) != 3 or min(self.k_pos) < 0:
            raise ParameterError(describe("k_pos", "three gains >= 0", self.k_pos))
        object.__setattr__(self, "_vel", DiscretePID(gains=tuple(self.velocity), ts=self.ts))

    @property
    def velocity_pid(self):
        """The velocity loop's :class:`~adaptflight.controllers.baseline.DiscretePID`."""
        return self._vel

    def init(self, n_runs: int) -> dict:
        return self._vel.init(n_runs)

    @staticmethod
    def earth_velocity(y: np.ndarray) -> np.ndarray:
        """The earth-frame (NED) velocity ``(n_runs, 3)`` of the 6-DOF output ``y``:
        ``T_BE^T V_b``."""
        ang = y[:, 6:9]
        T = dcm_body_from_earth(ang[:, 0], ang[:, 1], ang[:, 2])
        return np.einsum("rji,rj->ri", T, y[:, 3:6])

    def velocity_setpoint(self, r: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The position loop's velocity setpoint ``k_pos (p_ref - p)``, NED, ``(n_runs, 3)``."""
        return np.asarray(self.k_pos) * (r[:, :3] - y[:, :3])

    def step(self, state, r: np.ndarray, y: np.ndarray):
        """Returns ``(state, att_ref (n_runs, 3) rad, thrust (n_runs,) N)``."""
        ang = y[:, 6:9]
        vel, a, _ = self._vel.step(state, self.velocity_setpoint(r, y) - self.earth_velocity(y))
        psi = r[:, 3]
        c, s = np.cos(psi), np.sin(psi)
        lim = self.tilt_max
        theta_ref = np.clip(-(a[:, 0] * c + a[:, 1] * s) / self.g, -lim, lim)
        phi_ref = np.clip((-a[:, 0] * s + a[:, 1] * c) / self.g, -lim, lim)
        tilt = np.maximum(np.cos(ang[:, 0]) * np.cos(ang[:, 1]), 0.2)
        thrust = self.mass * (self.g - a[:, 2]) / tilt
        return vel, np.stack([phi_ref, theta_ref, psi], axis=1), thrust


@dataclass(frozen=True, kw_only=True)
class PositionController:
    """Position -> velocity -> attitude cascade -> ``[T, L, M, N]`` for ``Quadrotor6DOF``.

    Parameters
    ----------
    mass, g : float
        Nominal mass (kg) and gravity (m/s^2) of the thrust law.
    k_pos : (float, float, float)
        Position gains N, E, D, 1/s.
    velocity : (PIDGains, PIDGains, PIDGains)
        Velocity PI per axis (acceleration per m/s).
    tilt_max : float
        Limit of the roll and pitch commands, rad.
    attitude : AttitudeCascade3
        The thesis's attitude cascade (angles at 6:9, rates at 9:12 of the 6-DOF output).
    ts : float
        Period, s.
    """

    mass: float = 1.5
    g: float = 9.81
    k_pos: tuple[float, float, float] = _K_POS
    velocity: tuple[PIDGains, PIDGains, PIDGains] = _VELOCITY
    tilt_max: float = 0.35
    attitude: AttitudeCascade3 = AttitudeCascade3(angle_index=(6, 7, 8), rate_index=(9, 10, 11))
    ts: float = 0.01

    n_outputs = 4

    def __post_init__(self):
        loops = PositionLoops(
            mass=self.mass, g=self.g, k_pos=self.k_pos, velocity=self.velocity,
            tilt_max=self.tilt_max, ts=self.ts,
        )  # fmt: skip
        object.__setattr__(self, "_loops", loops)

    @property
    def loops(self) -> PositionLoops:
        """The position and velocity loops this controller runs before its attitude cascade."""
        return self._loops

    def init(self, n_runs: int) -> dict:
        return {"vel": self._loops.init(n_runs), "attitude": self.attitude.init(n_runs)}

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        vel, att_ref, thrust = self._loops.step(state["vel"], r, y)
        att, moments, extras = self.attitude.step(state["attitude"], t, att_ref, y)
        u = np.concatenate([thrust[:, None], moments], axis=1)
        return {"vel": vel, "attitude": att}, u, {**extras, "attitude_ref": att_ref}
