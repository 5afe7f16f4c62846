"""Quadrotor plants (spec part 4 Sec. 17 items 1-5, 11, 12) and the conformance checker."""

import math

import numpy as np
import pytest

from adaptflight.controllers.baseline import (
    AttitudeCascade3,
    BacksteppingAttitude,
    CascadeAxisController,
    HoverController,
    RateController,
    SingleAxis,
)
from adaptflight.errors import ParameterError
from adaptflight.plants import LTIPlant, NonlinearPlant, dc8_short_period
from adaptflight.plants.quadrotor import (
    AttitudePlant3,
    PitchAxisPlant,
    Quadrotor6DOF,
    dcm_body_from_earth,
    euler_rate_matrix,
    euler_rate_matrix_inv,
    mixer_inverse,
    mixer_inverse_printed,
    mixer_matrix,
    nominal_params,
    rotor_positions,
)
from adaptflight.signals import MotorLoss, ParameterChange, Step
from adaptflight.sim import (
    ConformanceError,
    Loop,
    SimConfig,
    check_controller,
    check_plant,
    simulate,
)

P = nominal_params()


def test_frames():
    rng = np.random.default_rng(0)
    phi, th, psi = rng.uniform(-1, 1, (3, 20))
    T = dcm_body_from_earth(phi, th, psi)
    np.testing.assert_allclose(
        T @ np.swapaxes(T, 1, 2), np.broadcast_to(np.eye(3), T.shape), atol=1e-12
    )  # orthonormal (item 1)
    g = T @ np.array([0, 0, 1.0])
    np.testing.assert_allclose(
        g,
        np.stack([-np.sin(th), np.sin(phi) * np.cos(th), np.cos(phi) * np.cos(th)], 1),
        atol=1e-12,
    )
    np.testing.assert_allclose(
        euler_rate_matrix(phi, th) @ euler_rate_matrix_inv(phi, th),
        np.broadcast_to(np.eye(3), T.shape),
        atol=1e-12,
    )


def test_mixer_and_rotor_geometry():
    chi = mixer_matrix(P.k_thrust, P.k_torque, P.arm)
    np.testing.assert_allclose(
        chi @ mixer_inverse(P.k_thrust, P.k_torque, P.arm), np.eye(4), atol=1e-12
    )  # item 3
    # Eq. (11.32) as printed is not the inverse of Eq. (11.30): the yaw column signs of rotors 3
    # and 4 are swapped, so a yaw command would produce no yaw moment (docs/reproduction.md)
    printed = chi @ mixer_inverse_printed(P.k_thrust, P.k_torque, P.arm)
    assert printed[3, 3] == pytest.approx(0.0, abs=1e-12)
    assert abs(printed[1, 3]) > 1.0
    # item 4: r_i x (0, 0, -T_i) = (-y_i T_i, x_i T_i, 0) reproduces the L and M rows of chi
    pos = rotor_positions(P.arm)
    np.testing.assert_allclose(-pos[:, 1] * P.k_thrust, chi[1], rtol=1e-12)
    np.testing.assert_allclose(pos[:, 0] * P.k_thrust, chi[2], rtol=1e-12)
    # hover speed: Omega0 = 387.84 rad/s (ch. 14) within 0.5 % (item 3)
    om2 = mixer_inverse(P.k_thrust, P.k_torque, P.arm) @ [P.mass * P.g, 0, 0, 0]
    assert math.sqrt(om2[0]) == pytest.approx(387.84, rel=0.005)


def test_six_dof_hover_equilibrium():
    # item 2: m = 1.5, K_T = 2.4457e-5 (so that Omega0 = 387.84): |V'| < 1e-9 at hover
    p = P.with_(k_thrust=2.4457e-5)
    plant = Quadrotor6DOF(params=p)
    st = plant.init(2, 0.01, 10)
    assert st["x"][0, 12] == pytest.approx(387.84, rel=1e-3)
    u = np.tile([p.mass * p.g, 0.0, 0.0, 0.0], (2, 1))
    dx = plant.derivative(st["x"], plant.motor_reference(st, u), np.zeros((2, 6)), st["values"])
    assert np.abs(dx[:, 3:6]).max() < 1e-9
    assert np.abs(dx).max() < 1e-9


def test_motor_reaches_63_percent_at_tau():
    # item 5: Omega from 0 to a step Omega_ref reaches 63.2 % at t = tau (0.5 %)
    p = P.with_(tau_motor=0.05)
    plant = Quadrotor6DOF(params=p, x0=np.zeros(16))
    st = plant.init(1, 0.01, 50)
    target = 400.0
    u = (mixer_matrix(p.k_thrust, p.k_torque, p.arm) @ np.full(4, target**2))[None]
    for _ in range(5):  # 5 ticks of 0.01 s = tau
        st = plant.advance(st, u, np.zeros((1, 6)))
    assert st["x"][0, 12] / target == pytest.approx(1 - math.exp(-1), rel=0.005)


def test_motor_loss_reduces_one_thrust():
    plant = Quadrotor6DOF(params=P)
    st = plant.init(2, 0.01, 10)
    st2 = plant.apply_event(st, MotorLoss(time=0.0, motor=1, fraction=np.array([0.3, 0.0])))
    np.testing.assert_allclose(st2["values"]["motor_effectiveness"], [[0.7, 1, 1, 1], [1, 1, 1, 1]])


def test_single_axis_pole():
    # item 11: the open-loop rate pole is K A = -1.314 (1e-3) for the nominal pitch axis
    st = PitchAxisPlant(params=P).init(1, 0.01)
    Phi = st["PhiT"].T
    assert math.log(Phi[1, 1]) / 0.01 == pytest.approx(-1.314, abs=1e-3)


