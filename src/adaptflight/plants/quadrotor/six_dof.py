"""6-DOF multirotor: rigid body (NED, Euler 3-2-1), mixer, first-order motors, faults.

State ``x`` (12 + n_rotors): ``[P_e (3, m), V_b (3, m/s), alpha_e (3, rad), omega_b (3, rad/s),
Omega (n_rotors, rad/s)]`` (16 for the thesis quadrotor).
Input ``u``, by ``command``:

* ``"wrench"`` (the thesis, default; 4 inputs): commanded ``[T (N), L, M, N (N m)]``; the mixer
  inverse gives ``Omega_ref = sqrt(max(chi^{-1} u, 0))`` (Eq. (11.32), clipped [A]; the
  pseudo-inverse for more than 4 rotors);
* ``"motors"`` (n_rotors inputs): each rotor's normalised command ``s_i`` in [0, 1] as an
  autopilot's mixer outputs it, through the rotor's thrust curve
  ``T_i = T_max (f s_i^2 + (1 - f) s_i)`` (PX4's ``THR_MDL_FAC`` / ArduPilot's
  ``MOT_THST_EXPO`` model, ``T_max = K_T omega_max^2``), so ``Omega_ref = sqrt(T_i / K_T)``;

each motor follows ``Omega' = (Omega_ref - Omega)/tau`` (Eq. (11.33)). Disturbance ``d`` (6):
body moment (3, N m) and body force (3, N). Equations (Eq. (11.8)-(11.29))::

    P_e'     = T_BE^T V_b
    V_b'     = -omega_b x V_b + (T_BE [0, 0, m g] + [0, 0, -sum T_i] + F_d) / m
    alpha_e' = E^{-1} omega_b
    omega_b' = I^{-1} (W[1:4] (eff_i Omega_i^2) + A omega_b - omega_b x I omega_b + M_d)

with ``T_i = eff_i K_T Omega_i^2`` and ``W`` the wrench matrix of the rotor geometry
(:func:`~adaptflight.vehicle.geometry.wrench_matrix`; for the thesis quadrotor the rows
of ``chi``, no leading minus: Eq. (11.25) prints one, spec part 4 erratum 1). Nonlinear: RK4
substeps per controller period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight._kernel_args import kernel_args, kernel_array
from adaptflight.errors import ParameterError, describe
from adaptflight.plants._linear import per_run
from adaptflight.plants.quadrotor.aero import AeroParams
from adaptflight.plants.quadrotor.params import QuadrotorParams
from adaptflight.signals.events import (
    MotorLoss,
    MotorStuck,
    ParameterChange,
    PayloadAttach,
    PayloadRelease,
)
from adaptflight.vehicle.geometry import RotorGeometry, wrench_matrix
from adaptflight.vehicle.mixer import mixer_inverse, rotor_positions

__all__ = ["Quadrotor6DOF"]

_SCALARS = ("mass", "k_thrust", "k_torque", "arm", "tau_motor")
_CHANGEABLE = (*_SCALARS, "inertia", "damping", "motor_effectiveness")


_PARALLEL_MIN_RUNS = 8  # below this a batch's RK4 runs on one thread (see advance_serial)


@dataclass(frozen=True, kw_only=True)
class Quadrotor6DOF:
    """The full vehicle; outputs the 12 rigid-body states (motor speeds are not measured).

    Parameters
    ----------
    params : QuadrotorParams
    mass, inertia, damping, k_thrust, k_torque, tau_motor : optional per-run overrides
        Scalars or ``(n_runs,)``; inertia and damping ``(3,)`` or ``(n_runs, 3)``.
    motor_effectiveness : array_like, optional
        Per-motor thrust fraction ``(4,)`` or ``(n_runs, 4)`` (1 = healthy).
    omega_max : float, optional
        Motor speed limit, rad/s ([A]: not given by the thesis; default none). Required with
        ``command="motors"`` (it sets the full-command thrust).
    x0 : array_like, optional
        Initial state (12 + n_rotors); default: at rest at the origin, motors at hover speed.
    rotors : RotorGeometry, optional
        Hub positions and spin directions (default: the thesis's X of Eq. (11.30), scaled by
        the per-run ``arm``).
    command : {"wrench", "motors"}
        What ``u`` is (module docstring).
    thrust_curve : float
        The rotors' true thrust-curve factor ``f`` in [0, 1] (``command="motors"``).
    aero : AeroParams, optional
        Frame drag, rotor drag and blade flapping (:mod:`.aero`); default none (the thesis).
    wind : wind model, optional
        ``init(n_runs, ts)``, ``step(state, t) -> (state, wind (n_runs, 3))``, earth-frame m/s
        held over each period (:mod:`adaptflight.signals.wind`); only felt through ``aero``.
    thrust_decay : float
        Battery sag: every rotor's ``K_T`` falls as ``K_T (1 - thrust_decay t)`` (1/s; 0: none).
    omega_min : float
        Idle speed of a running motor, rad/s (default 0).

    Notes
    -----
    Events (``apply_event``): :class:`MotorLoss` (effectiveness), :class:`MotorStuck` (the rotor
    holds a speed whatever its command), :class:`PayloadAttach` / :class:`PayloadRelease` (mass
    ``m_p`` at body offset ``r``: mass ``m + m_p``, inertia ``+ m_p (|r|^2 - r_i^2)`` per axis,
    and the weight's moment ``r x m_p g_B``; the offset's coupling of translation and rotation
    is neglected [A]), :class:`ParameterChange`.
    """

    params: QuadrotorParams
    mass: object = None
    inertia: object = None
    damping: object = None
    k_thrust: object = None
    k_torque: object = None
    tau_motor: object = None
    motor_effectiveness: object = None
    omega_max: float | None = None
    x0: object = None
    rotors: RotorGeometry | None = None
    command: str = "wrench"
    thrust_curve: float = 0.0
    aero: AeroParams | None = None
    wind: object = None
    thrust_decay: float = 0.0
    omega_min: float = 0.0

    n_disturbances = 6
    n_outputs = 12

    def __post_init__(self):
        if self.omega_max is not None and not self.omega_max > 0:
            raise ParameterError(describe("omega_max", "None or > 0 (rad/s)", self.omega_max))
        if self.command not in ("wrench", "motors"):
            raise ParameterError(describe("command", "'wrench' or 'motors'", self.command))
        if self.command == "motors" and self.omega_max is None:
            raise ParameterError(
                describe("omega_max", "a speed limit > 0 with command='motors'", self.omega_max)
            )
        if not (isinstance(self.thrust_curve, int | float) and 0.0 <= self.thrust_curve <= 1.0):
            raise ParameterError(describe("thrust_curve", "in [0, 1]", self.thrust_curve))
        if self.rotors is not None and not isinstance(self.rotors, RotorGeometry):
            raise ParameterError(describe("rotors", "None or a RotorGeometry", self.rotors))
        if self.aero is not None and not isinstance(self.aero, AeroParams):
            raise ParameterError(describe("aero", "None or an AeroParams", self.aero))
        if self.wind is not None and not callable(getattr(self.wind, "step", None)):
            raise ParameterError(describe("wind", "None or a wind model with step()", self.wind))
        if not (isinstance(self.thrust_decay, int | float) and 0 <= self.thrust_decay < 1):
            raise ParameterError(
                describe("thrust_decay", "in [0, 1) per second", self.thrust_decay)
            )
        hi = math.inf if self.omega_max is None else self.omega_max
        if not (isinstance(self.omega_min, int | float) and 0 <= self.omega_min < hi):
            raise ParameterError(describe("omega_min", f"in [0, omega_max = {hi})", self.omega_min))

    @property
    def n_rotors(self) -> int:
        return 4 if self.rotors is None else self.rotors.n_rotors

    @property
    def n_inputs(self) -> int:
        return 4 if self.command == "wrench" else self.n_rotors

    def _geometry(self, arm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hub positions ``(n_runs, n_rotors, 2)`` and spin directions ``(n_rotors,)``."""
        if self.rotors is None:
            return rotor_positions(1.0)[None] * arm[:, None, None], np.array([-1.0, 1, -1, 1])
        return np.broadcast_to(self.rotors.xy, (arm.size, self.n_rotors, 2)), self.rotors.spin

    def init(self, n_runs: int, ts: float, substeps: int = 10) -> dict:
        p = self.params
        v = {
            name: per_run(
                name,
                getattr(p, name) if getattr(self, name, None) is None else getattr(self, name),
                n_runs,
            )
            for name in _SCALARS
        }
        v["inertia"] = per_run(
            "inertia", p.inertia if self.inertia is None else self.inertia, n_runs, (3,)
        )
        v["damping"] = per_run(
            "damping", p.damping if self.damping is None else self.damping, n_runs, (3,)
        )
        nr = self.n_rotors
        v["motor_effectiveness"] = per_run(
            "motor_effectiveness",
            np.ones(nr) if self.motor_effectiveness is None else self.motor_effectiveness,
            n_runs,
            (nr,),
        )
        for name in ("mass", "k_thrust", "k_torque", "arm", "tau_motor"):
            if not np.all(v[name] > 0):
                raise ParameterError(describe(name, "> 0 in every run", getattr(self, name)))
        if self.x0 is None:
            x0 = np.zeros((n_runs, 12 + nr))
            x0[:, 12:] = np.sqrt(v["mass"] * p.g / (nr * v["k_thrust"]))[:, None]
        else:
            x0 = per_run("x0", self.x0, n_runs, (12 + nr,))
        v["aero"] = np.tile(self.aero.vector if self.aero is not None else np.zeros(6), (n_runs, 1))
        v["payload"] = np.zeros((n_runs, 4))
        v["stuck"] = np.full((n_runs, nr), np.nan)  # NaN: free; else the held speed, rad/s
        st = {
            "x": x0,
            "values": v,
            "h": ts / substeps,
            "substeps": substeps,
            "ts": ts,
            "t": 0.0,
            "wind": np.zeros((n_runs, 3)),
            "chi_inv": self._mixer_inverse(v),
        }
        if self.wind is not None:
            st["wind_state"] = self.wind.init(n_runs, ts)
        return st

    def _mixer_inverse(self, v: dict) -> np.ndarray | None:
        if self.command == "motors":
            return None
        if self.rotors is None:  # the closed form of Eq. (11.32) (corrected)
            return mixer_inverse(v["k_thrust"], v["k_torque"], v["arm"])
        xy, spin = self._geometry(v["arm"])
        return np.linalg.pinv(wrench_matrix(xy, spin, v["k_thrust"], v["k_torque"]))

    def output(self, state: dict) -> np.ndarray:
        return state["x"][:, :12]

    def motor_reference(self, state: dict, u: np.ndarray) -> np.ndarray:
        """``Omega_ref`` of the command ``u`` (module docstring), shape (n_runs, n_rotors)."""
        if self.command == "motors":
            s = np.clip(u, 0.0, 1.0)
            f = self.thrust_curve
            om = self.omega_max * np.sqrt(f * s * s + (1.0 - f) * s)
        else:
            sq = np.einsum("rij,rj->ri", state["chi_inv"], u)
            om = np.sqrt(np.maximum(sq, 0.0))
            om = om if self.omega_max is None else np.minimum(om, self.omega_max)
        if self.omega_min > 0:
            om = np.maximum(om, self.omega_min)
        stuck = state["values"]["stuck"]
        return np.where(np.isnan(stuck), om, stuck)

    def kernel_args(self, v: dict, wind=None, t: float = 0.0) -> tuple:
        """The compiled derivative's per-run arguments (the module docstring of
        :mod:`adaptflight.plants.quadrotor.six_dof_kernel`) from the parameter values ``v`` of a
        state, the wind at ``t``: what the plant's own advance and the compiled 6-DOF loop pass."""
        return self._kernel_args(v, wind, t)

    def _kernel_args(self, v: dict, wind=None, t: float = 0.0) -> tuple:
        xy, spin = self._geometry(v["arm"])
        kt = (
            v["k_thrust"] * max(0.0, 1.0 - self.thrust_decay * t)
            if self.thrust_decay
            else v["k_thrust"]
        )
        n = xy.shape[0]
        return kernel_args((
            v["mass"], v["inertia"], v["damping"], kt, v["k_torque"], v["tau_motor"],
            xy, spin, v["motor_effectiveness"],
            float(self.params.g), v.get("aero", np.zeros((n, 6))),
            np.zeros((n, 3)) if wind is None else wind,
            v.get("payload", np.zeros((n, 4))),
        ), np.float64)  # fmt: skip

    def derivative(self, x: np.ndarray, om_ref: np.ndarray, d: np.ndarray, v: dict) -> np.ndarray:
        """``x'`` (n_runs, 12 + n_rotors) of the equations of the module docstring (compiled:
        :mod:`adaptflight.plants.quadrotor.six_dof_kernel`)."""
        from adaptflight.plants.quadrotor import six_dof_kernel as kern

        f64 = np.float64
        xs = (kernel_array(x, f64), kernel_array(om_ref, f64), kernel_array(d, f64))
        return kern.derivative(*xs, *self._kernel_args(v))

    def advance(self, state: dict, u: np.ndarray, d: np.ndarray) -> dict:
        """RK4 substeps over one controller period with ``u`` and ``d`` held (compiled)."""
        from adaptflight.plants.quadrotor import six_dof_kernel as kern

        om_ref = np.ascontiguousarray(self.motor_reference(state, u), dtype=float)
        t = state.get("t", 0.0)
        new = dict(state)
        wind = state.get("wind")
        if self.wind is not None:
            new["wind_state"], wind = self.wind.step(state["wind_state"], t)
            new["wind"] = wind
        step = kern.advance if state["x"].shape[0] >= _PARALLEL_MIN_RUNS else kern.advance_serial
        x = step(
            *(kernel_array(a, np.float64) for a in (state["x"], om_ref, d)),
            *self._kernel_args(state["values"], wind, t), state["h"], state["substeps"],
        )  # fmt: skip
        new["x"] = x
        new["t"] = t + state.get("ts", state["h"] * state["substeps"])
        return new

    def apply_event(self, state: dict, event) -> dict:
        """:class:`MotorLoss`, :class:`MotorStuck`, :class:`PayloadAttach`,
        :class:`PayloadRelease` or a :class:`ParameterChange` of a parameter (class notes)."""
        v = dict(state["values"])
        n_runs = state["x"].shape[0]
        if isinstance(event, MotorStuck | MotorLoss) and event.motor > self.n_rotors:
            raise ParameterError(
                describe(f"{type(event).__name__}.motor", f"in 1..{self.n_rotors}", event.motor)
            )
        if isinstance(event, MotorStuck):
            stuck = v["stuck"].copy()
            i = event.motor - 1
            held = state["x"][:, 12 + i] if event.speed is None else event.speed
            stuck[:, i] = per_run("speed", held, n_runs)
            v["stuck"] = stuck
        elif isinstance(event, PayloadAttach | PayloadRelease):
            v = self._payload(v, event, n_runs)
        elif isinstance(event, MotorLoss):
            eff = v["motor_effectiveness"].copy()
            eff[:, event.motor - 1] *= 1.0 - per_run("fraction", event.fraction, n_runs)
            v["motor_effectiveness"] = eff
        elif isinstance(event, ParameterChange) and event.name in _CHANGEABLE:
            tail = v[event.name].shape[1:]
            v[event.name] = (
                per_run(event.name, event.value, n_runs, tail)
                if event.value is not None
                else v[event.name] * per_run("factor", event.factor, n_runs, tail)
            )
        else:
            raise ParameterError(
                describe(
                    "event",
                    "a MotorLoss, MotorStuck, PayloadAttach, PayloadRelease or a ParameterChange "
                    f"of one of {sorted(_CHANGEABLE)}",
                    event,
                )
            )
        new = {**state, "values": v}
        new["chi_inv"] = self._mixer_inverse(v)
        return new

    @staticmethod
    def _payload(v: dict, event, n_runs: int) -> dict:
        old = v["payload"]
        r_old = old[:, 1:]
        m_old = old[:, 0]
        # remove the attached payload, then add the new one (attach replaces, release clears)
        mass = v["mass"] - m_old
        inertia = v["inertia"] - m_old[:, None] * (np.sum(r_old**2, 1, keepdims=True) - r_old**2)
        pay = np.zeros_like(old)
        if isinstance(event, PayloadAttach):
            m = per_run("mass", event.mass, n_runs)
            r = np.broadcast_to(np.asarray(event.offset, float), (n_runs, 3))
            mass = mass + m
            inertia = inertia + m[:, None] * (np.sum(r**2, 1, keepdims=True) - r**2)
            pay = np.concatenate([m[:, None], r], axis=1)
        return {**v, "mass": mass, "inertia": inertia, "payload": pay}
