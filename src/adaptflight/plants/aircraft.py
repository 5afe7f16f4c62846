"""Aircraft plants: the DC-8 cruise short-period model of thesis Sec. 9.5."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight._lazy import control

__all__ = ["ShortPeriod", "dc8_short_period"]


@dataclass(frozen=True, kw_only=True)
class ShortPeriod:
    """Short-period dynamics ``x = [alpha, q]``, ``u = delta_e`` (Eq. (9.34)-(9.35)).

    ``x' = A x + B Lambda (u + theta^T x)``; the nominal plant has ``Lambda = 1``, ``theta = 0``.
    Units are those of the signals (the thesis's examples use degrees, see spec part 3 Sec. 0).

    Attributes
    ----------
    Z_alpha_V, Z_q_V, Z_delta_V : float
        ``Z_alpha/V`` (1/s), ``Z_q/V`` (-), ``Z_delta/V`` (1/s).
    M_alpha, M_q, M_delta : float
        Pitch-moment derivatives, 1/s^2, 1/s, 1/s^2.
    """

    Z_alpha_V: float = -0.8060
    Z_q_V: float = 0.0
    Z_delta_V: float = -0.04
    M_alpha: float = -9.1486
    M_q: float = -4.59
    M_delta: float = -4.59

    @property
    def A(self) -> np.ndarray:
        """State matrix, shape (2, 2)."""
        return np.array([[self.Z_alpha_V, 1.0 + self.Z_q_V], [self.M_alpha, self.M_q]])

    @property
    def B(self) -> np.ndarray:
        """Input matrix, shape (2, 1)."""
        return np.array([[self.Z_delta_V], [self.M_delta]])

    @property
    def C(self) -> np.ndarray:
        """Output row ``alpha``, shape (1, 2)."""
        return np.array([[1.0, 0.0]])

    @property
    def thesis_uncertainty(self) -> tuple[np.ndarray, float]:
        """``theta = (7.5 M_alpha, 2.5 M_q)`` and ``Lambda = 0.5`` of Sec. 9.5."""
        return np.array([7.5 * self.M_alpha, 2.5 * self.M_q]), 0.5

    def statespace(self) -> control.StateSpace:
        """Nominal plant with both states as outputs."""
        return control.ss(self.A, self.B, np.eye(2), np.zeros((2, 1)))

    def elevator_to_alpha(self) -> control.TransferFunction:
        """``G1(s) = alpha/delta_e`` of Eq. (9.36)."""
        return control.ss2tf(control.ss(self.A, self.B, self.C, 0))

    def elevator_to_q(self) -> control.TransferFunction:
        """``G2(s) = q/delta_e`` of Eq. (9.37)."""
        return control.ss2tf(control.ss(self.A, self.B, [[0.0, 1.0]], 0))

    def thesis_baseline(self) -> control.TransferFunction:
        """Baseline ``R(s) = 5/s G1(s)^{-1}`` of Eq. (9.38): closed loop ``alpha/r = 5/(s+5)``."""
        g1 = self.elevator_to_alpha()
        num = np.trim_zeros(np.asarray(g1.num[0][0], float), "f")
        den = np.asarray(g1.den[0][0], float)
        return control.tf(5 * den, np.polymul([1.0, 0.0], num))


def dc8_short_period() -> ShortPeriod:
    """The DC-8 cruise data of Sec. 9.5."""
    return ShortPeriod()
