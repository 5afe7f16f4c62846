"""Reference signals (thesis Sec. 9.5, 12.4, 13.2.5)."""

import math

import numpy as np
import pytest

from adaptflight.errors import DimensionError, ParameterError
from adaptflight.lti import l1_norm
from adaptflight.signals import PulseWave, Step, SumOfSines, prefilter

DT = 0.01
T = np.arange(0, 30 + DT / 2, DT)  # sampled as the engine does: t = k dt


def test_pulse_wave_dc8_definition():
    # alpha_cmd,1 = sum_n Pi((t - nT - T/4)/(T/2)), T = 10 (Sec. 9.5):
    # 1 on [10k, 10k + 5), 0 on [10k + 5, 10k + 10)
    r = PulseWave(period=10.0, duty=0.5, amplitude=1.0)(T)
    expected = ((T % 10) < 5 - 1e-9).astype(float)
    np.testing.assert_array_equal(r, expected)
    k5 = int(round(5 / DT))
    assert r[k5 - 1] == 1.0 and r[k5] == 0.0 and r[2 * k5] == 1.0  # left-closed edges


def test_step_and_sines():
    np.testing.assert_array_equal(
        Step(amplitude=10.0, t0=1.0)(np.array([0.99, 1.0, 2.0])), [0.0, 10.0, 10.0]
    )
    s = SumOfSines()  # sin(0.2 pi t) + sin(pi t), periods 10 s and 2 s
    np.testing.assert_allclose(s(T), np.sin(0.2 * math.pi * T) + np.sin(math.pi * T), atol=1e-15)
    np.testing.assert_allclose(s(T + 10.0), s(T), atol=1e-12)
    assert s(np.zeros((3, 4))).shape == (3, 4)  # shape of t is kept


def test_prefilter_eq_12_65():
    G = prefilter()
    assert complex(G(0)).real == pytest.approx(1.0)
    assert abs(G(2j * math.pi)) == pytest.approx(1 / math.sqrt(2), rel=1e-12)  # corner at 2 pi
    assert l1_norm(G) == pytest.approx(1.0, rel=1e-6)  # monotone step response


def test_prefilter_ss_realises_the_prefilter():
    # the controllers' realisation is python-control's own of w/(s + w), exactly
    from adaptflight.lti import as_ss
    from adaptflight.signals.references import prefilter_ss

    for w in (2 * math.pi, 5.0):
        for got, want in zip(prefilter_ss(w), as_ss(prefilter(w)), strict=True):
            np.testing.assert_array_equal(got, want)
    with pytest.raises(ParameterError, match="bandwidth must be"):
        prefilter_ss(0.0)


def test_bad_input():
    with pytest.raises(ParameterError, match="duty must be in"):
        PulseWave(duty=1.5)
    with pytest.raises(ParameterError, match="period must be a finite number > 0"):
        PulseWave(period=0.0)
    with pytest.raises(DimensionError, match="equal length"):
        SumOfSines(amplitudes=(1.0,), frequencies=(1.0, 2.0))
    with pytest.raises(ParameterError, match="bandwidth must be"):
        prefilter(-1.0)
