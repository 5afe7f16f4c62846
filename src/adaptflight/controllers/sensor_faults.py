"""Sensor faults injected between the vehicle and its controller: the measurement a controller
sees turns wrong at a time, per run, while the vehicle flies on its true state.

:class:`FaultedSensors` wraps any controller (a baseline, an augmented one, an
:class:`~adaptflight.controllers.Allocated` stack's inner part): the baseline and the
augmentation see the same corrupted measurement, as on a vehicle where both read one gyro.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["SENSOR_FAULT_KINDS", "FaultedSensors", "SensorFault"]

#: ``stuck``: the value at the onset is held; ``bias``: ``+ value``; ``scale``: ``x value``;
#: ``drift``: ``+ value (t - time)``; ``dropout``: bursts of ``value`` s every ``period`` s in
#: which the sensor stops updating (the last value is held).
SENSOR_FAULT_KINDS = ("stuck", "bias", "scale", "drift", "dropout")


@dataclass(frozen=True, kw_only=True)
class SensorFault:
    """One fault of the measurement ``y[:, channels]`` from ``time`` for ``duration`` s.

    Parameters
    ----------
    kind : str
        One of :data:`SENSOR_FAULT_KINDS`.
    time : float
        Onset, s.
    channels : tuple of int
        Measurement indices (e.g. 9 for the roll-rate gyro of the 6-DOF output).
    value : float or array (n_runs,)
        The bias (y's units), the scale factor, the drift rate (units/s) or the burst length
        (s); per run as an array. Unused for ``stuck``.
    duration : float
        s (inf: to the end).
    period : float
        ``dropout``: the bursts' period, s.
    """

    kind: str
    time: float
    channels: tuple[int, ...]
    value: object = 0.0
    duration: float = math.inf
    period: float = 0.5

    def __post_init__(self):
        if self.kind not in SENSOR_FAULT_KINDS:
            raise ParameterError(describe("kind", f"one of {SENSOR_FAULT_KINDS}", self.kind))
        if not (isinstance(self.time, int | float) and math.isfinite(self.time) and self.time >= 0):
            raise ParameterError(describe("time", "a finite number >= 0 (s)", self.time))
        if not (isinstance(self.channels, tuple) and self.channels
                and all(isinstance(c, int) and not isinstance(c, bool) and c >= 0
                        for c in self.channels)):  # fmt: skip
            raise ParameterError(
                describe("channels", "a non-empty tuple of measurement indices >= 0",
                         self.channels)
            )  # fmt: skip
        v = np.asarray(self.value, float)
        if v.ndim > 1 or not np.all(np.isfinite(v)):
            raise ParameterError(describe("value", "finite, a scalar or one per run", self.value))
        if self.kind == "dropout" and not np.all((v >= 0) & (v <= self.period)):
            raise ParameterError(
                describe("value", f"a burst length in [0, period = {self.period:g}] s", self.value)
            )
        if not (isinstance(self.duration, int | float) and self.duration > 0):
            raise ParameterError(describe("duration", "> 0 s (inf: to the end)", self.duration))
        if not (isinstance(self.period, int | float) and math.isfinite(self.period)
                and self.period > 0):  # fmt: skip
            raise ParameterError(describe("period", "a finite number > 0 (s)", self.period))

    def active(self, t: float) -> bool:
        return self.time - 1e-9 <= t < self.time + self.duration - 1e-9


@dataclass(frozen=True, kw_only=True)
class FaultedSensors:
    """``controller`` fed ``y`` with ``faults`` applied in order; the state holds what the
    faulty sensors hold (the value at a stuck onset, the last value before a dropout)."""

    controller: object
    faults: tuple[SensorFault, ...] = ()

    def __post_init__(self):
        if not (callable(getattr(self.controller, "init", None))
                and callable(getattr(self.controller, "step", None))):  # fmt: skip
            raise ParameterError(
                describe("controller", "a controller with init(n_runs) and step(...)",
                         self.controller)
            )  # fmt: skip
        if not (isinstance(self.faults, tuple)
                and all(isinstance(f, SensorFault) for f in self.faults)):  # fmt: skip
            raise ParameterError(describe("faults", "a tuple of SensorFault", self.faults))

    @property
    def n_outputs(self) -> int:
        return getattr(self.controller, "n_outputs", 1)

    def init(self, n_runs: int) -> dict:
        return {"inner": self.controller.init(n_runs),
                "held": {str(i): None for i in range(len(self.faults))}}  # fmt: skip

    def measure(self, state_held: dict, t: float, y: np.ndarray) -> tuple[dict, np.ndarray]:
        """The faulty measurement of ``y`` at ``t`` and the new held values (per fault, by
        index)."""
        out = y
        held = {str(i): state_held[str(i)] for i in range(len(self.faults))}
        n = y.shape[0]
        for i, f in enumerate(self.faults):
            k = str(i)
            ch = list(f.channels)
            if max(ch) >= y.shape[1]:
                raise ParameterError(
                    describe("SensorFault.channels", f"below the measurement's {y.shape[1]}",
                             f.channels)
                )  # fmt: skip
            if not f.active(t):
                held[k] = None
                continue
            if out is y:
                out = y.copy()
            x = out[:, ch]
            v = np.broadcast_to(np.asarray(f.value, float), (n,))[:, None]
            if f.kind == "stuck":
                held[k] = x.copy() if held[k] is None else held[k]
                out[:, ch] = held[k]
            elif f.kind == "bias":
                out[:, ch] = x + v
            elif f.kind == "scale":
                out[:, ch] = x * v
            elif f.kind == "drift":
                out[:, ch] = x + v * (t - f.time)
            else:  # dropout: hold during the first `value` s of each period
                phase = (t - f.time) % f.period
                hold = (phase < v[:, 0] - 1e-9)[:, None]
                last = x if held[k] is None else held[k]
                now = np.where(hold, last, x)
                held[k] = now.copy()
                out[:, ch] = now
        return held, out

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        held, y_f = self.measure(state["held"], t, y)
        inner, u, extras = self.controller.step(state["inner"], t, r, y_f)
        return {"inner": inner, "held": held}, u, extras
