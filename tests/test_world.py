"""The world the vehicle meets (issue 16): aerodynamics and wind, stuck motors, payloads,
battery sag, geometries. Expected numbers are analytic (stated per test) or the published
MIL-F-8785C Dryden spectra; tolerances are stated."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

from adaptflight.plants.quadrotor import Quadrotor6DOF, QuadrotorParams
from adaptflight.plants.quadrotor.aero import AeroParams
from adaptflight.signals import MotorLoss
from adaptflight.signals.events import MotorStuck, PayloadAttach, PayloadRelease
from adaptflight.signals.wind import (
    ConstantWind,
    DrydenTurbulence,
    OneMinusCosineGust,
    WindStep,
    WindSum,
    dryden_psd,
)
from adaptflight.vehicle.geometry import hex_x, octo_x, px4_quad_x, wrench_matrix

P = QuadrotorParams(mass=2.0, inertia=(0.02, 0.02, 0.04), k_thrust=8.5e-6, k_torque=1.4e-7,
                    damping=(0.0, 0.0, 0.0))  # fmt: skip
G = px4_quad_x(0.25)


def _deriv(plant, x=None, wind=(0.0, 0.0, 0.0)):
    st = plant.init(1, 0.01, 1)
    x = st["x"] if x is None else x
    args = plant._kernel_args(st["values"], np.array([wind], float), 0.0)
    from adaptflight.plants.quadrotor import six_dof_kernel as k

    return k.derivative(np.ascontiguousarray(x), np.ascontiguousarray(x[:, 12:]),
                        np.zeros((1, 6)), *args)  # fmt: skip


def test_frame_drag_is_quadratic_and_along_the_relative_wind():
    plant = Quadrotor6DOF(params=P, rotors=G, aero=AeroParams(c_d=(0.03, 0.03, 0.05)))
    for W in (2.0, 4.0):
        d = _deriv(plant, wind=(W, 0.0, 0.0))
        # at rest, airspeed -W x: D = -|v_a| c v_a = +c W^2 along the wind (north)
        assert d[0, 3] == pytest.approx(0.03 * W**2 / P.mass, rel=1e-12)
        assert d[0, 4] == pytest.approx(0.0, abs=1e-15)
    d = _deriv(plant, wind=(3.0, 4.0, 0.0))  # 5 m/s toward 53 deg: the force is along it
    assert d[0, 4] / d[0, 3] == pytest.approx(4.0 / 3.0, rel=1e-12)


def test_rotor_drag_is_linear_in_airspeed_and_rotor_speed():
    plant = Quadrotor6DOF(params=P, rotors=G, aero=AeroParams(k_d=8e-5))
    st = plant.init(1, 0.01, 1)
    om = st["x"][0, 12]
    for W in (1.0, 3.0):
        d = _deriv(plant, wind=(0.0, W, 0.0))
        # H_i = -Omega k_d v_i with v_i = -W y: sum over 4 rotors at hover speed
        assert d[0, 4] == pytest.approx(4 * om * 8e-5 * W / P.mass, rel=1e-12)


def test_blade_flapping_moment():
    plant = Quadrotor6DOF(params=P, rotors=G, aero=AeroParams(k_flap=1e-6))
    st = plant.init(1, 0.01, 1)
    om = st["x"][0, 12]
    d = _deriv(plant, wind=(2.0, 0.0, 0.0))
    # M_flap = sum Omega k_flap (v_i x e_z); v_i = (-2, 0, 0): moment about y = +2 k Omega each
    assert d[0, 10] == pytest.approx(4 * om * 1e-6 * 2.0 / 0.02, rel=1e-12)
    assert d[0, 9] == pytest.approx(0.0, abs=1e-15)


def test_steady_tilt_in_constant_wind_equals_the_drag_balance():
    # hover in a 6 m/s wind with frame drag only, position held by a simple PD on the wrench:
    # the vehicle settles tilted by atan(c W^2 / (m g)), nose up against a northward wind
    c, W = 0.04, 6.0
    plant = Quadrotor6DOF(params=P, rotors=G, aero=AeroParams(c_d=(c, c, c)),
                          wind=ConstantWind(speed=W))  # fmt: skip
    from adaptflight.controllers.baseline import PositionController
    from adaptflight.controllers.baseline.attitude3 import AttitudeCascade3
    from adaptflight.sim import Loop, SimConfig, simulate

    ctrl = PositionController(
        mass=P.mass, attitude=AttitudeCascade3(angle_index=(6, 7, 8), rate_index=(9, 10, 11))
    )
    loop = Loop(plant=plant, controller=ctrl,
                reference=lambda t: np.zeros((np.size(t), 4)) + [0, 0, -1.0, 0])  # fmt: skip
    res = simulate(loop, SimConfig(t_end=60.0, plant_rate=1000, engine="numpy"))
    theta = res["y"][0, -100:, 7].mean()
    assert theta == pytest.approx(math.atan(c * W**2 / (P.mass * 9.81)), rel=0.01)


def test_wind_models():
    ts = 0.01
    east = ConstantWind(speed=3.0, heading_deg=90)
    assert np.allclose(east.step(east.init(2, ts), 0.0)[1], [[0, 3, 0]] * 2, atol=1e-15)
    s = WindStep(time=1.0, speed=np.array([1.0, 2.0]))
    st = s.init(2, ts)
    assert np.all(s.step(st, 0.99)[1] == 0) and np.allclose(s.step(st, 1.0)[1][:, 0], [1, 2])
    g = OneMinusCosineGust(time=2.0, duration=1.0, amplitude=4.0)
    gs = g.init(1, ts)
    # A/2 (1 - cos(2 pi x)): peak A at mid-gust, 0 at its ends
    assert g.step(gs, 2.5)[1][0, 0] == pytest.approx(4.0)
    assert g.step(gs, 2.0)[1][0, 0] == pytest.approx(0.0) and g.step(gs, 3.5)[1][0, 0] == 0.0
    tot = WindSum((ConstantWind(speed=1.0), g))
    assert tot.step(tot.init(1, ts), 2.5)[1][0, 0] == pytest.approx(5.0)


def test_dryden_spectra_and_variance_against_mil_f_8785c():
    # Welch PSD of 20 runs x 600 s at 50 Hz vs the analytic one-sided PSD: band-averaged ratio
    # within 10 %, every Welch bin within 35 % (the estimator's own scatter at 20 averages)
    d = DrydenTurbulence(w20=10.0, mean_speed=5.0, altitude=10.0, seed=1)
    fs, n, N = 50, 20, 30000
    st = d.init(n, 1 / fs)
    rec = np.zeros((n, N, 3))
    for k in range(N):
        st, w = d.step(st, k / fs)
        rec[:, k] = w
    sc = d.scales
    comps = [(sc["L_u"], sc["sigma_u"], True), (sc["L_v"], sc["sigma_v"], False),
             (sc["L_w"], sc["sigma_w"], False)]  # fmt: skip
    for c, (L, sig, lon) in enumerate(comps):
        x = rec[:, :, c] - (5.0 if c == 0 else 0.0)
        f, Pw = welch(x, fs=fs, nperseg=4096, axis=1)
        ratio = Pw.mean(0) / (dryden_psd(2 * np.pi * f, L, sig, 5.0, lon) * 2 * np.pi)
        band = (f > 0.02) & (f < 5.0)
        assert ratio[band].mean() == pytest.approx(1.0, abs=0.1)
        assert np.all(np.abs(ratio[band] - 1) < 0.35)
    assert rec[:, :, 2].std() == pytest.approx(sc["sigma_w"], rel=0.05)  # sigma_w = 0.1 W20
    # one stream per run, independent of the batch size: run 1 of 2 and of 4 are the same
    d2 = DrydenTurbulence(w20=10.0, mean_speed=5.0, seed=1)
    s2, s4 = d2.init(2, 1 / fs), d2.init(4, 1 / fs)
    for k in range(3):
        s2, w2 = d2.step(s2, k / fs)
        s4, w4 = d2.step(s4, k / fs)
    assert np.array_equal(w2[1], w4[1]) and not np.array_equal(w4[1], w4[2])


def test_payload_moment_is_m_g_r():
    plant = Quadrotor6DOF(params=P, rotors=G)
    st = plant.init(1, 0.01, 1)
    st = plant.apply_event(st, PayloadAttach(time=0.0, mass=0.5, offset=(0.1, -0.05, 0.0)))
    v = st["values"]
    assert v["mass"][0] == pytest.approx(2.5)
    # inertia + m (|r|^2 - r_i^2): x gets m y^2, y gets m x^2, z gets m (x^2 + y^2)
    assert np.allclose(v["inertia"][0], [0.02 + 0.5 * 0.0025, 0.02 + 0.5 * 0.01,
                                         0.04 + 0.5 * 0.0125])  # fmt: skip
    d = _deriv_state(plant, st)
    # level, hover thrust of the old mass: the weight m g at r gives L = y m g, M = -x m g
    assert d[0, 9] * v["inertia"][0, 0] == pytest.approx(-0.05 * 0.5 * 9.81, rel=1e-12)
    assert d[0, 10] * v["inertia"][0, 1] == pytest.approx(-0.1 * 0.5 * 9.81, rel=1e-12)
    st = plant.apply_event(st, PayloadRelease(time=1.0))
    assert st["values"]["mass"][0] == pytest.approx(2.0)
    assert np.allclose(st["values"]["inertia"][0], P.inertia)


def _deriv_state(plant, st):
    from adaptflight.plants.quadrotor import six_dof_kernel as k

    x = st["x"]
    return k.derivative(x, np.ascontiguousarray(x[:, 12:]), np.zeros((1, 6)),
                        *plant._kernel_args(st["values"]))  # fmt: skip


def test_stuck_and_stopped_motor():
    plant = Quadrotor6DOF(params=P, rotors=G, command="motors", omega_max=1000.0)
    st = plant.init(1, 0.001, 2)
    om0 = st["x"][0, 12]
    st = plant.apply_event(st, MotorStuck(time=0.0, motor=1))
    st2 = plant.apply_event(st, MotorStuck(time=0.0, motor=2, speed=0.0))
    ref = plant.motor_reference(st2, np.full((1, 4), 0.9))
    assert ref[0, 0] == pytest.approx(om0) and ref[0, 1] == 0.0
    assert ref[0, 2] == pytest.approx(1000.0 * math.sqrt(0.9))  # the others follow commands


def test_thrust_decay_and_idle_speed():
    plant = Quadrotor6DOF(params=P, rotors=G, thrust_decay=0.01, omega_min=100.0,
                          command="motors", omega_max=1000.0)  # fmt: skip
    st = plant.init(1, 0.01, 1)
    assert plant._kernel_args(st["values"], None, 10.0)[3][0] == pytest.approx(0.9 * 8.5e-6)
    assert plant.motor_reference(st, np.zeros((1, 4)))[0, 0] == pytest.approx(100.0)


@pytest.mark.parametrize("geom", [hex_x(0.3), octo_x(0.35)])
def test_multirotor_geometries_are_balanced(geom):
    W = wrench_matrix(geom.xy, geom.spin, 1.0, 0.05)
    # equal speeds: thrust only, no moment (symmetric arms, balanced spin directions)
    assert np.allclose(W @ np.ones(geom.n_rotors), [geom.n_rotors, 0, 0, 0], atol=1e-12)
    assert np.linalg.matrix_rank(W) == 4


def test_motor_loss_event_on_a_hex_names_the_range():
    plant = Quadrotor6DOF(params=P, rotors=hex_x(0.3))
    st = plant.init(1, 0.01, 1)
    st = plant.apply_event(st, MotorLoss(time=0.0, motor=6, fraction=1.0))
    assert st["values"]["motor_effectiveness"][0, 5] == 0.0
    from adaptflight.errors import ParameterError

    with pytest.raises(ParameterError, match="MotorLoss.motor"):
        plant.apply_event(st, MotorLoss(time=0.0, motor=7, fraction=1.0))


@pytest.mark.parametrize(("sa", "sg"), [(0.05, 0.0), (0.0, 0.01), (0.1, 0.005)])
def test_mahony_error_statistics_match_the_complementary_filter(sa, sg):
    # at rest, the roll error is a first-order low-pass (bandwidth k_p) of the accelerometer
    # angle noise plus the integrated gyro noise: var = (s_a/g)^2 k_p dt/2 + s_g^2 dt/(2 k_p);
    # 200 runs x 5000 samples: the standard deviation within 5 %
    from adaptflight.controllers.estimation import Estimated, IMUModel, MahonyFilter

    class Hold:
        n_outputs = 4

        def init(self, n):
            return {}

        def step(self, st, t, r, y):
            return st, np.zeros((y.shape[0], 4)), {}

    dt, kp = 0.004, 2.0
    e = Estimated(controller=Hold(), imu=IMUModel(gyro_noise=sg, accel_noise=sa, heading_noise=None,
                                                  seed=3),
                  estimator=MahonyFilter(k_p=kp, k_i=0.0), ts=dt)  # fmt: skip
    n = 200
    st = e.init(n)
    y = np.zeros((n, 12))
    errs = []
    for k in range(6000):
        st, _, ex = e.step(st, k * dt, None, y)
        if k > 1000:
            errs.append(ex["attitude_est_error"][:, 0])
    pred = math.sqrt((sa / 9.81) ** 2 * kp * dt / 2 + sg**2 * dt / (2 * kp))
    assert np.std(errs) == pytest.approx(pred, rel=0.05)


def test_gyro_bias_is_estimated_by_the_integral_term():
    from adaptflight.controllers.estimation import Estimated, IMUModel, MahonyFilter

    class Probe:
        n_outputs = 4

        def init(self, n):
            return {}

        def step(self, st, t, r, y):
            return st, np.zeros((y.shape[0], 4)), {"rates": y[:, 9:12].copy()}

    e = Estimated(controller=Probe(), imu=IMUModel(gyro_noise=0.0, accel_noise=0.0,
                                                   heading_noise=0.0),
                  estimator=MahonyFilter(k_p=2.0, k_i=0.5), ts=0.01)  # fmt: skip
    st = e.init(1)
    st["bg"] = np.array([[0.02, -0.01, 0.005]])  # a constant gyro bias
    for k in range(6000):
        st, _, ex = e.step(st, k * 0.01, None, np.zeros((1, 12)))
    # the corrected rates the controller sees converge to the true (zero) rates
    assert np.abs(ex["rates"]).max() < 1e-4 and np.abs(ex["attitude_est_error"]).max() < 1e-3


def test_noisy_case_keeps_the_augmentations_advantage():
    from adaptflight.scenarios.cases import get_case, run_case

    b = run_case(get_case("px4-noisy-baseline")).metrics
    a = run_case(get_case("px4-noisy-l1pwc")).metrics
    assert a["max_tilt_error_deg"] < 0.65 * b["max_tilt_error_deg"]


def test_noise_family_scales_the_sensor_errors():
    from adaptflight.scenarios.autopilot import AutopilotScenario, run_family_batch

    sc = AutopilotScenario(autopilot="ardupilot", scheme="baseline", t_fault=1.0, t_end=3.0)
    out = run_family_batch(sc, "noise", [0.0, 1.0, 10.0, 100.0])
    tilt = out["max_tilt_error_deg"]
    assert tilt[0] == pytest.approx(0.0, abs=1e-9)  # no noise, no fault: it hovers level
    assert np.all(np.diff(tilt) > 0)  # worse sensors, larger attitude errors


def test_thesis_vehicle_payload_case():
    from adaptflight.scenarios.cases import get_case, run_case

    b = run_case(get_case("quad-payload-baseline")).metrics
    a = run_case(get_case("quad-payload-l1")).metrics
    # the L1 trims the payload's moment: a third of the baseline's drift or less
    assert a["horizontal_drift_m"] < b["horizontal_drift_m"] / 3


def test_six_dof_kernel_rk4_is_fourth_order():
    # the compiled RK4 of Quadrotor6DOF.advance (the only implementation of the dynamics): on a
    # tilted, spinning, translating state with a constant wrench, halving the sub-step cuts the
    # error against a 256-sub-step solution by 2^4 = 16 (asymptotic; accepted 13-19, measured
    # 17.3 / 16.6 / 16.3); a second-order rule would give about 4
    from adaptflight.plants.quadrotor import nominal_params

    plant = Quadrotor6DOF(params=nominal_params())

    def run(substeps, ts=0.01, t_end=0.5):
        st = plant.init(1, ts, substeps)
        st["x"][0, 3:12] = [1.0, 0.5, -0.3, 0.3, -0.2, 0.5, 1.0, -0.5, 0.8]
        u = np.array([[9.81, 0.02, -0.01, 0.005]])
        for _ in range(round(t_end / ts)):
            st = plant.advance(st, u, np.zeros((1, plant.n_disturbances)))
        return st["x"][0].copy()

    ref = run(256)
    err = [np.abs(run(s) - ref).max() for s in (1, 2, 4, 8)]
    ratios = [err[i] / err[i + 1] for i in range(3)]
    assert all(13.0 < r < 19.0 for r in ratios), ratios
