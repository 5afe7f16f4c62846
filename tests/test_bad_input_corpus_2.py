"""The second pass of the bad-input corpus (issue 33): the commands and components that came after
the first (``safety``, ``export``, ``replay``, ``boundary``, the autopilot scenario's faults and
runtime assurance, ``Assurance``, ``SensorFault``, ``InputGuard``, the bounded states).

The rules are the first corpus's (tests/test_bad_input_corpus.py): the CLI refuses with exit
code 2, one message naming the field (or option), no traceback and nothing run; the API raises
the documented ``ParameterError`` / ``DimensionError`` naming the parameter. Each value breaks
exactly one rule of the field's docstring.
"""

from __future__ import annotations

import math

import pytest
from test_bad_input_corpus import (
    CAMPAIGN_FILES,
    CASE_FILES,
    CLI_CASES,
    _assert_api_refused,
    _assert_refused,
)
from test_bad_input_corpus import _api_cases as _first_api_cases
from typer.testing import CliRunner

from adaptflight.cli import app

RUNNER = CliRunner()
nan, inf = math.nan, math.inf

# (field, bad values) of the autopilot scenario, through `run CASE --set scenario.F=V`
AUTOPILOT_SCENARIO = {
    "sensor_fault": ['"gyro_melted"', "1", "true"],
    "sensor_fault_axis": ['"w"', "0"],
    "sensor_fault_value": ["nan", "inf", "1e9", '"big"'],
    "design_b_factor": ["0.0", "-1.0", "nan", "inf", "1e9", '"x"'],
    "extra_delay": ["-1", "1.5", "1000000", '"one"'],
    "assurance": ['"yes"', "1", "2"],
    "estimate_bounds": ['"on"', "1"],
    "loss": ["1.5", "-0.1", "nan", '"half"'],
    "t_fault": ["-1.0", "nan", "100.0"],
    "t_end": ["0.0", "-1.0", "nan", "1e9"],
    "wind": ['"hurricane"', "3"],
    "wind_speed": ["-1.0", "nan", "1e3"],
    "gust_amplitude": ["-1.0", "nan", "1e3"],
    "gust_duration": ["0.0", "-2.0", "nan", "1e3"],
    "payload_mass": ["nan", "-1.0", '"heavy"'],
    "failure_detection": ["-1.0", "nan", "0.1"],
    "autopilot": ['"betaflight"', "4"],
    "scheme": ['"pid"', "0"],
    "colour": ["1"],
}


