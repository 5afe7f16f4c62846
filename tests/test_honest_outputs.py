"""Failed runs never look good, analysis outputs say where they stop, library edges (issue 14,
items 1, 5 and 6). Each expected number names its source."""

from __future__ import annotations

import json
import math
import warnings

import control
import numpy as np
import pytest
from typer.testing import CliRunner

from adaptflight.cli import app
from adaptflight.scenarios.cases import get_case, run_case, with_overrides

RUNNER = CliRunner()


def _strict_json(text: str):
    """json.loads that refuses the NaN / Infinity tokens (they are not JSON, RFC 8259)."""

    def bad(tok):
        raise ValueError(f"non-JSON token {tok}")

    return json.loads(text, parse_constant=bad)


# -- 1. a failed run must never look good ---------


def test_diverged_run_has_null_metrics_and_exit_1():
    # K = 1e12 makes the L1 loop diverge; its undisturbed twin diverges identically, so the
    # error against it was 0.0 before: now the metrics are null and the command fails
    res = RUNNER.invoke(app, ["run", "pitch-loss-l1", "--set", "design.K=1e12", "--json"])
    assert res.exit_code == 1
    doc = _strict_json(res.stdout)
    assert doc["status"] == "diverged"
    assert all(v is None for v in doc["metrics"].values()), doc["metrics"]
    assert "the run failed (diverged)" in res.stderr


def test_diverged_case_api_metrics_are_nan():
    case = with_overrides(get_case("pitch-loss-l1"), {"design.K": 1e12})
    out = run_case(case)
    assert out.status == "diverged"
    assert all(math.isnan(v) for v in out.metrics.values())


def test_ok_run_keeps_its_metrics():
    # the same case at its design K = 9 (Table 13.5: max error 2.78 deg; spec Sec. 17 band)
    out = run_case(get_case("pitch-loss-l1"))
    assert out.status == "ok" and out.metrics["max_error_deg"] == pytest.approx(2.78, rel=0.15)


def test_dc8_json_is_strict_json_and_a_failed_run_exits_1():
    # the printed (positive-feedback) sign diverges at t = 0.51 s (docs/reproduction.md)
    res = RUNNER.invoke(app, ["dc8", "--sign", "printed", "--t-end", "2", "--json"])
    assert res.exit_code == 1
    doc = _strict_json(res.stdout)
    assert doc["status"] == "diverged"
    assert all(w["value"] is None for w in doc["max_abs_alpha_error_deg"])


def test_sweep_summary_skips_and_counts_failed_rows(tmp_path):
    from adaptflight.campaigns import load_campaign, run_campaign

    p = tmp_path / "s.toml"
    p.write_text(
        'name = "sw"\ncase = "pitch-load-l1"\nkind = "sweep"\nshard_size = 2\n'
        '[set]\n"scenario.t_end" = 10.0\n[sweep]\n"design.K" = [9.0, 1e12]\n'
    )
    res = run_campaign(load_campaign(p), tmp_path / "o")
    tab = res.table()
    assert tab.column("status").to_pylist() == ["ok", "diverged"]
    assert math.isnan(tab.column("max_error_deg").to_pylist()[1])
    s = res.summary()
    assert (s["runs"], s["ok"], s["failed"]) == (2, 1, 1)
    m = s["metrics"]["max_error_deg"]
    assert m["n"] == 1 and m["mean"] == pytest.approx(tab.column("max_error_deg")[0].as_py())
    cli = RUNNER.invoke(app, ["campaign", str(p), "--out", str(tmp_path / "o"), "--resume"])
    assert cli.exit_code == 0 and "(1 failed)" in cli.output and "over 1 ok runs" in cli.output


# -- 5. honest analysis outputs ---------


def test_tdm_at_the_search_limit_is_not_a_margin():
    # the nominal cascade's margin is 0.07 s (Table 13.12): a 0.03 s search is stable throughout
    res = RUNNER.invoke(app, ["tdm", "pitch-load-baseline", "--max-delay", "0.03", "--json"])
    assert res.exit_code == 0, res.output
    doc = _strict_json(res.stdout)
    assert doc["margins_s"] == {"nominal": None, "worst": None}
    assert doc["at_search_limit"] == {"nominal": True, "worst": True}
    assert doc["margin_text"]["nominal"].startswith("> 0.030 s")
    text = RUNNER.invoke(app, ["tdm", "pitch-load-baseline", "--max-delay", "0.03"]).output
    assert "> 0.030 s (stable at the search limit" in text


