"""The vehicle's physical model from a TOML file: mass, inertia, rotor geometry, motors.

File layout (see ``adaptflight/data/vehicles/*.toml``, shipped: ``thesis``, ``x500``)::

    name = "..."
    [body]    mass (kg), inertia [Ixx, Iyy, Izz] (kg m^2), damping [3] (N m s, <= 0)
    [rotors]  frame = "thesis_quad_x" | "px4_quad_x" | "hex_x" with arm (m), or
              positions [[x, y], ...] (m, FRD) and directions [+1 CCW / -1 CW, ...];
              k_thrust (N/(rad/s)^2), k_torque (N m/(rad/s)^2), tau_motor (s),
              omega_max (rad/s), thrust_curve (f in [0, 1])
    [aero]    optional RotorPy coefficients: c_d [3] (N/(m/s)^2), k_d, k_z, k_flap
    [uncertainty]  relative half-ranges for Monte Carlo: mass, inertia, tau_motor, k_thrust
    [sources]      where each number comes from (free text)

Every field is validated; an error names the file, the field, the value and the rule.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from adaptflight.errors import ParameterError
from adaptflight.plants.quadrotor.aero import AeroParams
from adaptflight.plants.quadrotor.params import QuadrotorParams
from adaptflight.plants.quadrotor.six_dof import Quadrotor6DOF
from adaptflight.schema import FileModel, Real, Text, real, validate_file
from adaptflight.validate import read_toml_file
from adaptflight.vehicle.geometry import (
    RotorGeometry,
    hex_x,
    octo_x,
    px4_quad_x,
    thesis_quad_x,
)

__all__ = [
    "SHIPPED_VEHICLES",
    "Vehicle",
    "VehicleFile",
    "VehicleFileError",
    "load_vehicle",
    "vehicle_from_dict",
]

SHIPPED_VEHICLES = ("thesis", "x500")
_FRAMES = {
    "thesis_quad_x": thesis_quad_x, "px4_quad_x": px4_quad_x, "hex_x": hex_x, "octo_x": octo_x,
}  # fmt: skip
_UNCERTAIN = ("mass", "inertia", "tau_motor", "k_thrust")


class VehicleFileError(ParameterError):
    """A vehicle file that does not validate (names the file, the field, the value, the rule)."""


@dataclass(frozen=True, kw_only=True)
class Vehicle:
    """A multirotor's physical model (SI units).

    Attributes
    ----------
    name : str
    mass : float
        kg.
    inertia, damping : (float, float, float)
        kg m^2 and N m s.
    rotors : RotorGeometry
    k_thrust, k_torque : float
        ``T = K_T Omega^2`` (N/(rad/s)^2), ``Q = K_Q Omega^2`` (N m/(rad/s)^2).
    tau_motor : float
        Motor time constant, s.
    omega_max : float
        Rotor speed at full command, rad/s.
    thrust_curve : float
        The true thrust-curve factor of the motors (see ``Quadrotor6DOF(command="motors")``).
    uncertainty : dict
        Relative half-ranges of :data:`_UNCERTAIN` for Monte Carlo.
    sources : dict
        Provenance of the numbers.
    """

    name: str
    mass: float
    inertia: tuple[float, float, float]
    damping: tuple[float, float, float]
    rotors: RotorGeometry
    k_thrust: float
    k_torque: float
    tau_motor: float
    omega_max: float
    thrust_curve: float = 0.0
    aero: AeroParams | None = None
    uncertainty: dict = field(default_factory=dict, compare=False)
    sources: dict = field(default_factory=dict, compare=False)
    g: float = 9.81

    @property
    def n_rotors(self) -> int:
        return self.rotors.n_rotors

    @property
    def arm(self) -> float:
        """Mean hub distance from the centre of gravity, m."""
        return float(np.mean(np.hypot(*self.rotors.xy.T)))

    @property
    def thrust_max(self) -> float:
        """One rotor's thrust at full command, N (``K_T omega_max^2``)."""
        return self.k_thrust * self.omega_max**2

    @property
    def hover_fraction(self) -> float:
        """Collective thrust fraction that holds ``m g`` (PX4 ``MPC_THR_HOVER``, ArduPilot
        ``MOT_THST_HOVER``)."""
        return self.mass * self.g / (self.n_rotors * self.thrust_max)

    @property
    def params(self) -> QuadrotorParams:
        """The body as :class:`QuadrotorParams` (``arm`` the mean hub distance)."""
        return QuadrotorParams(
            mass=self.mass, g=self.g, arm=self.arm, inertia=self.inertia, damping=self.damping,
            k_thrust=self.k_thrust, k_torque=self.k_torque, tau_motor=self.tau_motor,
        )  # fmt: skip

    def plant(self, command: str = "motors", aero: bool = False, **overrides) -> Quadrotor6DOF:
        """The 6-DOF plant of this vehicle (``aero``: with the file's aerodynamics;
        ``overrides``: ``Quadrotor6DOF`` fields, e.g. per-run parameters or a wind model)."""
        if aero and self.aero is None:
            raise VehicleFileError(f"aero: vehicle {self.name!r} has no [aero] section")
        return Quadrotor6DOF(
            params=self.params, rotors=self.rotors, command=command, omega_max=self.omega_max,
            thrust_curve=self.thrust_curve, aero=self.aero if aero else None, **overrides,
        )  # fmt: skip

    def sample(self, n_runs: int, rng: np.random.Generator) -> dict:
        """Per-run overrides of :meth:`plant` drawn uniformly within :attr:`uncertainty`
        (``mass``, ``inertia`` (all axes), ``tau_motor``, ``k_thrust``), shape ``(n_runs,)``
        or ``(n_runs, 3)``."""
        out = {}
        for name in _UNCERTAIN:
            rel = float(self.uncertainty.get(name, 0.0))
            base = np.asarray(getattr(self, name), float)
            factor = 1.0 + rel * rng.uniform(-1.0, 1.0, (n_runs,) + (base.shape or ()))
            out[name] = base * factor
        return out


