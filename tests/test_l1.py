"""L1 with uncertain input gain (thesis Sec. 7.2) and its design checks (Lemma 7.2.1, 7.2.2).

Scenario of spec part 2 Sec. 7.1 [A]: A_n = [[0, 1], [-1, -1.4]], B = [0; 1], C = [1, 0],
omega = 0.6 in Omega = [0.05, 1.75], theta(t) = [1 + 0.5 sin 0.5t, -0.8],
sigma(t) = 0.5 sin t + 0.3,
D = 1/s, K = 60, r = step at 0.5 s, Q = I, eps = 0.1, Theta ball of radius 3, Delta = 2.
"""

import itertools

import control
import numpy as np
import pytest
from scipy.optimize import brentq

from adaptflight.analysis.l1_design import (
    l0_delay_margin,
    l1_filter,
    reference_system_check,
    small_gain_condition,
)
from adaptflight.controllers import L1InputGain
from adaptflight.errors import ParameterError
from adaptflight.plants import LTIPlant
from adaptflight.signals import DisturbanceStep
from adaptflight.sim import CommandPath, Loop, SimConfig, check_controller, simulate

A_N = np.array([[0.0, 1.0], [-1.0, -1.4]])
B_N = np.array([[0.0], [1.0]])
OMEGA = 0.6


def _plant():
    # time enters as a third state (t' = 1 through a constant disturbance channel), so the
    # time-varying theta(t) and sigma(t) are a matched nonlinearity psi(x, t)
    A = np.zeros((3, 3))
    A[:2, :2] = A_N

    def psi(z):
        t = z[:, 2]
        return np.stack(
            [(1 + 0.5 * np.sin(0.5 * t)) * z[:, 0], -0.8 * z[:, 1], 0.5 * np.sin(t) + 0.3], axis=1
        )

    return LTIPlant(
        A=A,
        B=np.array([[0.0], [1.0], [0.0]]),
        C=np.eye(3)[:2],
        Lambda=OMEGA,
        theta=np.ones(3) / OMEGA,
        psi=psi,
        E=np.array([[0.0], [0.0], [1.0]]),
    )


def _run(gamma, rate=5000, t_end=4.0, L=None):
    ctrl = L1InputGain(
        A_n=A_N,
        B=B_N,
        C=[[1.0, 0.0]],
        gamma=gamma,
        K=60.0,
        omega_bounds=(0.05, 1.75),
        theta_radius=3.0,
        sigma_bound=2.0,
        L=L,
        ts=1.0 / rate,
    )
    loop = Loop(
        plant=_plant(),
        controller=ctrl,
        reference=lambda t: np.where(t >= 0.5, 1.0, 0.0),
        command=CommandPath(delay_samples=0),
        events=(DisturbanceStep(time=0.0, value=1.0),),
    )
    return ctrl, simulate(
        loop, SimConfig(t_end=t_end, controller_rate=rate, plant_rate=rate, log_every=10)
    )


@pytest.fixture(scope="module")
def runs():
    return {g: _run(g) for g in (1e2, 1e3)}


@pytest.fixture(scope="module")
def long_run():
    return _run(1e3, rate=2000, t_end=20.0)


def test_prediction_error_shrinks_with_gamma(runs):
    # Eq. (7.14): |e| <= sqrt(theta_m/(lambda_min(P) Gamma)); spec [R]: 7.5e-3 / 8.1e-4 / 8.2e-5 at
    # Gamma = 1e2 / 1e3 / 1e4. Test: at least sqrt(10) per decade.
    err = {}
    for g, (_, res) in runs.items():
        late = res.t > 2.0
        err[g] = np.linalg.norm(res["e"][0, late], axis=1).max()
    assert err[1e2] / err[1e3] >= np.sqrt(10)
    assert err[1e2] == pytest.approx(7.5e-3, rel=0.5)  # same order as the spec's reproduction


def test_estimates_stay_in_their_sets_and_output_tracks(long_run):
    # spec Sec. 7.1 test (c): y(20) within 1 % of 1 ([R] 1.0023)
    ctrl, res = long_run
    w = res["omega"][0, :, 0]
    assert w.min() >= 0.05 and w.max() <= 1.75
    assert np.linalg.norm(res["theta"][0], axis=1).max() <= 3.0 + 1e-12
    assert np.abs(res["sigma"][0]).max() <= 2.0
    assert res["y"][0, -1, 0] == pytest.approx(1.0, abs=0.01)  # unit-DC-gain design (K_g)
    assert ctrl.K_g == pytest.approx(1.0)  # -1/(C A_n^-1 B) = 1 for this A_n


