"""Use a three-axis attitude controller on a single-axis plant (the thesis's pitch studies)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["SingleAxis"]

_AX = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True, kw_only=True)
class SingleAxis:
    """Embed ``y = [angle, rate]`` of one axis into the 3-axis measurement (others at 0) and
    return that axis's moment; the wrapped controller is unchanged.

    The wrapped controller must read angles at ``(0, 1, 2)`` and rates at ``(3, 4, 5)``.
    """

    controller: object
    axis: str = "y"

    n_outputs = 1

    def __post_init__(self):
        if self.axis not in _AX:
            raise ParameterError(describe("axis", "one of 'x', 'y', 'z'", self.axis))

    @property
    def index(self) -> int:
        """The axis's channel: 0 (x, roll), 1 (y, pitch) or 2 (z, yaw)."""
        return _AX[self.axis]

    def init(self, n_runs: int):
        return self.controller.init(n_runs)

    def step(self, state, t, r, y):
        k = _AX[self.axis]
        n = y.shape[0]
        y3 = np.zeros((n, 6))
        y3[:, k] = y[:, 0]
        y3[:, 3 + k] = y[:, 1]
        r3 = np.zeros((n, 3))
        r3[:, k] = r[:, 0]
        st, u3, extras = self.controller.step(state, t, r3, y3)
        return st, u3[:, k : k + 1], {name: v[:, k : k + 1] for name, v in extras.items()}
