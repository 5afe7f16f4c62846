"""ArduPilot's attitude limits, slew limiter, P+D limit, derivative feed-forward and loop order,
checked against values computed here from the firmware's own equations (not from the model).

Sources, written out below where a test needs them:

* ``libraries/AC_AttitudeControl/AC_AttitudeControl.cpp`` @5ecd6a1c:
  ``thrust_heading_rotation_angles`` limits the heading error to
  ``min(inv_sqrt_controller(1 / ATC_RAT_YAW_P, ATC_ANG_YAW_P, a_h), 45 deg)`` with
  ``a_h = constrain(ATC_ACCEL_Y_MAX / 2, 10, 120 deg/s^2)``; ``attitude_controller_run_quat``
  sets the yaw rate target to the measured yaw rate above 60 deg of thrust error and blends
  ``gyro_z (1 - s) + w_z s``, ``s = 1 - (e - 30 deg) / 30 deg``, between 30 and 60 deg, ``s``
  being the yaw feed-forward's ``_feedforward_scalar``; ``ang_vel_limit`` scales roll and pitch
  together onto the ellipse of the two limits.
* ``libraries/AP_Math/control.cpp``: ``sqrt_controller(e, p, a) = sqrt(2 a (|e| - a/(2 p^2)))``
  beyond ``|e| > a / p^2``; ``inv_sqrt_controller(o, p, a) = a/(2 p^2) + o^2/(2 a)`` for
  ``|o| >= a / p``.
* ``libraries/Filter/SlewLimiter.cpp`` @0057b570 (``N_EVENTS`` 2, ``WINDOW_MS`` 300 of
  ``SlewLimiter.h``): transcribed as :func:`_firmware_slew` (lists and a clock, as the C++).
* ``libraries/AC_PID/AC_PID.cpp``: ``PDMX`` scales P and D by ``PDMX / |P + D|``;
  ``get_ff() = FF target + D_FF (target - target_last) / dt``.
* ``ArduCopter/Copter.cpp`` ``fast_loop``: ``rate_controller_run`` and ``motors_output`` run
  before ``update_flight_mode``, so the rate PIDs track the targets of the previous pass.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptflight.controllers.baseline.ardupilot import (
    APAttitudeControl,
    APRatePID,
    ArduCopter,
    ang_vel_limit,
)
from adaptflight.quaternion import quat_from_euler

R = math.radians
F = np.zeros((1, 3), bool)


def _q(roll=0.0, pitch=0.0, yaw=0.0):
    return quat_from_euler(np.array([roll]), np.array([pitch]), np.array([yaw]))


def _sqrt_ctrl(e, p, a):
    lin = a / p**2
    return p * e if abs(e) <= lin else math.copysign(math.sqrt(2 * a * (abs(e) - lin / 2)), e)


def test_a_90_deg_yaw_step_commands_what_the_firmware_commands():
    # Copter defaults: ATC_ANG_YAW_P 4.5, ATC_RAT_YAW_P 0.18, ATC_ACCEL_Y_MAX 27000 cdeg/s^2
    att = APAttitudeControl()
    a_h = min(max(R(270.0) / 2, R(10.0)), R(120.0))  # the heading controller's acceleration
    o = 1 / 0.18
    inv = a_h / (2 * 4.5**2) + o**2 / (2 * a_h)  # |o| >= a_h / p: the sqrt branch
    assert o >= a_h / 4.5
    hmax = min(inv, R(45.0))
    assert hmax == R(45.0)  # the 45 deg cap binds at the defaults
    assert att.heading_error_max(0.18) == pytest.approx(hmax, rel=1e-15)
    expected = _sqrt_ctrl(hmax, 4.5, a_h)
    w, s = att.command(_q(), _q(yaw=R(90.0)), np.zeros(1), 0.18)
    assert w[0, 2] == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(1.753, abs=5e-4)  # the figure
    assert abs(w[0, 0]) < 1e-12 and abs(w[0, 1]) < 1e-12 and s[0] == 1.0
    # without the limit (ATC_RAT_YAW_P 0: the firmware skips it) the full 90 deg is acted on
    w0 = att.rate_target(_q(), _q(yaw=R(90.0)))
    assert w0[0, 2] == pytest.approx(_sqrt_ctrl(R(90.0), 4.5, a_h), rel=1e-12)
    assert w0[0, 2] == pytest.approx(2.523, abs=5e-4)


def test_a_small_heading_error_is_not_limited():
    # a stiff yaw rate loop: inv_sqrt_controller(1/2, 4.5, a_h) is below 45 deg and binds
    att = APAttitudeControl()
    a_h = R(120.0)
    o = 0.5
    assert o >= a_h / 4.5
    hmax = a_h / (2 * 4.5**2) + o**2 / (2 * a_h)
    assert att.heading_error_max(2.0) == pytest.approx(hmax, rel=1e-12) and hmax < R(45.0)
    w, _ = att.command(_q(), _q(yaw=0.5 * hmax), np.zeros(1), 2.0)
    assert w[0, 2] == pytest.approx(_sqrt_ctrl(0.5 * hmax, 4.5, a_h), rel=1e-12)
    w, _ = att.command(_q(), _q(yaw=3 * hmax), np.zeros(1), 2.0)
    assert w[0, 2] == pytest.approx(_sqrt_ctrl(hmax, 4.5, a_h), rel=1e-12)


def test_above_60_deg_of_tilt_error_the_yaw_target_is_the_measured_yaw_rate():
    # at 70 deg of thrust error with a heading error as well: no yaw command beyond holding
    # the measured yaw rate (the firmware corrects the thrust vector first)
    att = APAttitudeControl()
    for gz in (0.0, 0.37):
        w, s = att.command(_q(), _q(roll=R(70.0), yaw=R(40.0)), np.full(1, gz), 0.18)
        assert w[0, 2] == gz and s[0] == 1.0  # _feedforward_scalar untouched above 60 deg
    err, tilt = att.rotation_angles(_q(), _q(roll=R(70.0), yaw=R(40.0)))
    assert tilt[0] == pytest.approx(R(70.0), rel=1e-12)
    # what the square-root law alone would command on that heading error
    assert abs(_sqrt_ctrl(err[0, 2], 4.5, R(120.0))) > 1.0


def test_between_30_and_60_deg_the_yaw_target_blends_to_the_measured_rate():
    # 45 deg of pure roll error, no heading error: s = 1 - (45 - 30)/30 = 0.5, so the yaw target
    # is 0.5 gyro_z + 0.5 * 0, and the yaw feed-forward is halved
    att = APAttitudeControl()
    w, s = att.command(_q(), _q(roll=R(45.0)), np.full(1, 0.4), 0.18)
    assert s[0] == pytest.approx(0.5, rel=1e-12)
    assert w[0, 2] == pytest.approx(0.2, rel=1e-9)
    w, s = att.command(_q(), _q(roll=R(20.0)), np.full(1, 0.4), 0.18)
    assert s[0] == 1.0 and abs(w[0, 2]) < 1e-12  # below 30 deg: untouched


def test_the_roll_pitch_rate_limit_is_an_ellipse():
    w = np.array([[3.0, 4.0, 5.0], [0.5, 0.5, -0.1]])
    out = ang_vel_limit(w, (1.0, 2.0, 1.0))
    n = math.hypot(3.0 / 1.0, 4.0 / 2.0)
    np.testing.assert_allclose(out[0], [3.0 / n, 4.0 / n, 1.0], rtol=1e-15)
    np.testing.assert_allclose(out[1], [0.5, 0.5, -0.1], rtol=0)  # inside: untouched
    # with only one of roll/pitch limited, each is clipped on its own
    np.testing.assert_allclose(ang_vel_limit(w, (1.0, 0.0, 0.0))[0], [1.0, 4.0, 5.0])
    att = APAttitudeControl(rate_max=(1.0, 2.0, 0.0), accel_max=(0.0, 0.0, 0.0))
    wt = att.rate_target(_q(), _q(roll=0.3, pitch=-0.4))
    v = wt[0, :2] / np.array([1.0, 2.0])
    assert np.hypot(*v) == pytest.approx(1.0, rel=1e-12)


def _firmware_slew(samples, dt, smax, tau=1.0, n_events=2, window_ms=300):
    """``SlewLimiter::modifier`` transcribed statement by statement from the C++, with the
    vehicle powered long before (the zeroed event times are ancient)."""
    boot = 10**7  # ms since boot at the first sample
    alpha = dt / (dt + 1 / (2 * math.pi * 10.0))  # LowPassFilterFloat at 10 Hz
    out = []
    f = last = 0.0
    pos_ev, neg_ev = [0] * n_events, [0] * n_events
    pi = ni = 0
    pos_st = neg_st = False
    max_pos = max_neg = 0.0
    t_pos = t_neg = 0
    osc = 0.0
    for k, sample in enumerate(samples):
        now = boot + int(math.floor(k * dt * 1000 + 1e-9))
        f += ((sample - last) / dt - f) * alpha
        last = sample
        decay = min(dt, tau) / tau
        if not pos_st and f > smax:
            pi = 0 if pi >= n_events else pi
            pos_ev[pi] = now
            pi += 1
            pos_st, neg_st = True, False
        if not neg_st and f < -smax:
            ni = 0 if ni >= n_events else ni
            neg_ev[ni] = now
            ni += 1
            neg_st, pos_st = True, False
        oldest = min([now, *pos_ev, *neg_ev])
        if f > max_pos:
            max_pos, t_pos = min(f, 10 * smax), now
        elif now - t_pos > window_ms:
            max_pos *= 1 - decay
        if f < -max_neg:
            max_neg, t_neg = min(-f, 10 * smax), now
        elif now - t_neg > window_ms:
            max_neg *= 1 - decay
        dec = 0.5 * (max_pos + max_neg)
        if now - oldest > (n_events + 1) * window_ms:
            dec *= math.exp(-0.001 * (now - oldest - (n_events + 1) * window_ms) / tau)
        attack = min(2 * decay, 1.0)
        osc = min((1 - attack) * osc + attack * dec, dec)
        out.append(smax / osc if osc > smax else 1.0)
    return np.array(out)


def _pid_mods(pid, errors):
    """Dmod per tick of a P-only PID driven by ``errors`` (target, zero measurement): the
    output over ``P error``; and the P+D the slew limiter saw (the previous tick's output)."""
    st = pid.init(1)
    mods, pds = [], []
    for e in errors:
        pds.append(st["pd_last"][0, 0])
        st, out, _ = pid.step(st, np.full((1, 3), e), np.zeros((1, 3)), F)
        mods.append(out[0, 0] / (pid.p[0] * e))
    return np.array(mods), np.array(pds)


def test_the_slew_limiter_is_the_firmwares():
    dt = 1 / 400
    pid = APRatePID(p=(0.5, 0.5, 0.5), i=(0, 0, 0), d=(0, 0, 0), smax=(2.0,) * 3, rate=400,
                    flt_t=(0, 0, 0), flt_e=(0, 0, 0), flt_d=(0, 0, 0))  # fmt: skip
    t = np.arange(1600) * dt
    errors = np.where(np.sin(2 * math.pi * 5.0 * t) >= 0, 1.0, -1.0)  # a 5 Hz square wave
    mods, pds = _pid_mods(pid, errors)
    ref = _firmware_slew(pds, dt, 2.0)
    np.testing.assert_allclose(mods, ref, rtol=1e-12, atol=1e-15)
    assert mods.min() >= 0.1 and mods[-1] < 0.5  # engaged, never below 10 % of the gain
    # it takes two exceedances of each sign: the first 0.2 s (one cycle) are untouched
    assert np.all(mods[: int(0.2 / dt)] == 1.0)
    # engages gradually (2 s^-1 attack): the modifier first falls below 0.5 after ~1 s
    first = np.argmax(mods < 0.5) * dt
    assert 0.4 < first < 1.2, first


def test_a_single_step_does_not_engage_the_slew_limiter():
    # one large exceedance (a setpoint step) is one event: SlewLimiter needs N_EVENTS of each
    # sign within the window, so the gain is never reduced
    pid = APRatePID(p=(0.5, 0.5, 0.5), i=(0, 0, 0), d=(0, 0, 0), smax=(2.0,) * 3, rate=400,
                    flt_t=(0, 0, 0), flt_e=(0, 0, 0), flt_d=(0, 0, 0))  # fmt: skip
    errors = np.concatenate([np.full(5, 0.01), np.full(800, 1.0)])
    mods, pds = _pid_mods(pid, errors)
    np.testing.assert_allclose(mods, _firmware_slew(pds, 1 / 400, 2.0), rtol=1e-12)
    assert np.all(mods == 1.0)


def test_pd_limit_and_derivative_feed_forward():
    dt = 1 / 400
    zero = (0.0, 0.0, 0.0)
    pid = APRatePID(p=(1.0, 1.0, 1.0), i=zero, d=(0.01, 0.01, 0.01), pdmax=(0.3, 0.0, 0.3),
                    d_ff=(0.02, 0.0, 0.0), ff=(0.1, 0.0, 0.0), flt_t=zero, flt_e=zero,
                    flt_d=zero)  # fmt: skip
    st = pid.init(1)
    st, out, ff = pid.step(st, np.full((1, 3), 0.2), np.zeros((1, 3)), F)
    assert out[0, 0] == pytest.approx(0.2) and ff[0, 0] == pytest.approx(0.1 * 0.2)  # reset
    st, out, ff = pid.step(st, np.full((1, 3), 1.0), np.zeros((1, 3)), F)
    P, D = 1.0 * 1.0, 0.01 * (1.0 - 0.2) / dt  # error 1, its rate of change
    assert out[0, 1] == pytest.approx(P + D, rel=1e-12)  # pitch: no limit
    assert out[0, 0] == pytest.approx(0.3, rel=1e-12)  # roll: |P + D| scaled to PDMX
    assert ff[0, 0] == pytest.approx(0.1 * 1.0 + 0.02 * (1.0 - 0.2) / dt, rel=1e-12)
    assert st["pd_last"][0, 0] == pytest.approx(0.3)  # the slew limiter sees the limited P+D


def test_the_rate_pids_track_the_previous_passs_targets():
    # Copter's fast_loop: rate_controller_run (the previous pass's target), motors_output (the
    # previous pass's throttle), then update_flight_mode; on the first tick both are this
    # tick's. P only on roll so the output reads the tracked target back.
    zero = (0.0, 0.0, 0.0)
    ac = ArduCopter(rate=APRatePID(p=(1.0, 0.0, 0.0), i=zero, d=zero, flt_t=zero, flt_e=zero,
                                   flt_d=zero))  # fmt: skip
    st = ac.init(1)
    targets, outs, thr = [], [], []
    rng = np.random.default_rng(0)
    for k in range(6):
        y = np.zeros((1, 12))
        y[0, 6:9] = rng.normal(0, 0.05, 3)  # attitude changes every tick
        y[0, 2] = rng.normal(0, 0.3)  # so does the altitude (the throttle)
        new, u, ex = ac.step(st, k * ac.ts, np.zeros((1, 4)), y)
        targets.append(new["rate_sp"][0, 0])
        outs.append(u[0, 1])
        thr.append((u[0, 0], new["throttle"][0]))
        st = new
    assert outs[0] == pytest.approx(targets[0])  # first tick: its own target
    for k in range(1, 6):
        assert outs[k] == pytest.approx(targets[k - 1], rel=1e-12)  # one pass late
        assert thr[k][0] == thr[k - 1][1]


def test_the_yaw_feed_forward_is_scaled_between_30_and_60_deg():
    # rate_controller_run: set_yaw_ff(get_ff() * _feedforward_scalar). Yaw FF only (P, I, D 0),
    # no target filter; the vehicle rolled 45 deg from a level target and yawing at 0.4 rad/s:
    # the yaw target is 0.5 x 0.4 (the blend) and its feed-forward 0.5 x FF x target
    zero = (0.0, 0.0, 0.0)
    ac = ArduCopter(rate=APRatePID(p=zero, i=zero, d=zero, ff=(0.0, 0.0, 0.1), flt_t=zero,
                                   flt_e=zero, flt_d=zero))  # fmt: skip
    y = np.zeros((1, 12))
    y[0, 6] = R(45.0)
    y[0, 11] = 0.4
    st = ac.init(1)
    _, u, ex = ac.step(st, 0.0, np.zeros((1, 4)), y)
    assert ex["rate_sp"][0, 2] == pytest.approx(0.2, rel=1e-9)
    assert u[0, 3] == pytest.approx(0.1 * 0.2 * 0.5, rel=1e-9)


def test_the_yaw_d_filter_defaults_to_20_hz():
    # AC_AttitudeControl_Multi.h @0074fbc9: _pid_rate_yaw's filt_D_hz is RPY_FILT_HZ (20)
    assert APRatePID().flt_d == (20.0, 20.0, 20.0)
    from adaptflight.io.params import AP_SCHEMA

    assert AP_SCHEMA["ATC_RAT_YAW_FLTD"].default == 20.0
