"""Quadrotor physical parameters (thesis Table 12.1, Ch. 14, Table 12.8) with provenance.

Units are SI. Provenance codes follow ``shared/spec/part4-quadrotor.md`` Sec. 3:
[T] stated in the thesis, [D] derived from thesis numbers, [A] assumed (gap in the thesis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.rigid_body import AttitudeModel

__all__ = ["QuadrotorParams", "nominal_params", "worst_case_params"]


def _vec3(name: str, v) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ParameterError(describe(name, "3 finite numbers (X, Y, Z axes)", v))
    return tuple(float(x) for x in a)  # type: ignore[return-value]


@dataclass(frozen=True, kw_only=True)
class QuadrotorParams:
    """Physical parameters of the X-configuration quadrotor.

    Attributes
    ----------
    mass : float
        kg; "about 1.5 kg" [T ch. 14].
    g : float
        m/s^2 [A].
    arm : float
        Distance ``b`` from the centre of gravity to a rotor hub, m [T ch. 14].
    inertia : (float, float, float)
        ``(Ixx, Iyy, Izz)``, kg m^2 [T Table 12.1].
    damping : (float, float, float)
        Rotor aerodynamic damping ``A = diag(dL/dp, dM/dq, dN/dr)``, N m s, negative [T/D 12.51].
    k_thrust : float
        ``K_T``, N/(rad/s)^2 [D: midpoint of the 5-sigma values of Tables 12.8-12.9].
    k_torque : float
        ``K_Q``, N m/(rad/s)^2 [D: Tables 12.12-12.13].
    tau_motor : float
        Motor time constant, s [T: 0.0553 nominal, range [0.05, 0.1]].
    ts : float
        Controller sample time, s [T 12.29].
    effectiveness : float
        ``lambda`` of Eq. (12.31), 1 nominal, up to 1.022 at 5 sigma [T 12.32].
    """

    mass: float = 1.5
    g: float = 9.81
    arm: float = 0.28
    inertia: tuple[float, float, float] = (0.035, 0.035, 0.050)
    damping: tuple[float, float, float] = (-0.046, -0.046, -0.019)
    k_thrust: float = 2.465e-5
    k_torque: float = 1.485e-6
    tau_motor: float = 0.0553
    ts: float = 0.01
    effectiveness: float = 1.0
    provenance: dict = field(
        default_factory=lambda: {
            "mass": "T ch.14 (about 1.5 kg)",
            "g": "A",
            "arm": "T ch.14",
            "inertia": "T Table 12.1",
            "damping": "T Table 12.1, sign D (12.51)",
            "k_thrust": "D Tables 12.8-12.9",
            "k_torque": "D Tables 12.12-12.13",
            "tau_motor": "T 12.1.2",
            "ts": "T 12.29",
            "effectiveness": "T 12.31",
        },
        compare=False,
        repr=False,
    )

    def __post_init__(self):
        object.__setattr__(self, "inertia", _vec3("inertia", self.inertia))
        object.__setattr__(self, "damping", _vec3("damping", self.damping))
        for name in (
            "mass",
            "g",
            "arm",
            "k_thrust",
            "k_torque",
            "tau_motor",
            "ts",
            "effectiveness",
        ):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(describe(name, "a finite number > 0", v))
        if min(self.inertia) <= 0:
            raise ParameterError(
                describe("inertia", "positive on every axis (kg m^2)", self.inertia)
            )

    # Derived quantities (thesis Eq. (12.2), (12.16), (12.51)-(12.53)).
    @property
    def input_gain(self) -> np.ndarray:
        """``K = I^{-1}`` per axis, 1/(kg m^2), shape (3,)."""
        return 1.0 / np.asarray(self.inertia)

    @property
    def rate_pole(self) -> np.ndarray:
        """Open-loop rate pole ``K A`` per axis, 1/s, shape (3,) (nominal -1.314, -1.314, -0.38)."""
        return self.input_gain * np.asarray(self.damping)

    @property
    def attitude_model(self) -> AttitudeModel:
        """The nominal :class:`~adaptflight.rigid_body.AttitudeModel` of this vehicle."""
        return AttitudeModel(inertia=tuple(self.inertia), damping=tuple(self.damping))

    @property
    def gyro(self) -> np.ndarray:
        """``H = -K H_0``: ``((Iyy-Izz)/Ixx, (Izz-Ixx)/Iyy, (Ixx-Iyy)/Izz)``, Eq. (12.16)."""
        return self.attitude_model.gyro

    @property
    def hover_speed(self) -> float:
        """Rotor speed with ``4 K_T Omega0^2 = m g``, rad/s."""
        return math.sqrt(self.mass * self.g / (4 * self.k_thrust))

    def with_(self, **changes) -> QuadrotorParams:
        """Copy with some fields changed (validated again)."""
        return replace(self, **changes)


def nominal_params() -> QuadrotorParams:
    """The nominal vehicle of Table 12.1."""
    return QuadrotorParams()


def worst_case_params() -> QuadrotorParams:
    """The Monte Carlo sample of Table 12.8 with the lowest inner-loop margins (X/Y axes).

    Table values, rounded to two decimals by the thesis: ``tau = 0.05``, ``I = 0.03``,
    ``A = -0.03``, ``K_T = 2.52e-5`` (hence ``lambda = 2.52/2.465 = 1.022``, Eq. (12.32)).
    """
    p = QuadrotorParams()
    return p.with_(
        inertia=(0.03, 0.03, p.inertia[2]),
        damping=(-0.03, -0.03, p.damping[2]),
        tau_motor=0.05,
        k_thrust=2.52e-5,
        effectiveness=2.52e-5 / p.k_thrust,
    )
