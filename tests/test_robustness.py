"""Monte Carlo margins (Tables 12.6-12.13) and simulated time-delay margins (Sec. 13.2.6, 13.7.1).

The Monte Carlo tables are soft checks (spec part 4 item 19): the thesis gives neither the sample
count, nor the seed, nor the distribution of tau. Here: N = 2000, seed 0, tau ~ U[0.05, 0.1],
normals truncated at 5 sigma, a 3-sample inner-loop delay (docs/reproduction.md).
"""

import math

import numpy as np
import pytest

from adaptflight.analysis.delay_margin import simulated_delay_margin
from adaptflight.analysis.monte_carlo import monte_carlo_margins
from adaptflight.controllers.baseline import BacksteppingAttitude, CascadeAxisController, SingleAxis
from adaptflight.errors import ParameterError
from adaptflight.plants.quadrotor import PitchAxisPlant, nominal_params
from adaptflight.scenarios import get_scenario, run_pitch, vehicle
from adaptflight.signals import Step
from adaptflight.sim import Loop, SimConfig


@pytest.fixture(scope="module")
def mc_y():
    return monte_carlo_margins(2000, seed=0, axis="y")


@pytest.fixture(scope="module")
def mc_z():
    return monte_carlo_margins(2000, seed=0, axis="z")


def test_table_12_6_y_inner(mc_y):
    t = mc_y.table("inner")
    assert t["mean"]["g_m"] == pytest.approx(2.57, rel=0.10)
    assert t["mean"]["phi_m"] == pytest.approx(76.74, abs=4.0)
    assert t["mean"]["tau_m"] == pytest.approx(0.09, abs=0.01)
    assert t["min"]["g_m"] >= 1.4


def test_table_12_7_y_outer(mc_y):
    t = mc_y.table("outer")
    assert t["mean"]["g_m"] == pytest.approx(17.07, rel=0.10)
    assert t["mean"]["phi_m"] == pytest.approx(78.01, abs=4.0)
    assert t["mean"]["tau_m"] == pytest.approx(0.89, abs=0.03)


def test_tables_12_10_12_11_z(mc_z):
    ti, to = mc_z.table("inner"), mc_z.table("outer")
    assert ti["mean"]["g_m"] == pytest.approx(19.56, rel=0.15)
    assert ti["mean"]["phi_m"] == pytest.approx(82.56, abs=4.0)
    assert to["mean"]["g_m"] == pytest.approx(40.93, rel=0.15)
    assert to["mean"]["phi_m"] == pytest.approx(74.20, abs=4.0)


def test_table_12_8_extremes_are_low_inertia_fast_motor(mc_y):
    # Table 12.8: min phi_m and min g_m at low inertia and short tau (the thesis: inertia matters
    # most, then the motor time constant)
    ex = mc_y.extremes("inner")["min g_m"]
    assert ex["inertia"] < 0.035 and ex["tau_motor"] < 0.0553
    assert ex["g_m"] == pytest.approx(mc_y.table("inner")["min"]["g_m"])


def test_monte_carlo_reproducible_and_validated():
    a = monte_carlo_margins(50, seed=3)
    b = monte_carlo_margins(50, seed=3)
    np.testing.assert_array_equal(a.inner["g_m"], b.inner["g_m"])
    with pytest.raises(ParameterError, match="axis must be one of"):
        monte_carlo_margins(10, axis="w")


def _step_loop(controller, case="nominal"):
    return Loop(
        plant=PitchAxisPlant(params=vehicle(case)),
        controller=controller,
        reference=Step(amplitude=math.radians(10)),
    )


def test_nominal_cascade_tdm():
    # Table 13.12 baseline column: nominal 0.07 s (abs 0.01); spec [R] worst case 0.04 s
    cfg = SimConfig(t_end=40.0)
    nom = simulated_delay_margin(
        _step_loop(CascadeAxisController(u_sat=None)), cfg, max_extra_samples=12
    )
    assert nom.margin == pytest.approx(0.07, abs=0.01 + 1e-9)
    assert nom.stable[: int(round(nom.margin / 0.01)) + 1].all()
    worst = simulated_delay_margin(
        _step_loop(CascadeAxisController(u_sat=None), "worst"), cfg, max_extra_samples=12
    )
    assert worst.margin == pytest.approx(0.04, abs=0.01 + 1e-9)


def test_backstepping_tdm_and_no_integral_action():
    # item 33: nominal TDM ~ 0.14 s (abs 0.02), twice the cascade's; a constant load leaves a
    # steady-state error (no integral action, Sec. 13.7.1)
    bs = SingleAxis(controller=BacksteppingAttitude(model=nominal_params().attitude_model))
    tdm = simulated_delay_margin(_step_loop(bs), SimConfig(t_end=40.0), max_extra_samples=25)
    assert tdm.margin == pytest.approx(0.14, abs=0.02 + 1e-9)
    out = run_pitch(get_scenario("S3").with_(vehicle="nominal"), controller=bs)
    th = out.result["y"][0, :, 0]
    ref = out.result["r_f"][0, :, 0]
    t = out.result.t
    late = (t > 9.0) & (t < 10.0)  # load on since 7 s, reference settled at 30 deg
    assert np.abs(np.degrees(ref[late] - th[late])).min() > 0.5
    assert BacksteppingAttitude(
        model=nominal_params().attitude_model
    ).satisfies_design_rule  # Eq. (13.84) with Eq. (13.85)


def test_delay_margin_validation():
    with pytest.raises(ParameterError, match="max_extra_samples must be"):
        simulated_delay_margin(
            _step_loop(CascadeAxisController()), SimConfig(t_end=10.0), max_extra_samples=0
        )
    with pytest.raises(ParameterError, match="window must be in"):
        simulated_delay_margin(_step_loop(CascadeAxisController()), SimConfig(t_end=4.0))
