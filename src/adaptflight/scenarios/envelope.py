"""The rules that say a 6-DOF run failed physically, and the disturbance families of the
failure boundaries, shared by the full-vehicle and the autopilot scenarios."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from adaptflight.sim import SimResult
from adaptflight.sim.result import STATUS_CRASHED

__all__ = [
    "AIRBORNE_BY",
    "AIRBORNE_HEIGHT",
    "BELOW_GROUND",
    "FAMILIES",
    "MAX_TILT",
    "ground_contact",
]

#: Disturbance families of :func:`~adaptflight.scenarios.autopilot.autopilot_boundary` and
#: :func:`~adaptflight.scenarios.full_vehicle.full_vehicle_boundary`: (unit, description, integer).
FAMILIES = {
    "wind": ("m/s", "steady wind from t_fault (with drag)", False),
    "gust": ("m/s", "1-cosine gust amplitude at t_fault (with drag)", False),
    "turbulence": ("x", "Dryden turbulence intensity (1 = MIL-F-8785C sigma at w20)", False),
    "loss": ("", "thrust fraction lost by motor `motor` at t_fault", False),
    "payload": ("kg", "payload mass at payload_offset, attached at t_fault", False),
    "delay": ("ticks", "extra command delay, rate-loop ticks", True),
    "noise": (
        "x",
        "IMU noise and bias-walk multiplier (1 = the x500's IMU), estimator in the loop",
        False,
    ),
}


#: The physical envelope of every 6-DOF run (NED, the vehicle takes off from ``z = 0``): below
#: the ground plane by more than this (m: there is no ground model, so a vehicle that sinks
#: through it has hit it), tilted past this (rad, the angle of the body z axis from the
#: vertical: upside down), or never ``AIRBORNE_HEIGHT`` (m) above the ground by
#: ``AIRBORNE_BY`` (s) after the start, a run has crashed.
BELOW_GROUND = 0.1
MAX_TILT = np.pi / 2
AIRBORNE_HEIGHT = 0.05
AIRBORNE_BY = 1.0


def ground_contact(res: SimResult) -> SimResult:
    """Mark every run that leaves the physical envelope as ``crashed`` from the time it does
    (unless it failed earlier), so a failed flight never counts as ok, however finite its state
    stays: it comes back to the ground (``z_NED >= 0`` after it has been airborne), it sinks
    :data:`BELOW_GROUND` below the ground plane (from t = 0: a vehicle that never lifts off
    under a heavy payload), it tilts past :data:`MAX_TILT` (upside down, from t = 0: a motor
    stopped at the start), or it is not :data:`AIRBORNE_HEIGHT` up by :data:`AIRBORNE_BY`."""
    y = res["y"]
    z, t = y[:, :, 2], res.t
    up = z < 0.0
    came_down = (z >= 0.0) & np.maximum.accumulate(up, axis=1)
    tilt = np.arccos(np.clip(np.cos(y[:, :, 6]) * np.cos(y[:, :, 7]), -1.0, 1.0))
    out = came_down | (z > BELOW_GROUND) | (tilt > MAX_TILT)
    if t.size and t[-1] >= AIRBORNE_BY:  # a run long enough to have taken off
        late = t >= AIRBORNE_BY
        never = ~np.maximum.accumulate(z < -AIRBORNE_HEIGHT, axis=1)
        out |= never & late[None, :]
    t_hit = np.where(out.any(axis=1), t[np.argmax(out, axis=1)], np.inf)
    crashed = t_hit < np.where(res.ok, np.inf, res.failed_at)
    if not crashed.any():
        return res
    status = res.status.astype(object)
    failed_at = res.failed_at.copy()
    status[crashed] = STATUS_CRASHED
    failed_at[crashed] = t_hit[crashed]
    return replace(res, status=status.astype(str), failed_at=failed_at)