def _cli_cases() -> list:
    out = []
    for field, values in AUTOPILOT_SCENARIO.items():
        for v in values:
            out.append(("ap-set", ["run", "ardupilot-motorloss-l1", "--set",
                                   f"scenario.{field}={v}"], field))  # fmt: skip
    # failure_detection is PX4 motor_stop only (valid number, wrong context)
    out.append(("ap-set", ["run", "px4-motorloss-l1", "--set", "scenario.failure_detection=0.1"],
                "failure_detection"))  # fmt: skip
    # the safety table
    for args, field in [
        (["--autopilot", "betaflight"], "autopilot"),
        (["--autopilot", "px4", "--families", "meteor"], "families"),
        (["--autopilot", "px4", "--families", ""], "families"),
        (["--autopilot", "px4", "--schemes", "pid"], "schemes"),
        (["--autopilot", "px4", "--schemes", "baseline"], "schemes"),
        (["--autopilot", "px4", "--runs", "0"], "runs"),
        (["--autopilot", "px4", "--runs", "-5"], "runs"),
        (["--autopilot", "px4", "--runs", "many"], "--runs"),
        (["--autopilot", "px4", "--runs", "100000000"], "runs"),
        (["--autopilot", "px4", "--seed", "-1"], "seed"),
        (["--autopilot", "px4", "--json", "/nonexistent/dir/s.json"], "json"),
        (["--autopilot", "px4", "--seed", "x"], "--seed"),
    ]:
        out.append(("safety", ["safety", *args], field))
    # the export
    for args, field in [
        (["export", "pitch-loss-l1pwc", "--out", "OUT", "--real", "half"], "real"),
        (["export", "pitch-loss-l1pwc", "--out", "OUT", "--name", "_"], "name"),
        (["export", "pitch-loss-l1pwc", "--out", "OUT", "--name", "while"], "name"),
        (["export", "pitch-loss-l1pwc", "--out", "OUT", "--name", "Bad-Name"], "name"),
        (["export", "pitch-loss-l1pwc", "--out", "OUT", "--envelope-factor", "0.5"], "envelope"),
        (["export", "pitch-loss-l1pwc", "--out", "OUT", "--envelope-factor", "nan"], "envelope"),
        (["export", "pitch-loss-baseline", "--out", "OUT"], "augmentation"),
        (["export", "ardupilot-stuckgyro-baseline", "--out", "OUT"], "augmentation"),
        (["export", "nosuch-case", "--out", "OUT"], "scenario"),
        (["export", "pitch-loss-l1pwc", "--out", "OUT", "--set", "design.K=-1"], "K"),
    ]:
        out.append(("export", args, field))
    # the failure boundary
    bnd = ["boundary", "quad-thrustloss-l1", "--limit", "2.0"]
    for args, field in [
        ([*bnd, "--family", "meteor"], "family"),
        ([*bnd, "--family", "loss", "--steps", "1000000"], "steps"),
        ([*bnd, "--family", "loss", "--steps", "-1"], "steps"),
        ([*bnd, "--family", "loss", "--mc", "-1"], "mc"),
        ([*bnd, "--family", "loss", "--lo", "0.9", "--hi", "0.1"], "hi"),
        ([*bnd, "--family", "loss", "--schemes", "pid"], "schemes"),
        ([*bnd, "--family", "loss", "--metric", "happiness"], "metric"),
        (["boundary", "nosuch", "--family", "loss", "--limit", "2.0"], "scenario"),
    ]:
        out.append(("boundary", args, field))
    return out


CLI2 = _cli_cases()


@pytest.mark.parametrize(("cls", "args", "needle"), CLI2, ids=lambda x: str(x)[:70])
def test_cli_refuses(cls, args, needle, tmp_path):
    args = [str(tmp_path / "out") if a == "OUT" else a for a in args]
    res = RUNNER.invoke(app, args)
    _assert_refused(res, needle)
    assert not (tmp_path / "out").exists()  # nothing written


def _replay_cases(tmp_path):
    good = tmp_path / "d.toml"
    good.write_text('scheme = "l1"\nvehicle = "x500"\n')
    log = tmp_path / "not_a_log.ulg"
    log.write_bytes(b"\x00" * 64)
    text = tmp_path / "text.ulg"
    text.write_text("hello")
    return [
        (["replay", str(log), "--design", str(good)], "not_a_log.ulg"),
        (["replay", str(text), "--design", str(good)], "text.ulg"),
        (["replay", str(tmp_path / "missing.ulg"), "--design", str(good)], "missing.ulg"),
        (["replay", str(log), "--design", str(tmp_path / "nodesign.toml")], "nodesign.toml"),
        (["replay", str(log), "--design", str(good), "--rate", "0"], "rate"),
        (["replay", str(log), "--design", str(good), "--rate", "-5"], "rate"),
        (["replay", str(log), "--design", str(good), "--rate", "1000000"], "rate"),
        (["replay", str(log), "--design", str(good), "--rate", "fast"], "--rate"),
        (["replay", str(log), "--design", str(good), "--plot", "x.xyz"], "--plot"),
    ]


def test_replay_refusals(tmp_path):
    cases = _replay_cases(tmp_path)
    for args, needle in cases:
        _assert_refused(RUNNER.invoke(app, args), needle)
    for body, needle in [
        ('scheme = "pid"\n', "scheme"),
        ('scheme = "l1"\nvehicle = "zeppelin"\n', "vehicle"),
        ('scheme = "l1"\nautopilot = "betaflight"\n', "autopilot"),
        ('scheme = "l1"\n[design]\nK = -1\n', "K"),
        ('scheme = "l1"\n[design]\nnonsense = 1\n', "nonsense"),
        ("scheme = \n", "d.toml"),
    ]:
        d = tmp_path / "d.toml"
        d.write_text(body)
        _assert_refused(RUNNER.invoke(app, ["replay", str(tmp_path / "text.ulg"), "--design",
                                            str(d)]), needle)  # fmt: skip
    assert len(cases) + 6 == 15