def test_tdm_of_a_loop_unstable_without_delay():
    res = RUNNER.invoke(
        app, ["tdm", "pitch-load-l1", "--set", "design.K=1e12", "--max-delay", "0.02"]
    )
    assert res.exit_code == 0, res.output
    assert "unstable with no added delay" in res.output


def test_l1_filter_minimum_on_the_grid_edge_is_labelled():
    # ||G_d G_1||_L1 rises monotonically in K on the pitch design (docs/reproduction.md,
    # Fig. 13.6): the smallest value sits on the grid's first point, which is not an optimum
    doc = _strict_json(
        RUNNER.invoke(app, ["design", "l1-filter", "pitch-load-l1", "--json"]).stdout
    )
    assert doc["K_min_norm_on_grid"] == pytest.approx(0.1)
    assert doc["minimum"].startswith("at the grid edge")


def test_l1_norm_of_widely_separated_poles():
    from adaptflight.lti import l1_norm_info

    # 1/(s^2 + 1e5 s + 1): two real stable poles, so the impulse response is >= 0 and the L1
    # norm equals the DC gain, 1 (analytic)
    info = l1_norm_info(control.tf([1], [1, 1e5, 1]))
    assert info.value == pytest.approx(1.0, rel=1e-6) and info.error_bound < 1e-6
    # a true integrator is still not BIBO stable
    assert math.isinf(l1_norm_info(control.tf([1], [1, 0])).value)


