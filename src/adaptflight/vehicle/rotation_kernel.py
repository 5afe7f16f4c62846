"""The body-from-earth rotation matrix as a compiled scalar function (numba), inlined by the
6-DOF derivative and the compiled position loops: below both plants and controllers, so neither
reaches into the other for it (the numpy form is
:func:`adaptflight.rigid_body.dcm_body_from_earth`)."""

from __future__ import annotations

from adaptflight._numba import njit

__all__ = ["t_be"]


@njit(cache=True, error_model="numpy", inline="always")
def t_be(cf, sf, ct, st, cp, sp):
    """``T_BE = R_X(phi) R_Y(theta) R_Z(psi)`` (Eq. (11.1)-(11.4)), row-major, from the
    cosines and sines of ``phi``, ``theta``, ``psi``."""
    return (ct * cp, ct * sp, -st,
            sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct,
            cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct)  # fmt: skip