# -- the Python API: the newer components ------------------------------------------------------


def _api_cases():
    from adaptflight.controllers import Assurance, AugmentedL1, AugmentedMRAC, InputGuard
    from adaptflight.controllers.sensor_faults import FaultedSensors, SensorFault
    from adaptflight.laws import AdaptiveLaw, IntervalProjection
    from adaptflight.scenarios.autopilot import AutopilotScenario

    def asr(**kw):
        return Assurance(**{"ts": 0.01, **kw})

    def fault(**kw):
        return SensorFault(**{"kind": "stuck", "time": 1.0, "channels": (9,), **kw})

    def l1(**kw):
        return AugmentedL1(A=[[-1.0]], B=[[1.0]], K=10.0, gammas=(1.0, 1.0, 1.0, 1.0),
                           omega_bounds=(0.5, 2.0), lambda_bounds=(-0.5, 0.5),
                           theta_bounds=(-1.0, 1.0), ts=0.01, **kw)  # fmt: skip

    def mrac(**kw):
        law = AdaptiveLaw(gamma=1.0, projection=IntervalProjection(low=-1.0, high=1.0))
        return AugmentedMRAC(A=[[-1.0]], B=[[1.0]], theta_law=law, lambda_law=law, ts=0.01, **kw)

    def ap(**kw):
        return AutopilotScenario(**{"autopilot": "px4", **kw})

    cases = [
        ("Assurance", lambda: asr(ts=0.0), "ts"),
        ("Assurance", lambda: asr(ts=nan), "ts"),
        ("Assurance", lambda: asr(error_max=-1.0), "error_max"),
        ("Assurance", lambda: asr(error_max=nan), "error_max"),
        ("Assurance", lambda: asr(error_max="big"), "error_max"),
        ("Assurance", lambda: asr(ua_max=0.0), "ua_max"),
        ("Assurance", lambda: asr(ua_max=[1.0, -1.0]), "ua_max"),
        ("Assurance", lambda: asr(estimate_rate_max=0.0), "estimate_rate_max"),
        ("Assurance", lambda: asr(estimate_rate_max="fast"), "estimate_rate_max"),
        ("Assurance", lambda: asr(saturation_level=-2.0), "saturation_level"),
        ("Assurance", lambda: asr(saturation_max=0.0), "saturation_max"),
        ("Assurance", lambda: asr(saturation_max=1.5), "saturation_max"),
        ("Assurance", lambda: asr(saturation_window=0.001), "saturation_window"),
        ("Assurance", lambda: asr(stale_time=0.0), "stale_time"),
        ("Assurance", lambda: asr(stale_time=-1.0), "stale_time"),
        ("Assurance", lambda: asr(trip_time=-0.1), "trip_time"),
        ("Assurance", lambda: asr(trip_time=nan), "trip_time"),
        ("Assurance", lambda: asr(reengage_time=-1.0), "reengage_time"),
        ("Assurance", lambda: asr(reengage_time=1e9), "reengage_time"),
        ("Assurance", lambda: asr(ramp_time=0.001), "ramp_time"),
        ("Assurance", lambda: asr(ramp_time=inf), "ramp_time"),
        ("Assurance", lambda: asr(clear_ratio=0.0), "clear_ratio"),
        ("Assurance", lambda: asr(clear_ratio=1.5), "clear_ratio"),
        ("Assurance", lambda: asr(while_off="sleep"), "while_off"),
        ("Assurance", lambda: asr(max_trips=0), "max_trips"),
        ("Assurance", lambda: asr(max_trips=1.5), "max_trips"),
        ("Assurance", lambda: asr(origin=3), "origin"),
        (
            "Assurance.calibrated",
            lambda: Assurance.calibrated(0.01, {"e": [1.0], "u_a": [1.0]}, margin=0.5),
            "margin",
        ),
        ("SensorFault", lambda: fault(kind="melted"), "kind"),
        ("SensorFault", lambda: fault(time=-1.0), "time"),
        ("SensorFault", lambda: fault(time=nan), "time"),
        ("SensorFault", lambda: fault(channels=()), "channels"),
        ("SensorFault", lambda: fault(channels=(-1,)), "channels"),
        ("SensorFault", lambda: fault(channels=[9]), "channels"),
        ("SensorFault", lambda: fault(value=nan), "value"),
        ("SensorFault", lambda: fault(value=[[1.0]]), "value"),
        ("SensorFault", lambda: fault(kind="dropout", value=2.0), "value"),
        ("SensorFault", lambda: fault(duration=0.0), "duration"),
        ("SensorFault", lambda: fault(period=0.0), "period"),
        ("SensorFault", lambda: fault(period=inf), "period"),
        ("FaultedSensors", lambda: FaultedSensors(controller=object()), "controller"),
        ("FaultedSensors", lambda: FaultedSensors(controller=l1(), faults=[fault()]), "faults"),
        ("InputGuard", lambda: InputGuard(u_b_max=-1.0), "u_b_max"),
        ("InputGuard", lambda: InputGuard(x_max=nan), "x_max"),
        ("InputGuard", lambda: InputGuard(reset_after=0), "reset_after"),
        ("AugmentedL1", lambda: l1(error_bound=-0.1), "error_bound"),
        ("AugmentedL1", lambda: l1(error_bound=[0.1, 0.2]), "error_bound"),
        ("AugmentedL1", lambda: l1(u_a_bound=nan), "u_a_bound"),
        ("AugmentedL1", lambda: l1(u_a_bound=0.0), "u_a_bound"),
        ("AugmentedMRAC", lambda: mrac(error_bound=inf), "error_bound"),
        ("AugmentedMRAC", lambda: mrac(error_bound="tight"), "error_bound"),
        ("AutopilotScenario", lambda: ap(sensor_fault="melted"), "sensor_fault"),
        ("AutopilotScenario", lambda: ap(sensor_fault_axis="w"), "sensor_fault_axis"),
        ("AutopilotScenario", lambda: ap(sensor_fault_value=nan), "sensor_fault_value"),
        ("AutopilotScenario", lambda: ap(design_b_factor=0.0), "design_b_factor"),
        ("AutopilotScenario", lambda: ap(extra_delay=-1), "extra_delay"),
        ("AutopilotScenario", lambda: ap(assurance="yes"), "assurance"),
        ("AutopilotScenario", lambda: ap(autopilot="betaflight"), "autopilot"),
        ("AutopilotScenario", lambda: ap(estimate_bounds=True, scheme="l1"), "estimate_bounds"),
    ]
    return cases


