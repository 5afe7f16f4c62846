"""PX4's D term, as the firmware computes it: the angular acceleration is the finite difference
of the *filtered* rate (``VehicleAngularVelocity``: ``FilterAngularVelocity`` low-passes the
samples in place with ``IMU_GYRO_CUTOFF``, then ``FilterAngularAcceleration`` differentiates them
and smooths the difference with a first-order ``AlphaFilter`` at ``IMU_DGYRO_CUTOFF``).

Expected values are computed here from the firmware's filters written out: ``LowPassFilter2p``
(``ohm = tan(pi fc / fs)``, ``c = 1 + 2 cos(pi/4) ohm + ohm^2``, ``b0 = ohm^2 / c``, ``b1 = 2 b0``,
``b2 = b0``, ``a1 = 2 (ohm^2 - 1) / c``, ``a2 = (1 - 2 cos(pi/4) ohm + ohm^2) / c``) and
``AlphaFilter::setCutoffFreq`` (``alpha = dt / (dt + 1 / (2 pi fc))``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from firmware_filters import lp2p, lp2p_coefficients

from adaptflight.controllers.baseline.px4 import PX4RateControl


def _alpha(x, fs, fc):
    dt = 1 / fs
    a = dt / (dt + 1 / (2 * math.pi * fc))
    y, out = 0.0, []
    for v in x:
        y = y + a * (v - y)
        out.append(y)
    return np.array(out)


def test_the_d_term_differentiates_the_filtered_rate():
    rc = PX4RateControl(p=(0, 0, 0), i=(0, 0, 0), d=(0.01, 0.01, 0.01), ff=(0, 0, 0),
                        gyro_cutoff=40.0, dgyro_cutoff=20.0, yaw_torque_cutoff=0.0,
                        rate=1000)  # fmt: skip
    w = np.concatenate([np.zeros(10), np.ones(40), np.sin(np.arange(200) / 7.0)])
    st = rc.init(1)
    tau = []
    no = np.zeros((1, 3), bool)
    for v in w:
        st, t, _ = rc.step(st, np.zeros((1, 3)), np.full((1, 3), v), no, no)
        tau.append(t[0, 0])
    wf = lp2p(w, 1000, 40.0)
    acc = _alpha(np.diff(np.concatenate([[0.0], wf])) * 1000, 1000, 20.0)
    np.testing.assert_allclose(tau, -0.01 * acc, rtol=1e-10, atol=1e-14)


def test_the_margins_use_the_same_d_path():
    # the linearised controller is LP2p(z) (P + I T z^-1/(1 - z^-1) + D F1(z) (1 - z^-1)/T)
    from adaptflight.analysis.autopilot_loops import rate_loop
    from adaptflight.controllers.baseline.px4 import PX4Multicopter

    rc = PX4RateControl(dgyro_cutoff=20.0, yaw_torque_cutoff=0.0)
    kw = dict(torque_per_unit=np.array([4.0, 4.0, 0.5]), inertia=np.array([0.03, 0.03, 0.05]),
              damping=np.zeros(3), tau_motor=0.03, axis=0)  # fmt: skip
    L = rate_loop(PX4Multicopter(rate=rc), **kw)
    T, g = rc.ts, rc.gains
    b0, b1, b2, a1, a2 = lp2p_coefficients(1000, 40.0)
    a = T / (T + 1 / (2 * math.pi * 20.0))
    b, p = 4.0 / 0.03, 0.0
    for w in (2.0, 30.0, 300.0):
        s = 1j * w
        zi = np.exp(-s * T)
        lp = (b0 + b1 * zi + b2 * zi**2) / (1 + a1 * zi + a2 * zi**2)
        f1 = a / (1 - (1 - a) * zi)
        ctrl = lp * (g["P"][0] + g["I"][0] * T * zi / (1 - zi) + g["D"][0] * f1 * (1 - zi) / T)
        zoh = (1 - zi) / (s * T)
        plant = b / (s - p) / (0.03 * s + 1)
        assert L(s) == pytest.approx(ctrl * zoh * np.exp(-s * T) * plant, rel=1e-10)
