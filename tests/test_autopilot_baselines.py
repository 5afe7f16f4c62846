"""PX4 and ArduPilot baselines against hand-derived expectations (issue 12).

Every expected number is derived in the test from the firmware's equation it checks (the source
file is cited in each module's docstring: PX4 ``rate_control.cpp``, ``AttitudeControl.cpp``,
``ControlAllocationPseudoInverse.cpp``, ``ControlAllocationSequentialDesaturation.cpp``;
ArduPilot ``AC_PID.cpp``, ``control.cpp`` (sqrt_controller), ``AP_MotorsMatrix.cpp``), or is a
published value (PX4's legacy quad-X mixer roll/pitch scale 0.707107, ArduPilot's normalised
factors 0.5). Tolerances are floating-point round-off unless stated.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptflight.controllers import Allocated
from adaptflight.controllers.baseline.ardupilot import (
    APAttitudeControl,
    APMotorsMatrix,
    APRatePID,
    sqrt_controller,
)
from adaptflight.controllers.baseline.filters import Butterworth2, alpha_lowpass
from adaptflight.controllers.baseline.px4 import PX4Allocator, PX4AttitudeControl, PX4RateControl
from adaptflight.errors import ParameterError
from adaptflight.plants.quadrotor import Quadrotor6DOF, QuadrotorParams, mixer_matrix
from adaptflight.quaternion import quat_from_euler
from adaptflight.vehicle.geometry import hex_x, px4_quad_x, thesis_quad_x, wrench_matrix

F = np.zeros((1, 3), bool)


def _px4(**kw):
    base = dict(p=(0, 0, 0), i=(0, 0, 0), d=(0, 0, 0), ff=(0, 0, 0), gyro_cutoff=0.0,
                dgyro_cutoff=0.0, yaw_torque_cutoff=0.0, rate=1000)  # fmt: skip
    return PX4RateControl(**{**base, **kw})


# -- filters ------------------------------------------------------------------------------------


def test_butterworth_unit_dc_gain_and_half_power_at_cutoff():
    # bilinear transform with pre-warping: |H| = 1 at DC and exactly 1/sqrt(2) at f_c
    f = Butterworth2(1000, 40.0)
    b0, b1, b2, a1, a2 = f.coefficients
    for w, want in ((0.0, 1.0), (2 * math.pi * 40.0 / 1000, 1 / math.sqrt(2))):
        zi = np.exp(-1j * w)
        h = (b0 + b1 * zi + b2 * zi**2) / (1 + a1 * zi + a2 * zi**2)
        assert abs(h) == pytest.approx(want, rel=1e-12)
    st = f.init(1, 1)
    for _ in range(2000):  # step response settles at 1
        st, y = f.step(st, np.ones((1, 1)))
    assert y[0, 0] == pytest.approx(1.0, abs=1e-12)


def test_first_order_lowpass_step_response():
    # y_n = 1 - (1 - alpha)^n, alpha = dt / (dt + 1/(2 pi f))
    a = alpha_lowpass(20.0, 0.0025)
    assert a == pytest.approx(0.0025 / (0.0025 + 1 / (2 * math.pi * 20.0)), rel=1e-15)
    assert alpha_lowpass(0.0, 0.0025) == 1.0


# -- PX4 rate controller --------------------------------------------------------------------------


def test_px4_proportional_and_k_gain():
    rc = _px4(p=(0.15, 0.2, 0.3), k=(2.0, 1.0, 0.5))
    _, tau, _ = rc.step(rc.init(1), np.array([[0.1, 0.1, 0.1]]), np.zeros((1, 3)), F, F)
    assert np.allclose(tau, [[2 * 0.15 * 0.1, 0.2 * 0.1, 0.5 * 0.3 * 0.1]], rtol=1e-15)


def test_px4_integrator_step_with_i_factor_and_limit():
    rc = _px4(i=(0.2, 0.2, 0.2), k=(1.5, 1.5, 1.5), int_lim=(0.3, 0.3, 0.001))
    st = rc.init(1)
    e = 0.5  # rad/s: i_factor = 1 - (e / 400 deg/s)^2
    i_f = 1 - (e / math.radians(400)) ** 2
    for _ in range(10):
        st, tau, _ = rc.step(st, np.full((1, 3), e), np.zeros((1, 3)), F, F)
    # the torque of tick n uses the integral of ticks 0..n-1 (updated after the output)
    assert tau[0, 0] == pytest.approx(9 * i_f * 1.5 * 0.2 * e * 1e-3, rel=1e-12)
    assert st["int"][0, 0] == pytest.approx(10 * i_f * 1.5 * 0.2 * e * 1e-3, rel=1e-12)
    assert st["int"][0, 2] == pytest.approx(0.001)  # clipped at MC_YR_INT_LIM


def test_px4_integrator_freeze_at_saturation():
    rc = _px4(i=(1.0, 1.0, 1.0))
    st = rc.init(1)
    pos = np.array([[True, False, False]])
    for _ in range(5):
        st, _, _ = rc.step(st, np.array([[1.0, 1.0, -1.0]]), np.zeros((1, 3)), pos, F)
    assert st["int"][0, 0] == 0.0  # positive saturation: a positive error may not grow it
    assert st["int"][0, 1] > 0 and st["int"][0, 2] < 0
    st, _, _ = rc.step(st, np.array([[-1.0, 0, 0]]), np.zeros((1, 3)), pos, F)
    assert st["int"][0, 0] < 0  # ... but a negative one reduces it


def test_px4_derivative_on_measured_rate_and_feedforward():
    rc = _px4(d=(0.003, 0.003, 0.003), ff=(0.1, 0.2, 0.0), k=(2.0, 2.0, 2.0))
    st = rc.init(1)
    alpha = 3.0  # rad/s^2: a ramp in the measured rate
    for n in range(1, 4):
        st, tau, _ = rc.step(st, np.full((1, 3), 0.5), np.full((1, 3), alpha * n * 1e-3), F, F)
    # tau = -K D (d omega/dt) + FF omega_sp; FF is not scaled by K (MulticopterRateControl)
    assert np.allclose(tau, [[-2 * 0.003 * alpha + 0.05, -2 * 0.003 * alpha + 0.1, -0.018]])


def test_px4_yaw_torque_lowpass():
    rc = _px4(p=(0, 0, 1.0), yaw_torque_cutoff=2.0)
    a = alpha_lowpass(2.0, 1e-3)
    st = rc.init(1)
    for n in range(1, 6):
        st, tau, _ = rc.step(st, np.array([[0, 0, 1.0]]), np.zeros((1, 3)), F, F)
        assert tau[0, 2] == pytest.approx(1 - (1 - a) ** n, rel=1e-12)


def test_px4_rate_control_refuses_bad_cutoff():
    with pytest.raises(ParameterError, match="gyro_cutoff"):
        PX4RateControl(gyro_cutoff=600.0, rate=1000)
    with pytest.raises(ParameterError, match="rate"):
        PX4RateControl(rate=0)


# -- PX4 attitude controller ----------------------------------------------------------------------


def test_px4_attitude_pure_roll_and_yaw_weight():
    att = PX4AttitudeControl(p=(6.0, 5.0, 3.0), yaw_weight=0.5)
    q = quat_from_euler(np.zeros(1), np.zeros(1), np.zeros(1))
    roll = 0.2
    w = att.rate_setpoint(q, quat_from_euler(np.array([roll]), np.zeros(1), np.zeros(1)))
    # qe = rotation by roll about x: 2 Im(qe) = (2 sin(roll/2), 0, 0)
    assert np.allclose(w, [[6.0 * 2 * math.sin(roll / 2), 0, 0]], atol=1e-12)
    psi = 0.3
    w = att.rate_setpoint(q, quat_from_euler(np.zeros(1), np.zeros(1), np.array([psi])))
    # the yaw part is scaled by the weight, the gain divided by it: (P/w) 2 sin(w psi/2)
    assert np.allclose(w, [[0, 0, 3.0 / 0.5 * 2 * math.sin(0.5 * psi / 2)]], atol=1e-12)


def test_px4_attitude_rate_limit():
    att = PX4AttitudeControl(p=(6.0, 6.0, 3.0), rate_max=(1.0, 1.0, 1.0))
    q = quat_from_euler(np.zeros(1), np.zeros(1), np.zeros(1))
    w = att.rate_setpoint(q, quat_from_euler(np.array([1.0]), np.zeros(1), np.zeros(1)))
    assert w[0, 0] == pytest.approx(1.0)


# -- PX4 allocation -------------------------------------------------------------------------------


def test_px4_effectiveness_and_normalised_mix_of_quad_x():
    arm = 0.25
    al = PX4Allocator(rotors=px4_quad_x(arm), ct=6.5, km=0.05)
    a = arm / math.sqrt(2)
    E = al.effectiveness
    # column i: ct (p_i x (0,0,-1)) - ct km_i (0,0,-1); thrust ct (0,0,-1)
    assert np.allclose(E[:, 0], [-6.5 * a, 6.5 * a, 6.5 * 0.05, 0, 0, -6.5])
    assert np.allclose(E[:, 2], [6.5 * a, 6.5 * a, -6.5 * 0.05, 0, 0, -6.5])
    # PX4's legacy quad-X mixer: roll/pitch 0.707107, yaw 1, thrust 1 per motor
    assert np.allclose(np.abs(al.mix[:, :2]), math.sqrt(0.5), atol=1e-12)
    assert np.allclose(np.abs(al.mix[:, 2]), 1.0) and np.allclose(al.mix[:, 5], -1.0)
    # a unit normalised roll torque is 2 sqrt(2) ct |y| N m
    assert al.torque_per_unit[0] == pytest.approx(2 * math.sqrt(2) * 6.5 * a, rel=1e-12)


def test_px4_allocation_unsaturated_is_exact_and_saturation_is_flagged():
    al = PX4Allocator(rotors=px4_quad_x(0.25), ct=6.5, km=0.05)
    v = np.array([[0.5, 0.1, -0.05, 0.02]])
    flags, u, ex = al.allocate(al.init(1), v)
    got = (ex["thrust_linear"] @ al.effectiveness.T) * al.scale
    assert np.allclose(got[0, :3], v[0, 1:], atol=1e-12)
    assert np.allclose(-got[0, 5], 0.5, atol=1e-12) and not flags.any()
    flags, u, ex = al.allocate(al.init(1), np.array([[0.5, 2.0, 0.0, 0.0]]))
    assert flags[0, 0] == 1 and flags[0, 3:].sum() == 0  # roll positively saturated
    assert ex["unallocated"][0, 0] > 0 and np.all((u >= 0) & (u <= 1))


def test_px4_airmode_disabled_reduces_thrust_to_keep_roll():
    al = PX4Allocator(rotors=px4_quad_x(0.25), ct=6.5, km=0.05)
    _, _, ex = al.allocate(al.init(1), np.array([[0.95, 0.2, 0.0, 0.0]]))
    got = (ex["thrust_linear"] @ al.effectiveness.T) * al.scale
    # full roll kept (0.2 x 0.707 = 0.141 per motor), the thrust lowered so the top motor is 1
    assert got[0, 0] == pytest.approx(0.2, abs=1e-9)
    assert ex["thrust_linear"].max() == pytest.approx(1.0, abs=1e-9)
    assert -got[0, 5] == pytest.approx(1.0 - 0.2 * math.sqrt(0.5), abs=1e-9)


def test_px4_thrust_curve_inverse():
    al = PX4Allocator(rotors=px4_quad_x(0.25), thrust_curve=0.3)
    _, u, ex = al.allocate(al.init(1), np.array([[0.6, 0.05, 0.0, 0.0]]))
    t = ex["thrust_linear"]
    assert np.allclose(0.3 * u**2 + 0.7 * u, t, atol=1e-14)


def test_allocated_feeds_the_saturation_back_one_tick_later():
    al = PX4Allocator(rotors=px4_quad_x(0.25))

    class Probe:
        n_outputs = 4

        def init(self, n):
            return {}

        def step(self, st, t, r, y):
            return st, np.array([[0.5, 3.0, 0.0, 0.0]]), {"seen": y[:, -6:].copy()}

    c = Allocated(controller=Probe(), allocator=al)
    st = c.init(1)
    st, _, ex = c.step(st, 0.0, None, np.zeros((1, 12)))
    assert not ex["seen"].any()  # nothing saturated before the first allocation
    st, _, ex = c.step(st, 0.0, None, np.zeros((1, 12)))
    assert ex["seen"][0, 0] == 1.0  # the roll saturation of the previous tick


# -- ArduPilot ------------------------------------------------------------------------------------


def test_sqrt_controller_regions_and_continuity():
    p, a, dt = 4.5, 9.6, 0.0025
    lin = a / p**2  # the linear region ends here
    e = np.array([0.5 * lin, lin, 2.0, -2.0])
    out = sqrt_controller(e, p, a, 0.0)
    assert out[0] == pytest.approx(p * 0.5 * lin)
    assert out[1] == pytest.approx(p * lin)  # continuous: sqrt(2 a (lin - lin/2)) = a/p = p lin
    assert out[2] == pytest.approx(math.sqrt(2 * a * (2.0 - lin / 2)))
    assert out[3] == pytest.approx(-out[2])
    # never more than |error|/dt
    assert sqrt_controller(np.array([1e-4]), 1000.0, 0.0, dt)[0] == pytest.approx(1e-4 / dt)


def test_ap_rate_pid_terms():
    pid = APRatePID(p=(0.1, 0.1, 0.1), i=(0.2, 0.2, 0.2), d=(0.01, 0.0, 0.0), ff=(0.05, 0, 0),
                    imax=(0.5, 0.5, 0.0006), flt_t=(0, 0, 0), flt_e=(0, 0, 0), flt_d=(0, 0, 0),
                    rate=400)  # fmt: skip
    st = pid.init(1)
    dt = 1 / 400
    st, out, ff = pid.step(st, np.full((1, 3), 1.0), np.zeros((1, 3)), F)
    # first call resets the filters (error = target - measurement, D = 0); I updated first
    assert out[0, 0] == pytest.approx(0.1 * 1.0 + 0.2 * 1.0 * dt)
    assert ff[0, 0] == pytest.approx(0.05)
    st, out, _ = pid.step(st, np.full((1, 3), 1.0), np.full((1, 3), 0.5), F)
    # error 0.5: P 0.05, D 0.01 * (0.5 - 1)/dt, I two steps, yaw I clipped at IMAX
    assert out[0, 0] == pytest.approx(0.05 + 0.01 * (-0.5) / dt + 0.2 * dt * 1.5)
    assert st["integ"][0, 2] == pytest.approx(0.0006)


def test_ap_rate_pid_integrator_freeze_when_limited():
    pid = APRatePID(i=(1.0, 1.0, 1.0), rate=400)
    st = pid.init(1)
    lim = np.array([[True, True, False]])
    for _ in range(3):
        st, _, _ = pid.step(st, np.array([[1.0, -1.0, 1.0]]), np.zeros((1, 3)), lim)
    assert st["integ"][0, 0] == 0.0 and st["integ"][0, 1] == 0.0 and st["integ"][0, 2] > 0


def test_ap_error_filter_response():
    pid = APRatePID(p=(1.0, 1.0, 1.0), i=(0, 0, 0), d=(0, 0, 0), flt_e=(10.0, 10.0, 10.0),
                    flt_t=(0, 0, 0), rate=400)  # fmt: skip
    a = alpha_lowpass(10.0, 1 / 400)
    st = pid.init(1)
    st, out, _ = pid.step(st, np.zeros((1, 3)), np.zeros((1, 3)), F)  # reset at zero
    for n in range(1, 5):
        st, out, _ = pid.step(st, np.ones((1, 3)), np.zeros((1, 3)), F)
        assert out[0, 0] == pytest.approx(1 - (1 - a) ** n, rel=1e-12)


def test_ap_slew_limiter_off_by_default_and_bounded_when_on():
    for smax, check in ((0.0, lambda m: np.all(m == 1.0)), (2.0, lambda m: 0.1 <= m.min() < 1)):
        pid = APRatePID(p=(0.5, 0.5, 0.5), i=(0, 0, 0), d=(0, 0, 0), smax=(smax,) * 3, rate=400,
                        flt_t=(0, 0, 0), flt_e=(0, 0, 0))  # fmt: skip
        st = pid.init(1)
        mods = []
        for n in range(400):  # a 20 Hz square-wave error drives P fast
            e = 1.0 if (n // 10) % 2 else -1.0
            st, out, _ = pid.step(st, np.full((1, 3), e), np.zeros((1, 3)), F)
            mods.append(out[0, 0] / (0.5 * e))
        assert check(np.array(mods[5:]))


def test_ap_mixer_factors_and_roll_allocation():
    m = APMotorsMatrix(rotors=px4_quad_x(0.25), expo=0.0)
    f = m.factors
    assert np.allclose(np.abs(f["roll"]), 0.5) and np.allclose(np.abs(f["pitch"]), 0.5)
    # PX4 numbering 1 FR: roll factor cos(45 + 90 deg) normalised = -0.5, pitch +0.5
    assert f["roll"][0] == pytest.approx(-0.5) and f["pitch"][0] == pytest.approx(0.5)
    lim, s, ex = m.allocate(m.init(1), np.array([[0.5, 0.2, 0.0, 0.0]]))
    assert np.allclose(ex["thrust_rpyt"], 0.5 + 0.2 * f["roll"]) and not lim.any()
    lim, s, ex = m.allocate(m.init(1), np.array([[0.5, 3.0, 0.0, 0.0]]))
    assert lim[0, 0] and lim[0, 1]  # roll and pitch limited: full range used
    assert np.all((ex["thrust_rpyt"] >= -1e-12) & (ex["thrust_rpyt"] <= 1 + 1e-12))


def test_ap_thrust_expo_and_spin_range():
    m = APMotorsMatrix(rotors=px4_quad_x(0.25), expo=0.65, spin_min=0.15, spin_max=0.95)
    _, s, ex = m.allocate(m.init(1), np.array([[0.4, 0.0, 0.0, 0.0]]))
    # thrust = e s^2 + (1 - e) s; the ESC output s maps onto [spin_min, spin_max]
    assert np.allclose(0.65 * s**2 + 0.35 * s, 0.4, atol=1e-14)
    assert np.allclose(ex["actuator"], 0.15 + 0.8 * s)


def test_ap_yaw_headroom_limits_yaw():
    m = APMotorsMatrix(rotors=px4_quad_x(0.25), expo=0.0, yaw_headroom=0.2)
    f = m.factors
    # roll uses the whole range: no room for yaw but the MOT_YAW_HEADROOM floor (0.2)
    lim, _, ex = m.allocate(m.init(1), np.array([[0.5, 1.0, 0.0, 2.0]]))
    assert lim[0, 2]  # yaw limited
    y = ex["thrust_rpyt"][0]
    roll = y @ f["roll"] / (f["roll"] @ f["roll"])
    yaw = y @ f["yaw"] / (f["yaw"] @ f["yaw"])
    assert yaw / roll == pytest.approx(0.2 / 1.0, rel=1e-12)  # both scaled by the same rpy_scale


def test_ap_attitude_tilt_and_heading_split():
    att = APAttitudeControl(p=(4.5, 4.5, 4.5), accel_max=(0.0, 0.0, 0.0))
    q = quat_from_euler(np.zeros(1), np.zeros(1), np.zeros(1))
    e = att.attitude_error(q, quat_from_euler(np.array([0.1]), np.zeros(1), np.zeros(1)))
    # a pure tilt of the thrust vector by 0.1 rad about x: no heading error
    assert np.allclose(e, [[0.1, 0.0, 0.0]], atol=1e-12)
    e = att.attitude_error(q, quat_from_euler(np.zeros(1), np.zeros(1), np.array([0.2])))
    assert np.allclose(e, [[0.0, 0.0, 0.2]], atol=1e-12)  # a pure heading error
    e = att.attitude_error(q, quat_from_euler(np.array([0.1]), np.zeros(1), np.array([0.2])))
    # tilt axis turned by the target's yaw: (0.1 cos 0.2, 0.1 sin 0.2) to first order
    assert np.hypot(e[0, 0], e[0, 1]) == pytest.approx(0.1, rel=1e-9)
    w = att.rate_target(q, quat_from_euler(np.array([0.1]), np.zeros(1), np.zeros(1)))
    assert w[0, 0] == pytest.approx(4.5 * 0.1, rel=1e-9)  # linear law with accel_max = 0


# -- the plant's rotor geometry and motor commands ------------------------------------------------


def test_thesis_geometry_reproduces_chi():
    g = thesis_quad_x(0.28)
    W = wrench_matrix(g.xy, g.spin, 2.465e-5, 1.485e-6)
    assert np.allclose(W, mixer_matrix(2.465e-5, 1.485e-6, 0.28), rtol=1e-14, atol=0)


def test_hex_wrench_allocates_exactly_with_a_pseudo_inverse():
    p = QuadrotorParams()
    plant = Quadrotor6DOF(params=p, rotors=hex_x(0.3))
    st = plant.init(1, 0.01, 10)
    W = wrench_matrix(hex_x(0.3).xy, hex_x(0.3).spin, p.k_thrust, p.k_torque)
    u = np.array([[15.0, 0.1, -0.2, 0.05]])
    om2 = plant.motor_reference(st, u) ** 2
    assert np.allclose(om2 @ W.T, u, rtol=1e-12)


def test_motor_command_hover_holds_still():
    # T_i = T_max (f s^2 + (1 - f) s) = m g / n holds the vehicle at rest
    p = QuadrotorParams(mass=2.0, inertia=(0.02, 0.02, 0.04), k_thrust=8.5e-6, k_torque=1.4e-7)
    f, om_max = 0.4, 1000.0
    plant = Quadrotor6DOF(params=p, rotors=px4_quad_x(0.25), command="motors", omega_max=om_max,
                          thrust_curve=f)  # fmt: skip
    t_frac = p.mass * p.g / (4 * p.k_thrust * om_max**2)
    s = (-(1 - f) + math.sqrt((1 - f) ** 2 + 4 * f * t_frac)) / (2 * f)
    st = plant.init(1, 0.001, 2)
    for _ in range(200):
        st = plant.advance(st, np.full((1, 4), s), np.zeros((1, 6)))
    assert np.abs(st["x"][0, :12]).max() < 1e-9


def test_roll_moment_from_a_thrust_differential():
    # one extra Omega^2 on the FR rotor of PX4 quad X: L = -y K_T dO2, M = x K_T dO2
    p = QuadrotorParams(mass=2.0, inertia=(0.02, 0.03, 0.04), k_thrust=8.5e-6, k_torque=1.4e-7,
                        damping=(0.0, 0.0, 0.0))  # fmt: skip
    g = px4_quad_x(0.25)
    plant = Quadrotor6DOF(params=p, rotors=g)
    st = plant.init(1, 0.01, 1)
    x = st["x"].copy()
    x[0, 12] += 10.0
    om2 = x[0, 12] ** 2 - st["x"][0, 12] ** 2
    dx = plant.derivative(x, x[:, 12:], np.zeros((1, 6)), st["values"])
    a = 0.25 / math.sqrt(2)
    assert dx[0, 9] == pytest.approx(-a * p.k_thrust * om2 / 0.02, rel=1e-12)
    assert dx[0, 10] == pytest.approx(a * p.k_thrust * om2 / 0.03, rel=1e-12)
    assert dx[0, 11] == pytest.approx(p.k_torque * om2 / 0.04, rel=1e-12)  # CCW: +yaw


def test_px4_hex_allocation_is_exact_when_unsaturated():
    al = PX4Allocator(rotors=hex_x(0.3), ct=8.0, km=0.05)
    v = np.array([[0.5, 0.08, -0.05, 0.03]])
    _, _, ex = al.allocate(al.init(1), v)
    got = (ex["thrust_linear"] @ al.effectiveness.T) * al.scale
    assert np.allclose(got[0, :3], v[0, 1:], atol=1e-12) and got[0, 5] == pytest.approx(-0.5)


def test_px4_attitude_loop_runs_at_its_divider():
    # the rate setpoint is recomputed every 4th rate tick and held in between (250 Hz / 1 kHz)
    from adaptflight.controllers.baseline.position import PositionLoops
    from adaptflight.controllers.baseline.px4 import PX4Multicopter

    base = PX4Multicopter(attitude_divider=4, position=PositionLoops(ts=1e-3))
    st = base.init(1)
    y = np.zeros((1, 12))
    r = np.array([[1.0, 0.0, -1.0, 0.0]])  # a North step: the position loop tilts the vehicle
    seen = []
    for k in range(8):
        y[0, 6] = 0.01 * k  # the attitude moves every tick
        st, _, ex = base.step(st, k * 1e-3, r, y)
        seen.append(ex["rate_sp"][0].copy())
    for k in range(8):
        same = np.array_equal(seen[k], seen[k - 1]) if k else False
        assert same == (k % 4 != 0), k
