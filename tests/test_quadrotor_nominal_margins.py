"""Nominal cascade margins (thesis Tables 12.4, 12.5, 12.8) and Theorem 8.1.3's H R (Sec. 13.1).

Loop model: continuous PID/PD of Tables 12.2/12.3 (from the printed transfer functions), motor lag
1/(tau s + 1), and a pure loop delay of 2 samples (0.02 s) for the nominal tables, 3 samples for the
worst case of Table 12.8 (spec part 4 Sec. 5.5, 7.3); the outer loop adds the mean delay t_s/2 of
its own ZOH. Tolerances: spec part 4 Sec. 17 items 16-18 (w_pc of Table 12.5 with the inner-loop
tolerance, rel 3 %).
"""

import control
import numpy as np
import pytest

from adaptflight.analysis import axis_loops, baseline_loop, cascade_margins
from adaptflight.controllers.baseline import THESIS_INNER_GAINS
from adaptflight.lti import l1_norm
from adaptflight.plants.quadrotor import nominal_params, worst_case_params

NOM = nominal_params()


def test_table_12_4_inner_x():
    inner, _ = cascade_margins(NOM, "x")
    assert inner.w_gc == pytest.approx(20.4, rel=0.03)
    assert inner.phase_margin_deg == pytest.approx(84.5, abs=1.5)
    assert inner.delay_margin == pytest.approx(0.07, abs=0.005)
    assert inner.w_pc == pytest.approx(61.7, rel=0.03)
    assert inner.gain_margin == pytest.approx(2.84, rel=0.05)


def test_table_12_4_inner_z():
    inner, _ = cascade_margins(NOM, "z")
    assert inner.w_gc == pytest.approx(2.65, rel=0.03)
    assert inner.phase_margin_deg == pytest.approx(86.9, abs=1.0)
    assert inner.delay_margin == pytest.approx(0.57, abs=0.01)
    assert inner.w_pc == pytest.approx(53.6, rel=0.03)
    assert inner.gain_margin == pytest.approx(23.9, rel=0.05)


def test_table_12_5_outer():
    _, ox = cascade_margins(NOM, "x")
    assert ox.w_gc == pytest.approx(1.51, rel=0.03)
    assert ox.phase_margin_deg == pytest.approx(78.3, abs=1.5)
    assert ox.delay_margin == pytest.approx(0.9, abs=0.03)
    assert ox.w_pc == pytest.approx(34.2, rel=0.03)
    assert ox.gain_margin == pytest.approx(24.55, rel=0.08)
    _, oz = cascade_margins(NOM, "z")
    assert oz.w_gc == pytest.approx(1.29, rel=0.03)
    assert oz.phase_margin_deg == pytest.approx(74.9, abs=1.5)
    assert oz.delay_margin == pytest.approx(1.02, abs=0.03)
    assert oz.w_pc == pytest.approx(32.0, rel=0.03)
    # spec item 17 allows 20 % (its recipe, without the outer ZOH, gives 63.9); we get 54.2
    assert oz.gain_margin == pytest.approx(54.95, rel=0.08)


def test_outer_loop_without_its_zoh_matches_the_spec_recipe():
    # spec part 4 Sec. 7.3 [R] (no outer ZOH): X outer 1.51 / 78.8 deg / 0.91 s / 37.2 / 25.8
    _, ox = cascade_margins(NOM, "x", outer_delay=0.0)
    assert ox.w_gc == pytest.approx(1.51, rel=0.01)
    assert ox.phase_margin_deg == pytest.approx(78.8, abs=0.1)
    assert ox.w_pc == pytest.approx(37.2, rel=0.01)
    assert ox.gain_margin == pytest.approx(25.8, rel=0.01)


def test_table_12_8_worst_case_inner():
    inner, _ = cascade_margins(worst_case_params(), "y", loop_delay=0.03)
    assert inner.gain_margin == pytest.approx(1.55, rel=0.05)
    assert inner.phase_margin_deg == pytest.approx(47.57, abs=3.0)
    assert inner.delay_margin == pytest.approx(0.03, abs=0.005)


