"""Closed-loop reference model (Sec. 6.6), hedging (Sec. 6.4.1) and the Kalman gain (Sec. 6.3.1)."""

import numpy as np
import pytest

from adaptflight.controllers import DirectMRAC
from adaptflight.laws import AdaptiveLaw, KalmanGain
from adaptflight.plants import LTIPlant
from adaptflight.sim import CommandPath, Loop, SimConfig, check_controller, simulate


def _crm(L, RATE=1000):
    # spec Sec. 6.17 scalar case: A_n = -1, B = 1, psi = x, theta = 2, K_r = 1, Gamma = 10,
    # r = 1, x(0) = 0.5, theta(0) = 0, 30 s. Q = 2|A_n + L| makes P = 1, i.e. the spec's
    # V = e^2/2 + dtheta^2/(2 Gamma) and law theta' = -Gamma psi e B.
    c = DirectMRAC(
        A_n=[[-1.0]],
        B=[[1.0]],
        K_r=[[1.0]],
        theta_law=AdaptiveLaw(gamma=10.0),
        kr0=[[1.0]],
        L=[[L]],
        Q=[[2 * abs(-1 + L)]],
        ts=1 / RATE,
    )
    plant = LTIPlant(A=[[-1.0]], B=[[1.0]], C=[[1.0]], theta=[2.0], x0=[0.5])
    res = simulate(
        Loop(
            plant=plant, controller=c, reference=np.ones_like, command=CommandPath(delay_samples=0)
        ),
        SimConfig(t_end=30.0, controller_rate=RATE, plant_rate=RATE),
    )
    e = res["e"][0, :, 0]
    V = 0.5 * e**2 + 0.5 * (res["theta"][0, :, 0] - 2.0) ** 2 / 10
    peak = np.abs(res["x_ref"][0, :, 0] - (1 - np.exp(-res.t))).max()  # vs the open-loop model
    return e, V, np.sum(e**2) / RATE, peak


@pytest.fixture(scope="module")
def crm():
    return {L: _crm(L) for L in (0.0, -5.0, -20.0)}


def test_crm_lyapunov_and_bounds(crm):
    for L, (e, V, ie, peak) in crm.items():
        an_l = abs(-1 + L)
        # (a) V non-increasing (Eq. (6.110)), up to the O(ts) of the discrete laws
        assert np.diff(V).max() <= 1e-5 * V[0]
        # (b) sup|e| <= sqrt(2 V(0)) = 0.8062 (Eq. (6.112))
        assert np.abs(e).max() <= np.sqrt(2 * V[0]) == pytest.approx(0.8062, abs=1e-4)
        # (c) int e^2 <= V(0)/|A_n + L| (Eq. (6.115)); here V -> 0, so in continuous time it is an
        # equality (spec [R] 0.3250 / 0.0542 / 0.0155). The sampled laws deviate by O(ts): within
        # 2 % at 1 kHz, and the deviation halves at 2 kHz (checked below for L = -20).
        assert ie == pytest.approx(V[0] / an_l, rel=0.02)
        # (d) peaking of the model: |x_n - x_n_open| <= |L| sqrt(V(0)/(2 |A_n| |A_n + L|)) (6.119)
        assert peak <= abs(L) * np.sqrt(V[0] / (2 * an_l)) + 1e-12
    # (e) the trade-off: a larger |L| lowers int e^2 and raises the peaking
    ies = [crm[L][2] for L in (0.0, -5.0, -20.0)]
    peaks = [crm[L][3] for L in (0.0, -5.0, -20.0)]
    assert ies[0] > ies[1] > ies[2] and peaks[0] < peaks[1] < peaks[2]
    assert peaks[1] == pytest.approx(0.610, abs=0.01) and peaks[2] == pytest.approx(1.253, abs=0.01)
    e2, V2, ie2, _ = _crm(-20.0, RATE=2000)
    dev1 = abs(crm[-20.0][2] / (crm[-20.0][1][0] / 21) - 1)
    dev2 = abs(ie2 / (V2[0] / 21) - 1)
    assert dev2 < 0.6 * dev1  # first-order convergence to the continuous equality


