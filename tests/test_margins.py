"""Loop margins: a published oracle, analytic delay margins, python-control, batching."""

import math

import control
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from adaptflight.errors import DimensionError, ParameterError
from adaptflight.lti import (
    delay_response,
    loop_margins,
    loop_margins_batch,
    pade,
    zoh_lag,
    zoh_response,
)

tf = control.tf


def test_published_oracle():
    # L = 25/(s^3 + 10 s^2 + 10 s + 10): GM 3.6 at 3.1623 rad/s, PM 29.1104 deg at 1.7844 rad/s,
    # delay margin 0.2847 s (MATLAB allmargin documentation example).
    m = loop_margins(tf([25], [1, 10, 10, 10]))
    assert m.gain_margin == pytest.approx(3.6, rel=1e-9)
    assert m.w_pc == pytest.approx(math.sqrt(10), rel=1e-9)  # exact: w^2 = 10
    assert m.phase_margin_deg == pytest.approx(29.1104, abs=1e-4)
    assert m.w_gc == pytest.approx(1.7844, abs=1e-4)
    assert m.delay_margin == pytest.approx(0.2847, abs=1e-4)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(3.6), rel=1e-9)


@settings(max_examples=30, deadline=None)
@given(k=st.floats(0.1, 50.0), T=st.floats(0.0, 0.5))
def test_integrator_with_delay_is_analytic(k, T):
    # k e^{-sT}/s: w_gc = k, PM = pi/2 - kT, delay margin pi/(2k) - T, w_pc = pi/(2T), GM = w_pc/k.
    # Margins are meaningful for a stable closed loop, i.e. kT < pi/2.
    assume(k * T < math.pi / 2 - 1e-6)
    m = loop_margins(tf([k], [1, 0]), delay=T)
    assert m.w_gc == pytest.approx(k, rel=1e-9)
    assert m.delay_margin == pytest.approx(math.pi / (2 * k) - T, abs=1e-9)
    assert m.phase_margin_deg == pytest.approx(math.degrees(math.pi / 2 - k * T), abs=1e-7)
    if T > 1e-3 and math.pi / (2 * T) < 1e4 * k:
        assert m.w_pc == pytest.approx(math.pi / (2 * T), rel=1e-9)
        assert m.gain_margin == pytest.approx(math.pi / (2 * T * k), rel=1e-8)


def test_several_gain_crossovers_give_the_smallest_delay_margin():
    # 2/s times a resonance at 10 rad/s (zeta = 0.02, peak 25): |L| = 1 near 2 rad/s and twice
    # more around the resonance.
    m = loop_margins(tf([200.0], [1, 0.4, 100, 0]))
    assert len(m.gain_crossovers) == 3
    ratios = [
        math.radians(p) / w for w, p in zip(m.gain_crossovers, m.phase_margins_deg, strict=True)
    ]
    assert m.delay_margin == pytest.approx(min(ratios), rel=1e-12)


def test_agrees_with_python_control_without_delay():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(40):
        n = int(rng.integers(2, 5))
        poles = -rng.uniform(0.2, 20, size=n)
        L = tf([float(rng.uniform(5, 200))], np.poly(poles)) * tf([1], [1, 0])
        gm, pm, _, wpc, wgc, _ = control.stability_margins(L)
        m = loop_margins(L)
        if np.isfinite(gm):
            assert m.gain_margin == pytest.approx(gm, rel=1e-6)
            assert m.w_pc == pytest.approx(wpc, rel=1e-6)
        if np.isfinite(pm):
            assert m.phase_margin_deg == pytest.approx(pm, abs=1e-6)
            assert m.w_gc == pytest.approx(wgc, rel=1e-6)
            checked += 1
    assert checked > 20


def test_batch_equals_loop_of_singles():
    rng = np.random.default_rng(11)
    loops = [
        tf([float(k)], np.polymul([1, 0], np.poly(-rng.uniform(1, 30, 2))))
        for k in rng.uniform(10, 300, 25)
    ]
    delays = rng.uniform(0, 0.05, 25)
    batch = loop_margins_batch(loops, delay=delays)
    assert len(batch) == 25
    for i, L in enumerate(loops):
        single = loop_margins(L, delay=float(delays[i]))
        for f in ("gain_margin", "phase_margin_deg", "w_gc", "w_pc", "delay_margin"):
            assert getattr(batch[i], f) == pytest.approx(getattr(single, f), rel=1e-9, abs=1e-12)


def test_batch_array_form():
    num = np.array([[0, 0, 25.0], [0, 0, 50.0]])
    den = np.array([[1, 10, 10, 10.0], [1, 10, 10, 10.0]])
    b = loop_margins_batch((num, den))
    np.testing.assert_allclose(b.gain_margin, [3.6, 1.8], rtol=1e-9)


def test_pade_and_zoh():
    # 3rd-order Pade phase error at 60 rad/s for T = 0.02 is tiny (spec part 4 item 37: < 0.01 deg)
    P = pade(0.02, 3)
    w = 60.0
    err = np.degrees(np.angle(P(1j * w) / delay_response(0.02, w)))
    assert abs(err) < 0.01
    assert abs(P(1j * w)) == pytest.approx(1.0, rel=1e-12)  # all-pass
    # ZOH: (1 - e^{-jwT})/(jwT) -> 1 at DC, |.| = |sinc| and phase -wT/2
    ts = 0.01
    assert zoh_response(ts, 0.0) == pytest.approx(1.0)
    w = 100.0
    z = zoh_response(ts, w)
    assert z == pytest.approx((1 - np.exp(-1j * w * ts)) / (1j * w * ts), rel=1e-12)
    assert zoh_lag(ts).den[0][0].tolist() == pytest.approx([0.005, 1.0])  # 200/(s+200), Eq. 13.45


def test_bad_input():
    with pytest.raises(ParameterError, match="delay must be finite and >= 0"):
        loop_margins(tf([1], [1, 1]), delay=-0.1)
    with pytest.raises(ParameterError, match="proper"):
        loop_margins(tf([1, 0, 0], [1, 1]))
    with pytest.raises(DimensionError, match="SISO"):
        loop_margins(control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2))))
    with pytest.raises(ParameterError, match="omega_range must be given"):
        loop_margins(lambda s: 1 / s)
    with pytest.raises(ParameterError, match="omega_range must be 0 < w_min"):
        loop_margins(lambda s: 1 / s, omega_range=(1.0, 0.1))
    with pytest.raises(DimensionError, match="delay must be a scalar or of shape"):
        loop_margins_batch([tf([1], [1, 0])] * 3, delay=[0.1, 0.2])
    with pytest.raises(ParameterError, match="improper loop at index 1"):
        loop_margins_batch((np.array([[0, 1.0], [1.0, 0]]), np.array([[1.0, 1], [0, 1.0]])))
    with pytest.raises(ParameterError, match="n must be an integer"):
        pade(0.1, 0)
