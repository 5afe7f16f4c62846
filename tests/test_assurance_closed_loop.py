"""Runtime assurance in closed loop on the x500 (the mechanism behind the safety table of
``adaptflight safety``; the Monte Carlo itself is in docs/reproduction.md):

* a stuck roll gyro (ArduPilot; the baseline survives it, the L1 augmentation alone does not,
  measured): the stale monitor disengages within the stale time plus a tick, and the monitored
  vehicle survives with its peak tilt within 10 % of the baseline's (issue 32's criterion);
* a 30 % motor loss (what the augmentation is for): the monitors never trip and the flight is
  the unmonitored one, so all of the benefit is kept;
* nominal flight in turbulence with the x500's IMU noise: no trip (false disengagements).
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptflight.controllers.augment.assurance import EVENT_TRIP, REASON_STALE
from adaptflight.scenarios.autopilot import (
    ASSURANCE_POLICY,
    AutopilotScenario,
    run_autopilot,
    scenario_assurance,
)

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")


def _ap(**kw):
    return AutopilotScenario(autopilot="ardupilot", wind="turbulence", **{"fault": "none", **kw})


def test_a_stuck_gyro_is_caught_and_the_vehicle_flies_on_the_baseline():
    base = run_autopilot(_ap(scheme="baseline", sensor_fault="gyro_stuck"))
    alone = run_autopilot(_ap(scheme="l1", sensor_fault="gyro_stuck"))
    mon = run_autopilot(_ap(scheme="l1", sensor_fault="gyro_stuck", assurance=True))
    assert base.result.status[0] == "ok" and alone.result.status[0] != "ok"
    assert mon.result.status[0] == "ok"
    assert mon.metrics["max_tilt_error_deg"] <= 1.1 * base.metrics["max_tilt_error_deg"]
    res = mon.result
    ev = res["ra_event"][0, :, 0]
    k = np.nonzero(ev == EVENT_TRIP)[0]
    assert k.size >= 1
    t_trip = res.t[k[0]] - 4.0  # the fault at t_fault = 4 s
    assert 0.0 < t_trip <= ASSURANCE_POLICY["stale_time"] + 2 * (1 / 400)
    assert int(res["ra_reason"][0, k[0], 0]) & REASON_STALE
    assert np.all(res["ra_gain"][0, k[0] + 41 :, 0] == 0.0)  # 0.1 s ramp at 400 Hz: off


def test_a_motor_loss_never_trips_and_keeps_the_whole_benefit():
    plain = run_autopilot(_ap(scheme="l1", fault="motor_loss"))
    mon = run_autopilot(_ap(scheme="l1", fault="motor_loss", assurance=True))
    assert not (mon.result["ra_event"][0, :, 0] == EVENT_TRIP).any()
    for key in ("max_tilt_error_deg", "horizontal_drift_m"):
        assert mon.metrics[key] == pytest.approx(plain.metrics[key], rel=1e-9)


def test_nominal_flight_with_imu_noise_does_not_trip():
    sc = _ap(scheme="l1", sensors=True, assurance=True)
    out = run_autopilot(sc)
    assert out.result.status[0] == "ok"
    assert not (out.result["ra_event"][0, :, 0] == EVENT_TRIP).any()
    asr = scenario_assurance(sc)
    assert "calibration flights" in asr.origin and np.all(np.isfinite(asr.error_max))


def test_the_safety_table_pairs_the_runs_and_names_bad_families():
    # two nominal-vehicle runs of the motor-loss family: the three variants fly the same winds;
    # nothing fails, the monitors never trip, so the whole benefit is kept
    from adaptflight.errors import ParameterError
    from adaptflight.scenarios.safety import safety_campaign, safety_markdown, safety_rows

    camp = safety_campaign("ardupilot", families=["motor_loss"], schemes=("l1",), n_runs=2,
                           sample_vehicles=False)  # fmt: skip
    (row,) = safety_rows(camp)
    assert row["fail_baseline"] == row["fail_aug"] == row["fail_monitored"] == 0.0
    assert row["trips_per_hour"] == 0.0 and row["benefit_kept"] == pytest.approx(1.0)
    assert row["tilt_aug"] < 0.6 * row["tilt_baseline"]  # the augmentation's benefit
    assert "| motor_loss | l1 | 2 |" in safety_markdown([row], "ardupilot")
    with pytest.raises(ParameterError, match=r"families must be names of"):
        safety_campaign("px4", families=["meteor"], n_runs=1)


def test_the_safety_command_refuses_bad_input_before_any_flight(tmp_path):
    # bad input: named, exit 2, nothing flown (a bad --json path would otherwise be found after
    # an hour of flights) and nothing written
    from typer.testing import CliRunner

    from adaptflight.cli import app

    runner = CliRunner()
    for args, needle in (
        (["--json", str(tmp_path / "no" / "x.json")], "--json: cannot write in"),
        (["--json", str(tmp_path)], "is a directory"),
        (["--schemes", "baseline"], "schemes must be a non-empty selection"),
        (["--autopilot", "foo"], "autopilot must be one of"),
    ):
        res = runner.invoke(app, ["safety", "--runs", "1", *args])
        assert res.exit_code == 2, (args, res.output)
        assert needle in res.output, (args, res.output)
        assert "Traceback" not in res.output
        assert " + monitors" not in res.output and ": baseline" not in res.output
    assert list(tmp_path.iterdir()) == []