def test_phase_margin_ratio_is_delay_margin_for_a_single_crossover():
    inner, _ = cascade_margins(NOM, "y")
    assert len(inner.gain_crossovers) == 1
    assert inner.delay_margin == pytest.approx(
        np.radians(inner.phase_margin_deg) / inner.w_gc, rel=1e-12
    )


@pytest.mark.parametrize(
    "axis,num,den,rtol",
    [
        # Sec. 13.1 (Theorem 8.1.3). Our PID comes from Table 12.2's coefficients, printed to
        # three digits: the relative rounding is up to 2e-3 for X (5.29, 30.1) and 7e-3 for Z
        # (0.72, 13.5), which bounds the agreement (the thesis used unrounded gains:
        # 270.8 = 20 x 13.54).
        ("x", [151.1, 860.1, 868.6], [1, 252.4, 992.3, 868.6], 2e-3),
        ("z", [14.38, 270.8, 77.8], [1, 114.7, 307.8, 77.8], 7e-3),
    ],
)
def test_theorem_8_1_3_HR(axis, num, den, rtol):
    k = {"x": 0, "z": 2}[axis]
    # H R with A = K_n A_n, B = K_n, R = R_PID, C = 1 (no actuator, no delay); K_n A_n = -1.32 for X
    # and -0.37 for Z (Eq. 12.51), the values the printed polynomial was computed with.
    kn = NOM.input_gain[k]
    knan = {"x": -1.32, "z": -0.37}[axis]
    R = THESIS_INNER_GAINS[axis].transfer_function()
    loop = baseline_loop([[knan]], [[kn]], [[1.0]], R)
    HR = control.ss2tf(loop.HR)
    got_num = np.trim_zeros(np.asarray(HR.num[0][0]), "f")
    got_den = np.asarray(HR.den[0][0])
    scale = got_den[0]
    np.testing.assert_allclose(got_num / scale, num, rtol=rtol)
    np.testing.assert_allclose(got_den / scale, den, rtol=rtol)
    # ||H R||_L1 = 1 (Sec. 13.1; spec [R] 1.00003 / 1.000001, abs 1e-3)
    assert l1_norm(loop.HR) == pytest.approx(1.0, abs=1e-3)


def test_loop_delay_validation():
    from adaptflight.errors import ParameterError

    with pytest.raises(ParameterError, match="loop_delay must be"):
        axis_loops(NOM, "y", loop_delay=-0.01)
    with pytest.raises(ParameterError, match="axis must be one of"):
        axis_loops(NOM, "pitch")


def test_pid_transfer_functions_from_the_printed_gains():
    # items 13-14: the printed gains give the printed transfer functions: p/q
    # (5.29, 30.1, 30.4)/(s^2 + 100 s) within 0.5 %, r (0.72, 13.5, 3.89) within 2 %,
    # PD leads (K_P + 100 K_D) = 2.11 (printed 2.122, 1 %) and 23.01 (0.5 %)
    from adaptflight.controllers.baseline import PIDGains

    pq = PIDGains(k_p=0.298, k_i=0.304, k_d=0.050).transfer_function()
    np.testing.assert_allclose(
        np.asarray(pq.num[0][0]) / pq.den[0][0][0], [5.29, 30.1, 30.4], rtol=5e-3
    )
    r = PIDGains(k_p=0.135, k_i=0.039, k_d=0.006).transfer_function()
    np.testing.assert_allclose(
        np.asarray(r.num[0][0]) / r.den[0][0][0], [0.72, 13.5, 3.89], rtol=2.1e-2
    )
    assert 1.61 + 100 * 0.005 == pytest.approx(2.122, rel=1e-2)
    assert 1.41 + 100 * 0.216 == pytest.approx(23.01, rel=5e-3)
    np.testing.assert_allclose(np.asarray(pq.den[0][0]) / pq.den[0][0][0], [1, 100, 0])
