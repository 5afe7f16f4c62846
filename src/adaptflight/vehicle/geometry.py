"""Rotor geometry of a multirotor: hub positions and spin directions, and the wrench matrix.

Body frame FRD (x forward, y right, z down). Rotor ``i`` at ``(x_i, y_i)`` thrusts along
``-z_B``; its reaction torque about ``z_B`` is ``d_i K_Q Omega_i^2`` with ``d_i = +1`` for a rotor
spinning counter-clockwise seen from above (PX4's ``CA_ROTORi_KM > 0``) and ``-1`` clockwise.
The moment of rotor ``i``'s thrust ``T_i`` is ``r_i x (0, 0, -T_i) = (-y_i T_i, x_i T_i, 0)``
(PX4 ``ActuatorEffectivenessRotors::computeEffectivenessMatrix``, the same cross product).

:func:`thesis_quad_x` is the thesis's numbering (1 front-left, 2 front-right, 3 rear-right,
4 rear-left; directions ``-, +, -, +``), which reproduces ``chi`` of Eq. (11.30).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["RotorGeometry", "hex_x", "octo_x", "px4_quad_x", "thesis_quad_x", "wrench_matrix"]


@dataclass(frozen=True, kw_only=True)
class RotorGeometry:
    """Hub positions ``(x, y)`` in m (FRD) and spin directions (+1 CCW, -1 CW seen from above).

    Parameters
    ----------
    positions : sequence of (float, float)
        One ``(x_i, y_i)`` per rotor, m; at least 4 rotors.
    directions : sequence of int
        ``+1`` (counter-clockwise) or ``-1`` (clockwise) per rotor.
    name : str
        Label for reports.
    """

    positions: tuple[tuple[float, float], ...]
    directions: tuple[int, ...]
    name: str = "custom"

    def __post_init__(self):
        pos = np.asarray(self.positions, dtype=float)
        if pos.ndim != 2 or pos.shape[1] != 2 or pos.shape[0] < 4 or not np.all(np.isfinite(pos)):
            raise ParameterError(
                describe("positions", "at least 4 finite (x, y) hub positions in m", self.positions)
            )
        if len(self.directions) != pos.shape[0] or any(d not in (1, -1) for d in self.directions):
            raise ParameterError(
                describe(
                    "directions",
                    f"{pos.shape[0]} values, each +1 (CCW) or -1 (CW)",
                    self.directions,
                )  # fmt: skip
            )
        # thrust, roll, pitch and yaw must be independent (the allocation inverts them): rows
        # [1, -y, x, d] of the wrench matrix without its constants, rank 4
        W = np.stack([np.ones(len(pos)), -pos[:, 1], pos[:, 0], np.asarray(self.directions)])
        scale = max(1.0, float(np.abs(pos).max()))
        rank = int(np.linalg.matrix_rank(W / np.array([[1.0], [scale], [scale], [1.0]]),
                                         tol=1e-9))  # fmt: skip
        if rank < 4:
            raise ParameterError(
                describe(
                    "positions, directions",
                    "hubs and spins giving independent thrust, roll, pitch and yaw (a wrench "
                    f"matrix of rank 4; this one has rank {rank}: hubs all at one point or on "
                    "one line, or spins that give no yaw)",
                    (self.positions, self.directions),
                )
            )
        object.__setattr__(self, "positions", tuple(tuple(map(float, p)) for p in pos))
        object.__setattr__(self, "directions", tuple(int(d) for d in self.directions))

    @property
    def n_rotors(self) -> int:
        return len(self.directions)

    @property
    def xy(self) -> np.ndarray:
        """Hub positions, shape (n_rotors, 2), m."""
        return np.asarray(self.positions)

    @property
    def spin(self) -> np.ndarray:
        """Spin directions, shape (n_rotors,)."""
        return np.asarray(self.directions, dtype=float)


def thesis_quad_x(arm: float) -> RotorGeometry:
    """The thesis's X quadrotor (Eq. (11.30)): 1 FL, 2 FR, 3 RR, 4 RL; directions -, +, -, +."""
    a = arm / math.sqrt(2.0)
    return RotorGeometry(
        positions=((a, -a), (a, a), (-a, a), (-a, -a)), directions=(-1, 1, -1, 1), name="thesis X"
    )


def px4_quad_x(arm: float) -> RotorGeometry:
    """PX4's quad X numbering (``CA_AIRFRAME`` multirotor, SYS_AUTOSTART 4001 x500): 1 front-right
    CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW."""
    a = arm / math.sqrt(2.0)
    return RotorGeometry(
        positions=((a, a), (-a, -a), (a, -a), (-a, a)), directions=(1, 1, -1, -1), name="PX4 quad X"
    )


def hex_x(arm: float) -> RotorGeometry:
    """Hexarotor X (PX4 numbering: 1 right CW, then alternate around the hub): arms at
    90, 270, 330, 150, 30, 210 deg from forward, directions CW, CCW, CW, CCW, CCW, CW."""
    ang = np.radians([90.0, 270.0, 330.0, 150.0, 30.0, 210.0])
    pos = tuple((arm * math.cos(a), arm * math.sin(a)) for a in ang)
    return RotorGeometry(positions=pos, directions=(-1, 1, -1, 1, 1, -1), name="hex X")


def wrench_matrix(xy, spin, k_thrust, k_torque) -> np.ndarray:
    """``[T, L, M, N] = W [Omega_i^2]``, batched over the leading axis of ``xy`` / the gains.

    Parameters
    ----------
    xy : array, shape (n_runs, n_rotors, 2) or (n_rotors, 2)
    spin : array, shape (n_rotors,)
    k_thrust, k_torque : float or array (n_runs,)
        ``K_T`` (N/(rad/s)^2) and ``K_Q`` (N m/(rad/s)^2).

    Returns
    -------
    array, shape (n_runs, 4, n_rotors) (or (4, n_rotors) unbatched)
    """
    xy = np.asarray(xy, float)
    kt = np.asarray(k_thrust, float)[..., None]
    kq = np.asarray(k_torque, float)[..., None]
    ones = np.ones(xy.shape[:-1])
    return np.stack(
        [kt * ones, -xy[..., 1] * kt, xy[..., 0] * kt, kq * np.asarray(spin, float) * ones], axis=-2
    )


def octo_x(arm: float) -> RotorGeometry:
    """Octorotor X (PX4 numbering of ``octo_x``): arms at 22.5, 202.5, 67.5, 157.5, 337.5,
    247.5, 112.5, 292.5 deg from forward, directions CCW, CCW, CW, CW, CW, CW, CCW, CCW."""
    ang = np.radians([22.5, 202.5, 67.5, 157.5, 337.5, 247.5, 112.5, 292.5])
    pos = tuple((arm * math.cos(a), arm * math.sin(a)) for a in ang)
    return RotorGeometry(positions=pos, directions=(1, 1, -1, -1, -1, -1, 1, 1), name="octo X")
