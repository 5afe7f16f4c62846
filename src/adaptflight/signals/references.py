"""Reference signals of the thesis: step, pulse wave, sum of sines, prefilter (Eq. (12.65)).

Every signal is a frozen, validated configuration and a pure function of time, vectorised over
``t`` of any shape (batch first, then time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight._lazy import control
from adaptflight.errors import DimensionError, ParameterError, describe

__all__ = ["PulseWave", "Step", "SumOfSines", "prefilter", "prefilter_ss"]


def _finite(name: str, v, positive: bool = False) -> float:
    ok = isinstance(v, int | float) and math.isfinite(v) and (v > 0 if positive else True)
    if not ok:
        raise ParameterError(describe(name, "a finite number" + (" > 0" if positive else ""), v))
    return float(v)


@dataclass(frozen=True, kw_only=True)
class Step:
    """``amplitude`` for ``t >= t0``, 0 before (units of the reference)."""

    amplitude: float = 1.0
    t0: float = 0.0

    def __post_init__(self):
        _finite("amplitude", self.amplitude)
        _finite("t0", self.t0)

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.where(t >= self.t0, self.amplitude, 0.0)


@dataclass(frozen=True, kw_only=True)
class PulseWave:
    """Periodic pulse: ``amplitude`` on ``[t0 + kP, t0 + kP + duty P)``, ``low`` elsewhere.

    The thesis's DC-8 reference (Sec. 9.5, ``T = 10`` s, 1 deg) and the quadrotor reference of the
    load/loss scenarios (Sec. 13.2.5, 30 deg; period and duty are figure-only, default 10 s, 50 %).
    Intervals are left-closed; edges within ``1e-9 P`` of a sample are snapped so that sampled
    times ``k dt`` land on the side they belong to.
    """

    period: float = 10.0
    duty: float = 0.5
    amplitude: float = 1.0
    low: float = 0.0
    t0: float = 0.0

    def __post_init__(self):
        _finite("period", self.period, positive=True)
        _finite("amplitude", self.amplitude)
        _finite("low", self.low)
        _finite("t0", self.t0)
        if not (isinstance(self.duty, int | float) and 0 < self.duty < 1):
            raise ParameterError(describe("duty", "in (0, 1)", self.duty))

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        x = (t - self.t0) / self.period
        x = np.where(np.abs(x - np.round(x)) < 1e-9, np.round(x), x)
        phase = x - np.floor(x)
        high = (phase < self.duty - 1e-9) & (t >= self.t0)
        return np.where(high, self.amplitude, self.low)


@dataclass(frozen=True, kw_only=True)
class SumOfSines:
    """``sum_i a_i sin(w_i t + phi_i)``; the DC-8 PE reference is ``sin(0.2 pi t) + sin(pi t)``.

    Attributes
    ----------
    amplitudes : tuple of float
    frequencies : tuple of float
        rad/s.
    phases : tuple of float, optional
        rad (default zeros).
    """

    amplitudes: tuple[float, ...] = (1.0, 1.0)
    frequencies: tuple[float, ...] = (0.2 * math.pi, math.pi)
    phases: tuple[float, ...] | None = None

    def __post_init__(self):
        a = np.atleast_1d(np.asarray(self.amplitudes, float))
        w = np.atleast_1d(np.asarray(self.frequencies, float))
        p = (
            np.zeros_like(w)
            if self.phases is None
            else np.atleast_1d(np.asarray(self.phases, float))
        )
        if not (a.shape == w.shape == p.shape and a.ndim == 1 and a.size >= 1):
            raise DimensionError(
                describe(
                    "amplitudes/frequencies/phases",
                    "1-D and of equal length",
                    (a.shape, w.shape, p.shape),
                )
            )
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(w)) and np.all(np.isfinite(p))):
            raise ParameterError(
                describe(
                    "amplitudes/frequencies/phases",
                    "finite",
                    (self.amplitudes, self.frequencies, self.phases),
                )
            )
        object.__setattr__(self, "amplitudes", tuple(a))
        object.__setattr__(self, "frequencies", tuple(w))
        object.__setattr__(self, "phases", tuple(p))

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)[..., None]
        return np.sum(
            np.asarray(self.amplitudes)
            * np.sin(np.asarray(self.frequencies) * t + np.asarray(self.phases)),
            axis=-1,
        )


def prefilter(bandwidth: float = 2 * math.pi) -> control.TransferFunction:
    """Reference prefilter ``G(s) = w/(s + w)``, default ``2 pi/(s + 2 pi)`` (Eq. (12.65))."""
    w = _finite("bandwidth", bandwidth, positive=True)
    return control.tf([w], [1.0, w])


def prefilter_ss(bandwidth: float = 2 * math.pi) -> tuple[np.ndarray, ...]:
    """:func:`prefilter` as the realisation ``(A, B, C, D) = (-w, 1, w, 0)`` (python-control's
    own for that transfer function), for the controllers: building it does not import
    python-control, which with matplotlib is some 80 MB of a campaign process's memory."""
    w = _finite("bandwidth", bandwidth, positive=True)
    return np.array([[-w]]), np.array([[1.0]]), np.array([[w]]), np.array([[0.0]])
