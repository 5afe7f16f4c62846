"""L1 performance bounds (Theorem 7.2.3), piecewise-constant design norms (Eq. (7.63)-(7.64)),
derivative-free MRAC (Sec. 6.2.8) and pseudo-control hedging (Sec. 6.4.2)."""

import control
import numpy as np
import pytest

from adaptflight.analysis.l1_design import (
    l1_filter,
    performance_bounds,
    pwc_design_norms,
    small_gain_condition,
)
from adaptflight.controllers import DirectMRAC
from adaptflight.errors import ParameterError
from adaptflight.laws import DerivativeFreeLaw, pseudo_control_hedge
from adaptflight.lti import l1_norm, lyapunov
from adaptflight.plants import LTIPlant
from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

A_N = np.array([[0.0, 1.0], [-1.0, -1.4]])
B_N = np.array([[0.0], [1.0]])


def test_performance_bounds_theorem_7_2_3():
    Cf = control.tf([10.0], [1.0, 10.0])
    pb = performance_bounds(
        A_N, B_N, Cf, L_theta=2.0, theta_max=1.5, delta=1.0, omega_bounds=(0.5, 1.5)
    )
    # Eq. (7.15) with d_theta = d_sigma = 0: 4 theta_max^2 + 4 Delta^2 + (omega_u - omega_l)^2
    assert pb.theta_m == pytest.approx(4 * 2.25 + 4 + 1.0)
    # Eq. (7.35): gamma_1 = ||C||/(1 - ||G|| L) sqrt(theta_m/lambda_min(P)), ||C||_L1 = 1 here
    lam = small_gain_condition(A_N, B_N, Cf, 2.0).lam
    P = lyapunov(A_N, np.eye(2))
    assert pb.gamma_1 == pytest.approx(
        l1_norm(Cf) / (1 - lam) * np.sqrt(14.0 / np.linalg.eigvalsh(P).min()), rel=1e-9
    )
    assert pb.state_bound(1e4) == pytest.approx(pb.state_bound(1e2) / 10)  # 1/sqrt(Gamma)
    with pytest.raises(ParameterError, match="c0 must be such that H_1"):
        performance_bounds(
            A_N,
            B_N,
            Cf,
            L_theta=2.0,
            theta_max=1.5,
            delta=1.0,
            omega_bounds=(0.5, 1.5),
            c0=[0.0, 1.0],
        )  # c0^T H = s/(...): zero at 0
    with pytest.raises(ParameterError, match="satisfying"):
        performance_bounds(A_N, B_N, Cf, L_theta=10.0, theta_max=5, delta=1, omega_bounds=(0.5, 1))


def test_pwc_design_norms_shrink_with_the_filter_bandwidth():
    # Sec. 7.2.4: a higher bandwidth of C(s) makes ||G_m||_L1 smaller (G_m = H_xm (1 - C))
    norms = [
        pwc_design_norms(A_N, B_N, [[1.0], [0.0]], [[1.0, 1.0]], l1_filter(1.0, K))
        for K in (5.0, 20.0, 80.0)
    ]
    gm = [n[0] for n in norms]
    assert gm[0] > gm[1] > gm[2] > 0
    assert all(np.isfinite(n[1]) for n in norms)


def test_derivative_free_mrac():
    with pytest.raises(ParameterError, match="alpha_1 must be of spectral norm < 1"):
        DerivativeFreeLaw(alpha_1=1.0, alpha_2=0.1, delay_samples=5)
    law = DerivativeFreeLaw(alpha_1=0.0, alpha_2=0.3, delay_samples=3)
    s = law.init(2, [0.5])
    psi, ePB = np.array([[1.0], [2.0]]), np.array([[0.1], [-0.2]])
    s = law.step(s, 0.01, psi, ePB)
    np.testing.assert_allclose(s["theta"][:, 0, 0], -0.3 * psi[:, 0] * ePB[:, 0])  # static law
    # tracking of a slowly varying uncertainty stays bounded (spec Sec. 6.9 (c))
    law = DerivativeFreeLaw(alpha_1=0.95, alpha_2=0.05, delay_samples=10)
    mrac = DirectMRAC(A_n=[[-2.0]], B=[[1.0]], K_r=[[2.0]], theta_law=law, kr0=[[2.0]], ts=0.01)
    plant = LTIPlant(A=[[-2.0]], B=[[1.0]], C=[[1.0]], theta=[1.0])
    res = simulate(
        Loop(
            plant=plant,
            controller=mrac,
            reference=lambda t: np.sin(0.5 * t),
            command=CommandPath(delay_samples=0),
        ),
        SimConfig(t_end=40.0),
    )
    assert np.all(np.isfinite(res["e"])) and np.abs(res["e"]).max() < 1.0


