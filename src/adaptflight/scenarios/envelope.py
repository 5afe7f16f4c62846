"""The rules that say a 6-DOF run failed physically, and the disturbance families of the
failure boundaries, shared by the full-vehicle and the autopilot scenarios."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from adaptflight.sim import SimResult
from adaptflight.sim.result import STATUS_CRASHED

__all__ = ["FAMILIES", "ground_contact"]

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


def ground_contact(res: SimResult) -> SimResult:
    """Mark a run that comes back to the ground (``z_NED >= 0`` after it has been airborne; it
    takes off from ``z = 0``) as ``crashed`` from that time, unless it failed earlier: a vehicle
    on the ground must never count as ok, however finite its state stays (at a fine plant rate a
    crash can stay under the engine's divergence limit for the whole run)."""
    z = res["y"][:, :, 2]
    hit = (z >= 0.0) & (np.maximum.accumulate(z < 0.0, axis=1))
    t_hit = np.where(hit.any(axis=1), res.t[np.argmax(hit, axis=1)], np.inf)
    crashed = t_hit < np.where(res.ok, np.inf, res.failed_at)
    if not crashed.any():
        return res
    status = res.status.astype(object)
    failed_at = res.failed_at.copy()
    status[crashed] = STATUS_CRASHED
    failed_at[crashed] = t_hit[crashed]
    return replace(res, status=status.astype(str), failed_at=failed_at)
