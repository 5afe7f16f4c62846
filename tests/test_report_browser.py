"""The HTML report in a real headless Chromium (issue 7): it loads without errors, every table and
figure is there, a screenshot is taken. Skipped when Chromium is absent, unless
ADAPTFLIGHT_REQUIRE_BROWSER is set (CI installs Debian's chromium and sets it)."""

import json
import os
import re
import shutil
import subprocess

import pytest
from typer.testing import CliRunner

from adaptflight.cli import app

BROWSER = shutil.which("chromium") or shutil.which("chromium-browser")


def _browser():
    if BROWSER is None:
        if os.environ.get("ADAPTFLIGHT_REQUIRE_BROWSER"):
            pytest.fail("chromium is required here (ADAPTFLIGHT_REQUIRE_BROWSER) but not found")
        pytest.skip("chromium not installed")
    return BROWSER


def _chromium(*args, timeout=60):
    cmd = [_browser(), "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def report(tmp_path_factory, reproduction):
    # the session's one reproduction result, formatted by the real command (figures included)
    import adaptflight.report as rep

    quick, _ = reproduction
    out = tmp_path_factory.mktemp("report")
    mp = pytest.MonkeyPatch()
    mp.setattr(rep, "all_checks", lambda include_tables=False, progress=None: list(quick))
    try:
        res = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(out)])
    finally:
        mp.undo()
    assert res.exit_code == 0, res.output
    return out


def test_report_files(report):
    doc = json.loads((report / "reproduction.json").read_text())
    assert doc["meta"]["versions"]["adaptflight"] and len(doc["checks"]) > 50
    assert {c["status"] for c in doc["checks"]} <= {"match", "differs", "erratum", "soft"}
    names = (
        "pitch_l1_filter_design", "pitch_S4_schemes", "l1_reference_norm_vs_K", "bode_inner_y",
        "delay_margin_curves", "improvements_fig_13_25", "monte_carlo_S4_max_error",
        "fs1_trajectory_3d", "bode_inner_z", "bode_outer_y", "bode_outer_z",
        "backstepping_filter_fig_13_29", "rig_thrust_loss_fig_14_2", "drift_fig_6_1_6_3",
        "hedging_sec_6_4", "pitch_S3_schemes",
    )  # fmt: skip
    for name in names:
        assert (report / "figures" / f"{name}.png").stat().st_size > 10_000
        assert (report / "figures" / f"{name}.svg").read_text().lstrip().startswith("<?xml")
    page = (report / "report.html").read_text()
    assert "http://" not in page and "https://" not in page  # self-contained: no network
    assert "Ch. 13 - Adaptive augmentation of the quadrotor" in page


def test_report_in_headless_chromium(report):
    url = (report / "report.html").as_uri()
    dom = _chromium("--virtual-time-budget=10000", "--dump-dom", url)
    assert dom.returncode == 0, dom.stderr[-2000:]
    body = re.search(r"<body[^>]*>", dom.stdout).group(0)
    assert 'data-loaded="yes"' in body  # the load handler ran: no script error before it
    n_img = dom.stdout.count("<img")
    assert n_img >= 9 and f'data-images-ok="{n_img}"' in body  # every embedded figure decoded
    assert "Uncaught" not in dom.stderr
    assert dom.stdout.count("<table") >= 5 and dom.stdout.count("<tr>") > 80
    shot = report / "screenshot.png"
    res = _chromium("--window-size=1280,3000", f"--screenshot={shot}", url)
    assert res.returncode == 0, res.stderr[-2000:]
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 50_000
