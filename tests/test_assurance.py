"""Runtime assurance (controllers.augment.assurance): the monitors and the fallback policy, tick by
tick against the rules the module states (expected sequences computed here from those rules:
persistence, a linear ramp of ``ts / ramp_time`` per tick, hysteresis at ``clear_ratio``, the
dwell, the latch), and inside ``Augmented``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptflight.controllers import Assurance, Augmented, AugmentedMRAC
from adaptflight.controllers.augment.assurance import (
    EVENT_LATCH,
    EVENT_OFF,
    EVENT_ON,
    EVENT_REENGAGE,
    EVENT_TRIP,
    MODE_DISENGAGED,
    MODE_ENGAGED,
    MODE_LATCHED,
    MODE_RAMP_OUT,
    REASON_AUTHORITY,
    REASON_ERROR,
    REASON_ESTIMATE_RATE,
    REASON_GUARD,
    reason_names,
)
from adaptflight.errors import ParameterError
from adaptflight.laws import AdaptiveLaw, IntervalProjection

TS = 0.01


def _drive(asr, e_seq, ua=0.0, n=1, **kw):
    """Step ``asr`` on a sequence of predictor errors (one per tick); the gains, events, modes
    and reasons of every tick."""
    st = asr.init(n)
    gains, events, modes, reasons = [], [], [], []
    for e in e_seq:
        st, g, info = asr.step(st, np.full((n, 1), ua), {"e": np.full((n, 1), e)}, **kw)
        gains.append(g[0])
        events.append(info["event"][0])
        modes.append(info["mode"][0])
        reasons.append(info["reason"][0])
    return np.array(gains), np.array(events), np.array(modes), np.array(reasons)


def test_a_short_spike_does_not_trip():
    asr = Assurance(ts=TS, error_max=1.0, trip_time=0.05)
    # 4 ticks over the bound (0.04 s < 0.05 s), then clear
    g, ev, _, _ = _drive(asr, [2.0] * 4 + [0.0] * 20)
    assert np.all(g == 1.0) and not ev.any()


def test_a_trip_ramps_the_gain_out_linearly_then_disengages():
    asr = Assurance(ts=TS, error_max=1.0, trip_time=0.03, ramp_time=0.1, reengage_time=10.0)
    g, ev, modes, reasons = _drive(asr, [0.0] * 5 + [5.0] * 40)
    k = 5 + 2  # the third tick over the bound: 0.03 s held
    assert ev[k] == EVENT_TRIP and reasons[k] == REASON_ERROR
    assert np.all(g[:k] == 1.0)
    # then ts / ramp_time = 0.1 per tick, from the trip tick on: no step in g u_a
    expected = np.maximum(1.0 - 0.1 * np.arange(1, 12), 0.0)
    np.testing.assert_allclose(g[k : k + 11], expected, atol=1e-12)
    assert np.max(np.abs(np.diff(g))) <= 0.1 + 1e-12
    off = k + 9  # ten decrements of 0.1, the first on the trip tick
    assert ev[off] == EVENT_OFF and modes[off] == MODE_DISENGAGED
    assert np.all(g[off:] == 0.0)
    assert reason_names(reasons[k]) == "prediction error"


def test_reengage_needs_the_clear_level_for_the_dwell_and_ramps_in():
    asr = Assurance(ts=TS, error_max=1.0, trip_time=0.0, ramp_time=0.05, clear_ratio=0.5,
                    reengage_time=0.2)  # fmt: skip
    # trip, then 0.7 (below the bound, above the clear level 0.5) for 1 s: stays off
    seq = [2.0] + [0.7] * 100 + [0.1] * 60
    g, ev, modes, _ = _drive(asr, seq)
    off = int(np.nonzero(ev == EVENT_OFF)[0][0])
    assert off == 4  # the trip tick and four ramp ticks of 0.2 (0.05 s / 0.01 s)
    assert np.all(g[off:101] == 0.0)
    back = int(np.nonzero(ev == EVENT_REENGAGE)[0][0])
    # clear from tick 101 on: the 20th clear tick (0.2 s) starts the ramp in
    assert back == 101 + 19
    on = int(np.nonzero(ev == EVENT_ON)[0][0])
    assert on == back + 5 and modes[on] == MODE_ENGAGED and g[on] == 1.0
    # the re-engage tick still at 0, then 0.2 per tick
    np.testing.assert_allclose(g[back : on + 1], [0.0, 0.2, 0.4, 0.6, 0.8, 1.0], atol=1e-12)


def test_a_trip_during_the_ramp_in_ramps_out_from_where_it_is():
    asr = Assurance(ts=TS, error_max=1.0, trip_time=0.0, ramp_time=0.1, reengage_time=0.0)
    seq = [2.0] + [0.0] * 12 + [2.0] + [0.0] * 3
    g, ev, _, _ = _drive(asr, seq)
    trips = np.nonzero(ev == EVENT_TRIP)[0]
    assert list(trips[:2]) == [0, 13]
    assert g[13] == pytest.approx(g[12] - 0.1)  # continues from the ramp-in's value


def test_the_last_allowed_trip_latches():
    asr = Assurance(ts=TS, error_max=1.0, trip_time=0.0, ramp_time=0.02, reengage_time=0.05,
                    max_trips=2)  # fmt: skip
    seq = ([2.0] + [0.0] * 15) * 4
    g, ev, modes, _ = _drive(asr, seq)
    assert (ev == EVENT_TRIP).sum() == 2 and (ev == EVENT_LATCH).sum() == 1
    last = int(np.nonzero(ev == EVENT_LATCH)[0][0])
    assert np.all(modes[last:] == MODE_LATCHED) and np.all(g[last:] == 0.0)


def test_every_monitor_trips_on_its_own_and_nan_is_a_trip():
    asr = Assurance(ts=TS, error_max=1.0, ua_max=0.5, estimate_rate_max=10.0, trip_time=0.0)
    n = 4
    st = asr.init(n)
    ua = np.array([[0.1], [0.9], [0.1], [0.1]])  # run 1: beyond authority
    e = np.array([[0.0], [0.0], [np.nan], [0.0]])  # run 2: a NaN error
    th0 = np.zeros((n, 2))
    st, _, _ = asr.step(st, ua, {"e": e, "theta": th0})
    th1 = th0.copy()
    th1[3, 1] = 0.2  # run 3: 0.2 in one tick = 20 / s
    st, _, info = asr.step(st, np.full((n, 1), 0.1), {"e": np.zeros((n, 1)), "theta": th1},
                           guard_code=np.array([4, 0, 0, 0]))  # fmt: skip
    r = info["reason"]
    assert r[0] == REASON_GUARD
    assert r[3] == REASON_ESTIMATE_RATE
    first = asr.init(n)
    _, _, info0 = asr.step(first, ua, {"e": e, "theta": th0})
    assert info0["reason"][1] == REASON_AUTHORITY and info0["reason"][2] == REASON_ERROR
    assert info0["event"][0] == 0


def test_bad_settings_are_refused_naming_the_parameter():
    for kw, match in (
        (dict(ts=0.0), r"ts"),
        (dict(ts=TS, error_max=-1.0), r"error_max"),
        (dict(ts=TS, clear_ratio=1.5), r"clear_ratio"),
        (dict(ts=TS, while_off="pause"), r"while_off.*run.*freeze.*reset"),
        (dict(ts=TS, max_trips=0), r"max_trips"),
        (dict(ts=TS, ramp_time=0.001), r"ramp_time"),
    ):
        with pytest.raises(ParameterError, match=match):
            Assurance(**kw)
    asr = Assurance(ts=TS, error_max=(1.0, 1.0))
    with pytest.raises(ParameterError, match=r"error_max.*one bound or 3"):
        asr.step(asr.init(1), np.zeros((1, 1)), {"e": np.zeros((1, 3))})


class _Const:
    """A baseline that outputs a constant."""

    n_outputs = 1

    def init(self, n):
        return {}

    def step(self, st, t, r, y):
        return st, np.full((y.shape[0], 1), 0.2), {}


def _mrac():
    return AugmentedMRAC(
        A=[[-1.0]], B=[[1.0]], L=[[-5.0]], ts=TS,
        theta_law=AdaptiveLaw(gamma=50.0, projection=IntervalProjection(low=-10.0, high=10.0)),
        lambda_law=AdaptiveLaw(gamma=5.0, projection=IntervalProjection(low=-0.9, high=0.9)),
    )  # fmt: skip


@pytest.mark.parametrize("while_off", ["reset", "freeze", "run"])
def test_inside_augmented_the_gain_scales_u_a_and_the_state_follows_the_policy(while_off):
    asr = Assurance(ts=TS, error_max=0.05, trip_time=0.0, ramp_time=0.05, reengage_time=100.0,
                    while_off=while_off)  # fmt: skip
    aug = Augmented(baseline=_Const(), adaptive=_mrac(), assurance=asr)
    ref = Augmented(baseline=_Const(), adaptive=_mrac())
    st, st0 = aug.init(1), ref.init(1)
    r = np.zeros((1, 1))
    snap = None
    ramped = 0
    for k in range(60):
        y = np.array([[0.5 * math.sin(0.3 * k)]])  # a state the model does not predict
        st, u, ex = aug.step(st, k * TS, r, y)
        st0, _, _ = ref.step(st0, k * TS, r, y)
        np.testing.assert_allclose(u, 0.2 + ex["ra_u_a"], rtol=0, atol=1e-15)
        if ex["ra_event"][0, 0] == EVENT_TRIP:
            held = ex["u_a"].copy()
        if ex["ra_mode"][0, 0] == MODE_RAMP_OUT:  # the trip tick's u_a, scaled down
            np.testing.assert_allclose(ex["ra_u_a"], ex["ra_gain"] * held, rtol=0, atol=1e-15)
            ramped += 1
        elif ex["ra_mode"][0, 0] == MODE_ENGAGED:
            np.testing.assert_array_equal(ex["ra_u_a"], ex["u_a"])
        if ex["ra_event"][0, 0] == EVENT_OFF:
            snap = k
            th = st["adaptive"]["theta"]["theta"].copy()
            if while_off == "reset":  # restarted from the design's initial estimates
                np.testing.assert_array_equal(th, _mrac().init(1)["theta"]["theta"])
        if snap is not None and k > snap + 1:
            now = st["adaptive"]["theta"]["theta"]
            if while_off in ("reset", "run"):
                assert not np.array_equal(now, th)  # keeps adapting
            else:
                np.testing.assert_array_equal(now, th)  # held
    assert snap is not None and ramped == 4  # 0.8 ... 0.2, then 0 on the OFF tick
    assert np.all(ex["ra_gain"] == 0.0)


def test_a_guard_fault_trips_at_once_and_leaves_no_false_rate_behind():
    # a NaN measurement for one tick: the input guard refuses it (u_a = 0, state kept) and the
    # assurance trips on REASON_GUARD alone; the estimates of the refused tick are not compared
    # with the last good ones, so no estimate-rate or stale reason follows
    from adaptflight.controllers import InputGuard

    asr = Assurance(ts=TS, estimate_rate_max=1e3, stale_time=0.05, trip_time=0.05,
                    ramp_time=0.02, reengage_time=0.05)  # fmt: skip
    aug = Augmented(baseline=_Const(), adaptive=_mrac(), guard=InputGuard(), assurance=asr)
    st = aug.init(1)
    r = np.zeros((1, 1))
    reasons, events = [], []
    for k in range(40):
        y = np.array([[np.nan if k == 10 else 0.1 * math.sin(0.5 * k)]])
        st, u, ex = aug.step(st, k * TS, r, y)
        reasons.append(int(ex["ra_reason"][0, 0]))
        events.append(int(ex["ra_event"][0, 0]))
        assert np.isfinite(u).all()
    assert events[10] == EVENT_TRIP and reasons[10] == REASON_GUARD
    assert all(r in (0, REASON_GUARD) for r in reasons)
    assert EVENT_REENGAGE in events[11:]  # clear after the dwell: back on
