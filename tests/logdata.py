"""The public PX4 flight logs the log tests read (pyulog's test data, ``shared/data/ulog``; see
its README): a test that needs one skips where it is missing -- and fails where the data is
required (``ADAPTFLIGHT_REQUIRE_LOGS=1``; ``.ci/run`` sets it when the data is beside the
clone). ``ADAPTFLIGHT_ULOG_DIR`` points a clone elsewhere at the data."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REQUIRE = os.environ.get("ADAPTFLIGHT_REQUIRE_LOGS") == "1"
ULOGS = Path(
    os.environ.get("ADAPTFLIGHT_ULOG_DIR")
    or Path(__file__).resolve().parents[2] / "shared" / "data" / "ulog"
)
#: the logs of shared/data/ulog/README.md
LOGS = (
    "sample.ulg",
    "sample_log_small.ulg",
    "sample_logging_tagged_and_default_params.ulg",
    "sample_px4_events.ulg",
)


def need_ulog(name: str) -> Path:
    """The path of the shared log ``name``, or skip (fail where the data is required)."""
    p = ULOGS / name
    if not p.is_file():
        why = f"{p} is not on this machine (shared/data/ulog, see its README)"
        if REQUIRE:
            pytest.fail(why + "; ADAPTFLIGHT_REQUIRE_LOGS=1 requires it")
        pytest.skip(why)
    return p
