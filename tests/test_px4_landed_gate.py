"""PX4's landed gate on the rate integrator and its first-sample filter reset, checked against the
firmware's own rules (expected values computed here, not from the model):

* ``MulticopterRateControl::Run`` calls ``RateControl::update(..., _maybe_landed || _landed)``,
  and ``RateControl::update`` integrates only ``if (!landed)``.
* ``MulticopterLandDetector.cpp`` @f9973e04 with the defaults (``LNDMC_TRIG_TIME`` 1 s, so each
  hysteresis a third of it; ``LNDMC_Z_VEL_MAX`` 0.25 m/s, ``LNDMC_XY_VEL_MAX`` 1.5 m/s,
  ``LNDMC_ROT_MAX`` 20 deg/s, ``MPC_LAND_SPEED`` 0.7 m/s, ``MPC_THR_MIN`` 0.12): ground contact
  needs thrust <= 0.12 + 0.3 (hover - 0.12), a commanded descent >= 0.9 x 0.7 m/s and
  |v_z| <= min(0.9 x 0.7 x 0.5, 0.25); maybe-landed needs thrust <= 0.12 + 0.1 (hover -
  0.12), no free fall, roll/pitch rate <= 20 deg/s and the ground-contact state; landed follows
  maybe-landed; free fall is a specific force below 2 m/s^2 for 0.3 s. ``LandDetector::Run``
  evaluates the four conditions on the previous states and then updates the four hystereses
  (true after the condition held a third of the trigger time, false at once), every 20 ms.
* ``VehicleAngularVelocity::ResetFilters``: the gyro low-pass starts at the first sample
  (``LowPassFilter2p::reset(x)`` sets both delay elements to ``x / (b0 + b1 + b2)``) and the
  angular acceleration at 0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptflight.controllers.baseline.px4 import PX4Multicopter, PX4RateControl
from adaptflight.controllers.baseline.px4_land import PX4LandDetector

NO = np.zeros((1, 3), bool)


def test_the_gate_holds_the_integrator():
    rc = PX4RateControl(i=(0.5, 0.5, 0.5), yaw_torque_cutoff=0.0)
    st = rc.init(1)
    sp = np.full((1, 3), 0.2)
    st, _, _ = rc.step(st, sp, np.zeros((1, 3)), NO, NO, landed=np.array([False]))
    flying = st["int"].copy()
    assert np.all(flying > 0)
    st2, _, _ = rc.step(st, sp, np.zeros((1, 3)), NO, NO, landed=np.array([True]))
    np.testing.assert_array_equal(st2["int"], flying)  # held
    st3, _, _ = rc.step(st, sp, np.zeros((1, 3)), NO, NO, landed=None)
    assert np.all(st3["int"] > flying)


def test_the_gyro_filter_starts_at_the_first_sample():
    # a vehicle already turning at 0.4 rad/s when the loop starts: no start-up transient in the
    # filtered rate and no D kick; P only, so tau = P (sp - w) on every tick
    rc = PX4RateControl(p=(0.15, 0.15, 0.2), i=(0, 0, 0), d=(0.003, 0.003, 0.0), ff=(0, 0, 0),
                        yaw_torque_cutoff=0.0)  # fmt: skip
    st = rc.init(1)
    w = np.full((1, 3), 0.4)
    for _ in range(20):
        st, tau, _ = rc.step(st, np.zeros((1, 3)), w, NO, NO)
        np.testing.assert_allclose(tau[0], -np.array([0.15, 0.15, 0.2]) * 0.4, rtol=1e-12)
    b0, b1, b2, a1, a2 = rc.gyro_filter.coefficients
    assert b0 + b1 + b2 == pytest.approx(1 + a1 + a2, rel=1e-12)  # unity DC gain: the reset holds


def _detector_times(ld, hover, *, throttle, vz=0.0, az=0.0, vz_sp=1.0, w=0.0, seconds=1.5):
    """Pass the detector ``seconds`` of constant inputs (the vertical velocity ``vz + az t``);
    the first time (s) each flag is true."""
    st = ld.init(1)
    first = {"ground_contact": None, "maybe_landed": None, "landed": None, "freefall": None}
    for n in range(int(round(seconds / ld.period)) + 1):
        t = n * ld.period
        st = ld.update(st, t, np.array([[0.0, 0.0, vz + az * t]]), np.array([vz_sp]),
                       np.array([throttle]), np.array([[w, 0.0]]), hover)  # fmt: skip
        for k in first:
            if first[k] is None and st[f"{k}_state"][0]:
                first[k] = round(t, 6)
    return first, st


def test_touchdown_sets_the_flags_in_the_firmwares_order_and_time():
    ld, hover = PX4LandDetector(), 0.5
    low = 0.12 + (hover - 0.12) * 0.1  # below the minimal thrust (and so the low thrust)
    first, st = _detector_times(ld, hover, throttle=low - 0.01)
    # 20 ms passes: ground contact requested at 0 s holds 1/3 s -> true at the 0.34 s pass;
    # maybe-landed is requested on the next pass (it reads the previous ground-contact state) and
    # is true 0.34 s later; landed likewise
    assert first["ground_contact"] == pytest.approx(0.34)
    assert first["maybe_landed"] == pytest.approx(0.70)
    assert first["landed"] == pytest.approx(1.06)
    assert first["freefall"] is None  # at rest the specific force is g
    assert ld.gate(st)[0]


@pytest.mark.parametrize(
    ("why", "kw"),
    [
        ("hover thrust", dict(throttle=0.5)),
        ("no commanded descent (climb-rate mode)", dict(throttle=0.1, vz_sp=0.0)),
        ("descending at 0.3 m/s > min(0.5 x 0.9 x 0.7, 0.25)", dict(throttle=0.1, vz=0.3)),
        ("rolling at 25 deg/s", dict(throttle=0.1, w=math.radians(25.0))),
        ("free fall: a = g, specific force 0 < 2 m/s^2", dict(throttle=0.05, az=9.81)),
    ],
)
def test_no_landing_without_every_condition(why, kw):
    first, st = _detector_times(PX4LandDetector(), 0.5, **kw)
    assert first["maybe_landed"] is None and first["landed"] is None, why
    assert not PX4LandDetector().gate(st)[0]
    if "free fall" in why:
        # the first pass has no earlier velocity (a = 0): requested at 0.02 s, true 0.3 s later
        assert first["freefall"] == pytest.approx(0.32)


def test_a_flying_vehicle_never_gates_and_a_landed_one_holds_its_integrator():
    # PX4Multicopter on the ground (outputs held at rest, a small roll rate error) commanded 1 m
    # down: the position loops wind the thrust down to zero, the detector lands the vehicle and the
    # rate integrator stops; a hovering vehicle (r = y) never gates
    from adaptflight.sim.compiled_parts import CompiledPX4Multicopter

    base = PX4Multicopter()
    fast = CompiledPX4Multicopter(base)
    y = np.zeros((2, 18))
    y[:, 9] = 0.05  # a small roll rate: the integrator has an error to integrate
    r = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0]])  # run 1: hold; run 0: go down
    sa, sb = base.init(2), fast.init(2)
    held_from, integ = None, []
    for k in range(4000):  # 4 s at 1 kHz
        sa, ua, ea = base.step(sa, k * base.ts, r, y)
        sb, ub, eb = fast.step(sb, k * base.ts, r, y)
        np.testing.assert_allclose(ub, ua, rtol=0, atol=1e-12)
        np.testing.assert_allclose(eb["rate_integral"], ea["rate_integral"], rtol=0, atol=1e-12)
        integ.append(ea["rate_integral"][:, 0].copy())
        if held_from is None and base.land_detector.gate(sa["land"])[0]:
            held_from = k
    integ = np.array(integ)
    assert held_from is not None and held_from < 3000
    assert not base.land_detector.gate(sa["land"])[1]  # the hovering run flies on
    assert np.all(integ[held_from + 1 :, 0] == integ[held_from, 0])  # held once landed
    assert integ[-1, 1] < integ[held_from, 1]  # the flying run kept integrating (-0.05 rad/s)
