"""Event schedules: at a controller tick, a disturbance step, a parameter change, a motor loss.

Times must fall on a controller tick (integer tick counters, never float comparisons in the loop);
:func:`event_ticks` converts and rejects times that do not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = [
    "DisturbanceStep",
    "Event",
    "MotorLoss",
    "MotorStuck",
    "ParameterChange",
    "PayloadAttach",
    "PayloadRelease",
    "event_ticks",
]


def _motor(m) -> int:
    if not (isinstance(m, int) and not isinstance(m, bool) and m >= 1):
        raise ParameterError(describe("motor", "an integer >= 1 (1-based rotor number)", m))
    return m


def _time(t) -> float:
    if not (isinstance(t, int | float) and math.isfinite(t) and t >= 0):
        raise ParameterError(describe("time", "a finite number >= 0 (s)", t))
    return float(t)


@dataclass(frozen=True, kw_only=True)
class DisturbanceStep:
    """From ``time`` on, add ``value`` to disturbance channel ``channel`` (e.g. a moment, N m).

    ``value`` may be a scalar or an array of shape ``(n_runs,)`` (per-run magnitudes).
    """

    time: float
    value: float | np.ndarray
    channel: int = 0

    def __post_init__(self):
        _time(self.time)
        if not np.all(np.isfinite(np.asarray(self.value, float))):
            raise ParameterError(describe("value", "finite", self.value))


@dataclass(frozen=True, kw_only=True)
class ParameterChange:
    """From ``time`` on, set a plant parameter to ``value`` or multiply it by ``factor``."""

    time: float
    name: str
    value: float | np.ndarray | None = None
    factor: float | np.ndarray | None = None

    def __post_init__(self):
        _time(self.time)
        if (self.value is None) == (self.factor is None):
            raise ParameterError(
                describe("value/factor", "exactly one given", (self.value, self.factor))
            )


@dataclass(frozen=True, kw_only=True)
class MotorLoss:
    """From ``time`` on, motor ``motor`` (1-based; the plant checks it against its rotor count)
    keeps ``1 - fraction`` of its thrust (Sec. 12.4)."""

    time: float
    motor: int
    fraction: float | np.ndarray

    def __post_init__(self):
        _time(self.time)
        _motor(self.motor)
        f = np.asarray(self.fraction, float)
        if not np.all((f >= 0) & (f <= 1)):
            raise ParameterError(describe("fraction", "in [0, 1]", self.fraction))


@dataclass(frozen=True, kw_only=True)
class MotorStuck:
    """From ``time`` on, motor ``motor`` (1-based) holds ``speed`` rad/s (None: the speed it has
    at ``time``) whatever it is commanded; ``speed = 0`` is a motor that stops."""

    time: float
    motor: int
    speed: float | np.ndarray | None = None

    def __post_init__(self):
        _time(self.time)
        _motor(self.motor)
        if self.speed is not None:
            v = np.asarray(self.speed, float)
            if not (np.all(np.isfinite(v)) and np.all(v >= 0)):
                raise ParameterError(describe("speed", "None or >= 0 rad/s", self.speed))


@dataclass(frozen=True, kw_only=True)
class PayloadAttach:
    """From ``time`` on, a payload of ``mass`` kg (scalar or one per run) hangs at body-frame
    ``offset`` (x forward, y right, z down; m) from the centre of gravity."""

    time: float
    mass: float | np.ndarray
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        _time(self.time)
        m = np.asarray(self.mass, float)
        if not (np.all(np.isfinite(m)) and np.all(m >= 0)):
            raise ParameterError(describe("mass", ">= 0 kg", self.mass))
        r = np.asarray(self.offset, float)
        if r.shape != (3,) or not np.all(np.isfinite(r)):
            raise ParameterError(
                describe("offset", "3 finite numbers (m, body frame)", self.offset)
            )


@dataclass(frozen=True, kw_only=True)
class PayloadRelease:
    """At ``time`` the payload attached by :class:`PayloadAttach` is released."""

    time: float

    def __post_init__(self):
        _time(self.time)


Event = DisturbanceStep | ParameterChange | MotorLoss | MotorStuck | PayloadAttach | PayloadRelease


def event_ticks(events, rate: int, n_ticks: int) -> list[tuple[int, Event]]:
    """Tick index of every event, sorted; rejects times between ticks or after the end."""
    out = []
    for ev in events:
        k = round(ev.time * rate)
        if abs(ev.time * rate - k) > 1e-9 * max(1.0, abs(k)):
            raise ParameterError(
                describe(
                    f"{type(ev).__name__}.time",
                    f"a multiple of the controller period 1/{rate} s",
                    ev.time,
                )
            )
        if k >= n_ticks:
            raise ParameterError(
                describe(
                    f"{type(ev).__name__}.time",
                    f"before the end of the run ({n_ticks / rate:g} s)",
                    ev.time,
                )
            )
        out.append((int(k), ev))
    return sorted(out, key=lambda p: p[0])