API2 = _api_cases()


@pytest.mark.parametrize(("cls", "build", "needle"), API2, ids=lambda x: str(x)[:40])
def test_api_refuses(cls, build, needle):
    _assert_api_refused(build, needle)


def test_corpus_size():
    # the aim: at least 450 bad inputs in all, across both passes (the first corpus's
    # CLI, TOML (case files through run and tdm), unreadable files (6 kinds x 4 commands),
    # output paths (12), campaign options (6) and API cases; this file's CLI, replay and API)
    first = (len(CLI_CASES) + 2 * len(CASE_FILES) + len(CAMPAIGN_FILES) + 6 * 4 + 12 + 6
             + len(_first_api_cases()))  # fmt: skip
    second = len(CLI2) + 15 + len(API2) + len(VEHICLE_EDITS) + len(TUNE_FILES) + 7
    print({"first pass": first, "second pass": second, "total": first + second})
    assert first + second >= 450, (first, second)


def test_the_replay_work_bound_is_checked_before_it_runs(tmp_path, monkeypatch):
    # the bound on samples x law sub-steps (REPLAY_MAX_STEPS), lowered so the shared 31 s PX4
    # log at 1 kHz exceeds it: refused naming the work and the remedy, before the replay runs
    from logdata import need_ulog

    import adaptflight.analysis.replay as replay
    import adaptflight.scenarios.autopilot as ap
    from adaptflight.errors import ConfigError

    log = need_ulog("sample_px4_events.ulg")
    design = tmp_path / "d.toml"
    design.write_text('scheme = "l1"\nvehicle = "x500"\n')
    monkeypatch.setattr(ap, "REPLAY_MAX_STEPS", 1000)

    def never(*a, **k):
        raise AssertionError("the replay ran")

    monkeypatch.setattr(replay, "shadow_replay", never)
    with pytest.raises(ConfigError, match=r"law steps, more than 1e\+03 .*pass a lower --rate"):
        ap.replay_log(log, ap.load_replay_design(design), 1000)


