"""A corpus of bad inputs across the CLI, the TOML files and the Python API (issue 14).

Every entry must be refused *before* anything runs: the CLI with exit code 2, one message on
stderr naming the field (or option) and no traceback; the API with the documented exception
(:class:`~adaptflight.errors.ParameterError` or :class:`~adaptflight.errors.DimensionError`,
both ``ValueError``) whose message names the parameter. Expected strings are the names of the
fields themselves (the rule of DESIGN.md: "name the field, the value and the rule"); the values
are chosen to break exactly one rule each (the rule is in the field's docstring).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from adaptflight.cli import app
from adaptflight.errors import DimensionError, ParameterError

RUNNER = CliRunner()

# -- the CLI -------------------------------------------------------------------------------------

# (field, bad TOML values) of the pitch scenario: non-finite, out of range, off the 0.01 s grid,
# wrong type
PITCH_SCENARIO = {
    "amplitude_deg": ["nan", "inf", "-inf", "1e9", '"ten"', "true", "91.0"],
    "loss_fraction": ["1.5", "-0.1", "1.0", "nan", '"x"'],
    "t_end": ["inf", "nan", "0.0", "-1.0", "20.005", "1e12", '"long"'],
    "t_dist": ["-1.0", "nan", "30.0", "7.005"],
    "pulse_period": ["0.0", "-1.0", "nan", "0.005", "inf"],
    "pulse_duty": ["2.0", "0.0", "1.0", "nan", "-0.5"],
    "u_sat": ["-1.0", "0.0", "nan", "inf", '"big"'],
    "delay_samples": ["-1", "1.5", "1000", '"one"', "nan"],
    "vehicle": ['"heavy"', "3"],
    "reference": ['"ramp"', "1"],
    "disturbance": ['"gust"', "2"],
    "load_moment_mode": ['"huge"'],
    "desired": ['"other"'],
    "prefilter": ['"yes"', "1"],
    "colour": ["1"],
}
PITCH_DESIGN = {
    "L": ["nan", "inf", '"x"', "5.0", "true"],
    "gammas": [
        '["a", "b", "c", "d", "e"]',
        "[1, 1, 1]",
        "[nan, 1, 1, 1, 1]",
        "[-1, 1, 1, 1, 1]",
        "[0, 1, 1, 1, 1]",
        "[inf, 1, 1, 1, 1]",
        '"fast"',
    ],  # fmt: skip
    "K": ["0.0", "-1.0", "nan", "inf", '"nine"'],
    "eps": ["0.0", "2.0", "nan", "-0.5"],
    "u_sat": ["0.0", "-1.0", "nan"],
    "lambda_bounds": ["[2.0, 1.0]", "[0.0, 1.0]", "[nan, 1.0]", "[1.0]", '"x"', "[-1.0, 2.0]"],
    "alpha1_bounds": ["[1.0, 0.0]", "[nan, 1.0]", "[1.0, 1.0]"],
    "alpha2_bounds": ["[0.3, 0.1]", "[inf, 1.0]"],
    "sigma_bound": ["0.0", "-1.0", "nan"],
    "ts": ["0.02", "0.0", "nan", "-0.01"],
    "axis": ['"w"', "1"],
    "scheme": ['"pid"', "3"],
    "params": ["1"],
    "speed": ["1"],
}


def _cli_cases():
    out = []
    for field, values in PITCH_SCENARIO.items():
        case = "pitch-loss-mrac"
        for v in values:
            out.append(("run-set-scenario", ["run", case, "--set", f"scenario.{field}={v}"], field))
    for field, values in PITCH_DESIGN.items():
        for v in values:
            args = ["run", "pitch-load-l1", "--set", f"design.{field}={v}"]
            out.append(("run-set-design", args, field))
    # settings that cannot be meant
    out += [
        ("run-set", ["run", "pitch-load-baseline", "--set", "design.K=5"], "design.K"),
        ("run-set", ["run", "S3", "--set", "design.L=-20"], "design.L"),
        ("run-set", ["run", "pitch-load-mrac", "--set", "K=5"], "unknown setting"),
        ("run-set", ["run", "pitch-load-mrac", "--set", "design.K"], "design.K"),
        ("run-set", ["run", "pitch-load-mrac", "--set", "plant.K=1"], "plant.K"),
        ("run-set", ["run", "pitch-load-mrac", "--set", "design.a.b=1"], "design.a.b"),
        ("run-set", ["run", "aircraft-l1-k300", "--set", "design.K=5"], "design"),
        ("run-set", ["run", "aircraft-l1-k300", "--set", "scenario.mode=X"], "mode"),
        ("run-set", ["run", "aircraft-l1-k300", "--set", "scenario.t_end=1e9"], "t_end"),
        ("run-set", ["run", "aircraft-l1-k300", "--set", "scenario.rate=0"], "rate"),
        ("run-set", ["run", "aircraft-l1-k300", "--set", "scenario.K=nan"], "K"),
        ("run-set", ["run", "quad-thrustloss-l1", "--set", "scenario.loss=1.5"], "loss"),
        ("run-set", ["run", "quad-thrustloss-l1", "--set", "scenario.motor=5"], "motor"),
        ("run-set", ["run", "quad-thrustloss-l1", "--set", "scenario.altitude=nan"], "altitude"),
        ("run-set", ["run", "quad-thrustloss-l1", "--set", "scenario.seed=-1"], "seed"),
        ("run-set", ["run", "quad-thrustloss-l1", "--set", "scenario.scheme=pid"], "scheme"),
        ("run-set", ["run", "quad-thrustloss-l1", "--set", "scenario.t_loss=20"], "t_loss"),
        ("run-set", ["run", "rig-steady-l1", "--set", "scenario.d=nan"], "d"),
        ("run-set", ["run", "rig-steady-l1", "--set", "scenario.d=-80"], "d"),
        ("run-set", ["run", "rig-steady-l1", "--set", "scenario.motor=0"], "motor"),
        ("run-set", ["run", "rig-steady-l1", "--set", "scenario.t_on=35"], "t_on"),
        ("run-set", ["run", "rig-pulse-l1", "--set", "scenario.amplitude_deg=inf"], "amplitude"),
        ("run-id", ["run", "pitch-load-mrca"], "scenario"),
        ("run-id", ["run", "S5"], "scenario"),
    ]
    # the DC-8 command
    for opt, v, field in [
        ("--mode", "X", "mode"), ("--sign", "maybe", "sign"), ("--design", "pid", "design"),
        ("--reference", "ramp", "reference"), ("--k", "0", "K"), ("--k", "nan", "K"),
        ("--k", "-1", "K"), ("--k", "inf", "K"), ("--t-end", "0", "t_end"),
        ("--t-end", "nan", "t_end"), ("--t-end", "inf", "t_end"), ("--t-end", "0.00001", "t_end"),
        ("--t-end", "1e12", "t_end"), ("--scenario", "S1", "--scenario"),
        ("--scenario", "nosuch", "scenario"), ("--k", "abc", "--k"),
    ]:  # fmt: skip
        out.append(("dc8", ["dc8", opt, v], field))
    # delay margin and filter design
    for opt, v, field in [
        ("--resolution", "0", "resolution"), ("--resolution", "nan", "resolution"),
        ("--resolution", "0.003", "resolution"), ("--resolution", "-1", "resolution"),
        ("--max-delay", "0", "max_delay"), ("--max-delay", "nan", "max_delay"),
        ("--max-delay", "2", "max_delay"), ("--max-delay", "-1", "max_delay"),
        ("--plot", "x.xyz", "--plot"), ("--set", "design.K=nan", "K"),
        ("--resolution", "fine", "--resolution"),
    ]:  # fmt: skip
        out.append(("tdm", ["tdm", "pitch-load-l1", opt, v], field))
    out += [
        ("tdm", ["tdm", "aircraft-l1-k300"], "scenario"),
        ("tdm", ["tdm", "nosuch"], "scenario"),
        ("design", ["design", "l1-filter", "pitch-load-mrac"], "scenario"),
        ("design", ["design", "l1-filter", "nosuch"], "scenario"),
        ("design", ["design", "l1-filter", "pitch-load-l1", "--set", "design.K=-1"], "K"),
        ("design", ["design", "l1-filter", "pitch-load-l1", "--plot", "x.txt"], "--plot"),
        ("design", ["design", "l1-filter", "rig-steady-l1"], "scenario"),
    ]
    return out


CLI_CASES = _cli_cases()


def _assert_refused(res, needle: str) -> None:
    text = res.output
    assert res.exit_code == 2, f"exit {res.exit_code}: {text[-500:]!r} {res.exception!r}"
    assert "Traceback" not in text
    assert res.exception is None or isinstance(res.exception, SystemExit)
    _names(needle, text)


def _names(needle: str, text: str) -> None:
    """``text`` names ``needle``: as a whole word (case-sensitive) for short names such as
    ``K`` or ``d``, as a substring (any case) for longer ones."""
    if len(needle) <= 3:
        assert re.search(rf"(?<![A-Za-z_]){re.escape(needle)}(?![A-Za-z_])", text), text
    else:
        assert needle.lower() in text.lower(), text


@pytest.mark.parametrize(("cls", "args", "needle"), CLI_CASES, ids=lambda x: str(x)[:60])
def test_cli_refuses(cls, args, needle):
    _assert_refused(RUNNER.invoke(app, args), needle)


# -- TOML files: case files and campaign files ----------------------------------------------------

CASE_FILES = [
    ('case = "pitch-load-mrac"\ncolour = 1\n', "colour"),
    ("[scenario]\nt_end = 5.0\n", "case"),
    ("case = 3\n", "case"),
    ('case = "nosuch"\n', "scenario"),
    ('case = "pitch-load-mrac"\nscenario = 1\n', "scenario"),
    ('case = "pitch-load-mrac"\n[scenario]\ncolour = 1\n', "colour"),
    ('case = "pitch-load-mrac"\n[scenario]\nt_end = "x"\n', "t_end"),
    ('case = "pitch-load-mrac"\n[scenario]\nt_end = nan\n', "t_end"),
    ('case = "pitch-load-mrac"\n[scenario]\namplitude_deg = inf\n', "amplitude_deg"),
    ('case = "pitch-load-mrac"\n[design]\nK = -1.0\n', "K"),
    ('case = "pitch-load-mrac"\n[design]\ngammas = ["a"]\n', "gammas"),
    ('case = "pitch-load-baseline"\n[design]\nK = 5.0\n', "design.K"),
    ('case = "pitch-load-mrac"\n[design]\nts = 0.005\n', "ts"),
    ('case = "pitch-load-mrac"\n[scenario\n', "not valid TOML"),
    ('case = "pitch-load-mrac"\ndesign = [1, 2]\n', "design"),
    ('case = "aircraft-l1-k300"\n[scenario]\nsign = "maybe"\n', "sign"),
]

MC = """name = "mc"
case = "pitch-loss-mrac"
kind = "monte_carlo"
runs = 4
shard_size = 2
seed = 1
"""
SWEEP = """name = "sw"
case = "pitch-load-l1"
kind = "sweep"
[sweep]
"design.K" = [5.0, 9.0]
"""
CAMPAIGN_FILES = [
    (MC.replace('"mc"', '"../evil"'), "name"),
    (MC.replace('"mc"', '"a/b"'), "name"),
    (MC.replace('"mc"', '".hidden"'), "name"),
    (MC.replace('"mc"', '""'), "name"),
    (MC.replace('"mc"', "3"), "name"),
    (MC.replace('"mc"', '"a\\\\b"'), "name"),
    (SWEEP.replace('kind = "sweep"', 'kind = "sweep"\nruns = 10'), "runs"),
    (MC.replace("monte_carlo", "grid"), "kind"),
    (MC.replace("runs = 4", "runs = 0"), "runs"),
    (MC.replace("runs = 4", 'runs = "many"'), "runs"),
    (MC.replace("runs = 4", "runs = -1"), "runs"),
    (MC.replace("runs = 4", "runs = 100000000000"), "runs"),
    (MC.replace("runs = 4", "runs = 4.5"), "runs"),
    (MC.replace("shard_size = 2", "shard_size = 0"), "shard_size"),
    (MC.replace("seed = 1", "seed = -1"), "seed"),
    (MC.replace("seed = 1", 'seed = "x"'), "seed"),
    (MC.replace('"pitch-loss-mrac"', '"nosuch"'), "scenario"),
    (MC.replace('"pitch-loss-mrac"', "3"), "case"),
    (MC.replace('"pitch-loss-mrac"', '"aircraft-l1-k300"'), "case"),
    (MC + "set = 1\n", "set"),
    (MC + 'colour = "red"\n', "colour"),
    (MC + '[set]\n"scenario.t_end" = nan\n', "t_end"),
    (MC + '[set]\n"design.K" = -1.0\n', "K"),
    (MC + '[sweep]\n"design.K" = [1.0]\n', "sweep"),
    (SWEEP.replace("[5.0, 9.0]", "5.0"), "sweep"),
    (SWEEP.replace("[5.0, 9.0]", "[]"), "sweep"),
    (SWEEP.replace("[5.0, 9.0]", "[5.0, -1.0]"), "K"),
    (SWEEP.replace('"design.K"', '"design.colour"'), "colour"),
    (
        MC.replace("shard_size = 2", "shard_size = 100000").replace("runs = 4", "runs = 100000")
        + '[set]\n"scenario.t_end" = 1000.0\n',
        "memory",
    ),  # fmt: skip
    (MC.replace("name", "nom"), "nom"),
]


@pytest.mark.parametrize(("text", "needle"), CASE_FILES, ids=lambda x: str(x)[:40])
def test_case_file_refused(tmp_path, text, needle):
    p = tmp_path / "case.toml"
    p.write_text(text)
    for cmd in (["run", str(p)], ["tdm", str(p)]):
        res = RUNNER.invoke(app, cmd)
        _assert_refused(res, needle)
        assert str(p) in res.output or needle == "scenario"


@pytest.mark.parametrize(("text", "needle"), CAMPAIGN_FILES, ids=lambda x: str(x)[:40])
def test_campaign_file_refused(tmp_path, text, needle):
    p = tmp_path / "c.toml"
    p.write_text(text)
    res = RUNNER.invoke(app, ["campaign", str(p), "--out", str(tmp_path / "out")])
    _assert_refused(res, needle)
    assert not (tmp_path / "out" / "manifest.json").exists()  # nothing was started


def _bad_files(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    utf16 = tmp_path / "utf16.toml"
    utf16.write_bytes('case = "pitch-load-mrac"\n'.encode("utf-16"))
    latin = tmp_path / "latin1.toml"
    latin.write_bytes('case = "pitch-load-mrac"  # caf\xe9\n'.encode("latin-1"))
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    big = tmp_path / "big.toml"
    big.write_text("# x\n" * 300_000)
    return {
        "binary": (binary, "binary"),
        "utf16": (utf16, "UTF-8"),
        "latin1": (latin, "UTF-8"),
        "directory": (folder, "directory"),
        "missing": (tmp_path / "missing.toml", "no such file"),
        "huge": (big, "1 MiB"),
    }


@pytest.mark.parametrize("kind", ["binary", "utf16", "latin1", "directory", "missing", "huge"])
@pytest.mark.parametrize("command", ["run", "tdm", "design", "campaign"])
def test_unreadable_toml_files(tmp_path, kind, command):
    path, needle = _bad_files(tmp_path)[kind]
    args = {"design": ["design", "l1-filter", str(path)]}.get(command, [command, str(path)])
    res = RUNNER.invoke(app, args)
    _assert_refused(res, needle)
    assert str(path) in res.output


# -- output paths: checked before any work --------------------------------------------------------


def _output_cases(tmp_path: Path):
    f = tmp_path / "file.txt"
    f.write_text("x")
    d = tmp_path / "adir"
    d.mkdir()
    return [
        (["run", "pitch-load-baseline", "--out", str(f)], "--out"),
        (["run", "pitch-load-baseline", "--out", str(f / "sub")], "--out"),
        (["run", "pitch-load-baseline", "--plot", str(tmp_path / "x.xyz")], "--plot"),
        (["run", "pitch-load-baseline", "--plot", str(d)], "--plot"),
        (["run", "pitch-load-baseline", "--plot", str(f / "x.png")], "--plot"),
        (["run", "pitch-load-baseline", "--plot", str(tmp_path / "noext")], "--plot"),
        (["reproduce", "--quick", "--out", str(f)], "--out"),
        (["figures", "--out", str(f)], "--out"),
        (["tdm", "pitch-load-baseline", "--plot", str(d)], "--plot"),
        (["tdm", "pitch-load-baseline", "--plot", str(tmp_path / "x.jpeg2")], "--plot"),
        (["design", "l1-filter", "pitch-load-l1", "--plot", str(d)], "--plot"),
        (["campaign", "examples/mc_campaign.toml", "--out", str(f)], str(f)),
    ]


@pytest.mark.parametrize("i", range(12))
def test_output_paths_checked_first(tmp_path, i):
    args, needle = _output_cases(tmp_path)[i]
    _assert_refused(RUNNER.invoke(app, args), needle)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--max-shards", "0"], "--max-shards"),
        (["--max-shards", "-1"], "--max-shards"),
        (["--scheduler", "nonsense"], "--scheduler"),
        (["--scheduler", "tcp://127.0.0.1:99999"], "--scheduler"),
        (["--scheduler", "http://example.org"], "--scheduler"),
        (["--scheduler", ""], "--scheduler"),
    ],
)
def test_campaign_options_refused(tmp_path, args, needle):
    res = RUNNER.invoke(
        app, ["campaign", "examples/mc_campaign.toml", "--out", str(tmp_path / "o"), *args]
    )
    _assert_refused(res, needle)
    assert not (tmp_path / "o" / "manifest.json").exists()


# -- the Python API --------------------------------------------------------------------------------


def _api_cases():
    import control

    from adaptflight.analysis.delay_margin import simulated_delay_margin  # noqa: F401
    from adaptflight.campaigns import CampaignConfig
    from adaptflight.campaigns.runner import check_scheduler_address
    from adaptflight.controllers import AugmentedMRAC, DirectMRAC
    from adaptflight.controllers.augment import Augmented, LinearBaseline
    from adaptflight.laws import AdaptiveLaw, BallProjection, IntervalProjection
    from adaptflight.lti import l1_norm, loop_margins, lyapunov
    from adaptflight.plants import LTIPlant
    from adaptflight.scenarios import DC8Scenario, PitchScenario
    from adaptflight.scenarios.full_vehicle import FullVehicleScenario
    from adaptflight.scenarios.pitch_designs import PitchDesign
    from adaptflight.scenarios.rig import RigScenario
    from adaptflight.sim import CommandPath, Measurement, SimConfig

    nan, inf = math.nan, math.inf
    A2, B2 = [[0.0, 1.0], [-4.0, -2.8]], [[0.0], [1.0]]
    law = AdaptiveLaw(gamma=1.0)

    def mrac(**kw):
        args = dict(A_n=A2, B=B2, K_r=[[4.0]], theta_law=law, ts=0.01)
        args.update(kw)
        return DirectMRAC(**args)

    def amrac(**kw):
        args = dict(A=A2, B=B2, theta_law=law, lambda_law=law, ts=0.01)
        args.update(kw)
        return AugmentedMRAC(**args)

    base = LinearBaseline(R=control.tf([1.0], [1.0, 1.0]), C=[[1.0, 0.0]], ts=0.01)
    return [
        ("PitchScenario", lambda: PitchScenario(name="x", amplitude_deg=nan), "amplitude_deg"),
        ("PitchScenario", lambda: PitchScenario(name="x", loss_fraction=1.5), "loss_fraction"),
        ("PitchScenario", lambda: PitchScenario(name="x", pulse_period=0.0), "pulse_period"),
        ("PitchScenario", lambda: PitchScenario(name="x", pulse_duty=2.0), "pulse_duty"),
        ("PitchScenario", lambda: PitchScenario(name="x", u_sat=-1.0), "u_sat"),
        ("PitchScenario", lambda: PitchScenario(name="x", delay_samples=-1), "delay_samples"),
        ("PitchScenario", lambda: PitchScenario(name="x", t_end=inf), "t_end"),
        ("PitchScenario", lambda: PitchScenario(name="x", vehicle="big"), "vehicle"),
        ("DC8Scenario", lambda: DC8Scenario(mode="X"), "mode"),
        ("DC8Scenario", lambda: DC8Scenario(sign="maybe"), "sign"),
        ("DC8Scenario", lambda: DC8Scenario(K=nan), "K"),
        ("DC8Scenario", lambda: DC8Scenario(rate=True), "rate"),
        ("FullVehicle", lambda: FullVehicleScenario(loss=1.5), "loss"),
        ("FullVehicle", lambda: FullVehicleScenario(altitude=-1.0), "altitude"),
        ("FullVehicle", lambda: FullVehicleScenario(t_end=nan), "t_end"),
        ("Rig", lambda: RigScenario(d=nan), "d"),
        ("Rig", lambda: RigScenario(t_on=5.0, t_off=1.0), "t_on"),
        ("PitchDesign", lambda: PitchDesign(L=nan), "L"),
        ("PitchDesign", lambda: PitchDesign(K=0.0), "K"),
        ("PitchDesign", lambda: PitchDesign(gammas=("a", "b", "c", "d")), "gammas"),
        ("PitchDesign", lambda: PitchDesign(lambda_bounds=(2.0, 1.0)), "lambda_bounds"),
        ("PitchDesign", lambda: PitchDesign(eps=0.0), "eps"),
        ("SimConfig", lambda: SimConfig(t_end=nan), "t_end"),
        ("SimConfig", lambda: SimConfig(t_end=1.0, controller_rate=0), "controller_rate"),
        ("SimConfig", lambda: SimConfig(t_end=1.0, plant_rate=150), "plant_rate"),
        ("CommandPath", lambda: CommandPath(delay_samples=-1), "delay_samples"),
        ("Measurement", lambda: Measurement(noise_std=-1.0), "noise_std"),
        ("Interval", lambda: IntervalProjection(low=1.0, high=0.0), "interval"),
        ("Interval", lambda: IntervalProjection(low=0.0, high=1.0, eps=0.0), "eps"),
        ("Ball", lambda: BallProjection(radius=-1.0), "radius"),
        ("AdaptiveLaw", lambda: AdaptiveLaw(gamma=-1.0), "gamma"),
        ("AdaptiveLaw", lambda: AdaptiveLaw(gamma=nan), "gamma"),
        ("DirectMRAC", lambda: mrac(B=[[0.0, 1.0, 2.0]]), "B"),
        ("DirectMRAC", lambda: mrac(B=[1.0, 2.0, 3.0]), "B"),
        ("DirectMRAC", lambda: mrac(A_n=[[1.0, 2.0, 3.0]]), "A_n"),
        ("DirectMRAC", lambda: mrac(K_r=[[1.0], [2.0]]), "K_r"),
        ("DirectMRAC", lambda: mrac(Q=[[1.0, 0.0], [0.0, -1.0]]), "Q"),
        ("DirectMRAC", lambda: mrac(Q=[[1.0, 0.0, 0.0]]), "Q"),
        ("DirectMRAC", lambda: mrac(A_n=[[nan, 1.0], [0.0, -1.0]]), "A_n"),
        ("DirectMRAC", lambda: mrac(A_n="fast"), "A_n"),
        ("AugmentedMRAC", lambda: amrac(L=-5.0), "L"),
        ("AugmentedMRAC", lambda: amrac(Q=[[1.0, 2.0], [2.0, 1.0]]), "Q"),
        ("AugmentedMRAC", lambda: amrac(B=[[1.0, 2.0, 3.0]]), "B"),
        ("AugmentedMRAC", lambda: amrac(ts=0.0), "ts"),
        (
            "Augmented",
            lambda: Augmented(baseline=base, adaptive=amrac(), engage=(5.0, 1.0)),
            "engage",
        ),  # fmt: skip
        (
            "Augmented",
            lambda: Augmented(baseline=base, adaptive=amrac(), engage=(nan, 1.0)),
            "engage",
        ),  # fmt: skip
        ("Augmented", lambda: Augmented(baseline=base, adaptive=3), "adaptive"),
        (
            "Augmented",
            lambda: Augmented(baseline=base, adaptive=amrac(), channels=(-1,)),
            "channels",
        ),  # fmt: skip
        ("LTIPlant", lambda: LTIPlant(A=[[0.0]], B=[[1.0, 1.0]], C=[[1.0]], theta=[1.0]), "B"),
        ("lyapunov", lambda: lyapunov([[1.0]], [[1.0]]), "A"),
        ("lyapunov", lambda: lyapunov([[-1.0]], [[nan]]), "Q"),
        (
            "margins",
            lambda: loop_margins(control.tf([1], [1, 1]), omega_range=(2, 1)),
            "omega_range",
        ),  # fmt: skip
        ("l1_norm", lambda: l1_norm("not a system"), "sys"),
        ("Campaign", lambda: CampaignConfig(name="../x", case="pitch-loss-mrac"), "name"),
        ("Campaign", lambda: CampaignConfig(name="x", case="pitch-loss-mrac", runs=0), "runs"),
        ("scheduler", lambda: check_scheduler_address("tcp:/x"), "--scheduler"),
        ("memory", lambda: _simulate_huge(), "memory"),
    ]


def _simulate_huge():
    from adaptflight.scenarios import get_scenario, run_pitch

    return run_pitch(get_scenario("S3").with_(t_end=1e8))


API_CASES = _api_cases()


def _assert_api_refused(build, needle: str) -> None:
    """``build()`` raises the documented error, naming ``needle``."""
    with pytest.raises((ParameterError, DimensionError)) as exc:
        build()
    _names(needle, str(exc.value))


@pytest.mark.parametrize(("cls", "build", "needle"), API_CASES, ids=lambda x: str(x)[:40])
def test_api_refuses(cls, build, needle):
    _assert_api_refused(build, needle)


def test_corpus_size():
    # the "done when": at least 200 bad inputs across CLI, TOML and API
    n = len(CLI_CASES) + 2 * len(CASE_FILES) + len(CAMPAIGN_FILES) + 6 * 4 + 12 + 6 + len(API_CASES)
    assert n >= 200, n


def test_counts_by_class_are_reported(capsys):
    # printed in the test log (and quoted in the closing note): the corpus's classes
    counts: dict[str, int] = {}
    for cls, _, _ in CLI_CASES:
        counts[f"cli:{cls}"] = counts.get(f"cli:{cls}", 0) + 1
    counts["toml:case file (run + tdm)"] = 2 * len(CASE_FILES)
    counts["toml:campaign file"] = len(CAMPAIGN_FILES)
    counts["file:unreadable (6 kinds x 4 commands)"] = 24
    counts["cli:output paths"] = 12
    counts["cli:campaign options"] = 6
    counts["api"] = len(API_CASES)
    print(counts, sum(counts.values()))
    assert all(v > 0 for v in counts.values())
    assert np.sum(list(counts.values())) >= 200


@pytest.mark.parametrize("name", ["_", "___", "__x", "int", "while", "math", "string", "stddef"])
def test_export_names_that_would_not_compile_are_refused(tmp_path, name):
    # a name the module's identifiers and header are built from: only underscores (``__real``,
    # a GCC keyword), reserved (``__x``), a C keyword or a standard header it would shadow
    from adaptflight.codegen import ExportError, export_c
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    with pytest.raises(ExportError, match="must be a C identifier"):
        export_c(pitch_controller(PitchDesign(scheme="mrac")), tmp_path, name=name)
    assert not list(tmp_path.iterdir())


def test_values_are_checked_not_coerced(tmp_path):
    # a parameter value with a digit separator (float() reads 0.1_5 as 0.15) and a tuning flag
    # written as a string (bool("no") is True) are refused, naming the field
    from adaptflight.io import read_params
    from adaptflight.io.params import ParamFileError
    from adaptflight.scenarios.autopilot import params_file
    from adaptflight.scenarios.pitch_tuning import load_tune_file

    text = params_file("px4").read_text().replace("MC_ROLLRATE_P\t0.15", "MC_ROLLRATE_P\t0.1_5")
    p = tmp_path / "sep.params"
    p.write_text(text)
    with pytest.raises(ParamFileError, match="MC_ROLLRATE_P must be a number; got '0.1_5'"):
        read_params(p)
    t = tmp_path / "t.toml"
    t.write_text('case = "pitch-loss-mrac"\n[space]\ng1 = {low = 0.1, high = 10, log = "no"}\n')
    with pytest.raises(ParameterError, match=r"space.g1.log must be true or false; got 'no'"):
        load_tune_file(t)


@pytest.mark.parametrize(
    "section, value, needle",
    [
        ("sources", "from the datasheet", "[sources] must be a table; got 'from the datasheet'"),
        ("uncertainty", 0.1, "[uncertainty] must be a table; got 0.1"),
        ("name", 5, "name must be a string; got 5"),
    ],
)
def test_a_vehicle_section_of_the_wrong_type_is_named(tmp_path, section, value, needle):
    # was AttributeError: 'str' object has no attribute 'items' (file, API and CLI alike)
    import tomllib
    from importlib import resources

    from adaptflight.io.vehicle import VehicleFileError, load_vehicle, vehicle_from_dict

    data = tomllib.loads(
        resources.files("adaptflight").joinpath("data/vehicles/x500.toml").read_text()
    )
    data[section] = value
    with pytest.raises(VehicleFileError, match=re.escape(needle)):
        vehicle_from_dict(data)
    f = tmp_path / "v.toml"
    text = resources.files("adaptflight").joinpath("data/vehicles/x500.toml").read_text()
    head = f"{section} = {value!r}\n".replace("'", '"')
    lines = [ln for ln in text.splitlines() if not ln.startswith(f"{section} =")]
    cut = next((i for i, ln in enumerate(lines) if ln.split("#")[0].strip() == f"[{section}]"),
               None)  # fmt: skip
    if cut is not None:  # drop the real table of that name
        end = next((j for j in range(cut + 1, len(lines)) if lines[j].startswith("[")),
                   len(lines))  # fmt: skip
        lines = lines[:cut] + lines[end:]
    f.write_text(head + "\n".join(lines) + "\n")
    with pytest.raises(VehicleFileError, match=re.escape(needle)):
        load_vehicle(f)


def test_work_bounds_are_checked_before_any_work(tmp_path):
    # a bisection of a million steps, a DC-8 run at 1 MHz (2e7 ticks), and a sweep of 8.1e8
    # points: each refused at once, naming the parameter, the bound and the value
    from adaptflight.analysis.boundary import failure_boundary
    from adaptflight.campaigns import load_campaign
    from adaptflight.scenarios import DC8Scenario

    with pytest.raises(ParameterError, match=r"steps must be an integer in \[0, 30\]"):
        failure_boundary(lambda x: np.ones(np.size(x), bool), 0.0, 1.0, steps=1_000_000)
    with pytest.raises(ParameterError, match=r"t_end \* rate must be at most 2e\+06 ticks"):
        DC8Scenario(design="l1", rate=1_000_000, t_end=20.0)
    values = ", ".join(str(0.1 * (i + 1)) for i in range(900))
    f = tmp_path / "big.toml"
    f.write_text(f'name = "big"\ncase = "pitch-loss-mrac"\nkind = "sweep"\n[sweep]\n'
                 f'"design.gammas" = [[1.0, 1.0]]\n"scenario.t_end" = [{values}]\n'
                 f'"design.L" = [{values}]\n"design.K" = [{values}]\n')  # fmt: skip
    # refused from the sizes (the grid of 7.3e8 dicts is never built)
    with pytest.raises(ParameterError, match=r"value 729000000 is invalid \(a grid of at most"):
        load_campaign(f)
