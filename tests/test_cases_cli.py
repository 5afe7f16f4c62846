"""Named cases, `adaptflight list` / `run`, overrides and TOML case files (issue 7)."""

import json

import pytest
from typer.testing import CliRunner

from adaptflight.cli import app
from adaptflight.scenarios.cases import (
    CASES,
    ConfigError,
    get_case,
    load_case_file,
    parse_set,
    with_overrides,
)

RUNNER = CliRunner()

ISSUE_IDS = [
    "pitch-load-baseline",
    "pitch-load-mrac",
    "pitch-load-l1",
    "pitch-load-l1pwc",
    "pitch-loss-baseline",
    "pitch-loss-mrac",
    "pitch-loss-l1",
    "pitch-loss-l1pwc",
    "pitch-step-nominal",
    "pitch-step-worst",
    "aircraft-mrac-pulse",
    "aircraft-mrac-sines",
    "aircraft-l1-k55",
    "aircraft-l1-k300",
    "aircraft-l1-k1000",
    "quad-thrustloss-l1",
    "rig-steady-l1",
    "rig-pulse-l1",
]


def test_list_has_every_issue_id_with_a_description():
    res = RUNNER.invoke(app, ["list", "--json"])
    assert res.exit_code == 0, res.output
    rows = {r["id"]: r["description"] for r in json.loads(res.output)}
    for cid in ISSUE_IDS:
        assert cid in rows and len(rows[cid]) > 10
    assert set(rows) == set(CASES)