def _sweep_file(tmp_path, k_values, l_values, t_values):
    def arr(vs):
        return "[" + ", ".join(str(v) for v in vs) + "]"

    f = tmp_path / "sweep.toml"
    f.write_text(f'name = "s"\ncase = "pitch-loss-l1"\nkind = "sweep"\n[sweep]\n'
                 f'"design.K" = {arr(k_values)}\n"design.L" = {arr(l_values)}\n'
                 f'"scenario.t_end" = {arr(t_values)}\n')  # fmt: skip
    return f


def test_sweep_validation_is_proportional_to_the_distinct_settings(tmp_path, monkeypatch):
    # 20 x 20 x 20 = 8000 points: the scenario's 20 settings and the design's 400 combinations
    # are each validated once (was: all 8000 points built, 25 s); a bad value anywhere in the
    # grid is still refused, naming it
    import adaptflight.campaigns.config as config
    from adaptflight.campaigns import load_campaign
    from adaptflight.errors import ConfigError

    calls = []
    real = config.with_overrides
    monkeypatch.setattr(config, "with_overrides", lambda *a, **k: calls.append(1) or real(*a, **k))
    ks, ls, ts = (
        [20 + i for i in range(20)],
        [-10 - i for i in range(20)],
        [10 + i for i in range(20)],
    )
    cfg = load_campaign(_sweep_file(tmp_path, ks, ls, ts))
    assert cfg.n_runs == 8000 and len(cfg.points(7990)) == 10
    assert len(calls) <= 1 + 20 + 400  # the base case, the scenario's, the design's
    with pytest.raises(ConfigError, match=r"t_end"):
        load_campaign(_sweep_file(tmp_path, ks, ls, [*ts[:-1], -1.0]))
    with pytest.raises(ConfigError, match=r"\bK\b"):
        load_campaign(_sweep_file(tmp_path, [*ks[:-1], -5.0], ls, ts))


# -- one schema per file kind: the vehicle file (adaptflight.io.vehicle.VehicleFile) ------------


def _toml(data: dict) -> str:
    """A TOML text of a vehicle table (scalars, strings, lists; JSON's literals are TOML's)."""
    import json

    top = [f"{k} = {json.dumps(v)}" for k, v in data.items() if not isinstance(v, dict)]
    secs = [f"[{k}]\n" + "\n".join(f"{a} = {json.dumps(b)}" for a, b in v.items())
            for k, v in data.items() if isinstance(v, dict)]  # fmt: skip
    return "\n".join(top) + "\n\n" + "\n\n".join(secs) + "\n"


VEHICLE_EDITS = [
    # (dotted path, bad value, the message's words)
    ("body", "heavy", "[body] must be a table; got 'heavy'"),
    ("rotors", 3, "[rotors] must be a table; got 3"),
    ("aero", [1, 2], "[aero] must be a table; got [1, 2]"),
    ("body.mass", True, "body.mass must be a number; got True"),
    ("body.mass", -2.0, "body.mass must be a number > 0; got -2.0"),
    ("body.mass", 5000.0, "body.mass must be a number <= 1000; got 5000.0"),
    ("body.inertia", [0.02, 0.02], "body.inertia must be a list of 3 values"),
    ("body.inertia", "diag", "body.inertia must be a list; got 'diag'"),
    ("body.damping", [0.0, 0.1, 0.0], "body.damping[1] must be a number <= 0; got 0.1"),
    ("body.colour", "red", "[body] colour is not a known field (known: mass, inertia, damping)"),
    ("rotors.frame", "tricopter", "rotors.frame must be one of"),
    ("rotors.k_thrust", "big", "rotors.k_thrust must be a number; got 'big'"),
    ("rotors.tau_motor", 0.0, "rotors.tau_motor must be a number > 0; got 0.0"),
    ("rotors.thrust_curve", 1.5, "rotors.thrust_curve must be a number <= 1; got 1.5"),
    ("uncertainty.mass", 2.0, "uncertainty.mass must be a number <= 0.9; got 2.0"),
    ("uncertainty.speed", 0.1, "[uncertainty] speed is not a known field"),
    ("sources.mass", [1], "sources.mass"),
    ("name", 5, "name must be a string; got 5"),
    ("wheels", 4, "wheels is not a known field"),
]