def test_loop_margins_warns_for_an_open_loop_unstable_loop():
    from adaptflight.lti import OpenLoopUnstableWarning, loop_margins

    # L = 2/(s - 1): the closed loop (pole at -1) is stable, but only because of one Nyquist
    # encirclement; the crossings alone would not say so
    with pytest.warns(OpenLoopUnstableWarning, match="right half plane"):
        loop_margins(control.tf([2], [1, -1]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loop_margins(control.tf([2], [1, 1]))  # a stable loop stays silent


# -- 6. library edges ---------


def test_interval_contain_keeps_the_end_points_exactly():
    from adaptflight.laws import AdaptiveLaw, IntervalProjection

    p = IntervalProjection(low=1.31, high=9.54)
    v = np.array([[[1.31, 9.54]]]).reshape(1, 1, 2)
    p2 = IntervalProjection(low=[[1.31, 1.31]], high=[[9.54, 9.54]])
    assert np.array_equal(p2.contain(v), v)
    assert np.array_equal(p.contain(np.array([[[1.31]]])), np.array([[[1.31]]]))
    # and a controller accepts an initial estimate on the bound (it refused it by one ulp)
    from adaptflight.controllers import AugmentedMRAC

    AugmentedMRAC(
        A=[[-1.0]], B=[[1.0]], ts=0.01, lambda0=1.31,
        theta_law=AdaptiveLaw(gamma=1.0),
        lambda_law=AdaptiveLaw(gamma=1.0, projection=p),
    )  # fmt: skip


def test_multi_input_lti_plant():
    from adaptflight.plants import LTIPlant
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, SimConfig, simulate

    class Constant:
        def init(self, n):
            return {}

        def step(self, s, t, r, y):
            return s, np.ones((y.shape[0], 2)), {}

    plant = LTIPlant(A=[[-1.0, 0.0], [0.0, -2.0]], B=np.eye(2), C=np.eye(2))
    res = simulate(Loop(plant=plant, controller=Constant(), reference=Step(amplitude=0.0)),
                   SimConfig(t_end=5.0))  # fmt: skip
    # x_i(t) = (1 - e^{-a_i t})/a_i under a unit input that starts after the default one-sample
    # computation delay (CommandPath.delay_samples = 1), at the last logged tick (ZOH is exact
    # for a constant input)
    t = res.t[-1] - 0.01
    assert res["x"][0, -1] == pytest.approx([1 - math.exp(-t), (1 - math.exp(-2 * t)) / 2],
                                            rel=1e-12)  # fmt: skip


def test_aircraft_l1_descriptions_say_what_runs():
    for k in (55, 300, 1000):
        c = get_case(f"aircraft-l1-k{k}")
        assert c.scenario.mode == "KD" and "D(s) = 1/s" in c.description
        assert "C(s) = K/(s+K)" not in c.description


def test_sampled_law_check_flags_the_rig_and_passes_the_pitch_designs():
    # issue 13 (1): the Ch. 14 rig gains (Gamma_sigma = 1e5 at 100 Hz) make the sampled law
    # unstable (docs/reproduction.md: per-tick loop gain about 18); the Ch. 13 designs are stable
    from adaptflight.analysis.sampled import check_design, tick_spectral_radius
    from adaptflight.scenarios.cases import case_controller

    rig = check_design(case_controller(get_case("rig-steady-l1")))
    assert not rig.passed and rig.laws[0].spectral_radius > 1
    # the largest stable gain is below the design's 1e5, and above it the recursion is unstable
    c = rig.laws[0]
    assert c.max_stable_gain < 1e5 and c.rate_needed_hz > 100
    for cid in ("pitch-loss-mrac", "pitch-loss-l1", "quad-thrustloss-l1"):
        assert check_design(case_controller(get_case(cid))).passed, cid
    # scalar analytic case: Phi = a, GamB = g, PB = p -> eigenvalues of [[a, g], [-ts k p, 1]]
    a, g, p, ts, k = 0.9, 0.01, 2.0, 0.01, 50.0
    lam = np.linalg.eigvals([[a, g], [-ts * k * p, 1.0]])
    assert tick_spectral_radius(np.array([[a]]), np.array([g]), np.array([p]), ts, k) == (
        pytest.approx(float(np.abs(lam).max()), rel=1e-12)
    )
    res = RUNNER.invoke(app, ["run", "rig-steady-l1", "--json"])
    assert "a sampled adaptive law is unstable" in res.stderr


def test_sampled_check_of_signal_dependent_channels():
    # issue 13 (1): the DC-8 augmented L1 at 5 kHz, Gamma_omega = 1e4: at the run's largest
    # |u_a| the omega channel's per-tick recursion is unstable (estimates reversing on almost
    # every tick, as the issue reports); the pitch L1 stays stable at its own peaks
    from adaptflight.analysis.sampled import check_design, regressor_peaks
    from adaptflight.scenarios.cases import case_controller, with_overrides

    euler = {"scenario.law_substeps": 1, "scenario.law_integrator": "euler"}
    for cid, ok in (("aircraft-l1-k300", False), ("aircraft-l1-k300", True),
                    ("pitch-loss-l1", True), ("pitch-loss-mrac", True)):  # fmt: skip
        # the forward-Euler law at 5 kHz is flagged; the default (10 implicit sub-steps) passes
        case = get_case(cid)
        if cid.startswith("aircraft") and not ok:
            case = with_overrides(case, euler)
        ctrl = case_controller(case)
        res = run_case(case)
        chk = check_design(ctrl, regressor_peaks(ctrl, res.result))
        assert chk.passed is ok, chk.describe()
        if not ok:
            bad = [c for c in chk.laws if not c.stable]
            assert any(c.channel.startswith("omega") for c in bad)
        else:  # the MRAC signal channels are checked too (theta[0] at |q|, lambda at |u_b|)
            assert len(chk.laws) >= 3
    out = RUNNER.invoke(
        app,
        ["run", "aircraft-l1-k300", "--json", "--set", "scenario.law_substeps=1",
         "--set", "scenario.law_integrator=euler"],
    )  # fmt: skip
    assert out.exit_code == 0 and "omega (regressor u_a)" in out.stderr
    out = RUNNER.invoke(app, ["run", "aircraft-l1-k300", "--json"])
    assert out.exit_code == 0 and "omega (regressor u_a)" not in out.stderr
