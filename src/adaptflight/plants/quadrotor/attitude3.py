"""Three-axis attitude model of thesis Eq. (12.48) with a moment-level motor lag per axis.

::

    alpha_e' = E^{-1}(phi, theta) omega_b
    omega_b' = K (A omega_b + lambda m + d) + H f(omega_b)        (K = I^{-1}, H of Eq. (12.16))
    m'       = (u - m) / tau

Uncertainty enters through the per-run inertia, damping, gyroscopic coefficients and
effectiveness (``K_n Lambda_K``, ``A_n + A_delta``, ``H_n + H_delta`` of Eq. (12.49)).
Nonlinear (``E^{-1}``, ``f``): advanced by RK4 substeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.plants._integrate import rk4_step
from adaptflight.plants._linear import per_run
from adaptflight.plants.quadrotor.params import QuadrotorParams
from adaptflight.rigid_body import euler_rate_matrix_inv, gyro_coupling
from adaptflight.signals.events import ParameterChange

__all__ = ["AttitudePlant3"]


@dataclass(frozen=True, kw_only=True)
class AttitudePlant3:
    """Attitude dynamics of the three axes; outputs ``[phi, theta, psi, p, q, r]``.

    Parameters
    ----------
    params : QuadrotorParams
    inertia, damping, gyro, effectiveness : array_like, optional
        Per-run overrides, shape ``(3,)`` or ``(n_runs, 3)``; ``gyro`` defaults to Eq. (12.16).
    tau_motor : float or array_like, optional
    x0 : array_like, optional
        ``[phi, theta, psi, p, q, r, m_x, m_y, m_z]``.
    """

    params: QuadrotorParams
    inertia: object = None
    damping: object = None
    gyro: object = None
    effectiveness: object = None
    tau_motor: object = None
    x0: object = None

    n_inputs = 3
    n_disturbances = 3
    n_outputs = 6

    def init(self, n_runs: int, ts: float, substeps: int = 20) -> dict:
        """State for ``n_runs``; ``substeps`` RK4 steps per period ``ts`` (the engine passes
        ``plant_rate / controller_rate``)."""
        p = self.params
        v = {
            "inertia": per_run(
                "inertia", p.inertia if self.inertia is None else self.inertia, n_runs, (3,)
            ),
            "damping": per_run(
                "damping", p.damping if self.damping is None else self.damping, n_runs, (3,)
            ),
            "gyro": per_run("gyro", p.gyro if self.gyro is None else self.gyro, n_runs, (3,)),
            "effectiveness": per_run(
                "effectiveness",
                p.effectiveness if self.effectiveness is None else self.effectiveness,
                n_runs,
                (3,),
            ),
            "tau_motor": per_run(
                "tau_motor", p.tau_motor if self.tau_motor is None else self.tau_motor, n_runs
            )[:, None],
        }
        x0 = per_run("x0", np.zeros(9) if self.x0 is None else self.x0, n_runs, (9,))
        return {"x": x0, "values": v, "h": ts / substeps, "substeps": substeps}

    def output(self, state: dict) -> np.ndarray:
        return state["x"][:, :6]

    @staticmethod
    def derivative(x: np.ndarray, u: np.ndarray, d: np.ndarray, v: dict) -> np.ndarray:
        ang, w, m = x[:, :3], x[:, 3:6], x[:, 6:9]
        Ei = euler_rate_matrix_inv(ang[:, 0], ang[:, 1])
        dang = np.einsum("rij,rj->ri", Ei, w)
        dw = (v["damping"] * w + v["effectiveness"] * m + d) / v["inertia"] + v[
            "gyro"
        ] * gyro_coupling(w)
        dm = (u - m) / v["tau_motor"]
        return np.concatenate([dang, dw, dm], axis=1)

    def advance(self, state: dict, u: np.ndarray, d: np.ndarray) -> dict:
        v = state["values"]
        x = state["x"]
        for _ in range(state["substeps"]):
            x = rk4_step(lambda z: self.derivative(z, u, d, v), x, state["h"])
        return {**state, "x": x}

    def apply_event(self, state: dict, event) -> dict:
        """:class:`ParameterChange` of inertia, damping, gyro, effectiveness or tau_motor."""
        if not isinstance(event, ParameterChange) or event.name not in state["values"]:
            raise ParameterError(
                describe("event", f"a ParameterChange of one of {sorted(state['values'])}", event)
            )
        v = dict(state["values"])
        n_runs = state["x"].shape[0]
        tail = v[event.name].shape[1:]
        v[event.name] = (
            per_run(event.name, event.value, n_runs, tail)
            if event.value is not None
            else v[event.name] * per_run("factor", event.factor, n_runs, tail)
        )
        return {**state, "values": v}
