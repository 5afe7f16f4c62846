"""Start-up stays light (issue 15, item 4): the CLI's help and ``list`` do not import
python-control, matplotlib or scipy.signal (they are imported where used). Checked by what a
fresh interpreter has imported, not by timing (timings are benchmarks, not tests)."""

import json
import subprocess
import sys

import pytest

HEAVY = ("control", "matplotlib", "scipy.signal", "scipy.stats", "scipy.optimize", "pyarrow",
         "distributed")  # fmt: skip


def _imported_after(code: str) -> set[str]:
    probe = f"{code}\nimport sys\nprint(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True)  # fmt: skip
    return set(out.stdout.split())


def test_list_imports_nothing_heavy():
    mods = _imported_after(
        "from typer.testing import CliRunner\nfrom adaptflight.cli import app\n"
        "assert CliRunner().invoke(app, ['list']).exit_code == 0"
    )
    assert not (set(HEAVY) & mods), sorted(set(HEAVY) & mods)


def test_help_imports_nothing_heavy():
    mods = _imported_after(
        "from typer.testing import CliRunner\nfrom adaptflight.cli import app\n"
        "assert CliRunner().invoke(app, ['--help']).exit_code == 0"
    )
    assert not (set(HEAVY) & mods) and "adaptflight.scenarios" not in mods


@pytest.mark.parametrize("scheme", ["mrac", "l1"])
def test_a_pitch_monte_carlo_batch_imports_neither_control_nor_matplotlib(scheme):
    # the campaign shape's peak memory (issue 15: < 300 MB): python-control pulls in
    # matplotlib, some 80 MB; the cascade's prefilter and the L1 filter's default D(s) = 1/s
    # used to be built as control.tf
    mods = _imported_after(
        "import numpy as np\n"
        "from adaptflight.scenarios import get_scenario, run_pitch_batch, sample_vehicles\n"
        "from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller\n"
        "sc = get_scenario('S4')\n"
        "veh = sample_vehicles(np.random.default_rng(0), 8, sc.vehicle)\n"
        f"met = run_pitch_batch(sc, pitch_controller(PitchDesign(scheme={scheme!r})), veh)\n"
        "assert (met['status'] == 'ok').all()"
    )
    assert not ({"control", "matplotlib"} & mods), sorted({"control", "matplotlib"} & mods)


def test_list_with_a_current_catalogue_imports_no_numpy_and_no_registry():
    # 'adaptflight list' reads the stored catalogue (adaptflight._catalogue): the registry's
    # build (every scenario module, 75 validated cases) and numpy are not imported
    _imported_after(  # the first call (re)builds the stored list if it is not current
        "from typer.testing import CliRunner\nfrom adaptflight.cli import app\n"
        "assert CliRunner().invoke(app, ['list']).exit_code == 0"
    )
    mods = _imported_after(
        "from typer.testing import CliRunner\nfrom adaptflight.cli import app\n"
        "r = CliRunner().invoke(app, ['list', '--json'])\nassert r.exit_code == 0\n"
        "assert 'pitch-loss-mrac' in r.output"
    )
    assert not ({"numpy", "adaptflight.scenarios"} & mods), sorted(
        {"numpy", "adaptflight.scenarios"} & mods
    )


def test_the_catalogue_is_the_registry_and_follows_the_sources(tmp_path):
    from adaptflight._catalogue import case_list
    from adaptflight.scenarios.cases import list_cases

    src = tmp_path / "pkg"
    src.mkdir()
    (src / "a.py").write_text("x = 1\n")
    store = tmp_path / "catalogue.json"
    assert case_list(store, src) == list_cases()  # built from the registry and stored
    doc = json.loads(store.read_text())
    doc["cases"] = [["stored-only", "a row only the stored copy has"]]
    store.write_text(json.dumps(doc))
    assert case_list(store, src) == [("stored-only", "a row only the stored copy has")]
    (src / "a.py").write_text("x = 22\n")  # a source changed (its size): rebuilt
    assert case_list(store, src) == list_cases()
    store.write_text("{not json")  # unreadable: rebuilt, never an error
    assert case_list(store, src) == list_cases()
