"""Estimators (Sec. 3.3), feature maps (Ch. 5), observers and signal norms (App. 16, Sec. 17.1)."""

import math

import numpy as np
import pytest

from adaptflight.errors import DimensionError, ParameterError
from adaptflight.laws import (
    AdaptiveLaw,
    AdaptiveLoopRecovery,
    DerivativeEstimator,
    GradientEstimator,
    LuenbergerObserver,
    MITRule,
    ModulationFunction,
    RBFNetwork,
    RecursiveLeastSquares,
    SigmoidNN,
    batch_least_squares,
    rbf_default_width,
    signal_norm,
)

T = np.arange(0, 60, 0.01)
THETA = np.array([1.5, -0.7, 2.0])
PHI = np.stack([np.sin(T), np.cos(2 * T), np.ones_like(T)], axis=1)  # PE (spec Sec. 3.2)


def test_batch_least_squares_exact():
    est = batch_least_squares(PHI, PHI @ THETA)
    np.testing.assert_allclose(est, THETA, rtol=1e-9)
    with pytest.raises(ParameterError, match="phi must be exciting"):
        batch_least_squares(np.ones((10, 2)), np.ones(10))


def _fit(est, phi):
    s = est.init(1, np.zeros(3))
    errs = []
    for k in range(phi.shape[0]):
        s = est.step(s, phi[k : k + 1], np.array([phi[k] @ THETA]))
        errs.append(np.linalg.norm(s["theta"][0] - THETA))
    return s, np.array(errs)


def test_gradient_converges_with_pe_and_not_without():
    s, err = _fit(GradientEstimator(gamma=2.0, ts=0.01), PHI)
    # exponential decay: log-error slope < 0 and a 1000-fold reduction over 60 s
    slope = np.polyfit(T[1000:], np.log(err[1000:]), 1)[0]
    assert slope < 0 and err[-1] < 1e-3 * err[0]
    const = np.tile([1.0, 1.0, 0.0], (3000, 1))  # not PE: e -> 0, theta does not converge
    s, err = _fit(GradientEstimator(gamma=2.0, ts=0.01), const)
    assert abs(const[-1] @ (s["theta"][0] - THETA)) < 1e-6 and err[-1] > 0.5


def test_recursive_least_squares():
    s, err = _fit(RecursiveLeastSquares(pi0=100.0, beta=0.0, ts=0.01), PHI)
    assert err[-1] < 1e-3 * err[0]
    s2, err2 = _fit(RecursiveLeastSquares(pi0=100.0, beta=0.5, ts=0.01), PHI)
    assert err2[-1] < 1e-3 * err2[0]
    assert np.linalg.eigvalsh(s2["pi"][0]).min() > 0


def test_mit_rule_decreases_the_cost_with_the_exact_sensitivity():
    # static map y = theta^T phi, e = y_hat - y, grad_theta e = phi (Eq. (3.3)-(3.5))
    rule = MITRule(gamma=1.0, sensitivity=lambda st, phi: phi, ts=0.01)
    s = rule.init(1, np.zeros(3))
    J = []
    for k in range(3000):
        phi = PHI[k : k + 1]
        e = np.sum(s["theta"] * phi, axis=1) - phi @ THETA
        J.append(0.5 * float(e[0] ** 2))
        s = rule.step(s, e, phi)
    assert np.mean(J[-500:]) < 1e-3 * np.mean(J[:500])


def test_rbf_network():
    C = np.arange(5.0)[:, None]  # 1-D grid, spacing 1: d_max = 4 -> sigma = 4/sqrt(10)
    assert rbf_default_width(C) == pytest.approx(4 / math.sqrt(10), rel=1e-12)
    net = RBFNetwork(centers=C)
    f = net(C)
    np.testing.assert_allclose(np.diag(f[:, :5]), 1.0)
    np.testing.assert_array_equal(f[:, -1], 1.0)
    x = np.array([[1.3]])
    fd = (net(x + 1e-6) - net(x - 1e-6)) / 2e-6
    np.testing.assert_allclose(net.jacobian(x)[:, :, 0], fd, atol=1e-8)


@pytest.mark.parametrize("act", ["logistic", "bipolar_sigmoid", "tanh"])
def test_sigmoid_nn(act):
    rng = np.random.default_rng(0)
    nn = SigmoidNN(V=rng.normal(size=(2, 4)), a=rng.normal(size=4), activation=act)
    x = rng.normal(size=(3, 2))
    assert nn(x).shape == (3, 5) and nn.n_features == 5
    J = nn.jacobian(x)
    for j in range(2):
        dx = np.zeros(2)
        dx[j] = 1e-6
        np.testing.assert_allclose(J[:, :, j], (nn(x + dx) - nn(x - dx)) / 2e-6, atol=1e-8)


