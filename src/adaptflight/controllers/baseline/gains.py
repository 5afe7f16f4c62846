"""PID/PD gains of the nominal cascade (thesis Tables 12.2, 12.3) and their transfer functions."""

from __future__ import annotations

import math
from dataclasses import dataclass

from adaptflight._lazy import control
from adaptflight.errors import ParameterError, describe

__all__ = ["PIDGains", "THESIS_INNER_GAINS", "THESIS_OUTER_GAINS"]


@dataclass(frozen=True, kw_only=True)
class PIDGains:
    """Gains of ``R(s) = k_p + k_i/s + k_d s/(t_f s + 1)`` (thesis Eq. (12.55), (12.57)).

    Attributes
    ----------
    k_p, k_i, k_d : float
        Proportional, integral (1/s) and derivative (s) gains, in the units of the loop.
    t_f : float
        Derivative filter time constant, s (the thesis uses ``t_f = t_s = 0.01``).
    """

    k_p: float
    k_i: float = 0.0
    k_d: float = 0.0
    t_f: float = 0.01

    def __post_init__(self):
        for name in ("k_p", "k_i", "k_d"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(describe(name, "a finite number >= 0", v))
        if not (isinstance(self.t_f, int | float) and math.isfinite(self.t_f) and self.t_f > 0):
            raise ParameterError(describe("t_f", "a finite number > 0 (s)", self.t_f))

    @classmethod
    def from_printed_tf(cls, c2: float, c1: float, c0: float, t_f: float = 0.01) -> PIDGains:
        """Gains from the printed ``(c2 s^2 + c1 s + c0)/(s^2 + s/t_f)`` of Table 12.2.

        ``c0 = k_i/t_f``, ``c1 = k_p/t_f + k_i``, ``c2 = k_p + k_d/t_f``; the printed gains are
        rounded, so the printed coefficients are the more precise data (spec part 4 Sec. 6.1).
        """
        k_i = c0 * t_f
        k_p = (c1 - k_i) * t_f
        return cls(k_p=k_p, k_i=k_i, k_d=(c2 - k_p) * t_f, t_f=t_f)

    @classmethod
    def from_printed_pd_tf(cls, c1: float, c0: float, t_f: float = 0.01) -> PIDGains:
        """PD gains from the printed ``(c1 s + c0)/(s^2 + s/t_f)`` of Table 12.3.

        The printed transfer functions are the PD divided by ``s`` (they include the kinematic
        integrator, spec part 4 erratum 5): ``c0 = k_p/t_f``, ``c1 = k_p + k_d/t_f``.
        """
        k_p = c0 * t_f
        return cls(k_p=k_p, k_d=(c1 - k_p) * t_f, t_f=t_f)

    def transfer_function(self) -> control.TransferFunction:
        """Continuous-time ``R(s)`` (proper thanks to the derivative filter)."""
        lead = self.k_p * self.t_f + self.k_d
        if self.k_i:
            return control.tf([lead, self.k_p + self.k_i * self.t_f, self.k_i], [self.t_f, 1, 0])
        return control.tf([lead, self.k_p], [self.t_f, 1])


#: Inner (rate) PID of Table 12.2, from the printed transfer functions (axis p, q, r).
THESIS_INNER_GAINS = {
    "x": PIDGains.from_printed_tf(5.29, 30.1, 30.4),
    "y": PIDGains.from_printed_tf(5.29, 30.1, 30.4),
    "z": PIDGains.from_printed_tf(0.72, 13.5, 3.89),
}
#: Outer (angle) PD of Table 12.3, from the printed transfer functions (axis Phi, Theta, Psi).
THESIS_OUTER_GAINS = {
    "x": PIDGains.from_printed_pd_tf(2.122, 161.0),
    "y": PIDGains.from_printed_pd_tf(2.122, 161.0),
    "z": PIDGains.from_printed_pd_tf(23.01, 141.0),
}
