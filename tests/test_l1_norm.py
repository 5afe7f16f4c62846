"""L1 norm (thesis Definition 17.1.5) against analytic values, the thesis example and theory."""

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptflight.errors import DimensionError, ParameterError
from adaptflight.lti import hinf_norm, l1_norm, l1_norm_bound, l1_norm_info

tf = control.tf


def _coth(x):
    return math.cosh(x) / math.sinh(x)


# Analytic impulse-response integrals (spec part 3 Sec. 5.2; each derived by hand).
ANALYTIC = [
    (tf([1], [1, 1]), 1.0),  # e^{-t}
    (tf([1], [1, 0.1]), 10.0),  # e^{-0.1 t}
    (tf([1], [1, 2, 1]), 1.0),  # t e^{-t}: repeated pole (an eigen-based method fails here)
    (tf([-1, 1], [1, 2, 1]), 4 * math.exp(-0.5) - 1),  # (1 - 2t) e^{-t}, one sign change
    (tf([1, 2], [1, 1]), 2.0),  # delta + e^{-t}: feedthrough counts |D|
    (tf([1, 0], [1, 1]), 2.0),  # delta - e^{-t}
    (tf([3], [1]), 3.0),  # static gain
]
ANALYTIC += [
    # 1/(s^2 + 2 zeta s + 1): coth(pi zeta / (2 sqrt(1 - zeta^2))), derived from the lobe series.
    (tf([1], [1, 2 * z, 1]), _coth(math.pi * z / (2 * math.sqrt(1 - z * z))))
    for z in (0.05, 0.1, 0.3, 0.5, 0.7)
]


@pytest.mark.parametrize("sys,expected", ANALYTIC)
def test_analytic_values(sys, expected):
    info = l1_norm_info(sys, rtol=1e-9)
    assert info.value == pytest.approx(expected, rel=1e-8)
    assert info.error_bound <= 1e-9 * expected + 1e-12


@pytest.mark.parametrize("rtol", [1e-3, 1e-6, 1e-10])
def test_accuracy_matches_rtol(rtol):
    # Lightly damped case (zeta = 0.05) has ~200 sign changes: the hardest of the list.
    z = 0.05
    exact = _coth(math.pi * z / (2 * math.sqrt(1 - z * z)))
    info = l1_norm_info(tf([1], [1, 2 * z, 1]), rtol=rtol)
    assert abs(info.value - exact) <= rtol * exact
    assert abs(info.value - exact) <= info.error_bound + 1e-12 * exact


def test_thesis_example_definition_17_1_5():
    # G = [[1/(s+1), 1/(s+0.1)], [0, 1/(s+1)]] -> max(1 + 10, 1) = 11 (thesis Def. 17.1.5).
    G = tf([[[1], [1]], [[0], [1]]], [[[1, 1], [1, 0.1]], [[1], [1, 1]]])
    info = l1_norm_info(G)
    assert info.value == pytest.approx(11.0, rel=1e-6)
    np.testing.assert_allclose(info.entries, [[1, 10], [0, 1]], rtol=1e-6, atol=1e-12)


def test_plain_tuple_input_and_mimo_state_space():
    A = np.diag([-1.0, -0.1])
    B = np.eye(2)
    C = np.array([[1.0, 1.0]])
    assert l1_norm((A, B, C, np.zeros((1, 2)))) == pytest.approx(11.0, rel=1e-6)
    assert l1_norm(control.ss(A, B, C, [[0.5, -0.5]])) == pytest.approx(12.0, rel=1e-6)


def test_unstable_is_inf_and_hidden_unstable_mode_is_not():
    assert l1_norm(tf([1], [1, -1])) == math.inf
    assert l1_norm(tf([1], [1, 0])) == math.inf  # marginal: an integrator is not BIBO stable
    # (s - 1)/((s - 1)(s + 1)) = 1/(s + 1): the unstable mode is hidden, so the norm is 1.
    assert l1_norm(tf([1, -1], [1, 0, -1])) == pytest.approx(1.0, rel=1e-6)


