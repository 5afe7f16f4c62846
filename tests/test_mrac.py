"""Direct and indirect MRAC (thesis Sec. 4.2-4.3) and the parameter-drift example of Sec. 6.1."""

import numpy as np
import pytest

from adaptflight.controllers import DirectMRAC, IndirectMRAC
from adaptflight.errors import ParameterError
from adaptflight.laws import (
    AdaptiveLaw,
)
from adaptflight.lti import excitation
from adaptflight.plants import LTIPlant
from adaptflight.sim import CommandPath, Loop, SimConfig, check_controller, simulate


def _run(plant, ctrl, ref, t_end, rate, log_every=1):
    return simulate(
        Loop(plant=plant, controller=ctrl, reference=ref, command=CommandPath(delay_samples=0)),
        SimConfig(t_end=t_end, controller_rate=rate, plant_rate=rate, log_every=log_every),
    )


def test_python_control_oracle():
    # python-control examples/mrac_siso_lyapunov.py: plant a = -1, b = 0.5; model a_m = -2,
    # b_m = 2 -> k_r* = b_m/b = 4, k_x* = (a_m - a)/b = -2. In the form of Eq. (4.18):
    # A_n = -2, B = 2, Lambda = 0.25, theta = 2 (u = -theta x + K_r r). A two-sine reference (PE),
    # gamma = 4, 100 s at 100 Hz: within 2 %.
    mrac = DirectMRAC(
        A_n=[[-2.0]],
        B=[[2.0]],
        K_r=[[1.0]],
        theta_law=AdaptiveLaw(gamma=4.0),
        kr_law=AdaptiveLaw(gamma=4.0),
        ts=0.01,
    )
    plant = LTIPlant(A=[[-2.0]], B=[[2.0]], C=[[1.0]], Lambda=0.25, theta=[2.0])
    res = _run(plant, mrac, lambda t: np.sin(0.5 * t) + np.sin(1.7 * t), 100.0, 100)
    assert res["k_r"][0, -1, 0] == pytest.approx(4.0, rel=0.02)
    assert -res["theta"][0, -1, 0] == pytest.approx(-2.0, rel=0.02)  # k_x = -theta


A_N = np.array([[0.0, 1.0], [-4.0, -2.8]])
B_N = np.array([[0.0], [1.0]])
THETA = np.array([1.5, -0.7, 2.0])
LAM = 0.6


def _psi(x):
    return np.stack([x[:, 0], x[:, 1], np.tanh(x[:, 0])], axis=1)


def _ref(t):
    return np.sin(t) + 0.5 * np.sin(3.1 * t)


PLANT = LTIPlant(A=A_N, B=B_N, C=np.eye(2), Lambda=LAM, theta=THETA, psi=_psi, x0=[1.0, 0.0])


