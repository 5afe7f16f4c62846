"""Single-axis attitude model used in every Ch. 12.4 / Ch. 13 simulation (spec part 4 Sec. 5.5).

::

    Theta' = q
    q'     = (A q + lambda m + d) / I          (K = 1/I; Eq. (12.3) with f(omega) = 0)
    m'     = (u - m) / tau                      (moment-level motor lag, Eq. (12.29))

``u`` is the commanded moment after the command path (saturation, n-sample delay), ``d`` an
external moment (N m). The model is linear, so the engine advances it exactly over each tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.plants._linear import linear_advance, linear_state, per_run
from adaptflight.plants.quadrotor.params import QuadrotorParams
from adaptflight.signals.events import MotorLoss, ParameterChange

__all__ = ["PitchAxisPlant"]

_AXIS = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True, kw_only=True)
class PitchAxisPlant:
    """One attitude axis of the quadrotor (default the pitch axis Y).

    Parameters
    ----------
    params : QuadrotorParams
        Vehicle; inertia, damping, motor time constant and effectiveness of ``axis`` are used.
    axis : str
        'x', 'y' or 'z'.
    inertia, damping, tau_motor, effectiveness : float or array_like, optional
        Per-run overrides ``(n_runs,)`` for Monte Carlo (kg m^2, N m s, s, -).
    x0 : array_like, optional
        Initial ``[Theta (rad), q (rad/s), m (N m)]``.

    Notes
    -----
    Motor loss (:class:`~adaptflight.signals.MotorLoss`) of a fraction ``rho`` of motor ``i`` at
    hover
    thrust ``m g`` allocated by the mixer inverse (Eq. (11.32)), with L = N = 0, changes the pitch
    moment by ``-rho x_i m g / 4 - (rho/4) M`` where ``x_i = +-b/sqrt(2)`` (spec part 4 Sec. 8):
    a moment step plus the gain factor ``1 - rho/4`` on the realised moment.
    """

    params: QuadrotorParams
    axis: str = "y"
    inertia: object = None
    damping: object = None
    tau_motor: object = None
    effectiveness: object = None
    x0: object = None

    def __post_init__(self):
        if self.axis not in _AXIS:
            raise ParameterError(describe("axis", "one of 'x', 'y', 'z'", self.axis))

    n_inputs = 1
    n_disturbances = 1
    n_outputs = 2
    output_names = ("theta", "q")

    def _values(self, n_runs: int) -> dict:
        k = _AXIS[self.axis]
        p = self.params
        vals = {
            "inertia": p.inertia[k] if self.inertia is None else self.inertia,
            "damping": p.damping[k] if self.damping is None else self.damping,
            "tau_motor": p.tau_motor if self.tau_motor is None else self.tau_motor,
            "effectiveness": p.effectiveness if self.effectiveness is None else self.effectiveness,
        }
        out = {name: per_run(name, v, n_runs) for name, v in vals.items()}
        for name in ("inertia", "tau_motor", "effectiveness"):
            if not np.all(out[name] > 0):
                raise ParameterError(describe(name, "> 0 in every run", vals[name]))
        return out

    @staticmethod
    def _continuous(v: dict):
        n_runs = v["inertia"].shape[0]
        Ac = np.zeros((n_runs, 3, 3))
        Bc = np.zeros((n_runs, 3, 2))
        Ac[:, 0, 1] = 1.0
        Ac[:, 1, 1] = v["damping"] / v["inertia"]
        Ac[:, 1, 2] = v["effectiveness"] / v["inertia"]
        Ac[:, 2, 2] = -1.0 / v["tau_motor"]
        Bc[:, 1, 1] = 1.0 / v["inertia"]
        Bc[:, 2, 0] = 1.0 / v["tau_motor"]
        return Ac, Bc

    def init(self, n_runs: int, ts: float, substeps: int = 1) -> dict:
        # linear: advanced exactly over the period, whatever the substeps
        v = self._values(n_runs)
        x0 = per_run("x0", np.zeros(3) if self.x0 is None else self.x0, n_runs, (3,))
        st = linear_state(*self._continuous(v), ts, x0)
        st.update(values=v, ts=ts, d_offset=np.zeros((n_runs, 1)))
        return st

    def output(self, state: dict) -> np.ndarray:
        return state["x"][:, :2]

    def advance(self, state: dict, u: np.ndarray, d: np.ndarray) -> dict:
        new = dict(state)
        ud = np.concatenate([u, d + state["d_offset"]], axis=1)
        new["x"] = linear_advance(state, ud)
        return new

    def apply_event(self, state: dict, event) -> dict:
        """Apply a :class:`ParameterChange` (inertia, damping, tau_motor, effectiveness) or a
        :class:`MotorLoss` (gain factor and moment step, see Notes of the class)."""
        n_runs = state["x"].shape[0]
        v = dict(state["values"])
        d_offset = state["d_offset"]
        if isinstance(event, ParameterChange):
            if event.name not in v:
                raise ParameterError(
                    describe("ParameterChange.name", f"one of {sorted(v)}", event.name)
                )
            v[event.name] = (
                per_run(event.name, event.value, n_runs)
                if event.value is not None
                else v[event.name] * per_run("factor", event.factor, n_runs)
            )
        elif isinstance(event, MotorLoss):
            if self.axis == "z":
                raise ParameterError(describe("axis", "'x' or 'y' for a MotorLoss", self.axis))
            rho = per_run("fraction", event.fraction, n_runs)
            p = self.params
            arm = p.arm / math.sqrt(2.0)
            # rotor positions of the X configuration (spec part 4 Sec. 2.1)
            pos = {1: (arm, -arm), 2: (arm, arm), 3: (-arm, arm), 4: (-arm, -arm)}[event.motor]
            lever = pos[0] if self.axis == "y" else -pos[1]
            v["effectiveness"] = v["effectiveness"] * (1.0 - rho / 4.0)
            d_offset = d_offset - (rho * lever * p.mass * p.g / 4.0)[:, None]
        else:
            raise ParameterError(describe("event", "a ParameterChange or MotorLoss", event))
        new = linear_state(*self._continuous(v), state["ts"], state["x"])
        new.update(values=v, ts=state["ts"], d_offset=d_offset)
        return new