def test_activation_values():
    v = np.linspace(-5, 5, 11)
    lg = SigmoidNN(V=[[1.0]], a=[0.0], bias=False)
    assert lg(np.zeros((1, 1)))[0, 0] == 0.5  # logistic(0) (Eq. (5.3))
    bs = SigmoidNN(V=[[1.0]], a=[0.0], activation="bipolar_sigmoid", bias=False)
    # Eq. (5.4): (1 - e^-v)/(1 + e^-v) equals tanh(v/2), not tanh(v) (spec erratum E12)
    np.testing.assert_allclose(
        bs(v[:, None])[:, 0], (1 - np.exp(-v)) / (1 + np.exp(-v)), atol=1e-15
    )


def test_modulation_function():
    mu = ModulationFunction(R=2.0, delta=0.5)
    x = np.linspace(0, 3, 301)[:, None]
    m = mu(x)
    assert mu(np.array([[1.0]]))[0] == 0.0 and mu(np.array([[2.0]]))[0] == 1.0
    assert np.all(np.diff(m) >= 0) and np.abs(np.diff(m)).max() <= 0.01 / 1.0 + 1e-12


def test_adaptive_loop_recovery_acts_on_the_range_of_psi_x():
    # psi(x) = M x (psi_x = M constant, rank 1); with e = 0, theta decays along range(M M^T) only
    M = np.array([[1.0, 0.0], [1.0, 0.0]])
    law = AdaptiveLaw(gamma=1.0, modifications=(AdaptiveLoopRecovery(k=2.0),))
    s = law.init(1, [1.0, -1.0 + 2.0])  # components along [1, 1] and [1, -1]
    th0 = s["theta"][0, :, 0].copy()
    for _ in range(2000):
        s = law.step(s, 1e-3, np.zeros((1, 2)), np.zeros((1, 1)), ctx={"psi_x": M[None]})
    th = s["theta"][0, :, 0]
    u1, u2 = np.array([1, 1]) / np.sqrt(2), np.array([1, -1]) / np.sqrt(2)
    assert abs(th @ u2 - th0 @ u2) < 1e-12  # null space of psi_x psi_x^T: unchanged
    assert abs(th @ u1) < 1e-3 * abs(th0 @ u1)  # range: decays (rate k |M|^2 = 4)
    with pytest.raises(DimensionError, match="psi_x"):
        law.step(s, 1e-3, np.zeros((1, 2)), np.zeros((1, 1)))


def test_luenberger_and_derivative_estimator():
    A = np.array([[0.0, 1.0], [-2.0, -0.5]])
    B = np.array([[0.0], [1.0]])
    obs = LuenbergerObserver(A=A, B=B, C=[[1.0, 0.0]], L=[[10.0], [30.0]], ts=0.01)
    from adaptflight.lti import zoh_discretize

    Phi, Gam = zoh_discretize(A, B, 0.01)
    x = np.array([[1.0, -0.5]])
    xh = obs.init(1)
    for k in range(1000):
        u = np.array([[np.sin(0.01 * k)]])
        xh = obs.step(xh, u, x[:, :1])
        x = x @ Phi.T + u @ Gam.T
    # ZOH of y inside the observer is exact only for y held: bounded small error, converged
    assert np.abs(xh - x).max() < 0.05
    de = DerivativeEstimator(order=1, bandwidth=40.0, ts=0.001)
    s = de.init(1)
    t = np.arange(0, 2, 0.001)
    for tk in t:
        s = de.step(s, np.array([[2.0 * tk + 1.0]]))
    assert s[0, 1] == pytest.approx(2.0, rel=1e-3)  # a ramp's slope in steady state
    with pytest.raises(ParameterError, match="A - L C must be Hurwitz"):
        LuenbergerObserver(A=[[1.0]], B=[[1.0]], C=[[1.0]], L=[[0.5]])


def test_signal_norms():
    t = np.arange(0, 40, 1e-3)
    x = np.exp(-t)[:, None]
    assert signal_norm(x, 1e-3, 2) == pytest.approx(1 / math.sqrt(2), rel=1e-5)
    assert signal_norm(x, 1e-3, 1) == pytest.approx(1.0, rel=1e-5)
    assert signal_norm(x, 1e-3, math.inf) == 1.0
    with pytest.raises(ParameterError, match="p must be >= 1"):
        signal_norm(x, 1e-3, 0.5)