def test_direct_mrac_lyapunov_and_spec_example():
    # spec part 2 Sec. 4.2 [R] (continuous): V 7.38 -> 0.072 over 200 s, |e| ~ 0.03,
    # K_r_hat = 6.41 (ideal 4/0.6 = 6.667), theta_hat = [1.81, -0.93, 1.38]. Here at 250 Hz.
    mrac = DirectMRAC(
        A_n=A_N,
        B=B_N,
        K_r=[[4.0]],
        theta_law=AdaptiveLaw(gamma=5.0),
        kr_law=AdaptiveLaw(gamma=5.0),
        psi=_psi,
        ts=0.004,
    )
    res = _run(PLANT, mrac, _ref, 200.0, 250, log_every=5)
    e = res["e"][0]
    th = res["theta"][0].reshape(-1, 3, 1)
    kr = res["k_r"][0].reshape(-1, 1, 1)
    V = mrac.lyapunov_function(e, th, kr, THETA[:, None], np.array([[4 / LAM]]), LAM)
    assert V[0] == pytest.approx(7.385, abs=0.01)
    assert V[-1] == pytest.approx(0.072, rel=0.1)
    # non-increasing up to the O(ts) discretisation of the laws (continuous theory: exactly)
    assert np.diff(V).max() <= 1e-6 * V[0]
    # Eq. (4.33)-(4.35): |e(t)| <= sqrt(V(0)/lambda_min(P))
    bound = np.sqrt(V[0] / np.linalg.eigvalsh(mrac.P).min())
    assert np.linalg.norm(e, axis=1).max() <= bound
    assert kr[-1, 0, 0] == pytest.approx(6.41, abs=0.05)
    np.testing.assert_allclose(th[-1, :, 0], [1.81, -0.93, 1.38], atol=0.05)
    # the regressor [x, tanh x1, r] is persistently exciting under the two-sine reference
    reg = np.concatenate([res["x"][0], np.tanh(res["x"][0][:, :1]), res["r"][0]], axis=1)
    assert excitation(reg[len(reg) // 2 :], 0.02, 10.0) > 1e-3


def test_indirect_mrac_identifies_lambda():
    # spec Sec. 4.3 [R]: Lambda_0 = 1, Gamma_theta = 5, Gamma_Lambda = 2: Lambda_hat -> 0.6004
    # after 200 s, min over the run 0.31 (so the projection floor 0.05 is never active)
    ind = IndirectMRAC(
        A_n=A_N,
        B=B_N,
        K_r=[[4.0]],
        theta_law=AdaptiveLaw(gamma=5.0),
        gamma_lambda=2.0,
        psi=_psi,
        ts=0.004,
    )
    res = _run(PLANT, ind, _ref, 200.0, 250, log_every=5)
    lam = res["lambda"][0, :, 0]
    assert lam[-1] == pytest.approx(0.6, abs=0.005)
    assert 0.05 < lam.min() < 0.6
    assert np.linalg.norm(res["e"][0, -1]) < 0.02


def _drift(case_id):
    # Sec. 6.1 (the registered law-drift-* cases): x' = -0.1 x + tau, tau = 0.5/(s + 0.5) u
    # (unmodelled), x_n' = -x_n + r, r = 1, u = -theta x + r, theta' = -Gamma x e / 2 (P = 1/2);
    # 100 s at the thesis's 100 Hz
    from adaptflight.scenarios.cases import get_case, run_case

    out = run_case(get_case(case_id))
    assert out.status == "ok"
    return out.result["theta"][0, :, 0], out.result["e"][0, :, 0], out.metrics


def test_parameter_drift_example_6_1():
    # spec Sec. 6.1 [R]: Gamma = 0.1: theta(100) in [0.85, 0.95], |e(100)| < 0.02;
    # Gamma = 40: max |theta| > 10 (bursting)
    th, e, met = _drift("law-drift-g0.1")
    assert 0.85 <= th[-1] <= 0.95 and abs(e[-1]) < 0.02
    assert met["final_theta"] == th[-1] and met["final_error_abs"] == abs(e[-1])
    th, _, met = _drift("law-drift-g40")
    assert np.abs(th).max() > 10 and met["max_abs_theta"] == np.abs(th).max()


@pytest.mark.parametrize(
    ("case_id", "spec"),
    [("law-drift-g40-sigmamod", 0.91), ("law-drift-g40-emod", 1.59),
     ("law-drift-g40-optimalmod", 0.90)],
)  # fmt: skip
def test_modifications_bound_the_drift(case_id, spec):
    # spec Sec. 6.1 [R] at Gamma = 40, sigma = 1: max|theta| 0.91 / 1.59 / 0.90, to 0.01
    _, _, met = _drift(case_id)
    assert met["max_abs_theta"] == pytest.approx(spec, abs=0.01)


def test_mrac_conforms_and_validates():
    mrac = DirectMRAC(
        A_n=A_N,
        B=B_N,
        K_r=[[4.0]],
        theta_law=AdaptiveLaw(gamma=5.0),
        kr_law=AdaptiveLaw(gamma=5.0),
        psi=_psi,
    )
    check_controller(mrac, 2)
    ind = IndirectMRAC(A_n=A_N, B=B_N, K_r=[[4.0]], theta_law=AdaptiveLaw(gamma=5.0), psi=_psi)
    check_controller(ind, 2)
    with pytest.raises(ParameterError, match="A_n must be Hurwitz"):
        DirectMRAC(A_n=[[1.0]], B=[[1.0]], K_r=[[1.0]], theta_law=AdaptiveLaw(gamma=1.0))
    with pytest.raises(ParameterError, match="lambda_bounds must be 0 < low < high"):
        IndirectMRAC(
            A_n=A_N, B=B_N, K_r=[[4.0]], theta_law=AdaptiveLaw(gamma=1.0), lambda_bounds=(0.0, 2.0)
        )


def test_composite_mrac_corrected_sign_bounded_printed_sign_diverges():
    # spec Sec. 4.6 / E11 [R]: with lambda_f = 10, gamma_f = 1, Gamma_Lambda = 5 the corrected
    # law stays bounded and tracks (final error band below plain MRAC's), while the printed
    # minus of Eq. (4.76) (gradient ascent on e_y) diverges within 20 s
    from adaptflight.controllers import CompositeMRAC

    def comp(sign, gamma_f=1.0):
        return CompositeMRAC(
            A_n=A_N,
            B=B_N,
            K_r=[[4.0]],
            gamma_theta=5.0,
            gamma_kr=5.0,
            gamma_lambda=5.0,
            gamma_f=gamma_f,
            lambda_f=10.0,
            psi=_psi,
            sign=sign,
            ts=0.002,
        )

    good = _run(PLANT, comp("corrected"), _ref, 20.0, 500)
    plain = _run(
        PLANT,
        DirectMRAC(
            A_n=A_N,
            B=B_N,
            K_r=[[4.0]],
            theta_law=AdaptiveLaw(gamma=5.0),
            kr_law=AdaptiveLaw(gamma=5.0),
            psi=_psi,
            ts=0.002,
        ),
        _ref,
        20.0,
        500,
    )
    late = good.t > 15
    band_good = np.linalg.norm(good["e"][0, late], axis=1).max()
    band_plain = np.linalg.norm(plain["e"][0, late], axis=1).max()
    d_theta = np.linalg.norm(good["theta"][0] - THETA, axis=1)
    assert good.ok.all() and d_theta[-1] < d_theta[0] and band_good < band_plain
    bad = _run(PLANT, comp("thesis"), _ref, 20.0, 500)
    d_bad = np.linalg.norm(bad["theta"][0] - THETA, axis=1)
    assert (not bad.ok.all()) or d_bad.max() > 10 * d_bad[0]
    # gamma_f = 0 is direct MRAC exactly
    short = _run(PLANT, comp("corrected", gamma_f=0.0), _ref, 2.0, 500)
    ref = _run(
        PLANT,
        DirectMRAC(
            A_n=A_N,
            B=B_N,
            K_r=[[4.0]],
            theta_law=AdaptiveLaw(gamma=5.0),
            kr_law=AdaptiveLaw(gamma=5.0),
            psi=_psi,
            ts=0.002,
        ),
        _ref,
        2.0,
        500,
    )
    np.testing.assert_array_equal(short["u"], ref["u"])
    check_controller(comp("corrected"), 2)


def test_concurrent_learning_converges_without_pe():
    # spec Sec. 6.11 (b) [A, expected from refs [8, 12]]: with a history stack recorded during a
    # short excitation and then a constant reference (no PE), |W_hat - W| keeps decreasing
    # exponentially while plain MRAC stalls
    from adaptflight.controllers import ConcurrentLearningMRAC
    from adaptflight.controllers.concurrent import min_singular_value

    An = np.array([[0.0, 1.0], [-4.0, -2.8]])
    W = np.array([1.5, -0.7])
    plant = LTIPlant(A=An, B=B_N, C=np.eye(2), theta=W)

    def ref(t):
        return np.where(t < 10, np.sin(2 * t) + np.sin(0.7 * t), 1.0)

    cl = ConcurrentLearningMRAC(A_n=An, B=B_N, K_r=[[4.0]], gamma=5.0, stack_size=8, ts=0.01)
    plain = DirectMRAC(
        A_n=An, B=B_N, K_r=[[4.0]], theta_law=AdaptiveLaw(gamma=5.0), kr0=[[4.0]], ts=0.01
    )
    errs = {}
    for name, c in (("cl", cl), ("plain", plain)):
        res = _run(plant, c, ref, 40.0, 100)
        errs[name] = np.linalg.norm(res["theta"][0] - W, axis=1)
        if name == "cl":
            assert res["stack_size"][0, -1, 0] == 8 and res["stack_min_sv"][0, -1, 0] > 0.1
    k20, k40 = 2000, -1  # 10 s after the excitation ended, and the end
    assert errs["cl"][k40] < 0.2 * errs["cl"][k20]  # keeps learning without PE
    assert errs["plain"][k40] > 0.5 * errs["plain"][k20]  # plain MRAC stalls
    assert errs["cl"][k40] < 0.2 * errs["plain"][k40]
    assert min_singular_value(np.eye(3)[None]) == pytest.approx(1.0)
    check_controller(cl, 2)
    with pytest.raises(ParameterError, match="stack_size must be an integer >= 1"):
        ConcurrentLearningMRAC(A_n=An, B=B_N, K_r=[[4.0]], gamma=5.0, stack_size=0)


def test_split_indirect_mrac():
    # Eq. (4.50)-(4.56): V = e^T P e + dtheta_1^2/G1 + |dtheta_2|^2/G2 is non-increasing (no Lambda
    # in V); "previous_sample" (no inverse) stays within a small band of the exact solve
    from adaptflight.controllers import SplitIndirectMRAC
    from adaptflight.laws import IntervalProjection

    def ctrl(solve):
        return SplitIndirectMRAC(
            A_n=A_N,
            B=B_N,
            K_r=[[4.0]],
            psi=_psi,
            solve=solve,
            ts=0.004,
            theta1_law=AdaptiveLaw(gamma=2.0, projection=IntervalProjection(low=-0.9, high=2.0)),
            theta2_law=AdaptiveLaw(gamma=5.0),
        )

    ex = _run(PLANT, ctrl("exact"), _ref, 60.0, 250, log_every=5)
    th1_true, th2_true = LAM - 1, LAM * THETA
    c = ctrl("exact")
    e = ex["e"][0]
    V = (
        np.einsum("ti,ij,tj->t", e, c.P, e)
        + (ex["theta1"][0, :, 0] - th1_true) ** 2 / 2.0
        + np.sum((ex["theta2"][0] - th2_true) ** 2, axis=1) / 5.0
    )
    # continuous time: V' = -e^T Q e; the sampled (forward-Euler, 250 Hz) laws add O(ts^2) per
    # step: increments of at most 5e-6 V(0) per logged 20 ms
    assert np.diff(V).max() <= 5e-6 * V[0] and V[-1] < 0.5 * V[0]
    ps = _run(PLANT, ctrl("previous_sample"), _ref, 60.0, 250, log_every=5)
    assert np.abs(ps["x"][0] - ex["x"][0]).max() < 0.05
    check_controller(c, 2)


def test_q_modification():
    # Sec. 6.2.7 with the signs of E19/E20, Lambda = I. (a) at theta_hat = theta~ the memory
    # residual theta^T q - c vanishes up to the trapezoid error of the window integrals;
    # (b) [A, expected] without PE (sine for 5 s, then constant r) the Q-modification ends
    # closer to theta~ than plain MRAC (k = 0) at the same Gamma
    from adaptflight.controllers import QModificationMRAC

    An = np.array([[0.0, 1.0], [-4.0, -2.8]])
    plant = LTIPlant(A=An, B=B_N, C=np.eye(2), theta=[1.5, -0.7])
    ideal = np.array([-4.0, 1.5, -0.7])
    frozen = QModificationMRAC(
        A_n=An,
        B=B_N,
        K_r=[[4.0]],
        gamma=1e-12,
        k=1.0,
        window_samples=50,
        theta0=ideal[:, None],
        ts=0.01,
    )
    res = _run(plant, frozen, lambda t: np.sin(2 * t), 3.0, 100)
    full = res.t >= 0.52
    resid, c = res["q_residual"][0, full, 0], res["c"][0, full, 0]
    assert np.abs(resid).max() < 0.01 * np.abs(c).max()

    def ref(t):
        return np.where(t < 5, np.sin(2 * t), 1.0)

    final = {}
    for k in (0.0, 5.0):
        c_k = QModificationMRAC(
            A_n=An, B=B_N, K_r=[[4.0]], gamma=5.0, k=k, window_samples=100, ts=0.01
        )
        out = _run(plant, c_k, ref, 40.0, 100)
        final[k] = np.linalg.norm(out["theta"][0, -1] - ideal)
        assert out.ok.all()
    assert final[5.0] < 0.5 * final[0.0]
    check_controller(frozen, 2)


def test_indirect_mrac_lyapunov_non_increasing():
    # Eq. (4.40): V = e^T P e + dtheta^T dtheta Lambda / G_theta + dLambda^2 / G_Lambda,
    # V' = -e^T Q e
    ind = IndirectMRAC(
        A_n=A_N,
        B=B_N,
        K_r=[[4.0]],
        theta_law=AdaptiveLaw(gamma=5.0),
        gamma_lambda=2.0,
        psi=_psi,
        ts=0.004,
    )
    res = _run(PLANT, ind, _ref, 40.0, 250, log_every=5)
    e = res["e"][0]
    V = (
        np.einsum("ti,ij,tj->t", e, ind.P, e)
        + LAM * np.sum((res["theta"][0] - THETA) ** 2, axis=1) / 5.0
        + (res["lambda"][0, :, 0] - LAM) ** 2 / 2.0
    )
    # sampled laws at 250 Hz: increments of at most 5e-6 V(0) per logged 20 ms (O(ts^2) per step)
    assert np.diff(V).max() <= 5e-6 * V[0] and V[-1] < V[0]


def test_filtered_predictor_error_vanishes_at_the_true_parameters():
    # spec Sec. 4.5 test (a): with theta_hat = theta and Lambda_hat = Lambda (no adaptation) and
    # a consistent start (x(0) = 0), e_y = Lambda(u_f + theta^T psi_f) - Y = 0 up to the sampling
    # of the filters (the identity (4.68) is exact in continuous time)
    from adaptflight.controllers import CompositeMRAC

    plant = LTIPlant(A=A_N, B=B_N, C=np.eye(2), Lambda=LAM, theta=THETA, psi=_psi)
    comp = CompositeMRAC(
        A_n=A_N,
        B=B_N,
        K_r=[[4.0]],
        gamma_theta=1e-12,
        gamma_kr=1e-12,
        gamma_lambda=1e-12,
        gamma_f=1.0,
        lambda_f=10.0,
        psi=_psi,
        theta0=THETA[:, None],
        kr0=[[4.0 / LAM]],
        lambda0=LAM,
        ts=0.001,
    )
    res = _run(plant, comp, _ref, 5.0, 1000)
    ey = res["e_y"][0, :, 0]
    u = res["u"][0, :, 0]
    assert np.abs(ey).max() < 0.01 * np.abs(u).max()
