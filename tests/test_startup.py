"""Start-up stays light (issue 15, item 4): the CLI's help and ``list`` do not import
python-control, matplotlib or scipy.signal (they are imported where used). Checked by what a
fresh interpreter has imported, not by timing (timings are benchmarks, not tests)."""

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