# -- the file's schema (one declaration: types, ranges, nesting, unknown keys) ------------------

_Mass = real(gt=0, le=1000)


class _Body(FileModel):
    mass: _Mass  # kg
    inertia: Annotated[list[real(gt=0, le=1000)], Field(min_length=3, max_length=3)]  # kg m^2
    damping: Annotated[list[real(le=0)], Field(min_length=3, max_length=3)] = [0.0, 0.0, 0.0]


class _Rotors(FileModel):
    frame: Literal["thesis_quad_x", "px4_quad_x", "hex_x", "octo_x"] | None = None
    arm: real(gt=0, le=10) | None = None  # m
    positions: list[list[Real]] | None = None  # m, FRD
    directions: list[Real] | None = None  # +1 CCW, -1 CW
    k_thrust: real(gt=0, le=1)  # N/(rad/s)^2
    k_torque: real(gt=0, le=1)  # N m/(rad/s)^2
    tau_motor: real(gt=0, le=1)  # s
    omega_max: real(gt=0, le=1e5)  # rad/s
    thrust_curve: real(ge=0, le=1) = 0.0


class _Aero(FileModel):
    c_d: Annotated[list[real(ge=0, le=100)], Field(min_length=3, max_length=3)] = [0.0] * 3
    k_d: real(ge=0, le=1) | None = None
    k_z: real(ge=0, le=1) | None = None
    k_flap: real(ge=0, le=1) | None = None


class _Uncertainty(FileModel):
    mass: real(ge=0, le=0.9) | None = None
    inertia: real(ge=0, le=0.9) | None = None
    tau_motor: real(ge=0, le=0.9) | None = None
    k_thrust: real(ge=0, le=0.9) | None = None


class VehicleFile(FileModel):
    """The vehicle file's schema (the module docstring's layout)."""

    name: Text = "unnamed vehicle"
    body: _Body
    rotors: _Rotors
    aero: _Aero | None = None
    uncertainty: _Uncertainty = _Uncertainty()
    sources: dict[str, Text | Real] = {}


def _geometry(rot: _Rotors, origin: str) -> RotorGeometry:
    if rot.frame is not None:
        if rot.positions is not None or rot.directions is not None:
            raise VehicleFileError(f"{origin}rotors: give frame + arm or positions + directions")
        if rot.arm is None:
            raise VehicleFileError(f"{origin}rotors.arm is required with a frame")
        try:
            return _FRAMES[rot.frame](rot.arm)
        except ParameterError as exc:
            raise VehicleFileError(f"{origin}rotors.arm: {exc}") from None
    try:
        return RotorGeometry(positions=rot.positions, directions=tuple(rot.directions or ()))
    except (ParameterError, TypeError, ValueError) as exc:
        raise VehicleFileError(f"{origin}rotors.{exc}") from None


def vehicle_from_dict(data: dict, origin: str = "") -> Vehicle:
    """Validate the parsed TOML of a vehicle file against :class:`VehicleFile` (``origin``:
    ``"path: "`` for messages)."""
    if not isinstance(data, dict):
        raise VehicleFileError(f"{origin}a vehicle must be a table; got {type(data).__name__}")
    f = validate_file(VehicleFile, data, origin, VehicleFileError)
    aero = None
    if f.aero is not None:
        extra = {k: getattr(f.aero, k) for k in ("k_d", "k_z", "k_flap")
                 if getattr(f.aero, k) is not None}  # fmt: skip
        try:
            aero = AeroParams(c_d=tuple(f.aero.c_d), **extra)
        except ParameterError as exc:
            raise VehicleFileError(f"{origin}aero.{exc}") from None
    unc = {k: v for k, v in f.uncertainty.model_dump().items() if v is not None}
    r = f.rotors
    v = Vehicle(
        name=f.name,
        mass=f.body.mass,
        inertia=tuple(f.body.inertia),
        damping=tuple(f.body.damping),
        rotors=_geometry(r, origin),
        k_thrust=r.k_thrust,
        k_torque=r.k_torque,
        tau_motor=r.tau_motor,
        omega_max=r.omega_max,
        thrust_curve=r.thrust_curve,
        aero=aero,
        uncertainty=unc,
        sources={str(k): str(val) for k, val in f.sources.items()},
    )
    if v.mass * v.g >= v.n_rotors * v.thrust_max:
        raise VehicleFileError(
            f"{origin}rotors.omega_max must give more thrust than the weight; got "
            f"{v.n_rotors * v.thrust_max:.3g} N for {v.mass * v.g:.3g} N"
        )
    return v


def load_vehicle(ref: str | Path) -> Vehicle:
    """A shipped vehicle by name (:data:`SHIPPED_VEHICLES`) or a vehicle TOML file."""
    if str(ref) in SHIPPED_VEHICLES:
        text = resources.files("adaptflight").joinpath(f"data/vehicles/{ref}.toml").read_text()
        import tomllib

        return vehicle_from_dict(tomllib.loads(text), f"vehicle {ref!r}: ")
    path = Path(ref)
    return vehicle_from_dict(read_toml_file(path, VehicleFileError), f"{path}: ")
