"""The adaptive augmentations of the pitch-axis baseline (thesis Ch. 13) in S3 and S4.

Expected values: Tables 13.1-13.12 of the thesis with the tolerances of spec part 4 Sec. 17
(items 24, 27, 29, 33, 34); hard checks of the issue (reaction time <= 0.4 x and peak error <=
0.35 x the baseline's). The desired response is the same controller without the disturbance
(``PitchScenario.desired = "self"``, docs/reproduction.md gives the other reading too).
"""

import math

import numpy as np
import pytest

from adaptflight.analysis.delay_margin import simulated_delay_margin
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.scenarios import get_scenario, run_pitch, vehicle
from adaptflight.scenarios.pitch_designs import (
    ALPHA1_BOUNDS,
    ALPHA2_BOUNDS,
    SIGMA_BOUND_FACTOR,
    PitchDesign,
    pitch_controller,
)
from adaptflight.signals import Step
from adaptflight.sim import Loop, SimConfig

ADAPTIVE = ("mrac", "l1", "l1pwc")

# (reaction time s, max error deg, average error deg): Tables 13.1/13.2, 13.4/13.5, 13.7/13.8
THESIS = {
    ("S3", "mrac"): (0.32, 0.91, 0.25),
    ("S4", "mrac"): (0.31, 2.71, 1.04),
    ("S3", "l1"): (0.35, 0.93, 0.37),
    ("S4", "l1"): (0.36, 2.78, 1.10),
    ("S3", "l1pwc"): (0.48, 0.91, 0.40),
    ("S4", "l1pwc"): (0.47, 2.71, 1.20),
}
# spec part 4 Sec. 17: (abs tol reaction s, rel tol max, rel tol average)
TOL = {
    ("S3", "mrac"): (0.1, 0.6, 0.7),
    ("S4", "mrac"): (0.1, 0.6, 0.4),
    ("S3", "l1"): (0.1, 0.6, 0.6),
    ("S4", "l1"): (0.1, 0.6, 0.6),
    ("S3", "l1pwc"): (0.2, 0.5, 0.3),
    ("S4", "l1pwc"): (0.2, 0.3, 0.15),
}


@pytest.fixture(scope="module")
def outcomes():
    out = {}
    for sc_name in ("S3", "S4"):
        sc = get_scenario(sc_name)
        for scheme in ("baseline", *ADAPTIVE, "backstepping", "backstepping-l1pwc"):
            ctrl = pitch_controller(PitchDesign(scheme=scheme), prefilter=sc.prefilter)
            out[sc_name, scheme] = run_pitch(sc, ctrl)
    return out


@pytest.mark.parametrize("sc_name", ["S3", "S4"])
@pytest.mark.parametrize("scheme", ADAPTIVE)
def test_hard_checks(outcomes, sc_name, scheme):
    # issue 6: reaction <= 0.4 x baseline, peak <= 0.35 x baseline, both runs ok, observer error
    # bounded
    base = outcomes[sc_name, "baseline"].metrics
    out = outcomes[sc_name, scheme]
    m = out.metrics
    assert out.result.ok.all()
    assert m["reaction_time_s"] <= 0.4 * base["reaction_time_s"]
    assert m["max_error_deg"] <= 0.35 * base["max_error_deg"]
    # the observer error stays bounded: within 0.6 rad/s, the largest bound the thesis states
    # for any scheme (Sec. 13.7.3)
    assert np.isfinite(m["observer_error_max_rad_s"]) and m["observer_error_max_rad_s"] <= 0.6


@pytest.mark.parametrize("sc_name", ["S3", "S4"])
def test_estimates_stay_in_their_projection_sets(outcomes, sc_name):
    # Eq. (13.27)-(13.28) with the errata (spec Sec. 14 item 6); L1: lambda_hat in [0.1, 2]
    s = SIGMA_BOUND_FACTOR * 1.0
    r = outcomes[sc_name, "mrac"].result
    a1, sig, a2 = r["theta"][..., 0], r["theta"][..., 1], r["lambda"][..., 0]
    assert ALPHA1_BOUNDS[0] <= a1.min() and a1.max() <= ALPHA1_BOUNDS[1]
    assert ALPHA2_BOUNDS[0] <= a2.min() and a2.max() <= ALPHA2_BOUNDS[1]
    assert np.abs(sig).max() <= s
    r = outcomes[sc_name, "l1"].result
    assert 0.1 <= r["omega"].min() and r["omega"].max() <= 2.0
    assert ALPHA2_BOUNDS[0] <= r["lambda"].min() and r["lambda"].max() <= ALPHA2_BOUNDS[1]
    assert ALPHA1_BOUNDS[0] <= r["theta"].min() and r["theta"].max() <= ALPHA1_BOUNDS[1]
    assert np.abs(r["sigma"]).max() <= s
    # the estimates moved (the laws are active): sigma_hat takes the load / the loss
    assert np.abs(outcomes[sc_name, "mrac"].result["theta"][0, -1, 1]) > 0.01


