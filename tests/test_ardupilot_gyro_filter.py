"""ArduPilot's rate PID reads the filtered gyro (``INS_GYRO_FILTER``), in the step, the compiled
kernel and the linearised margins.

Expected values are computed here from the firmware's own filter, written out from ArduPilot's
``libraries/Filter/LowPassFilter2p.cpp`` / ``DigitalBiquadFilter``: ``fr = fs / fc``,
``ohm = tan(pi / fr)``, ``c = 1 + 2 cos(pi/4) ohm + ohm^2``, ``b0 = ohm^2 / c``, ``b1 = 2 b0``,
``b2 = b0``, ``a1 = 2 (ohm^2 - 1) / c``, ``a2 = (1 - 2 cos(pi/4) ohm + ohm^2) / c``; direct form
II (``d0 = x - a1 d1 - a2 d2``, ``y = b0 d0 + b1 d1 + b2 d2``). The firmware initialises the
filter at its first sample; the vehicle here starts at rest, so a zero state is the same.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from firmware_filters import lp2p, lp2p_coefficients

from adaptflight.controllers.baseline.ardupilot import APRatePID


def test_the_rate_pid_acts_on_the_filtered_gyro():
    # P only (no I, D, filters on the error): output = P (0 - filtered gyro), tick by tick
    zero = (0, 0, 0)
    pid = APRatePID(p=(1.0, 1.0, 1.0), i=zero, d=zero, ff=zero, flt_t=zero, flt_e=zero,
                    flt_d=zero, gyro_filter=20.0)  # fmt: skip
    gyro = np.concatenate([np.zeros(5), np.ones(60), 0.3 * np.sin(np.arange(60) / 3)])
    st = pid.init(1)
    out = []
    for g in gyro:
        st, u, _ = pid.step(st, np.zeros((1, 3)), np.full((1, 3), g), np.zeros((1, 3), bool))
        out.append(u[0, 0])
    np.testing.assert_allclose(out, -lp2p(gyro, 400, 20.0), rtol=1e-12, atol=1e-15)


def test_the_compiled_kernel_filters_the_same():
    from adaptflight.controllers.baseline.ardupilot import ArduCopter
    from adaptflight.sim.compiled_parts import CompiledArduCopter

    ac = ArduCopter(rate=APRatePID(gyro_filter=20.0))
    comp = CompiledArduCopter(ac)
    rng = np.random.default_rng(2)
    sa, sc = ac.init(3), comp.init(3)
    r = np.zeros((3, 4))
    for k in range(200):
        y = np.zeros((3, 12))
        y[:, 9:12] = rng.normal(size=(3, 3)) * 0.3
        sa, ua, _ = ac.step(sa, k * ac.ts, r, y)
        sc, uc, _ = comp.step(sc, k * ac.ts, r, y)
        np.testing.assert_allclose(uc, ua, rtol=1e-12, atol=1e-14)


def test_the_margins_include_the_filter():
    # the linearised loop with the filter is the loop without it times the firmware biquad's
    # frequency response at the loop rate
    from adaptflight.analysis.autopilot_loops import rate_loop
    from adaptflight.controllers.baseline.ardupilot import ArduCopter

    kw = dict(torque_per_unit=np.array([4.0, 4.0, 0.5]), inertia=np.array([0.03, 0.03, 0.05]),
              damping=np.zeros(3), tau_motor=0.03, axis=0)  # fmt: skip
    with_f = rate_loop(ArduCopter(rate=APRatePID(gyro_filter=20.0)), **kw)
    without = rate_loop(ArduCopter(rate=APRatePID(gyro_filter=0.0)), **kw)
    b0, b1, b2, a1, a2 = lp2p_coefficients(400, 20.0)
    for w in (1.0, 20.0, 120.0, 600.0):
        zi = np.exp(-1j * w / 400)
        h = (b0 + b1 * zi + b2 * zi**2) / (1 + a1 * zi + a2 * zi**2)
        assert with_f(1j * w) == pytest.approx(without(1j * w) * h, rel=1e-12)


def test_the_shipped_x500_margins_with_the_filter():
    # the flight-fidelity issue's measurement: with INS_GYRO_FILTER = 20 Hz the roll rate loop's
    # gain margin falls from 18.4 dB to 9.1 dB and its delay margin from 75 to 64 ms
    from adaptflight.analysis.autopilot_loops import rate_loop_margins
    from adaptflight.scenarios.autopilot import AutopilotScenario

    sc = AutopilotScenario(autopilot="ardupilot")
    v = sc.vehicle_model
    base = sc.baseline_parts[0]
    assert base.rate.gyro_filter == 20.0
    m = rate_loop_margins(base, sc.torque_per_unit, inertia=v.inertia, damping=v.damping,
                          tau_motor=v.tau_motor)  # fmt: skip
    assert 20 * math.log10(m["roll"].gain_margin) == pytest.approx(9.1, abs=0.05)
    assert m["roll"].delay_margin == pytest.approx(0.064, abs=0.0005)


def test_a_gyro_filter_above_nyquist_is_refused_or_clamped(tmp_path):
    from adaptflight.errors import ParameterError
    from adaptflight.io import load_vehicle
    from adaptflight.io.params import ardupilot_baseline, read_params

    with pytest.raises(ParameterError, match="gyro_filter"):
        APRatePID(gyro_filter=250.0, rate=400)
    p = tmp_path / "g.param"
    p.write_text("INS_GYRO_FILTER,250\n")
    base, _, rep = ardupilot_baseline(read_params(p), load_vehicle("x500"))
    assert base.rate.gyro_filter == pytest.approx(180.0)
    assert any(
        "INS_GYRO_FILTER = 250 Hz is above 0.45 x the 400 Hz loop" in w for w in rep.warnings
    )
