"""L1 piecewise constant (thesis Sec. 7.3, Eq. (7.78)): spec part 2 Sec. 7.3 scenario [A]:
A_n = [[0, 1], [-1, -1.4]], B_m = [0; 1], B_um = [1; 0], C = [1, 1], omega = 0.7, omega_0 = 1,
D = 1/s, K = 20, f_m = 0.5 sin 2t + 1 + 0.4 x_2, f_um = 0.3 cos t + 0.2 sin x_1, r = step at 1 s,
L = 0, plant RK4 at T_s/20."""

import numpy as np
import pytest
import scipy.linalg as sla

from adaptflight.controllers import L1PiecewiseConstant
from adaptflight.errors import DimensionError, ParameterError
from adaptflight.plants import LTIPlant, NonlinearPlant
from adaptflight.signals import DisturbanceStep
from adaptflight.sim import CommandPath, Loop, SimConfig, check_controller, simulate

A_N = np.array([[0.0, 1.0], [-1.0, -1.4]])
B_M = np.array([[0.0], [1.0]])
B_UM = np.array([[1.0], [0.0]])


def _f(z, u, d):
    x, t = z[:, :2], z[:, 2]
    fm = 0.5 * np.sin(2 * t) + 1 + 0.4 * x[:, 1]
    fum = 0.3 * np.cos(t) + 0.2 * np.sin(x[:, 0])
    dx = x @ A_N.T + B_M[:, 0] * (0.7 * u[:, 0] + fm)[:, None] + B_UM[:, 0] * fum[:, None]
    return np.concatenate([dx, d[:, :1]], axis=1)  # t' = 1 via a constant disturbance


PLANT = NonlinearPlant(f=_f, n_states=3, n_inputs=1, measure=np.eye(3)[:2])


def _run(law, ts, t_end):
    rate = int(round(1 / ts))
    ctrl = L1PiecewiseConstant(A_n=A_N, B_m=B_M, B_um=B_UM, C=[[1.0, 1.0]], K=20.0, law=law, ts=ts)
    loop = Loop(
        plant=PLANT,
        controller=ctrl,
        reference=lambda t: np.where(t >= 1, 1.0, 0.0),
        command=CommandPath(delay_samples=0),
        events=(DisturbanceStep(time=0.0, value=1.0),),
    )
    return ctrl, simulate(loop, SimConfig(t_end=t_end, controller_rate=rate, plant_rate=rate * 20))


def _err(res):
    return np.abs(res["e"][0, res.t > 2]).max()


def test_error_orders_basic_and_modified():
    # spec [R Sec. R.7]: basic 1.86e-2 (T_s = 0.01), O(T_s); modified 1.57e-4, O(T_s^2).
    # Tests: modified < 0.05 x basic at T_s = 0.01; slopes ~1 and >= 1.8 on halving T_s.
    e = {
        (law, ts): _err(_run(law, ts, 6.0)[1])
        for law in ("basic", "modified")
        for ts in (0.01, 0.005)
    }
    assert e["basic", 0.01] == pytest.approx(1.86e-2, rel=0.05)
    assert e["modified", 0.01] == pytest.approx(1.57e-4, rel=0.05)
    assert e["modified", 0.01] < 0.05 * e["basic", 0.01]
    assert np.log2(e["basic", 0.01] / e["basic", 0.005]) == pytest.approx(1.0, abs=0.2)
    assert np.log2(e["modified", 0.01] / e["modified", 0.005]) >= 1.8


def test_tracking_and_the_proportional_integral_form():
    _, res = _run("modified", 0.01, 20.0)
    y = res["y"][0] @ np.array([1.0, 1.0])
    assert y[-1] == pytest.approx(1.0, abs=0.02)  # spec (c): [R] 1.011
    # spec (d): sigma_k = -Phi^-1 (e^{A_e T_s} e_k + sum_{j<=k} e_j), to 1e-12, with
    # A_e = A_n (L = 0) and Phi = A_e^-1 (e^{A_e T_s} - I) [B_m, B_um] computed here
    e = res["e"][0]
    eA = sla.expm(A_N * 0.01)
    Phi_inv = np.linalg.inv(np.linalg.solve(A_N, (eA - np.eye(2)) @ np.hstack([B_M, B_UM])))
    pi = -(e @ eA.T + np.cumsum(e, axis=0)) @ Phi_inv.T
    np.testing.assert_allclose(res["sigma"][0], pi, rtol=1e-12, atol=1e-12)