@pytest.mark.parametrize("key", sorted(THESIS))
def test_thesis_tables(outcomes, key):
    # Tables 13.1-13.8, tolerances of spec Sec. 17 items 24, 27, 29
    m = outcomes[key].metrics
    rt, mx, av = THESIS[key]
    t_rt, t_mx, t_av = TOL[key]
    assert m["reaction_time_s"] == pytest.approx(rt, abs=t_rt)
    assert m["max_error_deg"] == pytest.approx(mx, rel=t_mx)
    assert m["mean_error_deg"] == pytest.approx(av, rel=t_av)


@pytest.mark.parametrize(
    "key, thesis",
    [
        (("S3", "mrac"), 0.12),
        (("S4", "mrac"), 0.35),  # printed 3.5: erratum (spec Sec. 14 item 9)
        (("S3", "l1"), 0.04),
        (("S4", "l1"), 0.11),
    ],
)
def test_observer_error_sup(outcomes, key, thesis):
    # Sec. 13.2.5 / 13.3: sup_t |omega_hat - omega|, rad/s; tolerance 50 % (spec Sec. 17 item 32)
    assert outcomes[key].metrics["observer_error_max_rad_s"] == pytest.approx(thesis, rel=0.5)


@pytest.mark.xfail(
    strict=True,
    reason="Sec. 13.5: sup e of L1 PWC 0.19/0.2 rad/s; ours 0.026/0.073 (the PWC law drives e to"
    " ~0 every tick; the thesis's implementation detail is unknown, docs/reproduction.md)",
)
@pytest.mark.parametrize("sc_name, thesis", [("S3", 0.19), ("S4", 0.2)])
def test_observer_error_sup_pwc(outcomes, sc_name, thesis):
    assert outcomes[sc_name, "l1pwc"].metrics["observer_error_max_rad_s"] == pytest.approx(
        thesis, rel=0.5
    )


def test_backstepping_keeps_a_steady_error_under_load(outcomes):
    # Sec. 13.7.1: no integral action. Small-angle steady state of (13.77)-(13.78) with a moment
    # d on a plant of input gain lambda: alpha~ = K_n d / (lambda (1 + a_m1 a_m2)),
    # K_n = 1/0.035, d = 0.077 N m, a_m1 a_m2 = 12.5, lambda = 1.022 (Table 12.8): 9.15 deg.
    # Measured 2.9 s after onset (time constants <= 1/2.5 s); tolerance 1 %
    r = outcomes["S3", "backstepping"].result
    k = int(np.argmin(np.abs(r.t - 9.9)))
    err = np.degrees(r["y"][1, k, 0] - r["y"][0, k, 0])
    lam = vehicle("worst").effectiveness
    expected = math.degrees((1 / 0.035) * 0.077 / (lam * (1 + 12.5)))
    assert err == pytest.approx(expected, rel=0.01)


def test_backstepping_l1pwc_observer_error(outcomes):
    # Sec. 13.7.3 (figures): the observer error stays within 0.6 rad/s; and the augmentation
    # removes the steady error of the backstepping baseline (hard checks as for the other schemes)
    for sc_name in ("S3", "S4"):
        m = outcomes[sc_name, "backstepping-l1pwc"].metrics
        base = outcomes[sc_name, "backstepping"].metrics
        assert m["observer_error_max_rad_s"] <= 0.6
        assert m["max_error_deg"] <= 0.35 * base["max_error_deg"]
        assert m["mean_error_deg"] <= 0.35 * base["mean_error_deg"]


def _tdm(scheme, case, subdivide=1):
    ctrl = pitch_controller(PitchDesign(scheme=scheme), prefilter=False)
    loop = Loop(
        plant=PitchAxisPlant(params=vehicle(case)),
        controller=ctrl,
        reference=Step(amplitude=math.radians(10)),
    )
    n = (20 if scheme.startswith("backstepping") else 12) * subdivide
    res = simulated_delay_margin(
        loop, SimConfig(t_end=40.0), max_extra_samples=n, subdivide=subdivide
    )
    return round(res.margin, 6)


def test_tdm_baseline_and_backstepping():
    # Table 13.12 (abs 0.01, spec item 16/25) and Sec. 13.7.1 (0.14 s, abs 0.02, spec item 33);
    # backstepping + L1 PWC "comparable to the adaptive schemes": <= 0.05 s (spec item 34)
    assert _tdm("baseline", "nominal") == pytest.approx(0.07, abs=0.01 + 1e-9)
    assert _tdm("baseline", "worst") == pytest.approx(0.03, abs=0.01 + 1e-9)
    assert _tdm("backstepping", "nominal") == pytest.approx(0.14, abs=0.02 + 1e-9)
    assert _tdm("backstepping-l1pwc", "nominal") <= 0.05


def test_tdm_pwc_smaller_than_baseline_at_5ms():
    # the thesis's qualitative result (Table 13.12), with 5 ms candidates (subdivide=2)
    for case in ("nominal", "worst"):
        assert _tdm("l1pwc", case, 2) < _tdm("baseline", case, 2)


