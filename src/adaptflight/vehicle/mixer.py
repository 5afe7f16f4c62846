"""X-configuration mixer ``chi`` and its inverse (thesis Eq. (11.30)-(11.32)).

Rotor geometry implied by ``chi`` (spec part 4 Sec. 2.1): 1 front-left, 2 front-right,
3 rear-right, 4 rear-left; reaction torques ``-K_Q, +K_Q, -K_Q, +K_Q``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["mixer_inverse", "mixer_inverse_printed", "mixer_matrix", "rotor_positions"]


def rotor_positions(arm: float) -> np.ndarray:
    """Hub positions ``(x_i, y_i)`` in the body frame, m, shape (4, 2)."""
    a = arm / math.sqrt(2.0)
    return np.array([[a, -a], [a, a], [-a, a], [-a, -a]])


def mixer_matrix(k_thrust, k_torque, arm) -> np.ndarray:
    """``[T, L, M, N] = chi [Omega_i^2]``; batched over leading axes of the parameters."""
    kt, kq, b = (np.asarray(v, float) for v in (k_thrust, k_torque, arm))
    s = kt * b / math.sqrt(2.0)
    one = np.ones_like(kt * kq * b)
    chi = np.stack(
        [
            np.stack([kt, kt, kt, kt], -1) * one[..., None],
            np.stack([s, -s, -s, s], -1) * one[..., None],
            np.stack([s, s, -s, -s], -1) * one[..., None],
            np.stack([-kq, kq, -kq, kq], -1) * one[..., None],
        ],
        -2,
    )
    return chi


def mixer_inverse(k_thrust, k_torque, arm) -> np.ndarray:
    """``chi^{-1}`` in closed form: the true inverse of :func:`mixer_matrix`.

    Eq. (11.32) prints the yaw column as ``(-, +, +, -)/(4 K_Q)``; with ``chi``'s yaw row
    ``(-K_Q, +K_Q, -K_Q, +K_Q)`` of Eq. (11.30) the inverse needs ``(-, +, -, +)/(4 K_Q)``
    (the printed one maps a yaw command to zero yaw moment and a roll moment). See
    :func:`mixer_inverse_printed` and docs/reproduction.md.
    """
    return _inverse(k_thrust, k_torque, arm, yaw_signs=(-1, 1, -1, 1))


def mixer_inverse_printed(k_thrust, k_torque, arm) -> np.ndarray:
    """Eq. (11.32) exactly as printed (not the inverse of ``chi``; kept to document the erratum)."""
    return _inverse(k_thrust, k_torque, arm, yaw_signs=(-1, 1, 1, -1))


def _inverse(k_thrust, k_torque, arm, yaw_signs) -> np.ndarray:
    kt, kq, b = (np.asarray(v, float) for v in (k_thrust, k_torque, arm))
    a = 1.0 / (4 * kt)
    c = math.sqrt(2.0) / (4 * kt * b)
    q = 1.0 / (4 * kq)
    one = np.ones_like(kt * kq * b)
    rows = [
        [a, c, c, yaw_signs[0] * q],
        [a, -c, c, yaw_signs[1] * q],
        [a, -c, -c, yaw_signs[2] * q],
        [a, c, -c, yaw_signs[3] * q],
    ]
    return np.stack([np.stack([v * one for v in r], -1) for r in rows], -2)