def test_l1_at_least_hinf_and_dc_for_random_siso():
    rng = np.random.default_rng(1)
    np.random.seed(1)  # noqa: NPY002 (control.rss draws from the global generator)
    for _ in range(20):
        n = int(rng.integers(1, 6))
        sys = control.rss(n, 1, 1, strictly_proper=bool(rng.integers(0, 2)))
        if np.max(np.linalg.eigvals(sys.A).real) > -1e-3:
            continue
        l1 = l1_norm(sys)
        # ||G||_L1 >= ||G||_Hinf >= |G(0)| (spec part 3 Sec. 5.2 sanity relations)
        assert l1 >= hinf_norm(sys) * (1 - 1e-6)
        assert hinf_norm(sys) >= abs(float(np.squeeze(control.dcgain(sys)))) * (1 - 1e-9)


stable_poly = st.lists(st.floats(0.05, 20.0), min_size=1, max_size=4)


@settings(max_examples=40, deadline=None)
@given(
    poles=stable_poly,
    k=st.floats(-10, 10).filter(lambda x: abs(x) > 1e-3),
    tau=st.floats(1e-3, 100.0),
)
def test_properties(poles, k, tau):
    den = np.poly(-np.asarray(poles))
    G = tf([1.0], den)
    base = l1_norm(G)
    # scaling: ||k G|| = |k| ||G||
    assert l1_norm(tf([k], den)) == pytest.approx(abs(k) * base, rel=1e-5)
    # first-order lag has unit L1 norm for every time constant
    assert l1_norm(tf([1], [tau, 1])) == pytest.approx(1.0, rel=1e-6)
    # Lemma 17.1.9: ||G1 G2|| <= ||G1|| ||G2||
    G2 = tf([1, -1.0], [1, 3.0])
    assert l1_norm(G * G2) <= base * l1_norm(G2) * (1 + 1e-5)
    # all real poles -> impulse response of one sign -> L1 = |G(0)|
    assert base == pytest.approx(1.0 / np.prod(poles), rel=1e-5)


def test_l1_bound_section_17_4():
    # Optimal-a values of spec part 3 Sec. 5.6 [R], each checked against the true norm.
    assert l1_norm_bound(tf([1], [1, 1])) == pytest.approx(1.0, rel=1e-6)
    assert l1_norm_bound(tf([1], [1, 2, 1])) == pytest.approx(1.088662, rel=1e-5)
    assert l1_norm_bound(tf([-1, 1], [1, 2, 1])) == pytest.approx(1.583298, rel=1e-5)
    assert l1_norm_bound(tf([1], [1, 0.6, 1])) == pytest.approx(2.440113, rel=1e-5)
    assert l1_norm_bound(tf([1], [1, 0.6, 1]), a=0.15) == pytest.approx(2.440840, rel=1e-5)
    # closed form for 1/(s+1) at a: sqrt(1/(2(1-a)) / (2a))
    a = 0.3
    assert l1_norm_bound(tf([1], [1, 1]), a=a) == pytest.approx(
        math.sqrt(1 / (2 * (1 - a)) / (2 * a)), rel=1e-10
    )


def test_eq_17_27_counterexample():
    # |H(jw)| = |M(jw)| everywhere yet ||h||_L1 > ||m||_L1: thesis Eq. (17.27) is false as printed.
    M = tf([1], [1, 1])
    H = tf([-1, 1], [1, 2, 1])
    w = np.logspace(-2, 2, 50)
    np.testing.assert_allclose(np.abs(H(1j * w)), np.abs(M(1j * w)), rtol=1e-12)
    assert l1_norm(H) > l1_norm(M) * 1.4


