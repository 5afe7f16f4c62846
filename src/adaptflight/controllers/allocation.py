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

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["Allocated"]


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
