"""Failure boundaries (issue 16): the batched bisection against exact thresholds and against a
brute-force sweep, a stopped motor on a hex vs a quad, and the CLI."""

from __future__ import annotations

import json
from importlib import resources

import numpy as np
import pytest
from typer.testing import CliRunner

from adaptflight.analysis.boundary import failure_boundary
from adaptflight.cli import app
from adaptflight.errors import ParameterError
from adaptflight.scenarios.autopilot import (
    AutopilotScenario,
    autopilot_boundary,
    params_file,
    run_autopilot,
    run_family_batch,
)


def test_bisection_brackets_an_exact_threshold():
    calls = []

    def ev(x):
        calls.append(x.size)
        return (x <= 0.37).astype(float)

    r = failure_boundary(ev, 0.0, 1.0, steps=3, per_step=4)
    a, b = r.bracket
    # each step divides the bracket by per_step + 1 = 5: width 1/5^4 after the grid and 3 steps
    assert a <= 0.37 < b and b - a == pytest.approx(1 / 5**4, rel=1e-9)
    assert r.boundary == a and r.monotone and calls == [6, 4, 4, 4]  # all of a step in one batch


def test_bisection_edges_integer_and_quantile():
    r = failure_boundary(lambda x: np.zeros(x.size), 1.0, 2.0)
    assert r.fails_at_lo and "fails already" in r.describe()
    r = failure_boundary(lambda x: np.ones(x.size), 1.0, 2.0)
    assert r.at_search_limit and r.describe().startswith(">")
    r = failure_boundary(lambda x: (x <= 13).astype(float), 0, 40, integer=True)
    assert r.bracket == (13.0, 14.0)
    # Monte Carlo: the fraction surviving falls linearly; 95 % survive up to 0.05
    r = failure_boundary(lambda x: 1 - x, 0.0, 1.0, quantile=0.95, steps=4)
    assert r.bracket[0] <= 0.05 < r.bracket[1]
    with pytest.raises(ParameterError, match="lo, hi"):
        failure_boundary(lambda x: x, 1.0, 1.0)


def test_boundary_agrees_with_a_brute_force_sweep():
    # ArduPilot x500, motor 1 losing a fraction of its thrust: survive = tilt error <= 4 deg
    sc = AutopilotScenario(autopilot="ardupilot", scheme="baseline", t_fault=1.0, t_end=3.0)
    grid = np.linspace(0.0, 1.0, 11)
    brute = run_family_batch(sc, "loss", grid)
    ok = (brute["status"] == "ok") & (np.nan_to_num(brute["max_tilt_error_deg"], nan=1e9) <= 4.0)
    r = autopilot_boundary(sc, "loss", "max_tilt_error_deg", 4.0, 0.0, 1.0, steps=1)
    assert r.monotone and ok[0] and not ok[-1]
    a, b = r.bracket
    # every brute-force point outside the bracket is classified as the bisection says
    for x, s in zip(grid, ok, strict=True):
        if x <= a:
            assert s, x
        elif x >= b:
            assert not s, x


def _hex_files(tmp_path, airmode: int):
    src = resources.files("adaptflight").joinpath("data/vehicles/x500.toml").read_text()
    lines = [ln for ln in src.splitlines() if not ln.startswith(("positions", "directions"))]
    veh = tmp_path / "hex.toml"
    veh.write_text("\n".join(lines).replace("[rotors]", '[rotors]\nframe = "hex_x"\narm = 0.25'))
    par = [ln for ln in params_file("px4").read_text().splitlines() if "CA_ROTOR" not in ln]
    text = "\n".join(par).replace("MPC_THR_HOVER\t0.5738", "MPC_THR_HOVER\t0.3825")
    text = text.replace("MC_AIRMODE\t0\t6", f"MC_AIRMODE\t{airmode}\t6")
    p = tmp_path / "hex.params"
    p.write_text(text + "\n")
    quad = tmp_path / "quad.params"
    quad.write_text(
        params_file("px4").read_text().replace("MC_AIRMODE\t0\t6", f"MC_AIRMODE\t{airmode}\t6")
    )
    return str(veh), str(p), str(quad)


