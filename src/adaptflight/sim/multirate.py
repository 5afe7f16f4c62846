"""A controller run every ``factor``-th tick of a faster simulation, its output held between.

Simulating a 100 Hz loop at 200 Hz with ``HeldController(c, 2)`` is the same sampled-data loop
(the controller samples at the same instants and holds its command for its own period); the
finer tick only lets the command path delay by half a controller period, as a time-delay-margin
search with 5 ms resolution needs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["HeldController"]


@dataclass(frozen=True)
class HeldController:
    """Run ``controller`` on ticks ``0, factor, 2 factor, ...`` and hold its output (and extras).

    Parameters
    ----------
    controller : controller
        Any controller of the engine protocol, designed for period ``factor * ts``.
    factor : int
        Ticks per controller period (>= 1).
    """

    controller: object
    factor: int

    def __post_init__(self):
        if not (isinstance(self.factor, int | np.integer) and self.factor >= 1):
            raise ParameterError(describe("factor", "an integer >= 1", self.factor))

    @property
    def n_outputs(self) -> int:
        return self.controller.n_outputs

    def init(self, n_runs: int) -> dict:
        return {"inner": self.controller.init(n_runs), "k": 0, "held": None}

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        if state["k"] % self.factor == 0:
            inner, u, extras = self.controller.step(state["inner"], t, r, y)
            held = (u, extras)
        else:
            inner, held = state["inner"], state["held"]
        return {"inner": inner, "k": state["k"] + 1, "held": held}, held[0], held[1]
