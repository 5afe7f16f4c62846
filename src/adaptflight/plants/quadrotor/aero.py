"""Aerodynamics of a multirotor (RotorPy's model, in NED/FRD): frame drag, rotor drag and blade
flapping, driven by each rotor's airspeed.

RotorPy (github.com/spencerfolk/rotorpy, ``rotorpy/vehicles/multirotor.py``, its vehicle
parameters ``c_Dx``, ``c_Dy``, ``c_Dz``, ``k_d``, ``k_z``, ``k_flap``) writes, in its FLU body
frame with ``v_a`` the body-frame airspeed (velocity minus wind) and ``v_i = v_a + omega x r_i``
the airspeed at rotor ``i``::

    D      = -|v_a| diag(c_Dx, c_Dy, c_Dz) v_a              frame (parasitic) drag
    H_i    = -Omega_i diag(k_d, k_d, k_z) v_i               rotor drag (H-force)
    M_i    = r_i x (T_i + H_i) - Omega_i k_flap (v_i x e_up)  blade flapping

FRD is FLU turned by 180 deg about x (a proper rotation), so the same vector equations hold with
``e_up = (0, 0, -1)``: ``M_flap,i = Omega_i k_flap (v_i x e_z)``. The compiled derivative of
:mod:`.six_dof_kernel` evaluates them; this module holds the validated coefficients.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["AeroParams"]


@dataclass(frozen=True, kw_only=True)
class AeroParams:
    """Aerodynamic coefficients (RotorPy's names; all >= 0; zero switches a term off).

    Parameters
    ----------
    c_d : (float, float, float)
        ``c_Dx, c_Dy, c_Dz``: frame drag, N/(m/s)^2.
    k_d, k_z : float
        Rotor drag in the rotor plane and along its axis, N/((rad/s)(m/s)).
    k_flap : float
        Blade-flapping moment, N m/((rad/s)(m/s)).
    """

    c_d: tuple[float, float, float] = (0.0, 0.0, 0.0)
    k_d: float = 0.0
    k_z: float = 0.0
    k_flap: float = 0.0

    def __post_init__(self):
        c = np.asarray(self.c_d, float).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0):
            raise ParameterError(describe("c_d", "3 finite values >= 0 (N/(m/s)^2)", self.c_d))
        object.__setattr__(self, "c_d", tuple(float(x) for x in c))
        for name in ("k_d", "k_z", "k_flap"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(describe(name, "a finite number >= 0", v))

    @property
    def vector(self) -> np.ndarray:
        """``[c_Dx, c_Dy, c_Dz, k_d, k_z, k_flap]`` (the kernel's layout)."""
        return np.array([*self.c_d, self.k_d, self.k_z, self.k_flap])