def test_no_uncertainty_means_no_prediction_error():
    # omega = omega_0 and f = 0: the predictor is the plant, e = 0 at every tick
    plant = LTIPlant(A=A_N, B=B_M, C=np.eye(2), E=np.zeros((2, 1)))
    ctrl = L1PiecewiseConstant(A_n=A_N, B_m=B_M, B_um=B_UM, C=[[1.0, 1.0]], K=20.0)
    res = simulate(
        Loop(
            plant=plant,
            controller=ctrl,
            reference=np.ones_like,
            command=CommandPath(delay_samples=0),
        ),
        SimConfig(t_end=5.0),
    )
    assert np.abs(res["e"]).max() < 1e-12


def test_validation_and_conformance():
    ctrl = L1PiecewiseConstant(A_n=A_N, B_m=B_M, B_um=B_UM, C=[[1.0, 1.0]], K=20.0)
    check_controller(ctrl, 2)
    assert ctrl.prefilter_gain[0, 0] == pytest.approx(1.0)  # -(C A_n^-1 B_m)^-1 for C = [1, 1]
    # spec E34: with C = [1, 0], H_m^-1 H_um = s + 1.4 and K D H_m^-1 H_um = K (s + 1.4)/s is proper
    L1PiecewiseConstant(A_n=A_N, B_m=B_M, B_um=B_UM, C=[[1.0, 0.0]], K=20.0)
    with pytest.raises(ParameterError, match="law must be 'modified' or 'basic'"):
        L1PiecewiseConstant(A_n=A_N, B_m=B_M, C=[[1.0, 1.0]], K=20.0, law="fast")
    with pytest.raises(DimensionError, match="C must be of shape"):
        L1PiecewiseConstant(A_n=A_N, B_m=B_M, C=[[1.0, 1.0, 0.0]], K=20.0)
    with pytest.raises(ParameterError, match="A_n \\+ L must be Hurwitz"):
        L1PiecewiseConstant(A_n=A_N, B_m=B_M, C=[[1.0, 1.0]], K=20.0, L=np.eye(2) * 3)


def test_mimo_unmatched_filters_and_tracking():
    # m = 2 regulated outputs, n = 3, one unmatched channel: the built filters equal
    # K/s [H_m(jw)^-1 H_um(jw)] at sample frequencies (independent complex linear algebra), and
    # the modified law tracks both outputs with a small prediction error
    A = np.array([[-1.0, 0.5, 0.0], [0.0, -2.0, 1.0], [0.3, 0.0, -3.0]])
    Bm = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    C = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.5]])
    ctrl = L1PiecewiseConstant(A_n=A, B_m=Bm, C=C, K=15.0, ts=0.01)
    Bum = ctrl._m["Bum"]
    for w in (0.3, 2.0, 10.0):
        s = 1j * w
        R = np.linalg.inv(s * np.eye(3) - A)
        ref = 15.0 / s * np.linalg.solve(C @ R @ Bm, C @ R @ Bum)
        for (i, j), blk in ctrl._m["unm"].items():
            Ad, Bd, Cd, Dd = blk.sys
            got = (Cd @ np.linalg.solve(s * np.eye(Ad.shape[0]) - Ad, Bd) + Dd)[0, 0]
            assert got == pytest.approx(ref[i, j], rel=1e-8)

    def f(z, u, d):
        x, t = z[:, :3], z[:, 3]
        fm = np.stack([0.3 * np.sin(t) + 0.2 * x[:, 2], 0.5 + 0.1 * x[:, 0]], axis=1)
        fum = 0.2 * np.cos(0.7 * t)
        dx = x @ A.T + (0.8 * u + fm) @ Bm.T + fum[:, None] * Bum[:, 0]
        return np.concatenate([dx, d[:, :1]], axis=1)

    plant = NonlinearPlant(f=f, n_states=4, n_inputs=2, measure=np.eye(4)[:3])
    res = simulate(
        Loop(
            plant=plant,
            controller=ctrl,
            reference=lambda t: np.stack([np.ones_like(t), -0.5 * np.ones_like(t)], 1),
            command=CommandPath(delay_samples=0),
            events=(DisturbanceStep(time=0.0, value=1.0),),
        ),
        SimConfig(t_end=15.0, controller_rate=100, plant_rate=2000),
    )
    y = res["y"][0, -1] @ C.T
    np.testing.assert_allclose(y, [1.0, -0.5], atol=0.03)
    assert np.abs(res["e"][0, res.t > 2]).max() < 1e-3
