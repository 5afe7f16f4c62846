"""Position and rate limits of an actuator: one implementation for the plant-side
:class:`~adaptflight.plants.ActuatorLimits` and the controller-side actuator model of
:class:`~adaptflight.laws.ControlDeficiencyHedge`."""

from __future__ import annotations

import numpy as np

from adaptflight.errors import ParameterError, describe


def check_limit(name: str, value) -> None:
    """``value`` is None or finite numbers > 0 (a scalar or one per channel)."""
    if value is not None and not np.all(np.isfinite(value) & (np.asarray(value, float) > 0)):
        raise ParameterError(describe(name, "None or finite numbers > 0", value))


def limited(u: np.ndarray, prev: np.ndarray, saturation, rate_limit, ts: float) -> np.ndarray:
    """``u`` clipped to ``+-saturation``, then moved from ``prev`` by at most ``rate_limit ts``."""
    v = u if saturation is None else np.clip(u, -saturation, saturation)
    if rate_limit is not None:
        step = np.asarray(rate_limit, float) * ts
        v = prev + np.clip(v - prev, -step, step)
    return v
