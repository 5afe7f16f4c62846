"""The inner (rate) loop alone: ``u = PID(r - rate)``, for rate-step analyses (Sec. 12.3.3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.baseline.gains import THESIS_INNER_GAINS, PIDGains
from adaptflight.controllers.baseline.pid import DiscretePID

__all__ = ["RateController"]


@dataclass(frozen=True, kw_only=True)
class RateController:
    """Rate PID of one axis; measurement ``y = [angle, rate]``, reference a rate (rad/s)."""

    gains: PIDGains = THESIS_INNER_GAINS["y"]
    ts: float = 0.01
    u_sat: float | None = None
    k_aw: float = 0.01

    n_outputs = 1

    def __post_init__(self):
        object.__setattr__(
            self,
            "_pid",
            DiscretePID(gains=self.gains, ts=self.ts, u_sat=self.u_sat, k_aw=self.k_aw),
        )

    def init(self, n_runs: int) -> dict:
        return self._pid.init(n_runs)

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        new, u, _ = self._pid.step(state, r - y[:, 1:2])
        return new, u, {}
