"""Discrete filters of the autopilots' control loops, batched (state arrays ``(n_runs, ...)``).

* :func:`alpha_lowpass` — first-order ``y += alpha (x - y)``, ``alpha = dt / (dt + 1/(2 pi f))``:
  ArduPilot ``calc_lowpass_alpha_dt`` (libraries/Filter/LowPassFilter.cpp) and PX4
  ``AlphaFilter::setCutoffFreq`` (src/lib/mathlib/math/filter/AlphaFilter.hpp), ``f = 0`` passes.
* :class:`Butterworth2` — second-order Butterworth biquad by the bilinear transform with
  pre-warping, direct form II: PX4 ``math::LowPassFilter2p``
  (src/lib/mathlib/math/filter/LowPassFilter2p.hpp).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["Butterworth2", "alpha_lowpass"]


def alpha_lowpass(cutoff_hz: float, dt: float) -> float:
    """Smoothing factor of the first-order low-pass (1 = no filtering when ``cutoff_hz <= 0``)."""
    if cutoff_hz <= 0:
        return 1.0
    return dt / (dt + 1.0 / (2.0 * math.pi * cutoff_hz))


@dataclass(frozen=True)
class Butterworth2:
    """PX4's ``LowPassFilter2p`` at sample rate ``fs`` (Hz) and cutoff ``fc`` (Hz; 0 disables).

    The state is the two delay elements per channel, ``(n_runs, 2, width)``; a filter started at
    zero input is at rest (the vehicle starts at rest).
    """

    fs: float
    fc: float

    def __post_init__(self):
        if not (self.fs > 0 and 0 <= self.fc):
            raise ParameterError(describe("cutoff", ">= 0 Hz with a sample rate > 0", self.fc))
        if self.fc >= self.fs / 2:
            raise ParameterError(
                describe("cutoff", f"below the Nyquist frequency {self.fs / 2:g} Hz", self.fc)
            )

    @property
    def coefficients(self) -> tuple[float, float, float, float, float]:
        """``(b0, b1, b2, a1, a2)`` (PX4 ``LowPassFilter2p::set_cutoff_frequency``)."""
        if self.fc <= 0:
            return 1.0, 0.0, 0.0, 0.0, 0.0
        ohm = math.tan(math.pi * self.fc / self.fs)
        c = 1.0 + 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm
        b0 = ohm * ohm / c
        return (
            b0,
            2.0 * b0,
            b0,
            2.0 * (ohm * ohm - 1.0) / c,
            (1.0 - 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm) / c,
        )

    def init(self, n_runs: int, width: int) -> np.ndarray:
        return np.zeros((n_runs, 2, width))

    def step(self, state: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        b0, b1, b2, a1, a2 = self.coefficients
        d1, d2 = state[:, 0], state[:, 1]
        d0 = x - d1 * a1 - d2 * a2
        return np.stack([d0, d1], axis=1), b0 * d0 + b1 * d1 + b2 * d2
