"""The log data's REQUIRE switch (issue 33): where ``ADAPTFLIGHT_REQUIRE_LOGS=1`` a missing shared
log fails the test that needs it instead of skipping it, as the compiler and browser switches do;
where it is set, every log of shared/data/ulog/README.md is there and parses."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from logdata import LOGS, REQUIRE, ULOGS

HERE = Path(__file__).resolve().parent


def _run_probe(tmp_path, env_extra: dict) -> subprocess.CompletedProcess:
    probe = tmp_path / "test_probe.py"
    probe.write_text(
        "from logdata import need_ulog\n\n\ndef test_needs_a_log():\n"
        "    need_ulog('no_such_log.ulg')\n"
    )
    import os

    env = {**os.environ, **env_extra, "PYTHONPATH": str(HERE)}
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
         str(probe)],
        capture_output=True, text=True, env=env, cwd=tmp_path,
    )  # fmt: skip


def test_a_missing_log_skips_or_fails_by_the_switch(tmp_path):
    skipped = _run_probe(tmp_path, {"ADAPTFLIGHT_REQUIRE_LOGS": "0"})
    assert skipped.returncode == 0 and "1 skipped" in skipped.stdout, skipped.stdout
    failed = _run_probe(tmp_path, {"ADAPTFLIGHT_REQUIRE_LOGS": "1"})
    assert failed.returncode == 1 and "ADAPTFLIGHT_REQUIRE_LOGS=1 requires it" in failed.stdout


@pytest.mark.skipif(not REQUIRE, reason="the log data is not required here")
def test_every_shared_log_is_there_and_parses():
    from pyulog import ULog

    for name in LOGS:
        ulog = ULog(str(ULOGS / name))
        assert ulog.data_list, name
