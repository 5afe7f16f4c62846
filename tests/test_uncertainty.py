"""Uncertainty model of thesis Sec. 12.1 / App. 17.2: delta method, 5-sigma bounds, sampling."""

import numpy as np
import pytest

from adaptflight.errors import ParameterError
from adaptflight.plants import UncertaintyModel, eta_bounds, ratio_moments
from adaptflight.plants.quadrotor import nominal_params, worst_case_params

U = UncertaintyModel()


def test_ratio_moments_against_monte_carlo():
    # spec part 3 Sec. 5.4 [R]: X~N(2, 0.1^2), Y~N(5, 0.2^2), rho = 0.3; mean within 0.1 %,
    # variance within 10 % (first-order approximation). Our own MC, 2e6 samples, seed 0.
    rng = np.random.default_rng(0)
    cov = 0.3 * 0.1 * 0.2
    xy = rng.multivariate_normal([2, 5], [[0.01, cov], [cov, 0.04]], size=2_000_000)
    r = xy[:, 0] / xy[:, 1]
    m, v = ratio_moments(2.0, 5.0, 0.01, 0.04, cov)
    assert m == pytest.approx(r.mean(), rel=1e-3)
    assert v == pytest.approx(r.var(), rel=0.10)
    # 1/W, W ~ N(5, 0.5^2): E ~ 1/mu + var/mu^3 = 0.202 (Eq. 17.12 with X = 1)
    m1, v1 = ratio_moments(1.0, 5.0, 0.0, 0.25)
    assert m1 == pytest.approx(0.202, rel=1e-12)
    assert v1 == pytest.approx(0.25 / 625, rel=1e-12)


def test_input_gain_and_gyro_moments_eq_12_15_12_23():
    # K_n = 28.6/20 (abs 0.05), sigma_K = 0.98/0.52 (abs 0.005), H_n = -/+0.43 (abs 0.005),
    # sigma_H = 0.054/0.034 (abs 0.002): spec part 4 item 7
    kn, sk = U.input_gain_moments
    np.testing.assert_allclose(kn, [28.6, 28.6, 20.0], atol=0.05)
    np.testing.assert_allclose(sk, [0.98, 0.98, 0.52], atol=0.005)
    hn, sh = U.gyro_moments
    np.testing.assert_allclose(hn, [-0.43, 0.43, 0.0], atol=0.005)
    np.testing.assert_allclose(sh, [0.054, 0.054, 0.034], atol=0.002)


def test_bounds_eq_12_54():
    # |Lambda - 1| <= 0.1713 / 0.1300 (abs 5e-4); |H_delta| <= 0.27 / 0.17 (abs 0.01);
    # lambda_max = 1.022 (abs 1e-3): spec part 4 item 8
    b = U.bounds
    np.testing.assert_allclose(b["lambda_K_minus_1"], [0.1713, 0.1713, 0.13], atol=5e-4)
    np.testing.assert_allclose(b["H_delta"], [0.27, 0.27, 0.17], atol=0.01)
    assert float(b["effectiveness_max"]) == pytest.approx(1.022, abs=1e-3)


def test_eta_bounds_and_the_printed_digit_slip():
    # Eq. (12.35) with lambda = 1.022, eps = 0.2: 1.022 + 0.2 + 1 = 2.222 (exact arithmetic)
    b = eta_bounds()
    assert b.conservative == pytest.approx(2.222, abs=1e-12)
    assert b.same_sign == pytest.approx(1.222, abs=1e-12)
    assert b.low_bandwidth == pytest.approx(0.222, abs=1e-12)
    # The printed 2.2022 and 1.2022 (Eq. 12.36, 12.37) follow from lambda_max = 1.0022 instead.
    slip = eta_bounds(effectiveness_max=1.0022)
    assert slip.conservative == pytest.approx(2.2022, abs=1e-12)
    assert slip.same_sign == pytest.approx(1.2022, abs=1e-12)


