"""H2, H-infinity and Lyapunov against analytic values and python-control."""

import math

import control
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from adaptflight.errors import DimensionError, ParameterError
from adaptflight.lti import h2_norm, h2_norm_sq, hinf_norm, lyapunov

tf = control.tf


def test_first_order():
    # 1/(s+1): H2 = 1/sqrt(2), Hinf = 1 (spec part 3 Sec. 5.3)
    assert h2_norm(tf([1], [1, 1])) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert h2_norm_sq(tf([1], [1, 1])) == pytest.approx(0.5, rel=1e-12)
    assert hinf_norm(tf([1], [1, 1])) == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("zeta", [0.05, 0.2, 0.5])
def test_resonant_peak(zeta):
    # peak of 1/(s^2 + 2 zeta s + 1) is 1/(2 zeta sqrt(1 - zeta^2)) for zeta < 1/sqrt(2)
    assert hinf_norm(tf([1], [1, 2 * zeta, 1])) == pytest.approx(
        1 / (2 * zeta * math.sqrt(1 - zeta**2)), rel=1e-8
    )


def test_against_grid_for_random_mimo_with_feedthrough():
    rng = np.random.default_rng(3)
    np.random.seed(3)  # noqa: NPY002 (control.rss draws from the global generator)
    for _ in range(10):
        sys = control.rss(4, 2, 3)
        if np.max(np.linalg.eigvals(sys.A).real) > -1e-2:
            continue
        sys = control.ss(sys.A, sys.B, sys.C, rng.normal(size=(2, 3)))
        w = np.concatenate([[0.0], np.logspace(-3, 3, 20_000)])
        resp = np.moveaxis(sys(1j * w), -1, 0)  # (n_w, 2, 3)
        sv = np.linalg.svd(resp, compute_uv=False)[:, 0]
        k = int(np.argmax(sv))
        # independent peak: dense grid, then a bounded local search around the grid maximum
        lo, hi = w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]
        res = minimize_scalar(
            lambda x, g=sys: -np.linalg.norm(g(1j * x), 2),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-12},
        )
        peak = max(sv[k], -res.fun)
        val = hinf_norm(sys)
        assert val >= peak * (1 - 1e-9)
        assert val <= peak * (1 + 1e-6)


def test_unstable_and_proper():
    assert hinf_norm(tf([1], [1, -1])) == math.inf
    assert h2_norm(tf([1, 1], [1, 2])) == math.inf  # not strictly proper


def test_lyapunov_solves_stated_equation():
    A = np.array([[-0.8060, 1.0], [-9.1486, -4.59]])  # DC-8, thesis Eq. (9.34)
    P = lyapunov(A, np.eye(2))
    np.testing.assert_allclose(P @ A + A.T @ P, -np.eye(2), atol=1e-12)
    assert np.all(np.linalg.eigvalsh(P) > 0)


def test_bad_input():
    with pytest.raises(ParameterError, match="A must be Hurwitz"):
        lyapunov(np.array([[1.0, 0], [0, -1]]), np.eye(2))
    with pytest.raises(DimensionError, match="A must be a square matrix"):
        lyapunov(np.ones((2, 3)), np.eye(2))
    with pytest.raises(DimensionError, match="Q must be of shape"):
        lyapunov(-np.eye(2), np.eye(3))
    with pytest.raises(ParameterError, match="Q must be symmetric"):
        lyapunov(-np.eye(2), np.array([[1.0, 0.5], [0.0, 1.0]]))
    with pytest.raises(ParameterError, match="finite"):
        lyapunov(np.array([[np.nan]]), np.eye(1))