def test_three_axis_model_reduces_to_single_axes():
    # item 12: with f(omega) = 0 (one axis excited, the others at rest) the 3-axis model follows
    # the single-axis model (RK4 at 2 kHz vs exact discretisation: 1e-9)
    ref = math.radians(10)
    cfg = SimConfig(t_end=3.0)
    r3 = simulate(
        Loop(
            plant=AttitudePlant3(params=P),
            controller=AttitudeCascade3(u_sat=1.0),
            reference=lambda t: np.stack([0 * t, 0 * t + ref, 0 * t], 1),
        ),
        cfg,
    )
    r1 = simulate(
        Loop(
            plant=PitchAxisPlant(params=P),
            controller=CascadeAxisController(u_sat=1.0),
            reference=Step(amplitude=ref),
        ),
        cfg,
    )
    np.testing.assert_allclose(r3["y"][0, :, [1, 4]].T, r1["y"][0], atol=1e-9)
    assert np.abs(r3["y"][0, :, [0, 2, 3, 5]]).max() == 0.0


def test_pitch_parameter_change_event():
    plant = PitchAxisPlant(params=P)
    st = plant.init(2, 0.01)
    st2 = plant.apply_event(st, ParameterChange(time=0.0, name="inertia", factor=[1.0, 2.0]))
    np.testing.assert_allclose(st2["values"]["inertia"], [0.035, 0.07])
    with pytest.raises(ParameterError, match="ParameterChange.name must be one of"):
        plant.apply_event(st, ParameterChange(time=0.0, name="mass", value=1.0))


def test_hover_controller_climbs_to_1_m():
    res = simulate(
        Loop(
            plant=Quadrotor6DOF(params=P),
            controller=HoverController(),
            reference=lambda t: np.stack([np.ones_like(t), 0 * t, 0 * t, 0 * t], 1),
        ),
        SimConfig(t_end=6.0, plant_rate=500, log=("y",)),
    )
    assert -res["y"][0, -1, 2] == pytest.approx(1.0, abs=0.02)


SP = dc8_short_period()
PLANTS = [
    PitchAxisPlant(params=P),
    AttitudePlant3(params=P),
    Quadrotor6DOF(params=P),
    LTIPlant(A=SP.A, B=SP.B, C=SP.C, Lambda=0.5, theta=SP.thesis_uncertainty[0]),
    LTIPlant(A=SP.A, B=SP.B, C=SP.C, theta=[0.5, -1.0], psi=np.tanh),
    NonlinearPlant(f=lambda x, u, d: -(x**3) + u + d, n_states=1, n_inputs=1),
]
CONTROLLERS = [
    (CascadeAxisController(), 2, 1),
    (CascadeAxisController(prefilter_bandwidth=2 * math.pi), 2, 1),
    (RateController(), 2, 1),
    (AttitudeCascade3(), 6, 3),
    (AttitudeCascade3(prefilter_bandwidth=2 * math.pi), 6, 3),
    (HoverController(), 12, 4),
    (BacksteppingAttitude(model=nominal_params().attitude_model), 6, 3),
    (SingleAxis(controller=BacksteppingAttitude(model=nominal_params().attitude_model)), 2, 1),
]


@pytest.mark.parametrize("plant", PLANTS, ids=lambda p: type(p).__name__)
def test_builtin_plants_conform(plant):
    check_plant(plant)


@pytest.mark.parametrize("ctrl,n_y,n_r", CONTROLLERS, ids=lambda c: type(c).__name__)
def test_builtin_controllers_conform(ctrl, n_y, n_r):
    check_controller(ctrl, n_y, n_reference=n_r)


def test_checker_catches_hidden_state():
    class Leaky:
        n_outputs = 1
        calls = [0]

        def init(self, n_runs):
            return {}

        def step(self, state, t, r, y):
            self.calls[0] += 1
            return state, np.full((r.shape[0], 1), float(self.calls[0])), {}

    with pytest.raises(ConformanceError, match="dataclass"):
        check_controller(Leaky(), 2)


def test_six_dof_serial_and_parallel_rk4_are_the_same_arithmetic():
    # a few runs step on one thread (advance_serial), a large batch on the thread pool
    # (advance): the same per-run arithmetic, so each run's state is equal bit for bit
    import adaptflight.plants.quadrotor.six_dof as six

    n = 80
    assert n >= six._PARALLEL_MIN_RUNS
    rng = np.random.default_rng(3)
    inertia = rng.uniform(0.02, 0.04, (n, 3))
    st = Quadrotor6DOF(params=P, inertia=inertia).init(n, 0.01, 10)
    st["x"][:, 6:12] = rng.normal(0.0, 0.2, (n, 6))  # off hover: attitude and rates
    u = np.column_stack([P.mass * P.g * rng.uniform(0.9, 1.1, n), rng.normal(0, 0.05, (n, 3))])
    d = np.zeros((n, 6))
    batch = Quadrotor6DOF(params=P, inertia=inertia).advance(st, u, d)["x"]
    for i in range(3):  # single runs: the serial kernel
        one = Quadrotor6DOF(params=P, inertia=inertia[i : i + 1])
        s1 = one.init(1, 0.01, 10)
        s1["x"] = st["x"][i : i + 1].copy()
        np.testing.assert_array_equal(one.advance(s1, u[i : i + 1], d[i : i + 1])["x"],
                                      batch[i : i + 1])  # fmt: skip