def test_nominal_and_worst_case_parameters():
    p = nominal_params()
    # K_n = 1/0.035 = 28.571 (1e-3), K_n A_n = -1.32 (abs 0.01): spec part 4 item 6, Eq. 12.51
    assert p.input_gain[1] == pytest.approx(28.571, abs=1e-3)
    assert p.rate_pole[1] == pytest.approx(-1.32, abs=0.01)
    # hover: 4 K_T Omega0^2 = m g with Omega0 = 387.84 rad/s (ch. 14), 0.5 %
    assert p.hover_speed == pytest.approx(387.84, rel=0.005)
    # H of Eq. (12.16): ((Iyy - Izz)/Ixx, ...) = (-0.4286, 0.4286, 0)
    np.testing.assert_allclose(p.gyro, [-0.015 / 0.035, 0.015 / 0.035, 0.0], atol=1e-12)
    w = worst_case_params()
    assert w.effectiveness == pytest.approx(1.022, abs=1e-3)  # 2.52e-5 / 2.465e-5
    assert (w.inertia[1], w.damping[1], w.tau_motor) == (0.03, -0.03, 0.05)  # Table 12.8


def test_sampling_is_truncated_and_reproducible():
    a = U.sample(np.random.default_rng(42), 20_000)
    b = U.sample(np.random.default_rng(42), 20_000)
    np.testing.assert_array_equal(a["inertia"], b["inertia"])
    z = (a["inertia"] - np.asarray(U.inertia_mean)) / np.asarray(U.inertia_std)
    assert np.abs(z).max() <= 5.0
    assert np.abs(z.mean(axis=0)).max() < 0.05  # 20k samples: 4 standard errors of the mean
    assert a["tau_motor"].min() >= 0.05 and a["tau_motor"].max() <= 0.1
    assert np.abs(a["k_thrust_ratio"] - 1).max() <= 5 * 44e-4


def test_bad_input():
    with pytest.raises(ParameterError, match="rng must be a numpy.random.Generator"):
        U.sample(0, 10)
    with pytest.raises(ParameterError, match="n must be an integer >= 1"):
        U.sample(np.random.default_rng(), 0)
    with pytest.raises(ParameterError, match="tau_range must be"):
        UncertaintyModel(tau_range=(0.1, 0.05))
    with pytest.raises(ParameterError, match="mean_y must be nonzero"):
        ratio_moments(1.0, 0.0, 0.1, 0.1)
    with pytest.raises(ParameterError, match="inertia must be positive"):
        nominal_params().with_(inertia=(0.035, 0.0, 0.05))
    with pytest.raises(ParameterError, match="tau_motor must be a finite number > 0"):
        nominal_params().with_(tau_motor=-1.0)


def test_mrac_parameter_bounds_eq_13_27():
    # item 9: alpha_2 Y [-0.2068, 0.1463] (abs 5e-4; printed "0.01463" is a typo), alpha_1 Y
    # [-0.0188, 0.0216] (abs 3e-4), alpha_2 Z [-0.1494, 0.1150] (abs 5e-4)
    from adaptflight.plants import mrac_parameter_bounds

    b = mrac_parameter_bounds()
    np.testing.assert_allclose(b["alpha_2"][1], [-0.2068, 0.1463], atol=5e-4)
    np.testing.assert_allclose(b["alpha_1"][1], [-0.0188, 0.0216], atol=3e-4)
    np.testing.assert_allclose(b["alpha_2"][2], [-0.1494, 0.1150], atol=5e-4)


def test_z_axis_rate_pole():
    # item 6 / Eq. (12.51): the thesis prints K_n A_n = -0.37 for Z, but Table 12.1 gives
    # A33 = -19e-3 and Izz = 0.05, i.e. -0.38 exactly; -0.37 needs A33 = -0.0185. We keep the table
    # value (docs/reproduction.md); the difference is right at the spec's abs 0.01 tolerance.
    assert nominal_params().rate_pole[2] == pytest.approx(-0.019 / 0.05, rel=1e-12)
    assert abs(nominal_params().rate_pole[2] - (-0.37)) <= 0.01 + 1e-12
