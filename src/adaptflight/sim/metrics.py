"""Performance metrics of results (thesis Sec. 12.4, 13.2.5; spec part 4 Sec. 9).

Offline metrics take arrays with the batch axis first, ``(n_runs, n_t)``, and return ``(n_runs,)``.
Online metrics (:class:`OnlinePeak`, :class:`OnlineMeanAbs`) are updated by the engine tick by
tick, so a 10,000-run batch needs no logged signals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, describe

__all__ = [
    "OnlineAbsMax",
    "OnlineDisturbanceMetrics",
    "OnlineMeanAbs",
    "OnlinePeak",
    "average_error",
    "disturbance_metrics",
    "improvement",
    "max_error",
    "overshoot",
    "reaction_time",
    "settling_time",
]


def _prep(t, y):
    t = np.asarray(t, float)
    y = np.atleast_2d(np.asarray(y, float))
    if y.shape[-1] != t.shape[0]:
        raise DimensionError(describe("y", f"of shape (n_runs, {t.shape[0]})", y.shape))
    return t, y


def settling_time(t, y, final=None, band: float = 0.05) -> np.ndarray:
    """Time after which ``|y - final| <= band |final|`` for good (5 % band by default), s.

    ``final`` defaults to the last sample of each run; ``inf`` if the run never settles.
    """
    t, y = _prep(t, y)
    f = y[:, -1] if final is None else np.broadcast_to(np.asarray(final, float), y.shape[:1])
    outside = np.abs(y - f[:, None]) > band * np.abs(f[:, None])
    last = np.where(outside.any(axis=1), y.shape[1] - 1 - np.argmax(outside[:, ::-1], axis=1), -1)
    out = np.where(last < 0, t[0], t[np.minimum(last + 1, t.size - 1)])
    return np.where(last == t.size - 1, np.inf, out)


def overshoot(y, final=None) -> np.ndarray:
    """Overshoot ``100 (max y - final)/|final|`` in percent (0 when there is none)."""
    y = np.atleast_2d(np.asarray(y, float))
    f = y[:, -1] if final is None else np.broadcast_to(np.asarray(final, float), y.shape[:1])
    peak = np.where(f >= 0, y.max(axis=1), y.min(axis=1))
    return np.maximum(0.0, 100.0 * (peak - f) * np.sign(f) / np.abs(f))


def _after(t, t0):
    k0 = int(np.searchsorted(t, t0 - 1e-9))
    if k0 >= t.size:
        raise ParameterError(describe("t0", f"within the signal (< {t[-1]:g} s)", t0))
    return k0


def reaction_time(t, error, t0: float) -> np.ndarray:
    """Time from the onset ``t0`` to the peak of ``|error|``, s (thesis Sec. 13.2.5)."""
    t, e = _prep(t, error)
    k0 = _after(t, t0)
    return t[k0 + np.argmax(np.abs(e[:, k0:]), axis=1)] - t0


def max_error(t, error, t0: float) -> np.ndarray:
    """Peak ``|error|`` after ``t0`` (units of ``error``)."""
    t, e = _prep(t, error)
    return np.abs(e[:, _after(t, t0) :]).max(axis=1)


def average_error(t, error, t0: float, window: float = 3.0) -> np.ndarray:
    """Mean ``|error|`` over ``[t0, t0 + window)`` (thesis: 3 s)."""
    t, e = _prep(t, error)
    k0 = _after(t, t0)
    k1 = int(np.searchsorted(t, t0 + window - 1e-9))
    return np.abs(e[:, k0:k1]).mean(axis=1)


def disturbance_metrics(
    t, y, y_desired, t0: float, *, window: float = 3.0, scale: float = 1.0
) -> dict[str, np.ndarray]:
    """Reaction time (s), maximum and average error of ``y`` against the desired response.

    ``error = y_desired - y``, multiplied by ``scale`` (e.g. ``180/pi`` for degrees).
    """
    e = scale * (np.atleast_2d(y_desired) - np.atleast_2d(y))
    return {
        "reaction_time": reaction_time(t, e, t0),
        "max_error": max_error(t, e, t0),
        "average_error": average_error(t, e, t0, window),
    }


def improvement(nominal, adaptive) -> dict[str, np.ndarray]:
    """How much better ``adaptive`` is than ``nominal`` (thesis Sec. 13.2.5, Fig. 13.25).

    Returns ``ratio = nominal / adaptive`` (e.g. "3.3x faster") and
    ``percent = 100 (1 - adaptive / nominal)`` (the bars of Fig. 13.25).
    """
    n = np.asarray(nominal, float)
    a = np.asarray(adaptive, float)
    return {"ratio": n / a, "percent": 100.0 * (1.0 - a / n)}


def in_window(t: float, t_from: float, t_to: float) -> bool:
    """``t`` in ``[t_from, t_to)`` with ticks snapped (no float-equality surprises at the edges)."""
    return t_from - 1e-9 <= t < t_to - 1e-9


@dataclass(frozen=True)
class OnlinePeak:
    """Running ``max |signal[:, channel] - offset|`` over ``[t_from, t_to)``, and its time."""

    name: str
    signal: str
    channel: int = 0
    t_from: float = 0.0
    t_to: float = np.inf
    offset: float = 0.0

    def init(self, n_runs: int) -> dict:
        return {"peak": np.zeros(n_runs), "t_peak": np.full(n_runs, np.nan)}

    def update(self, state: dict, k: int, t: float, sig: dict) -> dict:
        if not in_window(t, self.t_from, self.t_to):
            return state
        v = np.abs(sig[self.signal][:, self.channel] - self.offset)
        better = v > state["peak"]
        return {
            "peak": np.where(better, v, state["peak"]),
            "t_peak": np.where(better, t, state["t_peak"]),
        }

    def result(self, state: dict) -> np.ndarray:
        return np.stack([state["peak"], state["t_peak"]], axis=1)


@dataclass(frozen=True)
class OnlineMeanAbs:
    """Running mean of ``|signal[:, channel]|`` over ``[t_from, t_to)``."""

    name: str
    signal: str
    channel: int = 0
    t_from: float = 0.0
    t_to: float = np.inf

    def init(self, n_runs: int) -> dict:
        return {"sum": np.zeros(n_runs), "n": 0}

    def update(self, state: dict, k: int, t: float, sig: dict) -> dict:
        if not in_window(t, self.t_from, self.t_to):
            return state
        return {
            "sum": state["sum"] + np.abs(sig[self.signal][:, self.channel]),
            "n": state["n"] + 1,
        }

    def result(self, state: dict) -> np.ndarray:
        return state["sum"] / max(state["n"], 1)


@dataclass(frozen=True)
class OnlineDisturbanceMetrics:
    """:func:`disturbance_metrics` computed tick by tick, so a batch logs nothing.

    Run ``i`` (``i < n``) is compared with its desired response: run ``n + i`` of the same batch
    (``desired=None``, the undisturbed twins) or row ``i`` (or 0) of a precomputed array
    ``desired`` ``(n_des, n_ticks)``. ``error = scale (y_desired - y)`` of ``signal[:, channel]``.
    Result ``(n, 3)``: reaction time (s), max and average ``|error|`` (as the offline functions:
    the first peak after ``t0``, the mean over ``[t0, t0 + window)``).
    """

    name: str
    n: int
    t0: float
    window: float = 3.0
    scale: float = 1.0
    signal: str = "y"
    channel: int = 0
    desired: object = None

    def init(self, n_runs: int) -> dict:
        n = self.n
        return {"peak": np.full(n, -1.0), "t_peak": np.full(n, np.nan), "sum": np.zeros(n),
                "count": 0}  # fmt: skip

    def update(self, state: dict, k: int, t: float, sig: dict) -> dict:
        if not t >= self.t0 - 1e-9:
            return state
        y = sig[self.signal][:, self.channel]
        n = self.n
        if self.desired is None:
            y_des = y[n : 2 * n]
        else:
            d = np.asarray(self.desired)
            y_des = d[:, k] if d.shape[0] == n else np.broadcast_to(d[0, k], (n,))
        v = np.abs(self.scale * (y_des - y[:n]))
        better = v > state["peak"]
        new = {
            "peak": np.where(better, v, state["peak"]),
            "t_peak": np.where(better, t, state["t_peak"]),
            "sum": state["sum"],
            "count": state["count"],
        }
        if t < self.t0 + self.window - 1e-9:
            new["sum"] = state["sum"] + v
            new["count"] = state["count"] + 1
        return new

    def result(self, state: dict) -> np.ndarray:
        mean = state["sum"] / max(state["count"], 1)
        return np.stack([state["t_peak"] - self.t0, state["peak"], mean], axis=1)


@dataclass(frozen=True)
class OnlineAbsMax:
    """Running ``max |signal|`` over every channel and tick of runs ``[0, n)`` (NaN ignored)."""

    name: str
    signal: str
    n: int

    def init(self, n_runs: int) -> dict:
        return {"peak": np.full(self.n, np.nan)}

    def update(self, state: dict, k: int, t: float, sig: dict) -> dict:
        if self.signal not in sig:
            return state
        v = np.abs(np.asarray(sig[self.signal])[: self.n]).reshape(self.n, -1)
        # fmax ignores NaN: an all-NaN tick leaves the running peak as it was
        return {"peak": np.fmax(state["peak"], np.fmax.reduce(v, axis=1))}

    def result(self, state: dict) -> np.ndarray:
        return state["peak"]
