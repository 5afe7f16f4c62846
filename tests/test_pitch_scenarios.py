"""Scenarios S1-S4 of thesis Sec. 12.4 and the nominal rows of Tables 13.1 / 13.2.

Tolerances: spec part 4 Sec. 17 items 15 and 21.
"""

import math

import numpy as np
import pytest

from adaptflight.errors import ParameterError
from adaptflight.scenarios import (
    CALIBRATED_LOAD,
    get_scenario,
    list_scenarios,
    literal_load,
    run_pitch,
    vehicle,
)
from adaptflight.sim.metrics import (
    average_error,
    max_error,
    overshoot,
    reaction_time,
    settling_time,
)


def test_registry():
    # the pitch scenarios S1-S4 of Sec. 12.4 and the DC-8 examples of Sec. 9.5/10.6
    names = list_scenarios()
    assert [n for n in names if n.startswith("S")] == ["S1", "S2", "S3", "S4"]
    assert [n for n in names if n.startswith("DC8-")] == [
        "DC8-L1-K1000",
        "DC8-L1-K300",
        "DC8-L1-K55",
        "DC8-MRAC-pulse",
        "DC8-MRAC-sines",
        "DC8-baseline",
    ]
    assert len(names) == 10
    with pytest.raises(ParameterError, match="scenario must be one of"):
        get_scenario("S9")


def test_s1_step_nominal():
    # Fig. 12.6: settles in about 1.8 s with no overshoot; item 15: 5 % settling 1.5-1.9 s,
    # overshoot < 1 % (unsaturated: the derivative kick of the first tick, 1.96 N m, is not clipped)
    o = run_pitch(get_scenario("S1"))
    assert 1.5 <= float(o.metrics["settling_time_s"][0]) <= 1.9
    assert float(o.metrics["overshoot_pct"][0]) < 1.0
    assert np.abs(o.result["u"]).max() == pytest.approx(1.96, abs=0.01)


def test_s1_with_a_1_Nm_saturation_overshoots():
    # with u_sat = 1 N m (spec [A]) the weak anti-windup (k_aw = T_f) lets the step overshoot:
    # documented in docs/reproduction.md, not a thesis value
    o = run_pitch(get_scenario("S1").with_(u_sat=1.0))
    assert float(o.metrics["overshoot_pct"][0]) > 1.0


def test_s3_load_nominal_row_of_table_13_1():
    # Table 13.1 "Adaptive disabled": 1.07 s (abs 0.12), 4.61 deg (rel 5 %), 2.80 deg (rel 6 %)
    m = run_pitch(get_scenario("S3")).metrics
    assert m["reaction_time_s"] == pytest.approx(1.07, abs=0.12)
    assert m["max_error_deg"] == pytest.approx(4.61, rel=0.05)
    assert m["mean_error_deg"] == pytest.approx(2.80, rel=0.06)


def test_s3_literal_load_does_not_reproduce():
    # Eq. (12.66) printed: 0.5 kg at a tip -> 0.971 N m; it gives ~58 deg, not 4.61 (spec Sec. 8)
    assert literal_load(vehicle("worst")) == pytest.approx(-0.5 * 9.81 * 0.28 / math.sqrt(2))
    m = run_pitch(get_scenario("S3").with_(load_moment_mode="literal")).metrics
    assert m["max_error_deg"] > 10 * 4.61
    # the calibrated load is 0.077/0.971 = 7.9 % of the literal one
    assert abs(CALIBRATED_LOAD / literal_load(vehicle("worst"))) == pytest.approx(0.079, abs=0.001)


def test_s4_loss_nominal_row_of_table_13_2():
    # Table 13.2 "Adaptive disabled": 1.11 s (abs 0.15), 14.03 deg (rel 5 %), 8.53 deg (rel 5 %);
    # no calibration: 30 % of motor 1 in motor space
    m = run_pitch(get_scenario("S4")).metrics
    assert m["reaction_time_s"] == pytest.approx(1.11, abs=0.15)
    assert m["max_error_deg"] == pytest.approx(14.03, rel=0.05)
    assert m["mean_error_deg"] == pytest.approx(8.53, rel=0.05)


def test_s2_worst_case_step_settles():
    o = run_pitch(get_scenario("S2"))
    assert 1.3 <= float(o.metrics["settling_time_s"][0]) <= 2.0


def test_metric_definitions_on_analytic_signals():
    t = np.linspace(0, 10, 1001)
    y = 1 - np.exp(-t)  # first order: 5 % settling at -ln(0.05) = 2.9957 s, no overshoot
    assert settling_time(t, y[None], final=1.0)[0] == pytest.approx(-math.log(0.05), abs=0.01)
    assert overshoot(y[None], final=1.0)[0] == 0.0
    z = 1 + 0.2 * np.exp(-t) * np.sin(3 * t)
    assert overshoot(z[None], final=1.0)[0] == pytest.approx(100 * (z.max() - 1), rel=1e-12)
    e = np.where(t >= 7, (t - 7) * np.exp(-(t - 7)), 0.0)  # peak 1/e at t0 + 1
    assert reaction_time(t, e[None], 7.0)[0] == pytest.approx(1.0, abs=0.011)
    assert max_error(t, e[None], 7.0)[0] == pytest.approx(math.exp(-1), rel=1e-4)
    # mean over [7, 10) of s e^{-s}, s in [0, 3): (1 - 4 e^{-3}) / 3
    assert average_error(t, e[None], 7.0)[0] == pytest.approx((1 - 4 * math.exp(-3)) / 3, rel=2e-3)


def test_improvement_ratios_of_the_thesis():
    # item 20: thesis ratios 1.07/0.32 = 3.34, 2.80/0.25 = 11.2, 8.53/1.04 = 8.2 (exact arithmetic);
    # item 31: MRAC load percentages (70.1, 80.3, 91.1) from Table 13.1 (abs 0.1)
    from adaptflight.sim.metrics import improvement

    r = improvement([1.07, 4.61, 2.80], [0.32, 0.91, 0.25])
    np.testing.assert_allclose(r["ratio"][[0, 2]], [3.34375, 11.2], rtol=1e-12)
    assert improvement(8.53, 1.04)["ratio"] == pytest.approx(8.2019, abs=1e-4)
    np.testing.assert_allclose(r["percent"], [70.1, 80.3, 91.1], atol=0.1)
