"""Environment variables are checked by one rule each (adaptflight._env), before any work:
the command line exits 2 naming the variable, the value and the rule, with no traceback; a
campaign refuses to start instead of recording every run as failed."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from adaptflight._env import check_environment
from adaptflight.errors import ParameterError

BAD = [
    ("ADAPTFLIGHT_BLAS_THREADS", "99999999999999999999", "an integer in [0, 1024]"),
    ("ADAPTFLIGHT_BLAS_THREADS", "two", "an integer in [0, 1024]"),
    ("ADAPTFLIGHT_BLAS_THREADS", "-1", "an integer in [0, 1024]"),
    ("NUMBA_NUM_THREADS", "0", "an integer in [1, 1024]"),
    ("NUMBA_NUM_THREADS", "abc", "an integer in [1, 1024]"),
    ("ADAPTFLIGHT_SPECIALISE", "sometimes", "one of auto, always, never"),
    ("ADAPTFLIGHT_PROGRESS", "yes", "one of 0, 1"),
    ("ADAPTFLIGHT_MEMORY_LIMIT_GB", "lots", "a number of GiB > 0"),
    ("ADAPTFLIGHT_MEMORY_LIMIT_GB", "1_0", "a number of GiB > 0"),
]


@pytest.mark.parametrize("name, value, rule", BAD, ids=[f"{n}={v}" for n, v, _ in BAD])
def test_the_cli_refuses_a_bad_variable(name, value, rule):
    env = {**os.environ, name: value}
    res = subprocess.run([sys.executable, "-m", "adaptflight.cli", "list"], env=env,
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert res.returncode == 2, res.stderr
    assert name in res.stderr and rule in res.stderr and repr(value) in res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""


def test_the_api_and_a_campaign_refuse_it(monkeypatch, tmp_path):
    from adaptflight.campaigns import load_campaign, run_campaign

    monkeypatch.setenv("ADAPTFLIGHT_BLAS_THREADS", "lots")
    with pytest.raises(ParameterError, match="ADAPTFLIGHT_BLAS_THREADS must be an integer"):
        check_environment()
    f = tmp_path / "c.toml"
    f.write_text('name = "e"\ncase = "pitch-loss-mrac"\nruns = 2\nshard_size = 1\nseed = 1\n'
                 '[set]\n"scenario.t_end" = 8.0\n')  # fmt: skip
    with pytest.raises(ParameterError, match="ADAPTFLIGHT_BLAS_THREADS"):
        run_campaign(load_campaign(f), tmp_path / "out")
    assert not (tmp_path / "out" / "manifest.json").exists()  # nothing was started


def test_good_values_pass(monkeypatch):
    good = {"ADAPTFLIGHT_BLAS_THREADS": "0", "NUMBA_NUM_THREADS": "2",
            "ADAPTFLIGHT_SPECIALISE": "never", "ADAPTFLIGHT_PROGRESS": "1",
            "ADAPTFLIGHT_MEMORY_LIMIT_GB": "0.5"}  # fmt: skip
    for name, value in good.items():
        monkeypatch.setenv(name, value)
    check_environment()
