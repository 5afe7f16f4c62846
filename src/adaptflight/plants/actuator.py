"""A limited actuator in front of any plant: saturation and rate limit (thesis Sec. 6.4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight._limits import check_limit, limited

__all__ = ["ActuatorLimits"]


@dataclass(frozen=True, kw_only=True)
class ActuatorLimits:
    """``u -> clip(+-saturation) -> rate limit -> plant``.

    The rate limiter's output moves by at most ``rate_limit * ts`` per plant step (``ts`` the
    plant's period; it starts at rest at zero), so the plant sees the actuator's output, not the
    command. Events, outputs and sizes are the wrapped plant's.

    Parameters
    ----------
    plant : object
        Any plant of the engine's protocol.
    saturation : float or array_like (m,), optional
        Position limit, units of ``u``.
    rate_limit : float or array_like (m,), optional
        Rate limit, units of ``u`` per s.
    """

    plant: object
    saturation: object = None
    rate_limit: object = None

    def __post_init__(self):
        for name in ("saturation", "rate_limit"):
            check_limit(name, getattr(self, name))

    @property
    def n_inputs(self) -> int:
        return self.plant.n_inputs

    @property
    def n_disturbances(self) -> int:
        return self.plant.n_disturbances

    @property
    def n_outputs(self) -> int:
        return self.plant.n_outputs

    def init(self, n_runs: int, ts: float, substeps: int = 1) -> dict:
        inner = self.plant.init(n_runs, ts, substeps)
        # "x" mirrors the wrapped state (the engine's divergence check reads it)
        return {"x": inner["x"], "plant": inner, "act": np.zeros((n_runs, self.plant.n_inputs)),
                "ts": ts}  # fmt: skip

    def output(self, state: dict) -> np.ndarray:
        return self.plant.output(state["plant"])

    def actuator_output(self, state: dict, u: np.ndarray) -> np.ndarray:
        """What the plant receives for the command ``u`` this step."""
        return limited(u, state["act"], self.saturation, self.rate_limit, state["ts"])

    def advance(self, state: dict, u: np.ndarray, d: np.ndarray) -> dict:
        v = self.actuator_output(state, u)
        inner = self.plant.advance(state["plant"], v, d)
        return {**state, "x": inner["x"], "plant": inner, "act": v}

    def apply_event(self, state: dict, event) -> dict:
        inner = self.plant.apply_event(state["plant"], event)
        return {**state, "x": inner["x"], "plant": inner}
