"""Rigid-body kinematics and the nominal attitude model, shared by plants and controllers.

Frames and Euler angles follow the 3-2-1 (yaw-pitch-roll) convention, NED (thesis Sec. 11.1).
This module sits below both ``plants`` and ``controllers``, so a controller that needs the frame
kinematics or a nominal model never imports a plant. All functions are batched: angles of shape
``(n_runs,)`` give matrices ``(n_runs, 3, 3)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.validate import number

__all__ = [
    "AttitudeModel",
    "dcm_body_from_earth",
    "euler_rate_matrix",
    "euler_rate_matrix_inv",
    "gyro_coupling",
]


@dataclass(frozen=True, kw_only=True)
class AttitudeModel:
    """The nominal attitude dynamics a model-based controller is designed on (Eq. (12.51)-(12.53)):
    ``omega' = A_n omega + H_n f(omega) + K_n u`` per body axis.

    Parameters
    ----------
    inertia : (float, float, float)
        ``(Ixx, Iyy, Izz)``, kg m^2.
    damping : (float, float, float)
        ``A_n`` per axis, 1/s (negative: aerodynamic damping).
    """

    inertia: tuple[float, float, float]
    damping: tuple[float, float, float]

    def __post_init__(self):
        for name in ("inertia", "damping"):
            v = getattr(self, name)
            if not (isinstance(v, tuple | list) and len(v) == 3):
                raise ParameterError(describe(name, "three values (x, y, z)", v))
        for i, v in enumerate(self.inertia):
            number(f"inertia[{i}]", v, lo=0.0, lo_open=True, unit="kg m^2")
        for i, v in enumerate(self.damping):
            number(f"damping[{i}]", v, unit="1/s")

    @property
    def k_n(self) -> np.ndarray:
        """``K_n = 1/I`` per axis, 1/(kg m^2)."""
        return 1.0 / np.asarray(self.inertia, float)

    @property
    def a_n(self) -> np.ndarray:
        """``A_n`` per axis, 1/s."""
        return np.asarray(self.damping, float)

    @property
    def gyro(self) -> np.ndarray:
        """``H_n``: ``((Iyy-Izz)/Ixx, (Izz-Ixx)/Iyy, (Ixx-Iyy)/Izz)`` (Eq. (12.16))."""
        ixx, iyy, izz = self.inertia
        return np.array([(iyy - izz) / ixx, (izz - ixx) / iyy, (ixx - iyy) / izz])


def dcm_body_from_earth(phi, theta, psi) -> np.ndarray:
    """``T_BE = R_X(phi) R_Y(theta) R_Z(psi)`` (Eq. (11.1)-(11.4)), earth -> body."""
    phi, theta, psi = (np.asarray(a, float) for a in (phi, theta, psi))
    cf, sf, ct, st, cp, sp = (
        np.cos(phi),
        np.sin(phi),
        np.cos(theta),
        np.sin(theta),
        np.cos(psi),
        np.sin(psi),
    )
    T = np.empty((*phi.shape, 3, 3))
    T[..., 0, 0] = ct * cp
    T[..., 0, 1] = ct * sp
    T[..., 0, 2] = -st
    T[..., 1, 0] = sf * st * cp - cf * sp
    T[..., 1, 1] = sf * st * sp + cf * cp
    T[..., 1, 2] = sf * ct
    T[..., 2, 0] = cf * st * cp + sf * sp
    T[..., 2, 1] = cf * st * sp - sf * cp
    T[..., 2, 2] = cf * ct
    return T


def euler_rate_matrix(phi, theta) -> np.ndarray:
    """``E`` with ``omega_b = E alpha_e'`` (Eq. (11.7))."""
    phi, theta = np.asarray(phi, float), np.asarray(theta, float)
    E = np.zeros((*phi.shape, 3, 3))
    E[..., 0, 0] = 1.0
    E[..., 0, 2] = -np.sin(theta)
    E[..., 1, 1] = np.cos(phi)
    E[..., 1, 2] = np.sin(phi) * np.cos(theta)
    E[..., 2, 1] = -np.sin(phi)
    E[..., 2, 2] = np.cos(phi) * np.cos(theta)
    return E


def euler_rate_matrix_inv(phi, theta) -> np.ndarray:
    """``E^{-1}`` (singular at ``theta = +-pi/2``, gimbal lock)."""
    phi, theta = np.asarray(phi, float), np.asarray(theta, float)
    sf, cf, tt, ct = np.sin(phi), np.cos(phi), np.tan(theta), np.cos(theta)
    Ei = np.zeros((*phi.shape, 3, 3))
    Ei[..., 0, 0] = 1.0
    Ei[..., 0, 1] = sf * tt
    Ei[..., 0, 2] = cf * tt
    Ei[..., 1, 1] = cf
    Ei[..., 1, 2] = -sf
    Ei[..., 2, 1] = sf / ct
    Ei[..., 2, 2] = cf / ct
    return Ei


def gyro_coupling(w: np.ndarray) -> np.ndarray:
    """``f(omega_b) = [q r, p r, p q]`` (Eq. (11.19)), shape of ``w`` ``(..., 3)``."""
    p, q, r = w[..., 0], w[..., 1], w[..., 2]
    return np.stack([q * r, p * r, p * q], axis=-1)