@pytest.mark.xfail(
    strict=True,
    reason="Table 13.12: MRAC 0.03/0.01 s, L1 0.03/0.02, PWC 0.03/0.03; ours MRAC 0.09/0.06, L1"
    " 0.06/0.05, PWC 0.06/0.04 (the"
    " spec's own reproduction: MRAC 0.08/0.07). Under delay alpha2_hat falls (less gain) and"
    " alpha1_hat rises to its bound (more damping): adaptation widens the margin here"
    " (docs/reproduction.md)",
)
@pytest.mark.parametrize(
    "scheme, thesis", [("mrac", (0.03, 0.01)), ("l1", (0.03, 0.02)), ("l1pwc", (0.03, 0.03))]
)
def test_tdm_adaptive_table_13_12(scheme, thesis):
    assert _tdm(scheme, "nominal") == pytest.approx(thesis[0], abs=0.01 + 1e-9)
    assert _tdm(scheme, "worst") == pytest.approx(thesis[1], abs=0.01 + 1e-9)


def test_design_validation():
    from adaptflight.errors import ParameterError

    with pytest.raises(ParameterError, match="scheme must be one of"):
        PitchDesign(scheme="pid")
    with pytest.raises(ParameterError, match="gammas must be 4 gains for scheme 'mrac'"):
        PitchDesign(scheme="mrac", gammas=(1.0, 1.0))
    with pytest.raises(ParameterError, match="A \\+ L must be Hurwitz"):
        pitch_controller(PitchDesign(scheme="mrac", L=5.0))
    with pytest.raises(ParameterError, match="alpha1_bounds must be an interval with lower < up"):
        PitchDesign(scheme="l1", alpha1_bounds=(0.1, -0.1))
    with pytest.raises(ParameterError, match="sigma_bound must be a finite number > 0"):
        PitchDesign(scheme="mrac", sigma_bound=-0.4)


def test_l1_filter_design_fig_13_6():
    # spec item 26 (F = actuator * ZOH * Pade(0.02) of Eq. (13.45), alpha1 = -0.02, alpha2 =
    # 0.21): G_d G_1 stable at K = 9 with ||G_d G_1||_L1 ~ 2.0 (rel 5 %); stability lost at
    # K* = 61 (thesis, abs 4; spec [R] 63.4); C(s) itself unstable above ~44.2 (spec [R], abs 0.5)
    from adaptflight.scenarios.pitch_designs import l1_filter_design

    r = l1_filter_design(np.array([0.5, 5.4, 9.0, 30.0, 50.0, 60.0, 62.0, 64.0, 70.0]))
    assert r.norm[2] == pytest.approx(2.0, rel=0.05)
    assert r.K_unstable == pytest.approx(61.0, abs=4.0)
    assert r.K_filter_unstable == pytest.approx(44.2, abs=0.5)
    assert np.isfinite(r.norm[:7]).all() and np.isinf(r.norm[7:]).all()
    # the thesis's optimum K ~ 5.4 does not reproduce: the norm rises monotonically (spec [R])
    assert np.all(np.diff(r.norm[:7]) > 0)


def test_backstepping_filter_design_fig_13_29():
    # Eq. (13.89)-(13.91), Fig. 13.29 (image only; K = 9 chosen "by minimising" ||G_d||_L1).
    # With F = 1 the norm only falls with K (no minimum: the thesis must have had actuator
    # dynamics in F); with the F of Eq. (13.45) it has an interior minimum (ours at K = 12.4,
    # 4.17) and the chosen K = 9 is within 10 % of it
    import control

    from adaptflight.scenarios.pitch_designs import backstepping_filter_design

    K, n = backstepping_filter_design(np.linspace(1.0, 40.0, 391))
    i = int(np.argmin(n))
    assert 5.0 < K[i] < 20.0
    assert n[np.argmin(np.abs(K - 9.0))] <= 1.1 * n[i]
    _, n1 = backstepping_filter_design(np.array([1.0, 9.0, 50.0, 100.0]), F=1 + 0 * control.tf("s"))
    assert np.all(np.diff(n1) < 0)


@pytest.mark.parametrize(
    "nominal, adaptive, expected",
    [
        ((1.07, 4.61, 2.80), (0.32, 0.91, 0.25), (70.1, 80.3, 91.1)),  # MRAC load
        ((1.11, 14.03, 8.53), (0.31, 2.71, 1.04), (72.1, 80.7, 87.8)),  # MRAC loss
        ((1.07, 4.61, 2.80), (0.48, 0.91, 0.40), (55.1, 80.3, 85.7)),  # PWC load
    ],
)
def test_fig_13_25_percentages_from_the_thesis_tables(nominal, adaptive, expected):
    # spec item 31: Fig. 13.25 recomputed from Tables 13.10/13.11 (nominal max 4.61), abs 0.1
    from adaptflight.sim.metrics import improvement

    pct = improvement(np.array(nominal), np.array(adaptive))["percent"]
    assert np.allclose(pct, expected, atol=0.1)
