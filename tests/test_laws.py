"""The adaptive-law library (thesis Sec. 6.2-6.3, App. 16): properties from theory and the spec's
numeric checks (shared/spec/part2-adaptive-control.md Sec. 6)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptflight.errors import DimensionError, ParameterError
from adaptflight.laws import (
    AdaptiveLaw,
    BallProjection,
    CovarianceGain,
    DeadZone,
    EModification,
    IntervalProjection,
    OptimalModification,
    SigmaModification,
)
from adaptflight.lti import lyapunov


def _spd(rng, n):
    M = rng.normal(size=(n, n))
    return M @ M.T + 0.1 * np.eye(n)


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 4),
    eps=st.floats(0.05, 1.0),
    tmax=st.floats(0.1, 10.0),
)
def test_projection_property_6_15(seed, n, eps, tmax):
    # (theta - theta*)^T Gamma^-1 (Proj_G(theta, y) - G y) <= 0 for theta in Omega_1 and
    # theta* in Omega_0 (Eq. (6.15), Gamma-weighted form; spec Sec. 6.6 [D])
    rng = np.random.default_rng(seed)
    G = _spd(rng, n)
    c = rng.normal(size=n)
    proj = BallProjection(radius=tmax, center=c, eps=eps)

    def point(radius):
        d = rng.normal(size=n)
        return c + d / np.linalg.norm(d) * radius * rng.uniform(0, 1) ** (1 / n)

    theta = point(tmax)[None, :, None]
    star = point(tmax / np.sqrt(1 + eps))[None, :, None]
    y = rng.normal(size=(1, n, 1)) * 10 ** rng.uniform(-2, 2)
    p = proj.apply(theta, y, G)
    lhs = (theta - star)[0, :, 0] @ np.linalg.solve(G, (p - G @ y)[0, :, 0])
    assert lhs <= 1e-9 * (1 + np.abs(y).max())


def test_projection_passes_y_inside_and_when_pointing_inwards():
    proj = BallProjection(radius=1.0, eps=0.2)
    G = np.diag([2.0, 0.5])
    inside = np.array([[[0.5], [0.3]]])  # |theta| < 1/sqrt(1.2): f < 0
    y = np.array([[[3.0], [-1.0]]])
    np.testing.assert_array_equal(proj.apply(inside, y, G), np.einsum("ij,rjk->rik", G, y))
    edge = np.array([[[0.99], [0.0]]])  # f > 0 but y points inwards: unchanged
    y_in = np.array([[[-1.0], [0.5]]])
    np.testing.assert_allclose(proj.apply(edge, y_in, G), np.einsum("ij,rjk->rik", G, y_in))


def test_projection_continuous_across_f_zero():
    proj = BallProjection(radius=1.0, eps=0.5)
    G = np.eye(2)
    y = np.array([[[1.0], [0.2]]])
    r0 = 1 / np.sqrt(1.5)  # f = 0
    a = proj.apply(np.array([[[r0 - 1e-9], [0.0]]]), y, G)
    b = proj.apply(np.array([[[r0 + 1e-9], [0.0]]]), y, G)
    np.testing.assert_allclose(a, b, atol=1e-7)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), ts=st.floats(1e-4, 0.5))
def test_discrete_step_never_leaves_the_set(seed, ts):
    # adversarial y pushing outwards, any step size: the estimate stays in Omega_1
    rng = np.random.default_rng(seed)
    proj = BallProjection(radius=1.5, center=[0.2, -0.1], eps=0.3)
    law = AdaptiveLaw(gamma=_spd(rng, 2) * 50, projection=proj)
    s = law.init(4, [0.2, -0.1])
    for _ in range(200):
        push = rng.normal(size=(4, 2)) * 100
        s = law.step(s, ts, push, np.ones((4, 1)))
        d = s["theta"][:, :, 0] - np.array([0.2, -0.1])
        assert np.all(np.linalg.norm(d, axis=1) <= 1.5 * (1 + 1e-12))


def test_interval_projection_keeps_the_prior():
    # translated centre, prior [0.3, 1.5] (spec Sec. 6.6 test (e)), "estimate_in_prior" mode
    law = AdaptiveLaw(gamma=20.0, projection=IntervalProjection(low=0.3, high=1.5, eps=0.5))
    s = law.init(1, [[0.9]])
    lo, hi = [], []
    for k in range(4000):
        push = np.full((1, 1), 50.0 * np.sign(np.sin(0.01 * k)))
        s = law.step(s, 1e-3, push, np.ones((1, 1)))
        lo.append(s["theta"].min())
        hi.append(s["theta"].max())
    assert min(lo) >= 0.3 and max(hi) <= 1.5
    assert min(lo) < 0.35 and max(hi) > 1.45  # it does reach both ends


def test_sigma_modification_free_response():
    # psi e = 0: theta' = -Gamma sigma theta -> forward Euler (1 - ts G sigma)^k theta0, and
    # e^{-G sigma t} theta0 to O(ts) (spec Sec. 6.3)
    law = AdaptiveLaw(gamma=2.0, modifications=(SigmaModification(sigma=0.5),))
    s = law.init(1, [1.0, -2.0])
    for _ in range(1000):
        s = law.step(s, 1e-3, np.zeros((1, 2)), np.zeros((1, 1)))
    np.testing.assert_allclose(
        s["theta"][0, :, 0], (1 - 1e-3) ** 1000 * np.array([1.0, -2.0]), rtol=1e-12
    )
    np.testing.assert_allclose(s["theta"][0, :, 0], np.exp(-1.0) * np.array([1.0, -2.0]), rtol=1e-3)


def test_e_modification_vanishes_at_zero_error():
    law = AdaptiveLaw(gamma=3.0, modifications=(EModification(sigma=1.0),))
    s = law.init(2, [0.7])
    s2 = law.step(s, 0.01, np.ones((2, 1)), np.zeros((2, 1)))
    np.testing.assert_array_equal(s2["theta"], s["theta"])


def test_optimal_modification_damping_and_sigma_max():
    A = np.array([[0.0, 1.0], [-4.0, -2.8]])
    B = np.array([[0.0], [1.0]])
    mod = OptimalModification(sigma=1.0, A_n=A, B=B)
    M = mod._M
    assert np.linalg.eigvalsh(0.5 * (M + M.T)).max() < 0  # sym(B^T P A_n^-1 B) < 0 (spec 6.5 (a))
    # scalar closed form (spec Sec. 6.5 (b)): A_n = -a, B = b, Q = q:
    # sigma_max = 4 a^2/(b^2 th0^2)
    a, b, q, th0 = 2.0, 3.0, 1.7, 0.8
    sm = OptimalModification(sigma=1.0, A_n=[[-a]], B=[[b]], Q=[[q]]).sigma_max(th0)
    assert sm == pytest.approx(4 * a * a / (b * b * th0 * th0), rel=1e-12)


def test_dead_zone():
    P = lyapunov(np.array([[-1.0]]), np.array([[1.0]]))
    dz = DeadZone.from_disturbance_bound(P, np.eye(1), d_max=0.1, delta=0.5)
    assert dz.e0 == pytest.approx(2 * 0.5 * 0.1 / 1.0)  # Eq. (6.2)
    e = np.linspace(0, 0.3, 301)
    mu = dz.factor(e)
    assert np.all(mu[e <= 0.5 * dz.e0] == 0) and np.all(mu[e >= dz.e0] == 1)
    # continuous ramp: Lipschitz constant 1/((1 - delta) e0) (Eq. (6.4)), grid step 0.001
    assert np.abs(np.diff(mu)).max() <= 0.001 / (0.5 * dz.e0) + 1e-12
    law = AdaptiveLaw(gamma=5.0, dead_zone=dz)
    s = law.init(1, [0.3])
    s2 = law.step(s, 0.01, np.ones((1, 1)), np.full((1, 1), 0.02), e=np.full((1, 1), 0.04))
    np.testing.assert_array_equal(s2["theta"], s["theta"])  # inside the zone: frozen
    hard = DeadZone(e0=0.1)
    assert list(hard.factor(np.array([0.05, 0.1, 0.11]))) == [0.0, 0.0, 1.0]


def test_covariance_gain_bounded_and_spd():
    # psi = 0: Gamma' = alpha_10 (1 - |G|/K) G, logistic growth to |G| = K (spec Sec. 6.13 (b))
    law = AdaptiveLaw(
        gamma=np.diag([1.0, 2.0]), gain=CovarianceGain(alpha_10=2.0, k_alpha=10.0, alpha_2=0.0)
    )
    s = law.init(1, [0.0, 0.0])
    for _ in range(3000):
        s = law.step(s, 1e-2, np.zeros((1, 2)), np.zeros((1, 1)))
    assert np.linalg.norm(s["gamma"][0], 2) == pytest.approx(10.0, rel=1e-3)
    law2 = AdaptiveLaw(gamma=1.0, gain=CovarianceGain(alpha_10=1.0, k_alpha=5.0, alpha_2=1.0))
    s = law2.init(1, [0.0, 0.0, 0.0])
    rng = np.random.default_rng(0)
    for _ in range(2000):
        s = law2.step(s, 1e-2, rng.normal(size=(1, 3)), rng.normal(size=(1, 1)))
        assert np.linalg.eigvalsh(s["gamma"][0]).min() > 0


def test_bad_parameters():
    with pytest.raises(ParameterError, match="gamma must be a finite number > 0"):
        AdaptiveLaw(gamma=-1.0)
    with pytest.raises(ParameterError, match="gamma must be symmetric"):
        AdaptiveLaw(gamma=[[1.0, 0.5], [0.0, 1.0]])
    with pytest.raises(ParameterError, match="gamma must be positive definite"):
        AdaptiveLaw(gamma=[[1.0, 0.0], [0.0, -1.0]])
    with pytest.raises(ParameterError, match=r"eps must be in \(0, 1\]"):
        BallProjection(radius=1.0, eps=1.5)
    with pytest.raises(ParameterError, match="interval"):
        IntervalProjection(low=1.0, high=0.5)
    with pytest.raises(DimensionError, match="psi must be of shape"):
        law = AdaptiveLaw(gamma=1.0)
        law.step(law.init(1, [0.0, 0.0]), 0.01, np.ones((1, 3)), np.ones((1, 1)))
    with pytest.raises(DimensionError, match="gamma must be of size 2"):
        AdaptiveLaw(gamma=np.eye(3)).init(1, [0.0, 0.0])
    with pytest.raises(ParameterError, match="diagonal with an IntervalProjection"):
        AdaptiveLaw(gamma=[[1.0, 0.2], [0.2, 1.0]], projection=IntervalProjection(low=0, high=1))


def test_k_modification_short_window_is_extra_leakage():
    # Eq. (6.27) with e = 0 and a short window T: int_{t-T}^t theta ~ T theta, so
    # theta' ~ -(sigma + k T) theta -> theta(t) ~ e^{-(sigma + k T) t} theta(0)
    from adaptflight.laws import KModification

    ts, n, k, sigma = 1e-3, 2, 50.0, 0.5
    law = AdaptiveLaw(gamma=1.0, modifications=(KModification(sigma=sigma, k=k, window_samples=n),))
    s = law.init(1, [1.0])
    for _ in range(1000):
        s = law.step(s, ts, np.zeros((1, 1)), np.zeros((1, 1)))
    assert s["theta"][0, 0, 0] == pytest.approx(np.exp(-(sigma + k * n * ts) * 1.0), rel=1e-2)
    # the window integral is exact for the sampled estimate: z = ts * (last n values)
    buf = s["mods"]["0"]["buf"][0, :, 0, 0]
    assert s["mods"]["0"]["z"][0, 0, 0] == pytest.approx(ts * buf.sum(), rel=1e-12)
    with pytest.raises(ParameterError, match="window_samples must be an integer >= 1"):
        KModification(sigma=0.1, k=1.0, window_samples=0)


LAWS = [
    AdaptiveLaw(gamma=2.0),
    AdaptiveLaw(gamma=np.diag([1.0, 2.0, 3.0])),
    AdaptiveLaw(gamma=2.0, projection=BallProjection(radius=0.5, eps=0.2)),
    AdaptiveLaw(gamma=2.0, projection=IntervalProjection(low=-0.2, high=0.3)),
    AdaptiveLaw(gamma=2.0, dead_zone=DeadZone(e0=0.05, delta=0.5)),
    AdaptiveLaw(gamma=2.0, modifications=(SigmaModification(sigma=0.5), EModification(sigma=1.0))),
    AdaptiveLaw(gamma=2.0, gain=CovarianceGain(alpha_10=1.0, k_alpha=10.0, alpha_2=0.5)),
]


@pytest.mark.parametrize("law", LAWS, ids=lambda law: repr(law)[:60])
def test_builtin_laws_conform(law):
    from adaptflight.sim import check_law

    check_law(law, np.zeros((3, 2)))


def test_stateful_and_delay_laws_conform():
    from adaptflight.laws import DerivativeFreeLaw, KalmanGain, KModification
    from adaptflight.sim import check_law

    check_law(DerivativeFreeLaw(alpha_1=0.5, alpha_2=0.1, delay_samples=3), np.zeros((3, 1)))
    check_law(
        AdaptiveLaw(gamma=1.0, modifications=(KModification(sigma=0.1, k=1.0, window_samples=4),)),
        np.ones((3, 1)),
    )
    check_law(AdaptiveLaw(gamma=np.eye(3), gain=KalmanGain(sigma=0.5, q_k=0.1)), np.zeros(3))


def test_run_gamma_batch_equals_separate_gains():
    # a gain sweep as one batch: run i with run_gamma[i] must equal a law with gamma * run_gamma[i]
    # (exact: element-wise projection is Gamma times the unit-gain projection, Eq. (6.21)-(6.26));
    # the push drives the estimates into the projection boundary layer
    from adaptflight.laws import AdaptiveLaw, IntervalProjection

    proj = IntervalProjection(low=[-1.0, -0.5], high=[1.0, 0.5], eps=0.9)
    scales = np.array([[1.0, 1.0], [2.0, 0.5], [5.0, 3.0]])
    batch = AdaptiveLaw(gamma=[1.0, 4.0], projection=proj, run_gamma=scales)
    st = batch.init(3, [0.0, 0.0])
    singles = [AdaptiveLaw(gamma=[1.0 * a, 4.0 * b], projection=proj) for a, b in scales]
    sts = [law.init(1, [0.0, 0.0]) for law in singles]
    psi = np.array([[1.0, -0.7]])
    for k in range(400):
        ePB = np.array([[-np.sin(0.01 * k) - 0.3]])
        st = batch.step(st, 0.01, np.repeat(psi, 3, 0), np.repeat(ePB, 3, 0))
        sts = [law.step(s, 0.01, psi, ePB) for law, s in zip(singles, sts, strict=True)]
    expected = np.concatenate([s["theta"] for s in sts])
    assert np.allclose(st["theta"], expected, rtol=0, atol=1e-14)
    assert np.abs(expected).max() > 0.5  # the boundary layer was reached


def test_run_gamma_validation():
    from adaptflight.errors import DimensionError, ParameterError
    from adaptflight.laws import AdaptiveLaw, BallProjection

    with pytest.raises(ParameterError, match="run_gamma must be finite numbers > 0"):
        AdaptiveLaw(gamma=1.0, run_gamma=[1.0, -2.0])
    with pytest.raises(ParameterError, match="IntervalProjection or none"):
        AdaptiveLaw(gamma=1.0, projection=BallProjection(radius=1.0), run_gamma=[1.0, 2.0])
    with pytest.raises(DimensionError, match="run_gamma must be of shape \\(3,\\)"):
        AdaptiveLaw(gamma=1.0, run_gamma=[1.0, 2.0]).init(3, [0.0])


def test_projection_operators_before_any_clipping():
    # Proj itself (apply), not the step that contains the estimate afterwards: with
    # f = ((1 + eps)|theta - c|^2 - R^2) / (eps R^2) written out here (thesis Sec. 5.2, the
    # projection operator), (a) on the outer boundary f = 1 with an outward y the update is
    # tangent: grad f^T Proj = 0; (b) inside the band 0 < f < 1 the ball's Proj is
    # Gamma y - Gamma g g^T Gamma y f / (g^T Gamma g), g = grad f; (c) the interval's scalar
    # Proj is gamma y (1 - f) exactly, with f of each element's own half-width
    from adaptflight.laws import BallProjection, IntervalProjection

    rng = np.random.default_rng(3)
    R, eps, c = 2.0, 0.2, np.array([0.5, -0.3, 0.1])
    ball = BallProjection(radius=R, eps=eps, center=c)
    A = rng.normal(size=(3, 3))
    G = A @ A.T + 3 * np.eye(3)  # an SPD gain
    for frac in (1.0, 0.9, 0.75):  # f = 1 and two points inside the band
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        r = R * np.sqrt((1 + eps * (frac if frac < 1 else 1.0)) / (1 + eps))
        theta = (c + r * u)[None, :, None]
        y = (2.0 * u + 0.3 * rng.normal(size=3))[None, :, None]  # outward: u . y > 0
        d = theta[0, :, 0] - c
        f = ((1 + eps) * d @ d - R**2) / (eps * R**2)
        g = 2 * (1 + eps) * d / (eps * R**2)
        gy = G @ y[0, :, 0]
        expect = gy - (G @ g) * (g @ gy) * f / (g @ G @ g)
        got = ball.apply(theta, y, G)[0, :, 0]
        np.testing.assert_allclose(got, expect, rtol=1e-12, atol=1e-12)
        if frac == 1.0:
            assert f == pytest.approx(1.0, abs=1e-12)
            assert abs(g @ got) <= 1e-12 * np.linalg.norm(g) * np.linalg.norm(gy)
    lo, hi = np.array([-1.0, 0.0]), np.array([1.0, 4.0])
    box = IntervalProjection(low=lo, high=hi, eps=eps)
    cm, tm = (lo + hi) / 2, (hi - lo) / 2
    dd = np.array([0.985, -0.99]) * tm  # both inside the band, one outward per sign
    theta = (cm + dd)[None, :, None]
    y = np.array([0.4, -0.7])[None, :, None]  # y d > 0 for both
    fe = ((1 + eps) * dd**2 - tm**2) / (eps * tm**2)
    assert np.all((fe > 0) & (fe < 1))
    got = box.apply(theta, y, 2.5)[0, :, 0]
    np.testing.assert_allclose(got, 2.5 * y[0, :, 0] * (1 - fe), rtol=1e-14, atol=0)
    # inward y: unchanged
    np.testing.assert_array_equal(box.apply(theta, -y, 2.5)[0, :, 0], -2.5 * y[0, :, 0])
