"""DC-8 short period of thesis Sec. 9.5: plant, baseline, closed-loop norms, the printed P."""

import control
import numpy as np
import pytest

from adaptflight.analysis import baseline_loop
from adaptflight.lti import l1_norm, l1_norm_info, lyapunov
from adaptflight.plants import dc8_short_period

SP = dc8_short_period()
# Thesis Sec. 9.5, printed with four decimals (MATLAB's lyap(A, I) convention).
P_PRINTED = np.array([[0.2518, -0.2970], [-0.2970, 0.7010]])


def test_modes():
    # omega_n = 3.58 rad/s, zeta = 0.753 (printed to 3 digits: abs 0.005 / 0.0005)
    ev = np.linalg.eigvals(SP.A)
    wn = abs(ev[0])
    assert wn == pytest.approx(3.58, abs=0.005)
    assert -ev[0].real / wn == pytest.approx(0.753, abs=0.0005)


def test_transfer_functions_eq_9_36_9_37():
    # G1 = (-0.04 s - 4.774)/(s^2 + 5.396 s + 12.85), G2 = (-4.59 s - 3.334)/(...): printed to
    # 3-4 significant digits, so rel 5e-4.
    g1, g2 = SP.elevator_to_alpha(), SP.elevator_to_q()
    np.testing.assert_allclose(np.trim_zeros(g1.num[0][0], "f"), [-0.04, -4.774], rtol=5e-4)
    np.testing.assert_allclose(g1.den[0][0], [1, 5.396, 12.85], rtol=5e-4)
    np.testing.assert_allclose(np.trim_zeros(g2.num[0][0], "f"), [-4.59, -3.334], rtol=5e-4)
    # zero of G1 at about -120 (exact -119.34)
    assert np.roots(np.trim_zeros(g1.num[0][0], "f"))[0] == pytest.approx(-119.34, abs=0.01)


def test_baseline_closed_loop_is_5_over_s_plus_5():
    # T(s) = alpha/alpha_cmd = 5/(s + 5) (thesis Eq. (9.39)): compare frequency responses
    loop = baseline_loop(SP.A, SP.B, SP.C, SP.thesis_baseline())
    w = np.logspace(-2, 3, 30)
    t_alpha = loop.T_xr(1j * w)[0, 0]
    np.testing.assert_allclose(t_alpha, 5 / (1j * w + 5), rtol=1e-8)


def test_norms_of_assumptions_8_1_1_and_8_1_2():
    loop = baseline_loop(SP.A, SP.B, SP.C, SP.thesis_baseline())
    info = l1_norm_info(loop.T_xr)
    # ||T_xr||_L1 = max(1.0, 7.8) = 7.8 (thesis Sec. 9.5; printed to 2 digits, abs 0.05)
    assert info.entries[0, 0] == pytest.approx(1.0, abs=1e-6)  # 5/(s+5) exactly
    assert info.entries[1, 0] == pytest.approx(7.8, abs=0.05)
    assert info.value == pytest.approx(7.8, abs=0.05)
    # The printed ||T_ur||_L1 = 1.2 cannot hold: T_ur has feedthrough D_R = -125, so its norm is at
    # least 125 (docs/reproduction.md). The computed value is 250.64.
    t_ur = l1_norm(loop.T_ur)
    assert t_ur >= 125.0
    assert t_ur != pytest.approx(1.2, rel=0.5)
    assert float(np.squeeze(loop.T_ur.D)) == pytest.approx(-125.0, rel=1e-3)


def test_printed_P_solves_matlab_convention_not_the_stated_equation():
    A = SP.A
    # The stated equation (Eq. (9.17)): A^T P + P A = -Q; our lyapunov solves it.
    P = lyapunov(A, np.eye(2))
    np.testing.assert_allclose(A.T @ P + P @ A, -np.eye(2), atol=1e-12)
    # The printed P solves A P + P A^T = -I instead (to its 4 printed decimals).
    np.testing.assert_allclose(A @ P_PRINTED + P_PRINTED @ A.T, -np.eye(2), atol=2e-3)
    np.testing.assert_allclose(lyapunov(A.T, np.eye(2)), P_PRINTED, atol=5e-5)
    # ... and does not solve the stated one: A^T P + P A is indefinite with it.
    M = A.T @ P_PRINTED + P_PRINTED @ A
    ev = np.linalg.eigvalsh(0.5 * (M + M.T))
    assert ev.min() < 0 < ev.max()
    assert not np.allclose(P, P_PRINTED, atol=1e-2)


def test_uncertain_plant_pole_counts():
    # Sec. 9.5: theta = (7.5 M_alpha, 2.5 M_q), Lambda = 0.5: open loop 1 unstable pole, baseline
    # closed loop 2 unstable poles.
    theta, lam = SP.thesis_uncertainty
    A_unc = SP.A + lam * SP.B @ theta[None, :]
    assert np.sum(np.linalg.eigvals(A_unc).real > 0) == 1
    loop = baseline_loop(A_unc, lam * SP.B, SP.C, SP.thesis_baseline())
    assert np.sum(np.linalg.eigvals(loop.T_xr.A).real > 0) == 2
    assert l1_norm(loop.T_xr) == float("inf")
    assert control.ss(loop.T_xr).nstates == 4