@pytest.mark.parametrize(("path", "value", "needle"), VEHICLE_EDITS, ids=lambda x: str(x)[:30])
def test_the_vehicle_schema_gives_one_refusal_by_api_file_and_cli(tmp_path, path, value, needle):
    # the same mistake gives the same message from a dict (API), from the file, and through the
    # CLI (`--set scenario.vehicle=FILE`, exit 2, no traceback)
    import tomllib
    from importlib import resources

    from adaptflight.io.vehicle import VehicleFileError, load_vehicle, vehicle_from_dict

    data = tomllib.loads(
        resources.files("adaptflight").joinpath("data/vehicles/x500.toml").read_text()
    )
    head, _, key = path.partition(".")
    if key:
        data.setdefault(head, {})[key] = value
    else:
        data[head] = value
    with pytest.raises(VehicleFileError) as exc:
        vehicle_from_dict(data)
    assert needle in str(exc.value)
    f = tmp_path / "v.toml"
    f.write_text(_toml(data))
    with pytest.raises(VehicleFileError) as exc:
        load_vehicle(f)
    assert needle in str(exc.value) and str(f) in str(exc.value)
    res = RUNNER.invoke(app, ["run", "ardupilot-motorloss-l1", "--set", f"scenario.vehicle={f}"])
    _assert_refused(res, needle)


# -- the tuning file's schema (scenarios.pitch_tuning) --------------------------------------------

_TUNE_OK = 'case = "pitch-loss-mrac"\n[space]\ng1 = {low = 0.1, high = 10, log = true}\n'
TUNE_FILES = [
    ('case = "pitch-loss-mrac"\ncolour = 1\n[space]\ng1 = {low = 0.1, high = 10}\n', "colour"),
    ("[space]\ng1 = {low = 0.1, high = 10}\n", "case is required"),
    ("case = 5\n[space]\ng1 = {low = 0.1, high = 10}\n", "case must be a string"),
    ('case = "pitch-loss-mrac"\n', "space is required"),
    ('case = "pitch-loss-mrac"\nspace = 5\n', "[space] must be a table"),
    ('case = "pitch-loss-mrac"\n[space]\n', "space must have at least 1 entries"),
    ('case = "pitch-loss-mrac"\n[space]\ng1 = 5\n', "[space.g1] must be a table"),
    ('case = "pitch-loss-mrac"\n[space]\ng1 = {high = 10}\n', "space.g1.low is required"),
    ('case = "pitch-loss-mrac"\n[space]\ng1 = {low = "a", high = 10}\n', "space.g1.low must be"),
    ('case = "pitch-loss-mrac"\n[space]\ng1 = {low = 0.1, high = 10, step = 1}\n', "step"),
    (
        'case = "pitch-loss-mrac"\n[space]\ng1 = {low = 0.1, high = 10, integer = 1}\n',
        "space.g1.integer must be true or false",
    ),
    ('case = "pitch-loss-mrac"\n[space]\nzz = {low = 0.1, high = 10}\n', "space.zz"),
    ('case = "pitch-loss-mrac"\n[space]\ng1 = {low = 10, high = 0.1}\n', "g1"),
    ('case = "pitch-step-nominal"\n[space]\ng1 = {low = 0.1, high = 10}\n', "case"),
    ('case = "no-such-case"\n[space]\ng1 = {low = 0.1, high = 10}\n', "no-such-case"),
    (_TUNE_OK.replace("[space]", "trials = 0\n[space]"), "trials must be a number >= 1; got 0"),
    (_TUNE_OK.replace("[space]", 'trials = "many"\n[space]'), "trials must be an integer"),
    (_TUNE_OK.replace("[space]", "trials = 2.5\n[space]"), "trials must be an integer"),
    (_TUNE_OK.replace("[space]", "batch = 1000000\n[space]"), "batch must be a number <= 100000"),
    (_TUNE_OK.replace("[space]", "seed = -1\n[space]"), "seed must be a number >= 0"),
    (_TUNE_OK.replace("[space]", 'maximize = "yes"\n[space]'), "maximize must be true or false"),
    (_TUNE_OK.replace("[space]", 'storage = ""\n[space]'), "storage"),
    (_TUNE_OK.replace("[space]", 'objective = "speed"\n[space]'), "objective must be one of"),
    (_TUNE_OK.replace("[space]", "constraints = [1, 2]\n[space]"), "[constraints] must be a table"),
    (_TUNE_OK + '[constraints]\nmax_error_deg = ["~", 5.0]\n', "constraints.max_error_deg[0]"),
    (_TUNE_OK + '[constraints]\nmax_error_deg = ["<=", nan]\n', "constraints.max_error_deg[1]"),
    (_TUNE_OK + '[constraints]\nmax_error_deg = ["<=", 5.0, 1]\n', "constraints.max_error_deg"),
    (_TUNE_OK + '[constraints]\nhappiness = ["<=", 5.0]\n', "constraints.happiness"),
]