def test_a_stopped_motor_is_survivable_on_a_hex_not_on_a_quad(tmp_path):
    # PX4 with its failure-aware allocation (CA_FAILURE_MODE 1, detection after 50 ms) and
    # MC_AIRMODE 1: the hex (same motors, X-hex at 0.25 m) keeps its attitude on five motors;
    # the quad cannot hold yaw on three and crashes
    veh, hex_par, quad_par = _hex_files(tmp_path, airmode=1)
    common = dict(autopilot="px4", fault="motor_stop", t_fault=4.0, t_end=9.0, altitude=3.0,
                  failure_detection=0.05)  # fmt: skip
    hexa = run_autopilot(AutopilotScenario(vehicle=veh, params_file=hex_par, **common))
    quad = run_autopilot(AutopilotScenario(params_file=quad_par, **common))
    assert hexa.result.status[0] == "ok" and hexa.metrics["max_tilt_error_deg"] < 5.0
    assert quad.result.status[0] == "crashed"
    # the quad's yaw runs away before it falls: it spins (> 90 deg of yaw error)
    y, ref = quad.result["y"][0], quad.result["attitude_ref"][0]
    k = np.searchsorted(quad.result.t, quad.result.failed_at[0]) - 1
    assert abs(np.degrees(np.angle(np.exp(1j * (y[k, 8] - ref[k, 2]))))) > 90 or abs(y[k, 11]) > 2


def test_cli_boundary(tmp_path):
    r = CliRunner().invoke(app, [
        "boundary", "ardupilot-motorloss-baseline", "--family", "loss", "--metric",
        "max_tilt_error_deg", "--limit", "4", "--schemes", "baseline,l1pwc", "--steps", "0",
        "--set", "scenario.t_end=3.0", "--set", "scenario.t_fault=1.0", "--json",
    ])  # fmt: skip
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)  # the work notice goes to stderr
    b, a = doc["boundary"]["baseline"]["value"], doc["boundary"]["l1pwc"]["value"]
    assert a >= b  # the augmentation tolerates at least the loss the baseline does
    r = CliRunner().invoke(app, ["boundary", "pitch-loss-l1", "--family", "loss", "--limit", "4"])
    assert r.exit_code == 2 and "autopilot case" in r.output
    r = CliRunner().invoke(app, ["boundary", "px4-payload-l1", "--family", "hail", "--limit", "4"])
    assert r.exit_code == 2 and "--family" in r.output


def test_report_section(tmp_path, monkeypatch):
    import adaptflight.report.boundary as rb
    from adaptflight.report.html import write_report

    monkeypatch.setattr(rb, "BOUNDARY_STUDIES", (("ardupilot", "loss", "max_tilt_error_deg",
                                                   4.0, 0.0, 1.0),))  # fmt: skip
    monkeypatch.setattr(rb, "SCHEMES", ("baseline", "l1pwc"))
    st = rb.boundary_studies(steps=0)
    h, j = write_report([], tmp_path, boundary=st)
    page = h.read_text()
    assert "Failure boundaries" in page and "l1pwc" in page
    doc = json.loads(j.read_text())
    assert doc["boundary"][0]["boundary"]["baseline"]["value"] >= 0.0


def test_thesis_vehicle_boundary_agrees_with_a_sweep_and_the_cli():
    # FS1 (the thesis vehicle and cascade, L1 on): the bisected motor-loss boundary (drift
    # <= 2 m, no crash) lies in the bracket a brute-force 1 %-step sweep finds (measured
    # 0.56: the L1 holds 56 % of one motor's thrust; the baseline 9.6 %, docs/reproduction.md).
    from adaptflight.scenarios.full_vehicle import (
        FullVehicleScenario,
        full_vehicle_boundary,
        run_full_vehicle_family,
    )

    sc = FullVehicleScenario(adaptive=True, t_end=12.0)
    grid = np.round(np.arange(0.52, 0.63, 0.01), 2)
    out = run_full_vehicle_family(sc, "loss", grid)
    ok = (out["status"] == "ok") & (out["horizontal_drift_m"] <= 2.0)
    assert ok[0] and not ok[-1]
    last_ok = grid[np.flatnonzero(ok)[-1]]
    r = full_vehicle_boundary(sc, "loss", "horizontal_drift_m", 2.0, 0.52, 0.62, steps=2)
    assert r.monotone and not r.fails_at_lo and not r.at_search_limit
    assert last_ok <= r.bracket[1] and r.boundary <= last_ok + 0.01
    res = CliRunner().invoke(app, ["boundary", "quad-thrustloss-l1", "--family", "loss",
                                   "--limit", "2", "--steps", "1", "--mc", "3"])  # fmt: skip
    assert res.exit_code == 2 and "--mc: value 3 is invalid" in res.output
