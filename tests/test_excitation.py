"""Persistency of excitation level (thesis Sec. 17.3, spec part 3 Sec. 5.5)."""

import numpy as np
import pytest

from adaptflight.errors import DimensionError, ParameterError
from adaptflight.lti import excitation, excitation_profile

DT = 1e-3
T = np.arange(0, 20, DT)


def test_sin_cos_window_two_pi():
    # int_t^{t+W} [sin, cos][sin, cos]^T has eigenvalues W/2 +- |sin W|/2 for every t; W = 2 pi
    # gives pi. The window is rounded to whole samples (6283 dt), hence the exact W below.
    psi = np.stack([np.sin(T), np.cos(T)], axis=-1)
    W = round(2 * np.pi / DT) * DT
    assert excitation(psi, DT, 2 * np.pi) == pytest.approx(W / 2 - abs(np.sin(W)) / 2, rel=1e-6)


def test_collinear_regressor_is_not_exciting():
    psi = np.stack([np.sin(T), 2 * np.sin(T)], axis=-1)
    assert excitation(psi, DT, 2 * np.pi) == pytest.approx(0.0, abs=1e-9)


def test_constant_plus_sine():
    # [1, sin t] over 2 pi: [[2 pi, 0], [0, pi]] -> lambda_min = pi at every window start
    psi = np.stack([np.ones_like(T), np.sin(T)], axis=-1)
    prof = excitation_profile(psi, DT, 2 * np.pi)
    np.testing.assert_allclose(prof, np.pi, rtol=1e-4)


def test_batched_shape():
    psi = np.stack([np.sin(T), np.cos(T)], axis=-1)
    batch = np.stack([psi, 2 * psi])
    lvl = excitation(batch, DT, 2 * np.pi)
    assert lvl.shape == (2,)
    np.testing.assert_allclose(lvl, np.array([1, 4]) * lvl[0], rtol=1e-12)  # quadratic in psi
    assert lvl[0] == pytest.approx(np.pi, rel=1e-4)


def test_bad_input():
    with pytest.raises(DimensionError, match="signal must be of shape"):
        excitation(np.ones(10), DT, 1.0)
    with pytest.raises(ParameterError, match="dt must be"):
        excitation(np.ones((10, 2)), -1.0, 1.0)
    with pytest.raises(ParameterError, match="window must be in"):
        excitation(np.ones((10, 2)), 0.1, 5.0)
    with pytest.raises(ParameterError, match="signal must be finite"):
        excitation(np.full((10, 2), np.nan), 0.1, 0.5)
