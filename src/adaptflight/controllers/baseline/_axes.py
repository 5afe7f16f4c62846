"""Per-axis (roll, pitch, yaw) parameter validation shared by the autopilot baselines."""

from __future__ import annotations

import numpy as np

from adaptflight.errors import ParameterError, describe

#: The body z axis (FRD: down).
EZ = np.array([0.0, 0.0, 1.0])


def vec3(name: str, v, lo: float = 0.0) -> tuple[float, float, float]:
    """Three finite values >= ``lo`` (roll, pitch, yaw) as a tuple of floats."""
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(a < lo):
        raise ParameterError(describe(name, f"3 finite values >= {lo:g} (roll, pitch, yaw)", v))
    return tuple(float(x) for x in a)  # type: ignore[return-value]
