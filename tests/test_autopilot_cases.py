"""The PX4- and ArduPilot-tuned x500 cases (issue 12): fault cases baseline vs augmented, the
rate-loop margins against a hand-derived loop, the simulated delay margin against the linearised
one, the augmentation exported to C in closed loop, the shadow replay and the identification.

These are our cases, not the thesis's; the expected behaviour is the thesis's finding on its own
vehicle (Tables 13.1-13.5, Sec. 13.4: the augmentation cuts the attitude error after a fault and
costs delay margin, Table 13.12), and the numbers are recorded in docs/reproduction.md.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from logdata import need_ulog
from scipy.optimize import brentq
from typer.testing import CliRunner

from adaptflight.analysis.autopilot_loops import rate_loop_margins
from adaptflight.analysis.replay import identify_rate_axis
from adaptflight.cli import app
from adaptflight.controllers.baseline.px4 import PX4Multicopter, PX4RateControl
from adaptflight.io.params import ParamFileError
from adaptflight.scenarios.autopilot import (
    AutopilotScenario,
    load_replay_design,
    replay_log,
    run_autopilot,
)
from adaptflight.scenarios.case_analysis import autopilot_delay_margin, case_rate_loop_margins
from adaptflight.scenarios.cases import get_case

RUNNER = CliRunner()


@pytest.fixture(scope="module")
def motor_loss():
    return {
        (ap, s): run_autopilot(AutopilotScenario(autopilot=ap, scheme=s, fault="motor_loss"))
        for ap in ("px4", "ardupilot")
        for s in ("baseline", "l1", "l1pwc", "mrac")
    }


@pytest.mark.parametrize("ap", ["px4", "ardupilot"])
@pytest.mark.parametrize("scheme", ["l1", "l1pwc", "mrac"])
def test_augmentation_cuts_the_fault_transient(motor_loss, ap, scheme):
    base, aug = motor_loss[(ap, "baseline")], motor_loss[(ap, scheme)]
    assert base.result.status[0] == "ok" and aug.result.status[0] == "ok"
    b, a = base.metrics, aug.metrics
    # the thesis's pattern (Tables 13.1-13.3): a smaller and shorter error; here at least 35 %
    # less peak tilt error and half the drift (measured: 44-66 % and 82-98 %, reproduction.md)
    assert a["max_tilt_error_deg"] < 0.65 * b["max_tilt_error_deg"]
    assert a["mean_tilt_error_deg"] < 0.5 * b["mean_tilt_error_deg"]
    assert a["horizontal_drift_m"] < 0.5 * b["horizontal_drift_m"]
    assert a["recovery_time_s"] < b["recovery_time_s"]


def test_payload_case_improves_too():
    out = {
        s: run_autopilot(AutopilotScenario(autopilot="px4", scheme=s, fault="payload")).metrics
        for s in ("baseline", "l1pwc")
    }
    assert out["l1pwc"]["max_tilt_error_deg"] < 0.65 * out["baseline"]["max_tilt_error_deg"]
    # the altitude loop is the baseline's in both: the same drop (thrust is not augmented)
    assert out["l1pwc"]["altitude_drop_m"] == pytest.approx(out["baseline"]["altitude_drop_m"],
                                                            abs=0.01)  # fmt: skip


def test_rate_loop_margins_against_a_hand_derived_loop():
    # P only, no filters, no command delay, no damping: L = P b ZOH(jw) / (jw (tau jw + 1))
    rc = PX4RateControl(p=(0.15, 0.15, 0.2), i=(0, 0, 0), d=(0, 0, 0), gyro_cutoff=0.0,
                        dgyro_cutoff=0.0, yaw_torque_cutoff=0.0, rate=1000)  # fmt: skip
    from adaptflight.controllers.baseline.position import PositionLoops

    base = PX4Multicopter(rate=rc, position=PositionLoops(ts=1e-3))
    s_k, I, tau, T = 4.2, 0.0217, 0.0125, 1e-3
    m = rate_loop_margins(base, np.array([s_k, s_k, s_k]), inertia=(I, I, 0.04),
                          damping=(0, 0, 0), tau_motor=tau, delay_samples=0)["roll"]  # fmt: skip

    def L(w):
        s = 1j * w
        return 0.15 * s_k / I * (1 - np.exp(-s * T)) / (s * T) / (s * (tau * s + 1))

    w_gc = brentq(lambda w: abs(L(w)) - 1, 1.0, 3000.0)
    pm = 180 + math.degrees(np.angle(L(w_gc)))
    assert m.w_gc == pytest.approx(w_gc, rel=1e-6)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-4)
    assert m.delay_margin == pytest.approx(math.radians(pm) / w_gc, rel=1e-5)


def test_simulated_delay_margin_matches_the_linearised_rate_loop():
    # PX4 baseline: the rate loop limits the delay margin; simulation (1 ms candidates) and the
    # linearised loop (exact delays) agree to the simulation's resolution plus 2 ticks
    case = get_case("px4-motorloss-baseline")
    lin = case_rate_loop_margins(case)["roll"].delay_margin
    sim = autopilot_delay_margin(case.scenario, max_delay=0.06)
    assert sim.stable_without_delay and not sim.at_search_limit
    assert abs(sim.margin - lin) <= 0.003, (sim.margin, lin)


def test_augmentation_costs_delay_margin():
    # Table 13.12's finding on the thesis vehicle: the adaptive loops have less delay margin
    base = autopilot_delay_margin(get_case("ardupilot-motorloss-baseline").scenario)
    l1 = autopilot_delay_margin(get_case("ardupilot-motorloss-l1").scenario)
    assert 0 < l1.margin < base.margin


def _need_cc():
    from adaptflight.codegen.native import find_cc

    if find_cc() is None and os.environ.get("ADAPTFLIGHT_REQUIRE_CC") != "1":
        pytest.skip("no C compiler (CI installs gcc and sets ADAPTFLIGHT_REQUIRE_CC=1)")


def test_exported_c_flies_the_same_closed_loop(tmp_path):
    _need_cc()
    from adaptflight.codegen import export_c
    from adaptflight.codegen.native import compiled_controller
    from adaptflight.controllers import Allocated
    from adaptflight.scenarios.autopilot import autopilot_controller

    sc = AutopilotScenario(autopilot="ardupilot", scheme="l1pwc", t_end=6.0)
    py = autopilot_controller(sc)
    res = export_c(py.controller, tmp_path, name="ap_x500_l1pwc")
    c = Allocated(controller=compiled_controller(res), allocator=py.allocator)
    a, b = run_autopilot(sc), run_autopilot(sc, controller=c)
    # the same controller: trajectories equal to round-off over 6 s with a motor fault at 4 s
    assert np.abs(a.result["y"] - b.result["y"]).max() < 1e-9
    assert np.abs(a.result["u_a"] - b.result["u_a"]).max() < 1e-9


def test_identification_recovers_a_known_rate_axis():
    # omega[k+1] = a omega[k] + b u[k-2] + noise, PRBS input: the fit's 95 % intervals hold
    rng = np.random.default_rng(4)
    rate, p, K, d = 250, -8.0, 150.0, 2
    T = 1 / rate
    a = math.exp(p * T)
    b = K * (a - 1) / p
    u = np.repeat(rng.choice([-0.1, 0.1], 400), 5)
    w = np.zeros(u.size)
    for k in range(d, u.size - 1):
        w[k + 1] = a * w[k] + b * u[k - d] + 1e-3 * rng.standard_normal()
    fit = identify_rate_axis(w, u, rate, max_delay=5, thrust=np.full(u.size, 0.5))
    assert fit.delay_ticks == d and fit.trustworthy
    assert abs(fit.gain - K) < max(fit.gain_ci, 1e-9) * 1.5
    assert abs(fit.pole - p) < fit.pole_ci * 1.5
    weak = identify_rate_axis(w, 1e-3 * u, rate, thrust=np.full(u.size, 0.5))
    assert not weak.trustworthy and "barely moves" in weak.reason


def _ulog(name):
    return need_ulog(name)


@pytest.mark.parametrize(
    "name",
    ["sample.ulg", "sample_log_small.ulg", "sample_logging_tagged_and_default_params.ulg",
     "sample_px4_events.ulg"],
)  # fmt: skip
def test_shadow_replay_on_the_shipped_logs(tmp_path, name):
    design = tmp_path / "d.toml"
    design.write_text('scheme = "l1"\nautopilot = "px4"\nvehicle = "x500"\n')
    if name in ("sample.ulg", "sample_logging_tagged_and_default_params.ulg"):
        # a bench log (never armed) and a log that stays landed: nothing to replay
        with pytest.raises(ParamFileError, match="does not fly in this log"):
            replay_log(_ulog(name), load_replay_design(design))
        return
    out = replay_log(_ulog(name), load_replay_design(design))
    rep = out["replay"]
    assert out["sampled_check"].passed  # sub-stepped until stable at the log's rate
    assert np.all(np.isfinite(rep.u_a)) and np.all(np.isfinite(rep.e))
    assert rep.u_a.shape == out["log"].rates.shape
    seg = out["segment"]  # only the longest flying segment is replayed
    assert out["log"].flying.all() and seg["duration_s"] < seg["log_duration_s"]
    # the README's warning holds: these hover/bench logs do not excite the axes enough
    for f in out["fits"]:
        assert not f.trustworthy and f.reason


def test_cli_run_tdm_replay_and_campaign(tmp_path):
    r = RUNNER.invoke(app, ["run", "ardupilot-payload-l1pwc", "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.output)
    assert doc["status"] == "ok" and doc["metrics"]["max_tilt_error_deg"] > 0
    r = RUNNER.invoke(app, ["tdm", "ardupilot-motorloss-baseline", "--json", "--max-delay", "0.08"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.output)
    assert doc["rate_loop_margins"]["roll"]["phase_margin_deg"] > 30
    log = _ulog("sample_px4_events.ulg")
    design = tmp_path / "d.toml"
    design.write_text('scheme = "mrac"\nvehicle = "x500"\n')
    r = RUNNER.invoke(app, ["replay", str(log), "--design", str(design), "--json"])
    assert r.exit_code == 0, r.output
    assert len(json.loads(r.output)["identification"]) == 3
    bad = tmp_path / "bad.toml"
    bad.write_text('scheme = "pid"\n')
    r = RUNNER.invoke(app, ["replay", str(log), "--design", str(bad)])
    assert r.exit_code == 2 and "scheme must be" in r.output
    camp = tmp_path / "mc.toml"
    camp.write_text(
        'name = "mc"\ncase = "ardupilot-motorloss-l1"\nkind = "monte_carlo"\n'
        'runs = 3\nshard_size = 3\nseed = 1\n[set]\n"scenario.t_end" = 5.0\n'
    )
    r = RUNNER.invoke(app, ["campaign", str(camp), "--out", str(tmp_path / "out")])
    assert r.exit_code == 0, r.output
    from adaptflight.campaigns import load_results

    tab = load_results(tmp_path / "out")
    assert tab.num_rows == 3 and set(tab.column("status").to_pylist()) == {"ok"}
    assert len(set(tab.column("vehicle_mass").to_pylist())) == 3  # three sampled vehicles


def test_cli_exports_an_autopilot_augmentation(tmp_path):
    _need_cc()
    r = RUNNER.invoke(app, ["export", "px4-motorloss-l1", "--out", str(tmp_path), "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.output)
    assert doc["rate_hz"] == 1000 and doc["sampled_law_check"]["passed"]
    assert any(f.endswith("px4_motorloss_l1.c") for f in doc["files"])
    r = RUNNER.invoke(app, ["export", "px4-motorloss-baseline", "--out", str(tmp_path / "b")])
    assert r.exit_code == 2 and "baseline alone" in r.output


def test_cli_points_a_case_at_the_users_files(tmp_path):
    # the user's own parameter file (a copy with a different rate P) and vehicle file, by --set
    from adaptflight.scenarios.autopilot import params_file

    par = tmp_path / "mine.param"
    par.write_text(
        params_file("ardupilot").read_text().replace("ATC_RAT_RLL_P,0.135", "ATC_RAT_RLL_P,0.2")
    )
    r = RUNNER.invoke(app, ["run", "ardupilot-motorloss-baseline", "--set",
                            f"scenario.params_file={par}", "--set", "scenario.vehicle=x500",
                            "--set", "scenario.t_end=5.0", "--json"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["status"] == "ok"
    bad = tmp_path / "bad.param"
    # outside the range the firmware flies (a gain beyond @Range alone is flown, with a warning)
    bad.write_text(par.read_text().replace("ATC_RAT_RLL_P,0.2", "ATC_RAT_RLL_P,-1"))
    r = RUNNER.invoke(app, ["run", "ardupilot-motorloss-baseline", "--set",
                            f"scenario.params_file={bad}"])  # fmt: skip
    assert r.exit_code == 2 and "ATC_RAT_RLL_P must be in" in r.output and str(bad) in r.output


def test_an_edited_parameter_file_is_read_again(tmp_path):
    # the scenarios share one parse of each parameter file (a memo keyed on the file's mtime and
    # size): an edit must give the new gain, a broken edit the file's own error
    from adaptflight.errors import ParameterError
    from adaptflight.scenarios.autopilot import params_file

    par = tmp_path / "mine.params"
    text = params_file("px4").read_text()
    assert "MC_ROLLRATE_P\t0.15\t" in text
    par.write_text(text)
    first = AutopilotScenario(autopilot="px4", params_file=str(par))
    assert first.baseline_parts[0].rate.p[0] == 0.15  # MC_ROLLRATE_P of the shipped file
    assert AutopilotScenario(autopilot="px4", params_file=str(par)).baseline_parts is \
        first.baseline_parts  # fmt: skip
    par.write_text(text.replace("MC_ROLLRATE_P\t0.15\t", "MC_ROLLRATE_P\t0.175\t"))
    st = par.stat()
    os.utime(par, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # a coarse clock still sees it
    assert AutopilotScenario(autopilot="px4", params_file=str(par)).baseline_parts[0].rate.p[0] \
        == 0.175  # fmt: skip
    par.write_text(text.replace("MC_ROLLRATE_P\t0.15\t", "MC_ROLLRATE_P\tx\t"))
    with pytest.raises(ParameterError, match="MC_ROLLRATE_P must be a number"):
        AutopilotScenario(autopilot="px4", params_file=str(par))
