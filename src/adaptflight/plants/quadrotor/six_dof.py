"""6-DOF quadrotor: rigid body (NED, Euler 3-2-1), X mixer, first-order motors, faults.

State ``x`` (16): ``[P_e (3, m), V_b (3, m/s), alpha_e (3, rad), omega_b (3, rad/s),
Omega (4, rad/s)]``.
Input ``u`` (4): commanded ``[T (N), L, M, N (N m)]``; the mixer inverse gives
``Omega_ref = sqrt(max(chi^{-1} u, 0))`` (Eq. (11.32), clipped [A]), each motor follows
``Omega' = (Omega_ref - Omega)/tau`` (Eq. (11.33)). Disturbance ``d`` (6): body moment (3, N m) and
body force (3, N). Equations (Eq. (11.8)-(11.29))::

    P_e'     = T_BE^T V_b
    V_b'     = -omega_b x V_b + (T_BE [0, 0, m g] + [0, 0, -sum T_i] + F_d) / m
    alpha_e' = E^{-1} omega_b
    omega_b' = I^{-1} (chi[1:4] (eff_i Omega_i^2) + A omega_b - omega_b x I omega_b + M_d)

with ``T_i = eff_i K_T Omega_i^2``; the moments are the rows of ``chi`` (no leading minus:
Eq. (11.25) prints one, spec part 4 erratum 1). Nonlinear: RK4 substeps per controller period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.plants._integrate import rk4_step
from adaptflight.plants._linear import per_run
from adaptflight.plants.quadrotor.mixer import mixer_inverse
from adaptflight.plants.quadrotor.params import QuadrotorParams
from adaptflight.rigid_body import dcm_body_from_earth, euler_rate_matrix_inv
from adaptflight.signals.events import MotorLoss, ParameterChange

__all__ = ["Quadrotor6DOF"]

_SCALARS = ("mass", "k_thrust", "k_torque", "arm", "tau_motor")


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
        Motor speed limit, rad/s ([A]: not given by the thesis; default none).
    x0 : array_like, optional
        Initial state (16); default: at rest at the origin, motors at hover speed.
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

    n_inputs = 4
    n_disturbances = 6
    n_outputs = 12

    def __post_init__(self):
        if self.omega_max is not None and not self.omega_max > 0:
            raise ParameterError(describe("omega_max", "None or > 0 (rad/s)", self.omega_max))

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
        v["motor_effectiveness"] = per_run(
            "motor_effectiveness",
            np.ones(4) if self.motor_effectiveness is None else self.motor_effectiveness,
            n_runs,
            (4,),
        )
        for name in ("mass", "k_thrust", "k_torque", "arm", "tau_motor"):
            if not np.all(v[name] > 0):
                raise ParameterError(describe(name, "> 0 in every run", getattr(self, name)))
        if self.x0 is None:
            x0 = np.zeros((n_runs, 16))
            x0[:, 12:] = np.sqrt(v["mass"] * p.g / (4 * v["k_thrust"]))[:, None]
        else:
            x0 = per_run("x0", self.x0, n_runs, (16,))
        return {
            "x": x0,
            "values": v,
            "h": ts / substeps,
            "substeps": substeps,
            "chi_inv": mixer_inverse(v["k_thrust"], v["k_torque"], v["arm"]),
        }

    def output(self, state: dict) -> np.ndarray:
        return state["x"][:, :12]

    def motor_reference(self, state: dict, u: np.ndarray) -> np.ndarray:
        """``Omega_ref`` of the commanded ``[T, L, M, N]``, shape (n_runs, 4)."""
        sq = np.einsum("rij,rj->ri", state["chi_inv"], u)
        om = np.sqrt(np.maximum(sq, 0.0))
        return om if self.omega_max is None else np.minimum(om, self.omega_max)

    def derivative(self, x: np.ndarray, om_ref: np.ndarray, d: np.ndarray, v: dict) -> np.ndarray:
        g = self.params.g
        vel, ang, w, om = x[:, 3:6], x[:, 6:9], x[:, 9:12], x[:, 12:16]
        T = dcm_body_from_earth(ang[:, 0], ang[:, 1], ang[:, 2])
        dpos = np.einsum("rji,rj->ri", T, vel)  # T_BE^T V_b
        om2 = v["motor_effectiveness"] * om * om
        thrust = v["k_thrust"][:, None] * om2
        a = v["arm"][:, None] / np.sqrt(2.0) * thrust
        mom = np.stack(
            [
                a[:, 0] - a[:, 1] - a[:, 2] + a[:, 3],
                a[:, 0] + a[:, 1] - a[:, 2] - a[:, 3],
                v["k_torque"] * (-om2[:, 0] + om2[:, 1] - om2[:, 2] + om2[:, 3]),
            ],
            axis=1,
        )
        m = v["mass"][:, None]
        force = m * g * T[:, :, 2] + d[:, 3:6]
        force[:, 2] -= thrust.sum(axis=1)
        dvel = -np.cross(w, vel) + force / m
        Ei = euler_rate_matrix_inv(ang[:, 0], ang[:, 1])
        dang = np.einsum("rij,rj->ri", Ei, w)
        I = v["inertia"]
        dw = (mom + v["damping"] * w - np.cross(w, I * w) + d[:, :3]) / I
        dom = (om_ref - om) / v["tau_motor"][:, None]
        return np.concatenate([dpos, dvel, dang, dw, dom], axis=1)

    def advance(self, state: dict, u: np.ndarray, d: np.ndarray) -> dict:
        v = state["values"]
        om_ref = self.motor_reference(state, u)
        x = state["x"]
        for _ in range(state["substeps"]):
            x = rk4_step(lambda z: self.derivative(z, om_ref, d, v), x, state["h"])
        return {**state, "x": x}

    def apply_event(self, state: dict, event) -> dict:
        """:class:`MotorLoss` (motor effectiveness) or :class:`ParameterChange` of a parameter."""
        v = dict(state["values"])
        n_runs = state["x"].shape[0]
        if isinstance(event, MotorLoss):
            eff = v["motor_effectiveness"].copy()
            eff[:, event.motor - 1] *= 1.0 - per_run("fraction", event.fraction, n_runs)
            v["motor_effectiveness"] = eff
        elif isinstance(event, ParameterChange) and event.name in v:
            tail = v[event.name].shape[1:]
            v[event.name] = (
                per_run(event.name, event.value, n_runs, tail)
                if event.value is not None
                else v[event.name] * per_run("factor", event.factor, n_runs, tail)
            )
        else:
            raise ParameterError(
                describe("event", f"a MotorLoss or a ParameterChange of one of {sorted(v)}", event)
            )
        new = {**state, "values": v}
        new["chi_inv"] = mixer_inverse(v["k_thrust"], v["k_torque"], v["arm"])
        return new
