"""A user-supplied nonlinear plant ``x' = f(x, u, d)``, ``y = h(x)``, advanced by RK4 substeps.

For dynamics the library does not model (unmatched nonlinearities, the test cases of Ch. 7).
``f`` must be batched: ``x (n_runs, n)``, ``u (n_runs, m)``, ``d (n_runs, q)`` to ``(n_runs, n)``.
Time-varying dynamics can carry time as a state (``t' = 1`` through a constant disturbance).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.plants._integrate import rk4_step
from adaptflight.plants._linear import per_run

__all__ = ["NonlinearPlant"]


@dataclass(frozen=True, kw_only=True)
class NonlinearPlant:
    """Parameters
    ----------
    f : callable
        ``f(x, u, d) -> x'``, batched.
    n_states, n_inputs, n_disturbances : int
    measure : callable or array_like, optional
        ``h(x) -> (n_runs, p)`` or a matrix ``C`` (default: the full state).
    x0 : array_like, optional
        ``(n,)`` or ``(n_runs, n)``.
    """

    f: Callable
    n_states: int
    n_inputs: int
    n_disturbances: int = 1
    measure: object = None
    x0: object = None

    def __post_init__(self):
        if not callable(self.f):
            raise ParameterError(describe("f", "a callable f(x, u, d)", self.f))
        for name in ("n_states", "n_inputs", "n_disturbances"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ParameterError(describe(name, "an integer >= 1", v))
        if self.measure is not None and not callable(self.measure):
            C = np.atleast_2d(np.asarray(self.measure, float))
            if C.shape[1] != self.n_states:
                raise DimensionError(
                    describe("measure", f"a matrix with {self.n_states} columns", C.shape)
                )

    @property
    def n_outputs(self) -> int:
        return self.output({"x": np.zeros((1, self.n_states))}).shape[1]

    def init(self, n_runs: int, ts: float, substeps: int = 10) -> dict:
        x0 = per_run(
            "x0", np.zeros(self.n_states) if self.x0 is None else self.x0, n_runs, (self.n_states,)
        )
        return {"x": x0, "h": ts / substeps, "substeps": substeps}

    def output(self, state: dict) -> np.ndarray:
        x = state["x"]
        if self.measure is None:
            return x
        if callable(self.measure):
            return np.asarray(self.measure(x))
        return x @ np.atleast_2d(np.asarray(self.measure, float)).T

    def advance(self, state: dict, u: np.ndarray, d: np.ndarray) -> dict:
        x = state["x"]
        for _ in range(state["substeps"]):
            x = rk4_step(lambda z: self.f(z, u, d), x, state["h"])
        return {**state, "x": x}

    def apply_event(self, state: dict, event) -> dict:
        raise ParameterError(
            describe("event", "a DisturbanceStep (a NonlinearPlant has no named parameters)", event)
        )
