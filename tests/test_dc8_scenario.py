"""The DC-8 runner and its CLI (thesis Sec. 9.5, 10.6; reference values: spec part 3 [R])."""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from adaptflight.cli import app
from adaptflight.errors import ParameterError
from adaptflight.scenarios import DC8Scenario, run_dc8


def test_runner_l1_k300_first_pulse():
    # spec [R] K = 300, mode KD: max |alpha - alpha_n| 0.427 deg on [0, 10) (15 %: LSODA vs
    # 5 kHz ZOH); the same number as tests/test_augment.py, through the library runner
    out = run_dc8(DC8Scenario(design="l1", K=300.0, t_end=10.0))
    assert out.result.ok.all()
    assert out.window_max(0.0, 10.0) == pytest.approx(0.427, rel=0.15)
    est = out.final_estimates()
    assert set(est) == {"omega", "lambda", "theta", "sigma"}
    assert 0.5 <= est["omega"][0] <= 1.0 and np.all(est["theta"] >= -50.0)


def test_runner_reports_a_diverged_baseline_without_raising():
    # Sec. 9.5: the baseline alone on the uncertain plant has two unstable poles
    out = run_dc8(DC8Scenario(design="baseline", t_end=2.0))
    assert out.result.status[0] == "diverged"
    assert math.isnan(out.window_max(0.0, 2.0))  # a failed run has no metric (issue 14)


def test_cli_dc8_json_and_table():
    runner = CliRunner()
    res = runner.invoke(app, ["dc8", "--design", "baseline", "--t-end", "2", "--json"])
    assert res.exit_code == 1, res.output  # the baseline alone diverges: a failed run exits 1
    doc = json.loads(res.output)
    assert doc["status"] == "diverged" and doc["max_abs_alpha_error_deg"][0]["value"] is None
    assert 0.0 < doc["failed_at"] < 2.0
    res = runner.invoke(app, ["dc8", "--design", "mrac", "--t-end", "1"])
    assert res.exit_code == 0, res.output
    assert "status: ok" in res.output and "theta_hat(t_end)" in res.output


def test_cli_dc8_bad_input_names_the_parameter():
    res = CliRunner().invoke(app, ["dc8", "--design", "pid"])
    assert res.exit_code == 2
    assert "design must be one of 'baseline', 'l1', 'mrac'; got 'pid'" in res.output
    with pytest.raises(ParameterError, match="reference must be one of 'pulse', 'sines'"):
        DC8Scenario(reference="step")
    with pytest.raises(ParameterError, match="t_end"):
        DC8Scenario(t_end=-1.0)


def test_registered_dc8_scenarios():
    # the DC-8 examples by name (Sec. 9.5, 10.6); the CLI runs one and rejects a pitch one
    from adaptflight.scenarios import get_scenario

    assert (
        get_scenario("DC8-L1-K55").K == 55.0 and get_scenario("DC8-MRAC-sines").reference == "sines"
    )
    res = CliRunner().invoke(app, ["dc8", "--scenario", "DC8-baseline", "--json"])
    assert res.exit_code == 1, res.output  # diverges (Sec. 9.5): exit 1
    assert json.loads(res.output)["status"] == "diverged"
    res = CliRunner().invoke(app, ["dc8", "--scenario", "S1"])
    assert res.exit_code == 2 and "--scenario must be a DC-8 scenario" in res.output
