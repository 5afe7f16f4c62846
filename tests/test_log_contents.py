"""Log contents are checked before analysis (adaptflight.io.ulog): repeated or decreasing
timestamps and non-finite samples are cut out and reported, a log left with nothing usable is
refused with the reason, and nothing reaches a third-party numerical error. The damage is
applied to a parsed public PX4 log (shared/data/ulog, pyulog's test data) in memory."""

from __future__ import annotations

import numpy as np
import pytest
from logdata import ULOGS, need_ulog

from adaptflight.io.params import ParamFileError
from adaptflight.io.ulog import clean_samples, rate_log_of

LOG = ULOGS / "sample_px4_events.ulg"


@pytest.fixture()
def parsed():
    log = need_ulog("sample_px4_events.ulg")
    from pyulog import ULog

    return ULog(str(log))


def _topic(ulog, name):
    return next(d for d in ulog.data_list if d.name == name and d.multi_id == 0)


def test_clean_samples_cuts_repeats_decreases_and_non_finite_values():
    t = np.array([10, 20, 20, 15, 30, 40, 50], dtype=np.uint64)  # unsigned: 15 - 20 would wrap
    v = np.array([[0.0], [1.0], [2.0], [3.0], [np.nan], [5.0], [6.0]])
    notes = []
    tc, vc = clean_samples(t, v, "x", notes)
    assert tc.tolist() == [10.0, 20.0, 40.0, 50.0] and vc[:, 0].tolist() == [0.0, 1.0, 5.0, 6.0]
    assert notes == ["x: 2 samples with a repeated or decreasing timestamp cut out",
                     "x: 1 non-finite samples cut out"]  # fmt: skip


def test_a_clean_log_has_no_notes(parsed):
    log = rate_log_of(parsed, LOG)
    assert log.notes == () and log.duration > 10.0


def test_nan_samples_and_a_backwards_jump_are_cut_and_reported(parsed):
    av = _topic(parsed, "vehicle_angular_velocity")
    av.data["xyz[0]"] = av.data["xyz[0]"].astype(float)
    av.data["xyz[0]"][100:110] = np.nan  # ten NaN gyro samples
    ts = _topic(parsed, "vehicle_torque_setpoint")
    ts.data["timestamp"] = ts.data["timestamp"].copy()
    ts.data["timestamp"][200:205] = ts.data["timestamp"][100]  # five samples back in time
    log = rate_log_of(parsed, LOG)
    assert any("10 non-finite samples" in n for n in log.notes)
    assert any("5 samples with a repeated or decreasing timestamp" in n for n in log.notes)
    assert np.isfinite(log.rates).all() and np.isfinite(log.torque_sp).all()


def test_constant_timestamps_are_refused_with_the_reason(parsed):
    # every timestamp equal: was ZeroDivisionError in the median logging rate
    ts = _topic(parsed, "vehicle_torque_setpoint")
    ts.data["timestamp"] = np.full_like(ts.data["timestamp"], ts.data["timestamp"][0])
    with pytest.raises(
        ParamFileError, match="fewer than 10 usable samples.*repeated or decreasing"
    ):
        rate_log_of(parsed, LOG)


def test_a_timestamp_jump_is_refused_before_any_allocation(parsed):
    # one sample 100 days late (an unsigned wrap of a damaged log): was MemoryError, 134 TiB
    for name in ("vehicle_angular_velocity", "vehicle_torque_setpoint", "vehicle_thrust_setpoint"):
        d = _topic(parsed, name)
        d.data["timestamp"] = d.data["timestamp"].copy()
        d.data["timestamp"][-1] = d.data["timestamp"][-2] + np.uint64(100 * 86400 * 10**6)
    with pytest.raises(ParamFileError, match=r"timestamps span .* h \(at most 24 h"):
        rate_log_of(parsed, LOG)
