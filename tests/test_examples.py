"""Every script and file in examples/ runs (issue 7)."""

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from adaptflight.cli import app

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.parametrize("script", sorted(EXAMPLES.glob("*.py")), ids=lambda p: p.name)
def test_example_script_runs(script):
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout.strip()


@pytest.mark.parametrize("file", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.name)
def test_example_file_runs(file, tmp_path):
    data = tomllib.loads(file.read_text())
    if "name" in data:  # a campaign file
        args = ["campaign", str(file), "--out", str(tmp_path / "c")]
    else:
        args = ["run", str(file), "--json"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