@pytest.mark.parametrize(("text", "needle"), TUNE_FILES, ids=lambda x: str(x)[:40])
def test_tuning_file_refused_by_file_and_cli(tmp_path, text, needle):
    from adaptflight.errors import ConfigError
    from adaptflight.scenarios.pitch_tuning import load_tune_file

    f = tmp_path / "t.toml"
    f.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_tune_file(f)
    assert needle in str(exc.value) and str(f) in str(exc.value), str(exc.value)
    _assert_refused(RUNNER.invoke(app, ["tune", str(f)]), needle)


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"runs": 0}, "runs must be a number >= 1; got 0"),
        ({"runs": "many"}, "runs must be an integer; got 'many'"),
        ({"shard_size": True}, "shard_size must be an integer; got True"),
        ({"seed": -3}, "seed must be a number >= 0; got -3"),
        ({"kind": "grid"}, "kind must be one of"),
        ({"set": [1]}, "[set] must be a table; got [1]"),
        ({"colour": 1}, "colour is not a known field"),
    ],
    ids=lambda x: str(x)[:30],
)
def test_a_campaign_mistake_is_refused_alike_by_the_api_and_the_file(tmp_path, changes, needle):
    # the campaign file's schema is CampaignConfig's too: one message for one mistake
    import json

    from adaptflight.campaigns import CampaignConfig, load_campaign
    from adaptflight.errors import ConfigError

    base = {"name": "mc", "case": "pitch-loss-mrac", "kind": "monte_carlo", "runs": 4}
    data = {**base, **changes}
    if "colour" not in changes:
        with pytest.raises(ConfigError) as api:
            CampaignConfig(**data)
        assert needle in str(api.value)
    f = tmp_path / "c.toml"
    f.write_text("\n".join(f"{k} = {json.dumps(v)}" for k, v in data.items()) + "\n")
    with pytest.raises(ConfigError) as file:
        load_campaign(f)
    assert needle in str(file.value) and str(f) in str(file.value)
    res = RUNNER.invoke(app, ["campaign", str(f), "--out", str(tmp_path / "o")])
    _assert_refused(res, needle)


def test_the_safety_table_says_its_work_before_it_starts():
    # issue 33: no command runs for minutes without saying so first; the estimate is the
    # measured wall time per flight (safety.FLIGHT_SECONDS) times the flights
    from adaptflight.scenarios.safety import FLIGHT_SECONDS, safety_campaign

    said = []
    safety_campaign("ardupilot", families=["motor_loss"], schemes=("l1",), n_runs=1,
                    progress=said.append, sample_vehicles=False)  # fmt: skip
    assert said[0].startswith("ardupilot: 3 flights (1 families x 3 variants x 1 runs)")
    big = 11 * 7 * 1000 * FLIGHT_SECONDS["px4"] / 60
    assert 20 < big < 60  # the PX4 table at 1000 runs: about 40 min (docs/reproduction.md)
