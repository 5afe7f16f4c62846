"""The physical envelope of every 6-DOF run from t = 0 (scenarios.envelope.ground_contact): a
vehicle that never leaves the ground, sinks through it, or turns upside down has crashed, with
null metrics and a failed exit, however finite its state stays."""

from __future__ import annotations

import numpy as np
import pytest

from adaptflight.scenarios import envelope
from adaptflight.scenarios.cases import get_case, run_case, with_overrides
from adaptflight.sim import SimResult


def _result(z, phi=None, theta=None, dt=0.01):
    """A one-run SimResult with the 12-state output's z (NED) and attitude."""
    n = len(z)
    y = np.zeros((1, n, 12))
    y[0, :, 2] = z
    if phi is not None:
        y[0, :, 6] = phi
    if theta is not None:
        y[0, :, 7] = theta
    return SimResult(t=np.arange(n) * dt, signals={"y": y}, status=np.array(["ok"]),
                     failed_at=np.array([np.nan]), metrics={}, metadata={})  # fmt: skip


def test_each_rule_of_the_envelope():
    t = np.arange(300) * 0.01
    climb = -np.minimum(t, 1.0)  # airborne by 0.05 s, holds 1 m
    assert envelope.ground_contact(_result(climb)).status[0] == "ok"
    # back to the ground after flying: crashed when z reaches 0 (the rule before t = 0 rules)
    back = np.where(t < 2.0, climb, 0.0)
    r = envelope.ground_contact(_result(back))
    assert r.status[0] == "crashed" and r.failed_at[0] == pytest.approx(2.0)
    # sinks through the ground from the start (a payload it cannot lift): crashed at 0.1 m
    sink = 0.5 * 9.81 * t**2
    r = envelope.ground_contact(_result(sink))
    first = t[np.argmax(sink > envelope.BELOW_GROUND)]
    assert r.status[0] == "crashed" and r.failed_at[0] == pytest.approx(first)
    # upside down (tilt = arccos(cos phi cos theta) > 90 deg), even with the altitude held
    phi = np.where(t > 1.5, 2.0, 0.0)
    r = envelope.ground_contact(_result(climb, phi=phi))
    assert r.status[0] == "crashed" and r.failed_at[0] == pytest.approx(t[np.argmax(t > 1.5)])
    # 80 deg of roll and 80 of pitch is inside (tilt arccos(cos^2 80 deg) = 88.3 deg); 100 deg
    # of roll is outside
    tilted = np.full(t.size, np.radians(80.0))
    assert envelope.ground_contact(_result(climb, phi=tilted, theta=tilted)).status[0] == "ok"
    r = envelope.ground_contact(_result(climb, phi=np.full(t.size, np.radians(100.0))))
    assert r.status[0] == "crashed"
    # resting on the ground (never 5 cm up) past AIRBORNE_BY: crashed at AIRBORNE_BY
    r = envelope.ground_contact(_result(np.zeros(t.size)))
    assert r.status[0] == "crashed" and r.failed_at[0] == pytest.approx(envelope.AIRBORNE_BY)
    # a run shorter than AIRBORNE_BY is not judged on taking off
    assert envelope.ground_contact(_result(np.zeros(50))).status[0] == "ok"


@pytest.mark.parametrize(
    "cid, overrides",
    [
        # a motor lost at t = 0: the x500 flips and falls (before: ok, 134 deg of tilt)
        ("px4-motorloss-l1", {"scenario.t_fault": 0.0, "scenario.loss": 1.0}),
        # 100 kg at t = 0: it never lifts off and sinks (before: ok, 122 m "below" the ground)
        (
            "px4-motorloss-baseline",
            {"scenario.fault": "payload", "scenario.payload_mass": 100.0, "scenario.t_fault": 0.0},
        ),  # fmt: skip
        # the thesis vehicle with 90 % of motor 1's thrust lost at t = 0
        ("quad-thrustloss-l1", {"scenario.t_loss": 0.0, "scenario.loss": 0.9}),
    ],
    ids=["motor-at-0", "payload-at-0", "thesis-motor-at-0"],
)
def test_a_flight_that_fails_from_the_start_is_crashed(cid, overrides):
    ov = {**overrides, "scenario.t_end": 4.0}
    res = run_case(with_overrides(get_case(cid), ov))
    assert res.status == "crashed", res.status
    assert all(np.all(np.isnan(v)) for v in res.metrics.values() if np.ndim(v) == 0)
    # the same case as registered, shortened, stays ok
    assert run_case(with_overrides(get_case(cid), {"scenario.t_end": 8.0})).status == "ok"


def test_a_batch_stops_once_every_run_has_failed():
    # the printed-sign L1 DC-8 loop (positive feedback, Sec. 10.3 erratum) diverges at 0.51 s:
    # the batch stops there instead of simulating the 20 s horizon (73 s -> about 3 s here),
    # its later log rows are NaN and the metadata says when it stopped
    from adaptflight.scenarios import DC8Scenario, run_dc8

    out = run_dc8(DC8Scenario(design="l1", sign="printed", t_end=20.0))
    res = out.result
    assert list(res.status) == ["diverged"]
    assert res.metadata["stopped_at"] == pytest.approx(res.failed_at[0])
    y = res["y"][0, :, 0]
    after = res.t > res.failed_at[0] + 0.01
    assert np.isnan(y[after]).all() and np.isfinite(y[~after][: int(0.4 * y.size / 20)]).all()
    # a batch with a run still flying simulates to the end
    assert "stopped_at" not in out.nominal.metadata