def test_run_pitch_load_l1_json():
    # issue 7: the output parses and carries metrics with units in the keys, the thesis values
    # beside them (Table 13.4), config and versions
    res = RUNNER.invoke(app, ["run", "pitch-load-l1", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert set(doc) >= {"scenario", "status", "metrics", "config", "versions", "thesis"}
    assert doc["scenario"] == "pitch-load-l1" and doc["status"] == "ok"
    m = doc["metrics"]
    for k in ("reaction_time_s", "max_error_deg", "mean_error_deg"):
        assert isinstance(m[k], float)
    assert doc["thesis"]["max_error_deg"] == 0.93
    assert doc["config"]["design"]["scheme"] == "l1" and doc["versions"]["adaptflight"]


def test_run_with_set_and_out(tmp_path):
    res = RUNNER.invoke(
        app,
        ["run", "pitch-loss-mrac", "--set", "scenario.t_end=12", "--set", "design.L=-20",
         "--out", str(tmp_path)],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "result.json").read_text())
    assert doc["config"]["scenario"]["t_end"] == 12.0 and doc["config"]["design"]["L"] == -20.0
    assert (tmp_path / "pitch-loss-mrac.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "setting, message",
    [
        ("scenario.colour=1", "scenario.colour: unknown field"),  # unknown key
        ("scenario.t_end=abc", "scenario.t_end: value 'abc' is invalid"),  # wrong type
        ("scenario.vehicle=moon", "vehicle case must be 'nominal', 'worst'"),  # out of range
        ("scenario.t_dist=7.005", "t_dist must be a multiple of the 0.01 s period"),  # ticks
        ("design.L=5", "A + L must be Hurwitz"),  # unstable observer
        ("design.K=-9", "K must be"),  # unstable filter
        (
            "design.lambda_bounds=[2.0, 0.1]",
            "lambda_bounds must be an interval with lower < upper",
        ),  # empty set
        ("solver.dt=1", "unknown setting"),
    ],
)
def test_bad_settings_name_field_value_and_rule(setting, message, tmp_path):
    case = "pitch-load-l1"
    res = RUNNER.invoke(app, ["run", case, "--set", setting, "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert message in res.output
    assert not (tmp_path / "o").exists()  # nothing ran, nothing written


@pytest.mark.parametrize(
    "case, setting, message",
    [
        ("aircraft-l1-k300", "scenario.rate=0", "rate must be an integer >= 1"),
        ("aircraft-l1-k300", "scenario.t_end=20.00001", "t_end must be a multiple of the period"),
        ("quad-thrustloss-l1", "scenario.t_loss=7.0005", "t_loss must be a multiple of the 0.01"),
        (
            "rig-steady-l1",
            "scenario.experiment=hover",
            "experiment must be one of 'steady', 'pulse'",
        ),
    ],
)
def test_bad_settings_of_other_vehicles(case, setting, message):
    # rates that do not fit the horizon, events off the tick grid, values out of range
    res = RUNNER.invoke(app, ["run", case, "--set", setting])
    assert res.exit_code == 2 and message in res.output


def test_case_file(tmp_path):
    p = tmp_path / "case.toml"
    p.write_text('case = "pitch-load-mrac"\n[scenario]\nt_end = 15.0\n[design]\nL = -20.0\n')
    case = load_case_file(p)
    assert case.scenario.t_end == 15.0 and case.design.L == -20.0
    res = RUNNER.invoke(app, ["run", str(p), "--json"])
    assert res.exit_code == 0 and json.loads(res.output)["config"]["design"]["L"] == -20.0


@pytest.mark.parametrize(
    "text, message",
    [
        ('case = "pitch-load-mrac"\nsolver = 1\n', "solver is not a known field"),
        ('case = "pitch-load-mrac"\n[scenario]\nt_end = "long"\n', "scenario.t_end: value 'long'"),
        ('case = "pitch-load-mrac"\n[design]\nfoo = 1\n', "design.foo: unknown field"),
        ('case = "nope"\n', "scenario must be a registered id"),
        ("[scenario]\nt_end = 1.0\n", "case is required"),
        ("case = \n", "not valid TOML"),
    ],
)
def test_bad_case_files(tmp_path, text, message):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_case_file(p)
    assert str(p) in str(exc.value) and message in str(exc.value)


def test_overrides_validate_before_running():
    case = with_overrides(get_case("pitch-load-mrac"), parse_set(["design.gammas=[1, 1, 1, 2]"]))
    assert case.design.gammas == (1, 1, 1, 2)
    with pytest.raises(ConfigError, match="gammas must be 4 gains"):
        with_overrides(get_case("pitch-load-mrac"), parse_set(["design.gammas=[1.0]"]))


def test_tdm_command():
    # Table 13.12 procedure through the CLI: the nominal cascade 0.075 / 0.045 s at 5 ms
    # (docs/reproduction.md; thesis 0.07 / 0.03 at 10 ms, abs 0.01)
    res = RUNNER.invoke(app, ["tdm", "pitch-load-baseline", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["margins_s"]["nominal"] == pytest.approx(0.07, abs=0.01)
    assert doc["margins_s"]["worst"] == pytest.approx(0.03, abs=0.015)
    assert len(doc["delays_s"]["nominal"]) == 21
    bad = RUNNER.invoke(app, ["tdm", "aircraft-l1-k300"])
    assert bad.exit_code == 2 and "a pitch case" in bad.output
    bad = RUNNER.invoke(app, ["tdm", "pitch-load-l1", "--resolution", "0.003"])
    assert bad.exit_code == 2 and "resolution: value 0.003 is invalid" in bad.output


def test_design_l1_filter_command():
    # Fig. 13.6 (thesis ~61, spec [R] 63.4) and Thm 10.4.2 (Fig. 10.1: 223 with the flipped sign)
    res = RUNNER.invoke(app, ["design", "l1-filter", "pitch-load-l1", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["K_GdG1_unstable"] == pytest.approx(61.0, abs=4.0)
    assert doc["norm_GdG1_at_K"] == pytest.approx(2.0, rel=0.05)
    res = RUNNER.invoke(app, ["design", "l1-filter", "aircraft-l1-k300", "--json"])
    doc = json.loads(res.output)
    assert doc["K_min_Lambda_0.5_flipped_sign"] == pytest.approx(223.0, abs=0.5)
    bad = RUNNER.invoke(app, ["design", "l1-filter", "pitch-load-mrac"])
    assert bad.exit_code == 2 and "an L1 case" in bad.output
