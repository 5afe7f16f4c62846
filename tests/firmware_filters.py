"""The autopilots' second-order low-pass, written out from the firmware for the tests' expected
values: PX4 ``math::LowPassFilter2p`` and ArduPilot ``DigitalBiquadFilter`` /
``LowPassFilter2p`` share it -- ``ohm = tan(pi fc / fs)``, ``c = 1 + 2 cos(pi/4) ohm + ohm^2``,
``b0 = ohm^2 / c``, ``b1 = 2 b0``, ``b2 = b0``, ``a1 = 2 (ohm^2 - 1) / c``,
``a2 = (1 - 2 cos(pi/4) ohm + ohm^2) / c``, direct form II (``d0 = x - a1 d1 - a2 d2``,
``y = b0 d0 + b1 d1 + b2 d2``), from rest."""

from __future__ import annotations

import math

import numpy as np


def lp2p_coefficients(fs: float, fc: float) -> tuple[float, float, float, float, float]:
    ohm = math.tan(math.pi * fc / fs)
    c = 1 + 2 * math.cos(math.pi / 4) * ohm + ohm * ohm
    b0 = ohm * ohm / c
    return (b0, 2 * b0, b0, 2 * (ohm * ohm - 1) / c,
            (1 - 2 * math.cos(math.pi / 4) * ohm + ohm * ohm) / c)  # fmt: skip


def lp2p(x, fs: float, fc: float) -> np.ndarray:
    b0, b1, b2, a1, a2 = lp2p_coefficients(fs, fc)
    d1 = d2 = 0.0
    out = []
    for v in x:
        d0 = v - d1 * a1 - d2 * a2
        out.append(b0 * d0 + b1 * d1 + b2 * d2)
        d2, d1 = d1, d0
    return np.array(out)
