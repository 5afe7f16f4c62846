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

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from adaptflight.errors import ParameterError
from adaptflight.plants.quadrotor.aero import AeroParams
from adaptflight.plants.quadrotor.params import QuadrotorParams
from adaptflight.plants.quadrotor.six_dof import Quadrotor6DOF
from adaptflight.validate import read_toml_file
from adaptflight.vehicle.geometry import (
    RotorGeometry,
    hex_x,
    octo_x,
    px4_quad_x,
    thesis_quad_x,
)

__all__ = ["SHIPPED_VEHICLES", "Vehicle", "VehicleFileError", "load_vehicle", "vehicle_from_dict"]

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


def _number(origin, name, v, lo=None, hi=None, lo_open=False):
    ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    ok = ok and (lo is None or (v > lo if lo_open else v >= lo)) and (hi is None or v <= hi)
    if not ok:
        rng = f"{'>' if lo_open else '>='} {lo}" if lo is not None else "finite"
        rng += f" and <= {hi}" if hi is not None else ""
        raise VehicleFileError(f"{origin}{name} must be a number {rng}; got {v!r}")
    return float(v)


def _triple(origin, name, v, lo=None, hi=None, lo_open=False):
    if not (isinstance(v, list) and len(v) == 3):
        raise VehicleFileError(f"{origin}{name} must be a list of 3 numbers (x, y, z); got {v!r}")
    return tuple(_number(origin, f"{name}[{i}]", x, lo, hi, lo_open) for i, x in enumerate(v))


def _known(origin: str, table: dict, where: str, names: tuple[str, ...]) -> None:
    extra = sorted(set(table) - set(names))
    if extra:
        raise VehicleFileError(
            f"{origin}[{where}] {extra[0]} is not a known field (known: {', '.join(names)})"
        )


def vehicle_from_dict(data: dict, origin: str = "") -> Vehicle:
    """Validate the parsed TOML of a vehicle file (``origin``: ``"path: "`` for messages)."""
    if not isinstance(data, dict):
        raise VehicleFileError(f"{origin}a vehicle must be a table; got {type(data).__name__}")
    _known(origin, data, "top", ("name", "body", "rotors", "aero", "uncertainty", "sources"))
    for sec in ("uncertainty", "sources"):  # optional tables: a string or a number is refused
        if sec in data and not isinstance(data[sec], dict):
            raise VehicleFileError(f"{origin}[{sec}] must be a table; got {data[sec]!r}")
    if "name" in data and not isinstance(data["name"], str):
        raise VehicleFileError(f"{origin}name must be a string; got {data['name']!r}")
    for sec in ("body", "rotors"):
        if not isinstance(data.get(sec), dict):
            raise VehicleFileError(f"{origin}[{sec}] is required (a table)")
    body, rot = data["body"], data["rotors"]
    _known(origin, body, "body", ("mass", "inertia", "damping"))
    _known(
        origin, rot, "rotors",
        ("frame", "arm", "positions", "directions", "k_thrust", "k_torque", "tau_motor",
         "omega_max", "thrust_curve"),
    )  # fmt: skip
    for name in ("mass", "inertia"):
        if name not in body:
            raise VehicleFileError(f"{origin}body.{name} is required")
    for name in ("k_thrust", "k_torque", "tau_motor", "omega_max"):
        if name not in rot:
            raise VehicleFileError(f"{origin}rotors.{name} is required")
    if "frame" in rot:
        if rot["frame"] not in _FRAMES:
            raise VehicleFileError(
                f"{origin}rotors.frame must be one of {sorted(_FRAMES)}; got {rot['frame']!r}"
            )
        if "positions" in rot or "directions" in rot:
            raise VehicleFileError(f"{origin}rotors: give frame + arm or positions + directions")
        arm = _number(origin, "rotors.arm", rot.get("arm"), 0, 10, True)
        try:
            geom = _FRAMES[rot["frame"]](arm)
        except ParameterError as exc:
            raise VehicleFileError(f"{origin}rotors.arm: {exc}") from None
    else:
        try:
            geom = RotorGeometry(
                positions=rot.get("positions"), directions=rot.get("directions", ())
            )
        except (ParameterError, TypeError, ValueError) as exc:
            raise VehicleFileError(f"{origin}rotors.{exc}") from None
    aero = None
    if "aero" in data:
        a = data["aero"]
        if not isinstance(a, dict):
            raise VehicleFileError(f"{origin}[aero] must be a table; got {a!r}")
        _known(origin, a, "aero", ("c_d", "k_d", "k_z", "k_flap"))
        try:
            aero = AeroParams(
                c_d=_triple(origin, "aero.c_d", a.get("c_d", [0.0, 0.0, 0.0]), 0.0, 100.0),
                **{
                    k: _number(origin, f"aero.{k}", a[k], 0.0, 1.0)
                    for k in ("k_d", "k_z", "k_flap")
                    if k in a
                },
            )
        except ParameterError as exc:
            raise VehicleFileError(f"{origin}aero.{exc}") from None
    unc = data.get("uncertainty", {})
    _known(origin, unc, "uncertainty", _UNCERTAIN)
    for k, v in unc.items():
        _number(origin, f"uncertainty.{k}", v, 0.0, 0.9)
    v = Vehicle(
        name=str(data.get("name", "unnamed vehicle")),
        mass=_number(origin, "body.mass", body["mass"], 0, 1000, True),
        inertia=_triple(origin, "body.inertia", body["inertia"], 0, 1000, True),
        damping=_triple(origin, "body.damping", body.get("damping", [0.0, 0.0, 0.0]), None, 0.0),
        rotors=geom,
        k_thrust=_number(origin, "rotors.k_thrust", rot["k_thrust"], 0, 1, True),
        k_torque=_number(origin, "rotors.k_torque", rot["k_torque"], 0, 1, True),
        tau_motor=_number(origin, "rotors.tau_motor", rot["tau_motor"], 0, 1, True),
        omega_max=_number(origin, "rotors.omega_max", rot["omega_max"], 0, 1e5, True),
        thrust_curve=_number(origin, "rotors.thrust_curve", rot.get("thrust_curve", 0.0), 0, 1),
        aero=aero,
        uncertainty={k: float(v) for k, v in unc.items()},
        sources={str(k): str(v) for k, v in data.get("sources", {}).items()},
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