def test_error_bound_7_14(runs):
    # theta_m of Eq. (7.15) with max|theta| = 3 (the ball), Delta = 2, omega range 1.7, and the
    # rates d_theta = 0.25, d_sigma = 0.5 of the scenario
    ctrl, res = runs[1e3]
    P = ctrl.P
    lp, lq = np.linalg.eigvalsh(P).max(), 1.0
    th_m = 4 * 9 + 4 * 4 + 1.7**2 + 4 * (lp / lq) * (0.25 * 3 + 0.5 * 2)
    bound = np.sqrt(th_m / (np.linalg.eigvalsh(P).min() * 1e3))
    assert np.linalg.norm(res["e"][0], axis=1).max() <= bound


def test_small_gain_vs_lemma_7_2_2():
    # spec Sec. 7.1 [R]: ||G||_L1 = 0.18711 for C = 10/(s+10); small gain needs the box
    # |theta_i| <= t_b with 2 t_b ||G|| < 1, i.e. t_b < 2.672; Lemma 7.2.2 holds up to t_b = 9.5613
    # (closed form of the characteristic polynomial [D]).
    Cf = control.tf([10.0], [1.0, 10.0])
    sg = small_gain_condition(A_N, B_N, Cf, L_theta=2 * 2.6)
    assert sg.norm_G == pytest.approx(0.18711, rel=1e-4)
    assert sg.satisfied and not small_gain_condition(A_N, B_N, Cf, L_theta=2 * 2.7).satisfied
    assert 1 / (2 * sg.norm_G) == pytest.approx(2.672, abs=5e-4)

    def box(tb):
        g = np.linspace(-tb, tb, 41)
        return reference_system_check(A_N, B_N, Cf, itertools.product(g, g))

    assert box(5.0).stable and box(9.5).stable and not box(9.6).stable
    assert box(5.0).max_real == pytest.approx(-0.296, abs=1e-3)
    limit = brentq(lambda tb: reference_system_check(A_N, B_N, Cf, [(tb, tb)]).max_real, 9, 10)
    assert limit == pytest.approx(9.5613, abs=1e-4)


def test_l1_filter_and_l0_delay_margin():
    C = l1_filter(0.5, 20.0)
    assert complex(C(0)).real == pytest.approx(1.0)
    assert -np.roots(C.den[0][0])[0] == pytest.approx(10.0)  # bandwidth omega K
    # L_0 for theta = 0: C/(1 - C) = omega K/s -> delay margin pi/(2 omega K) (Eq. (7.37))
    assert l0_delay_margin(A_N, B_N, C, [0.0, 0.0]) == pytest.approx(np.pi / 20, rel=1e-6)


def test_conformance_and_validation():
    ctrl = L1InputGain(
        A_n=A_N,
        B=B_N,
        C=[[1.0, 0.0]],
        gamma=100.0,
        K=60.0,
        omega_bounds=(0.05, 1.75),
        theta_radius=3.0,
        sigma_bound=2.0,
    )
    check_controller(ctrl, 2)
    with pytest.raises(ParameterError, match="omega_bounds must be 0 < omega_l < omega_u"):
        L1InputGain(
            A_n=A_N,
            B=B_N,
            C=[[1.0, 0.0]],
            gamma=1.0,
            K=1.0,
            omega_bounds=(1.0, 0.5),
            theta_radius=1.0,
            sigma_bound=1.0,
        )
    with pytest.raises(ParameterError, match="A_n \\+ L must be Hurwitz"):
        L1InputGain(
            A_n=A_N,
            B=B_N,
            C=[[1.0, 0.0]],
            gamma=1.0,
            K=1.0,
            omega_bounds=(0.1, 1.0),
            theta_radius=1.0,
            sigma_bound=1.0,
            L=np.eye(2) * 5,
        )
    with pytest.raises(ParameterError, match="D must be strictly proper"):
        L1InputGain(
            A_n=A_N,
            B=B_N,
            C=[[1.0, 0.0]],
            gamma=1.0,
            K=1.0,
            omega_bounds=(0.1, 1.0),
            theta_radius=1.0,
            sigma_bound=1.0,
            D=control.tf([1.0, 1.0], [1.0, 2.0]),
        )