def test_hedging_hides_the_saturation():
    # Eq. (6.78): with theta_hat = theta (no adaptation, gamma tiny) and the exact actuator model
    # in the hedge, e stays 0 while u saturates; without the hedge it does not.
    sat = 0.6

    def run(hedge, rate=100):
        c = DirectMRAC(
            A_n=[[-2.0]],
            B=[[1.0]],
            K_r=[[2.0]],
            theta_law=AdaptiveLaw(gamma=1e-12),
            theta0=[[1.0]],
            kr0=[[2.0]],
            hedge=hedge,
            ts=1 / rate,
        )
        plant = LTIPlant(A=[[-2.0]], B=[[1.0]], C=[[1.0]], theta=[1.0])
        return simulate(
            Loop(
                plant=plant,
                controller=c,
                reference=np.ones_like,
                command=CommandPath(delay_samples=0, saturation=sat),
            ),
            SimConfig(t_end=5.0, controller_rate=rate, plant_rate=rate),
        )

    hedged = run(lambda u: np.clip(u, -sat, sat))
    assert np.abs(hedged["u"]).max() == pytest.approx(sat)  # the actuator does saturate
    e_unhedged = np.abs(run(None)["e"]).max()
    # continuous time: e = 0 exactly; sampled, the hedge term theta x is held over the period,
    # so e = O(ts): tiny next to the unhedged error, and ten times smaller at 1 kHz
    e100 = np.abs(hedged["e"]).max()
    e1000 = np.abs(run(lambda u: np.clip(u, -sat, sat), rate=1000)["e"]).max()
    assert e_unhedged > 0.05 and e100 < 0.02 * e_unhedged
    assert e1000 < 0.2 * e100


def test_kalman_gain_riccati_steady_state():
    # Eq. (6.65) with constant |e| = e_bar: S' = -sigma e_bar S^2/R + Q_K ->
    # S* = sqrt(Q_K R/(sigma e_bar)) (spec Sec. 6.12 (a)), to 1e-6
    sigma, q, r, eb = 0.5, 2.0, 3.0, 0.4
    law = AdaptiveLaw(gamma=1.0, gain=KalmanGain(sigma=sigma, q_k=q, r=r))
    s = law.init(1, [0.0])
    e = np.full((1, 1), eb)
    for _ in range(20000):
        s = law.step(s, 1e-3, np.zeros((1, 1)), np.zeros((1, 1)), e=e)
    assert s["gamma"][0, 0, 0] == pytest.approx(np.sqrt(q * r / (sigma * eb)), rel=1e-6)
    law3 = AdaptiveLaw(gamma=np.eye(3), gain=KalmanGain(sigma=1.0, q_k=np.eye(3) * 0.1))
    s = law3.init(1, np.zeros(3))
    rng = np.random.default_rng(0)
    for _ in range(500):
        s = law3.step(
            s, 1e-2, rng.normal(size=(1, 3)), rng.normal(size=(1, 1)), e=rng.normal(size=(1, 2))
        )
        assert np.linalg.eigvalsh(s["gamma"][0]).min() > 0


def test_crm_validates_and_conforms():
    from adaptflight.errors import ParameterError

    with pytest.raises(ParameterError, match="A_n \\+ L must be Hurwitz"):
        DirectMRAC(
            A_n=[[-1.0]], B=[[1.0]], K_r=[[1.0]], theta_law=AdaptiveLaw(gamma=1.0), L=[[2.0]]
        )
    check_controller(
        DirectMRAC(
            A_n=[[-1.0]],
            B=[[1.0]],
            K_r=[[1.0]],
            L=[[-5.0]],
            theta_law=AdaptiveLaw(gamma=1.0),
            hedge=lambda u: np.clip(u, -1, 1),
        ),
        1,
    )


def test_kalman_gain_of_the_sigma_modification():
    # Sec. 6.3.1 on sigma-mod ("any added term", Eq. (6.60)-(6.64)): S' = -sigma S^2/R + Q_K
    # -> S* = sqrt(Q_K R/sigma) whatever e is (analytic, to 1e-6); and it composes with a scheme
    from adaptflight.errors import ParameterError

    sigma, q, r = 0.5, 2.0, 3.0
    law = AdaptiveLaw(gamma=1.0, gain=KalmanGain(sigma=sigma, q_k=q, r=r, modification="sigma"))
    s = law.init(1, [0.0])
    for _ in range(20000):
        s = law.step(s, 1e-3, np.zeros((1, 1)), np.zeros((1, 1)), e=np.zeros((1, 1)))
    assert s["gamma"][0, 0, 0] == pytest.approx(np.sqrt(q * r / sigma), rel=1e-6)
    with pytest.raises(ParameterError, match="modification must be 'e' or 'sigma'"):
        KalmanGain(sigma=1.0, q_k=1.0, modification="q")