def test_bad_input_messages():
    with pytest.raises(ParameterError, match="proper"):
        l1_norm(tf([1, 0, 0], [1, 1]))
    with pytest.raises(DimensionError, match="square"):
        l1_norm((np.ones((2, 3)), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))))
    with pytest.raises(DimensionError, match="B must be of shape"):
        l1_norm((-np.eye(2), np.ones((3, 1)), np.ones((1, 2)), np.zeros((1, 1))))
    with pytest.raises(ParameterError, match="finite"):
        l1_norm((np.array([[np.nan]]), [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(ParameterError, match="rtol must be"):
        l1_norm(tf([1], [1, 1]), rtol=0.5)
    with pytest.raises(ParameterError, match="continuous-time"):
        l1_norm(tf([1], [1, 0.5], 0.1))
    with pytest.raises(ParameterError, match="strictly proper"):
        l1_norm_bound(tf([1, 2], [1, 1]))
    with pytest.raises(ParameterError, match=r"a must be in \(0, alpha\)"):
        l1_norm_bound(tf([1], [1, 1]), a=2.0)


def test_high_order_transfer_function_with_large_coefficients():
    # regression: a 10th-order tf whose companion form holds entries ~1.6e15 (G_d G_1 of Sec.
    # 13.3.1 at K = 9) was reported 0 (the marginal-pole margin scaled with the entries, and the
    # Krylov reduction then dropped every state). Reference: brute-force integral of |g(t)| from
    # scipy's impulse response on a fine grid over 30 s (tolerance 1e-3 relative: grid error)
    from scipy import signal

    num = [
        -1828.82857,
        -412748.286,
        8673141.71,
        4137958150.0,
        85536715400.0,
        921868343000.0,
        3453851430000.0,
        3126857140000.0,
    ]
    den = [
        0.0025,
        1.85471429,
        549.488571,
        81310.7714,
        6403339.14,
        304810719.0,
        10525494100.0,
        159827915000.0,
        1388051200000.0,
        3926994290000.0,
        3126857140000.0,
    ]
    t = np.linspace(0, 30, 600001)
    _, g = signal.impulse(signal.lti(num, den), T=t)
    ref = np.trapezoid(np.abs(g), t)
    assert l1_norm(control.tf(num, den)) == pytest.approx(ref, rel=1e-3)
    assert ref > 1.9


def test_two_zeros_inside_one_grid_step():
    # g(t) = ((t - a)^2 - d^2) e^{-t}: zeros at a -+ d = 1.05, 1.15, both inside the grid step
    # [1.0, 1.25] (h = 0.25/|lambda| = 0.25), so only the hidden-pair test can find them.
    # Laplace: 2/(s+1)^3 - 2a/(s+1)^2 + (a^2 - d^2)/(s+1). Exact value from the antiderivative
    # F = -(p + p' + p'') e^{-t} of p(t) e^{-t} between the zeros (analytic, tolerance 1e-9).
    a, d = 1.1, 0.05
    num = np.polyadd(np.polyadd([2.0], np.polymul([-2 * a], [1, 1])),
                     np.polymul([a * a - d * d], [1, 2, 1]))  # fmt: skip
    G = tf(num, np.poly([-1.0, -1.0, -1.0]))

    def F(t):
        p = (t - a) ** 2 - d * d
        return -(p + 2 * (t - a) + 2) * math.exp(-t)

    z1, z2 = a - d, a + d
    exact = (F(z1) - F(0)) - (F(z2) - F(z1)) + (0 - F(z2))
    info = l1_norm_info(G, rtol=1e-10)
    assert info.n_sign_changes == 2
    assert info.value == pytest.approx(exact, rel=1e-9)
    assert abs(info.value - exact) <= info.error_bound + 1e-13


def test_the_grid_step_changes_when_the_fast_mode_dies():
    # g(t) = e^{-t} - 2 e^{-10 t}: the grid step is 0.025 s until the fast mode is dead (5 s),
    # then 0.25 s; one zero at t0 = ln 2 / 9. Antiderivative F = -e^{-t} + 0.2 e^{-10 t}, so
    # ||g||_1 = F(0) - 2 F(t0) (analytic, tolerance 1e-10).
    G = tf([1], [1, 1]) - tf([2], [1, 10])
    t0 = math.log(2) / 9

    def F(t):
        return -math.exp(-t) + 0.2 * math.exp(-10 * t)

    info = l1_norm_info(G, rtol=1e-11)
    assert info.n_sign_changes == 1
    assert info.value == pytest.approx(F(0) - 2 * F(t0), rel=1e-10)
    assert info.t_end > 5.0  # the integration went past the fast mode's death


def test_a_response_too_lightly_damped_to_converge_is_refused():
    # zeta = 1e-6: the tail bound needs ~56e6 grid steps (200/zeta to the 50-time-constant
    # horizon), beyond the 20e6 step limit; the norm must say so rather than return a guess
    with pytest.raises(RuntimeError, match="did not converge within 20000000 steps"):
        l1_norm(tf([1], [1, 2e-6, 1]))
