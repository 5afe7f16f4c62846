"""Truncated, corrupt and disarmed logs are detected and reported, never read silently.

Expected behaviour: the ULog framing (PX4's ``ulog_file_format.md``: a 16-byte header, then
messages of a 3-byte header and their declared payload) says a log was cut (its last message
declares more bytes than the file has) or holds bytes that are no ULog message; the reader then
warns with the usable span, or refuses where nothing usable remains. Whether the vehicle flew is
computed from the log's own topics; the expected fractions here are recomputed from the topics
with pyulog directly, not from the reader.
"""

from __future__ import annotations

import numpy as np
import pytest
from logdata import need_ulog

from adaptflight.io import load_vehicle
from adaptflight.io.params import ParamFileError, px4_baseline, read_ulog_params
from adaptflight.io.ulog import read_rate_log
from adaptflight.io.ulog_integrity import ulog_integrity


def _ulog(name):
    return need_ulog(name)


@pytest.mark.parametrize("name", ["sample.ulg", "sample_log_small.ulg", "sample_px4_events.ulg",
                                  "sample_logging_tagged_and_default_params.ulg"])  # fmt: skip
def test_the_shipped_logs_are_whole(name):
    r = ulog_integrity(_ulog(name))
    assert r.whole and r.parsed_to == r.size and r.messages > 1000


def test_a_truncated_log_is_reported_with_its_usable_span(tmp_path):
    # the case: the 68.8 s log cut to 300 KB was read as "4.5 s at 50 Hz" without a word
    src = _ulog("sample.ulg").read_bytes()
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(src[:300_000])
    r = ulog_integrity(cut)
    assert r.truncated and r.size == 300_000 and r.declared > r.left
    log = read_rate_log(cut)
    notes = " ".join(log.notes)
    assert "truncated" in notes and f"usable span: {log.duration:.1f} s" in notes
    # its parameters say so too
    _, _, rep = px4_baseline(read_ulog_params(cut), load_vehicle("x500"), rate=1000)
    assert any("truncated" in w for w in rep.warnings)


def test_random_bytes_after_a_valid_header(tmp_path):
    src = _ulog("sample.ulg").read_bytes()
    junk = tmp_path / "junk.ulg"
    junk.write_bytes(src[:16] + np.random.default_rng(0).bytes(200_000))
    r = ulog_integrity(junk)
    assert r.unreadable >= 190_000 and not r.whole
    with pytest.raises(ParamFileError, match="corrupt"):
        read_ulog_params(junk)


def test_corruption_in_the_middle_is_located(tmp_path):
    src = _ulog("sample_px4_events.ulg").read_bytes()
    bad = tmp_path / "mid.ulg"
    bad.write_bytes(src[:400_000] + b"\xff" * 5000 + src[400_000:])
    r = ulog_integrity(bad)
    # found where the bytes went in (the message they landed in ends just after them), and the
    # reader resynchronised on the next sync message: the rest of the log is read
    assert r.gaps and 400_000 <= r.gaps[0][0] <= 405_000 and r.parsed_to == r.size
    assert any("corrupt" in n for n in read_rate_log(bad).notes)


def _topic(path, name, field):
    from pyulog import ULog

    d = next(x for x in ULog(str(path), [name]).data_list if x.multi_id == 0)
    return d.data["timestamp"].astype(float), d.data[field]


def test_flying_is_the_logs_own_armed_and_landed_state():
    # the events log is landed most of the time (the issue: it passed the thrust-based flying
    # check); the reader's mask equals armed and not landed, held on its grid
    p = _ulog("sample_px4_events.ulg")
    log = read_rate_log(p)
    assert log.flying_source == "actuator_armed.armed and not vehicle_land_detected.landed"
    t_a, armed = _topic(p, "actuator_armed", "armed")
    t_l, landed = _topic(p, "vehicle_land_detected", "landed")
    t_u, _ = _topic(p, "vehicle_torque_setpoint", "xyz[0]")
    t_w, _ = _topic(p, "vehicle_angular_velocity", "xyz[0]")
    t_th, _ = _topic(p, "vehicle_thrust_setpoint", "xyz[2]")
    start = max(t_u[0], t_w[0], t_th[0])
    grid = start + np.arange(log.t.size) * 1e6 / log.rate

    def hold(t, v):
        return v[np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 1)]

    expected = (hold(t_a, armed) > 0) & ~(hold(t_l, landed) > 0)
    np.testing.assert_array_equal(log.flying, expected)
    assert 0.2 < expected.mean() < 0.5  # landed most of the log
    assert log.flying_segments()[0][1] - log.flying_segments()[0][0] == expected.sum()
