"""A controller followed by an autopilot's control allocation (mixer), with its feedback.

Autopilot rate controllers read the allocator's saturation report of the previous cycle (PX4's
``control_allocator_status``, ArduPilot's ``motors.limit``) to freeze their integrators. That
report is a message the controller receives, like a measurement: :class:`Allocated` appends it
to ``y`` (after the plant's outputs) for the wrapped controller and keeps it as explicit state.
An augmentation composed inside (``Allocated(controller=Augmented(...))``) adds ``u_a`` to the
virtual command (the torque setpoint) before the allocation, where PX4's and ArduPilot's
custom-controller hooks inject it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["Allocated", "WrenchAllocator", "augmentation_of", "replace_augmentation"]


@dataclass(frozen=True, kw_only=True)
class Allocated:
    """``motors = allocate(controller(r, [y, feedback]))``.

    Parameters
    ----------
    controller : controller
        Outputs the virtual command ``v`` (e.g. ``[thrust, tau_x, tau_y, tau_z]``).
    allocator : allocator
        ``init(n_runs) -> feedback (n_runs, n_feedback)``, ``allocate(feedback, v) ->
        (feedback, motors (n_runs, n_rotors), extras)``, ``n_rotors``, ``n_feedback``.

    reconfigure : (float, allocator), optional
        From this time (s) on, allocate with the second allocator (e.g. PX4's with a failed motor
        removed, after its failure detector fired: an ideal detector with the latency the
        caller chooses).

    The extras add ``v`` (the virtual command) and ``feedback`` to the controller's.
    """

    controller: object
    allocator: object
    reconfigure: tuple | None = None

    def __post_init__(self):
        for name, meth in (("controller", "step"), ("allocator", "allocate")):
            part = getattr(self, name)
            if not callable(getattr(part, meth, None)):
                raise ParameterError(describe(name, f"an object with {meth}(...)", part))
        if self.reconfigure is not None and not (
            isinstance(self.reconfigure, tuple) and len(self.reconfigure) == 2
            and callable(getattr(self.reconfigure[1], "allocate", None))
        ):  # fmt: skip
            raise ParameterError(
                describe("reconfigure", "None or (time, allocator)", self.reconfigure)
            )

    @property
    def n_outputs(self) -> int:
        return self.allocator.n_rotors

    def init(self, n_runs: int) -> dict:
        return {"inner": self.controller.init(n_runs), "feedback": self.allocator.init(n_runs)}

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        fb = state["feedback"]
        inner, v, ex = self.controller.step(state["inner"], t, r, np.concatenate([y, fb], axis=1))
        alloc = self.allocator
        if self.reconfigure is not None and t >= self.reconfigure[0] - 1e-9:
            alloc = self.reconfigure[1]
        fb_new, motors, ax = alloc.allocate(fb, v)
        return {"inner": inner, "feedback": fb_new}, motors, {**ex, **ax, "v": v, "feedback": fb}


@dataclass(frozen=True, kw_only=True)
class WrenchAllocator:
    """The thesis's mixer (Eq. (11.30)-(11.32), corrected inverse) with the motors' speed limits,
    and the deficiency it reports.

    ``Omega^2 = clip(chi^-1 [T, L, M, N], omega_min^2, omega_max^2)``, the command of each motor
    through the inverse of the rotors' thrust curve (``Omega = omega_max sqrt(f s^2 + (1 - f) s)``,
    :class:`~adaptflight.plants.quadrotor.Quadrotor6DOF` with ``command="motors"``), and the
    feedback ``Delta = v - chi Omega^2``: the part of the wrench the motors could not deliver
    ``(n_runs, 4)``, [T, L, M, N]. It is the thesis loop's saturation made visible: the plant in
    wrench mode clips the same speeds silently.

    Parameters
    ----------
    k_thrust, k_torque, arm : float
        Rotor constants (N/(rad/s)^2, N m/(rad/s)^2) and arm, m.
    omega_max, omega_min : float
        Motor speed limits, rad/s.
    thrust_curve : float
        ``f`` of the thrust curve, [0, 1].
    """

    k_thrust: float
    k_torque: float
    arm: float
    omega_max: float
    omega_min: float = 0.0
    thrust_curve: float = 0.0

    n_rotors = 4
    n_feedback = 4

    def __post_init__(self):
        from adaptflight.vehicle.mixer import mixer_inverse, mixer_matrix

        for name in ("k_thrust", "k_torque", "arm", "omega_max"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ParameterError(describe(name, "a finite number > 0", v))
        if not 0 <= self.omega_min < self.omega_max:
            raise ParameterError(describe("omega_min", "in [0, omega_max)", self.omega_min))
        if not 0 <= self.thrust_curve <= 1:
            raise ParameterError(describe("thrust_curve", "in [0, 1]", self.thrust_curve))
        chi = mixer_matrix(self.k_thrust, self.k_torque, self.arm)
        chi_inv = mixer_inverse(self.k_thrust, self.k_torque, self.arm)
        object.__setattr__(self, "_mats", (chi.T.copy(), chi_inv.T.copy()))

    def init(self, n_runs: int) -> np.ndarray:
        return np.zeros((n_runs, self.n_feedback))

    def allocate(self, feedback: np.ndarray, v: np.ndarray):
        chiT, chi_invT = self._mats
        sq = np.clip(v @ chi_invT, self.omega_min**2, self.omega_max**2)
        w = sq / self.omega_max**2  # (Omega/omega_max)^2 = f s^2 + (1 - f) s
        f = self.thrust_curve
        if f == 0:
            s = w
        else:
            s = (-(1.0 - f) + np.sqrt((1.0 - f) ** 2 + 4.0 * f * w)) / (2.0 * f)
        achieved = sq @ chiT
        return v - achieved, s, {"achieved": achieved}


def _wrapped(controller):
    """The controller a wrapper flies (an :class:`Allocated` before its allocation, an
    ``Estimated`` on its estimates, a ``FaultedSensors`` on its faulty measurements), or None
    for a controller that wraps none."""
    from adaptflight.controllers.estimation import Estimated
    from adaptflight.controllers.sensor_faults import FaultedSensors

    if isinstance(controller, Allocated | Estimated | FaultedSensors):
        return controller.controller
    return None


def augmentation_of(controller):
    """The :class:`~adaptflight.controllers.Augmented` a controller flies (itself, or the one
    inside its wrappers: :class:`Allocated`, ``Estimated``), or None for a baseline alone."""
    from adaptflight.controllers.augment.composition import Augmented

    while not isinstance(controller, Augmented):
        controller = _wrapped(controller)
        if controller is None:
            return None
    return controller


def replace_augmentation(controller, new):
    """``controller`` with the ``Augmented`` it flies (see :func:`augmentation_of`) replaced by
    ``new`` (any controller of the engine protocol: e.g. the same design compiled to C)."""
    from adaptflight.controllers.augment.composition import Augmented

    if isinstance(controller, Augmented):
        return new
    inner = _wrapped(controller)
    if inner is None:
        raise ParameterError(
            describe(
                "controller", "a controller that flies an augmentation", type(controller).__name__
            )
        )
    return dataclasses.replace(controller, controller=replace_augmentation(inner, new))