def test_pseudo_control_hedge():
    # Delta v = 0 for an ideal actuator; for a linear f_hat = a x + b u and a saturation,
    # Delta v = b (u - sat(u)) (spec Sec. 6.15)
    a, b = -1.0, 2.0

    def f_hat(x, xd, u):
        return a * x + b * u

    u = np.array([0.5, 3.0, -4.0])
    x = np.zeros(3)
    np.testing.assert_array_equal(pseudo_control_hedge(f_hat, x, x, u, u), 0.0)
    np.testing.assert_allclose(
        pseudo_control_hedge(f_hat, x, x, u, np.clip(u, -1, 1)), b * (u - np.clip(u, -1, 1))
    )


def test_actuator_recast_7_2_5():
    # spec Sec. 7.2 [D]: F = 1/(0.05 s + 1), omega in [0.8, 1.2] -> c = 1,
    # F - 1 = -tau s/(tau s + 1): impulse -delta + (1/tau) e^{-t/tau}, ||F - 1||_L1 = 2
    from adaptflight.analysis.l1_design import actuator_recast

    dm, ds = actuator_recast(control.tf([1.0], [0.05, 1.0]), 0.8, 1.2, rho_u=3.0, d_u=10.0)
    assert dm == pytest.approx(2 * 3.0, rel=1e-6) and ds == pytest.approx(2 * 10.0, rel=1e-6)
    with pytest.raises(ParameterError, match="0 < omega_l < omega_u"):
        actuator_recast(control.tf([1.0], [1.0, 1.0]), 1.2, 0.8, 1.0, 1.0)


def test_filter_check_eq_7_23():
    from adaptflight.analysis.l1_design import filter_check

    ok = filter_check(20.0, np.linspace(0.1, 2.0, 5))
    assert ok.ok and ok.worst_pole_real == pytest.approx(-0.1 * 20.0)
    # D without an integrator: C(0) != 1
    bad = filter_check(20.0, [0.5, 1.0], D=control.tf([1.0], [1.0, 1.0]))
    assert bad.stable and not bad.unit_dc_gain and not bad.ok


def test_sliding_mode_guard_removes_r_outside_the_domain():
    # spec Sec. 5.4: for |x| >= R the output contains no r term (perturb r: u unchanged)
    from adaptflight.controllers import DirectMRAC, SlidingModeGuard
    from adaptflight.laws import AdaptiveLaw, ModulationFunction

    mrac = DirectMRAC(
        A_n=[[-1.0, 0.0], [0.0, -2.0]],
        B=[[0.0], [1.0]],
        K_r=[[1.0]],
        theta_law=AdaptiveLaw(gamma=1.0),
        kr0=[[1.0]],
    )
    g = SlidingModeGuard(
        controller=mrac,
        modulation=ModulationFunction(R=2.0, delta=0.5),
        k_smc=3.0,
        feedforward_gain=1.0,
    )
    st = g.init(1)
    far = np.array([[3.0, 0.0]])
    _, u1, ex = g.step(st, 0.0, np.array([[1.0]]), far)
    _, u2, _ = g.step(st, 0.0, np.array([[5.0]]), far)
    assert ex["mu"][0, 0] == 1.0 and u1 == pytest.approx(u2)
    near = np.array([[0.5, 0.0]])
    _, u3, ex3 = g.step(st, 0.0, np.array([[1.0]]), near)
    _, u4, _ = g.step(st, 0.0, np.array([[5.0]]), near)
    assert ex3["mu"][0, 0] == 0.0 and u4[0, 0] - u3[0, 0] == pytest.approx(4.0)
