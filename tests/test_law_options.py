"""Every option of the adaptive law composes with every scheme it applies to (issue 17, item 1).

Options: the Q-modification (thesis Sec. 6.2.7, Eq. (6.39)-(6.45)), concurrent learning
(Sec. 6.2.10, Eq. (6.56)-(6.59)) with a centred difference or the Kalman smoother and with a
time-varying Gamma (Eq. (6.66)-(6.71)), and the Kalman adaptive gain (Sec. 6.3.1, Eq. (6.65)).
Schemes: DirectMRAC, IndirectMRAC, L1InputGain, AugmentedMRAC, AugmentedL1 on one plant,
``x' = A x + B Lambda (u + theta^T x)``, ``A = [[0, 1], [-4, -2.8]]``, ``B = [0, 1]^T``,
``theta = (1.5, -0.7)``, 100 Hz.
"""

import control
import numpy as np
import pytest

from adaptflight.controllers import (
    Augmented,
    AugmentedL1,
    AugmentedMRAC,
    DirectMRAC,
    IndirectMRAC,
    L1InputGain,
    LinearBaseline,
)
from adaptflight.errors import ParameterError
from adaptflight.laws import (
    AdaptiveLaw,
    BallProjection,
    CentredDifference,
    ConcurrentLearning,
    CovarianceGain,
    IntervalProjection,
    KalmanGain,
    KalmanSmoother,
    QModification,
)
from adaptflight.plants import LTIPlant
from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

A = np.array([[0.0, 1.0], [-4.0, -2.8]])
B = np.array([[0.0], [1.0]])
TH = np.array([1.5, -0.7])
LAM = 0.6
RATE = 100
TS = 1.0 / RATE
BASE = LinearBaseline(R=control.tf([4.0], [1.0]), C=[[1.0, 0.0]], ts=TS)

MEMORY = {
    "qmod": QModification(k=5.0, window_samples=100),
    "cl": ConcurrentLearning(stack_size=8),
    "cl_smoother": ConcurrentLearning(stack_size=8, derivative=KalmanSmoother(lag=3)),
}
GAINS = {
    "covariance": CovarianceGain(alpha_10=0.5, k_alpha=10.0, alpha_2=0.1),
    "kalman": KalmanGain(sigma=0.1, q_k=1.0),
    "kalman_sigma": KalmanGain(sigma=0.1, q_k=1.0, modification="sigma"),
}


def _scheme(name, gamma, memory=None, gain=None, truth=False):
    """A scheme of the matrix; ``truth`` starts every estimate at its true value."""
    th0 = TH[:, None] if truth else None
    if name == "direct":
        law = AdaptiveLaw(gamma=gamma, memory=memory, gain=gain)
        c = DirectMRAC(A_n=A, B=B, K_r=[[4.0]], theta_law=law, theta0=th0, kr0=[[4.0]], ts=TS)
        return c, 1.0, TH
    if name == "indirect":
        law = AdaptiveLaw(gamma=gamma, memory=memory, gain=gain)
        c = IndirectMRAC(A_n=A, B=B, K_r=[[4.0]], theta_law=law, theta0=th0, ts=TS,
                         gamma_lambda=1e-12 if truth else 2.0,
                         lambda0=LAM if truth else 1.0)  # fmt: skip
        return c, LAM, TH
    if name == "l1":
        c = L1InputGain(A_n=A, B=B, C=[[1.0, 0.0]], gamma=(gamma,) * 3, K=20.0, ts=TS,
                        omega_bounds=(0.2, 2.0), theta_radius=10.0, sigma_bound=5.0,
                        omega0=LAM if truth else None, theta0=LAM * TH if truth else None,
                        memory=memory, theta_gain=gain)  # fmt: skip
        return c, LAM, LAM * TH
    if name == "aug_mrac":
        aug = AugmentedMRAC(
            A=A, B=B, ts=TS, theta0=th0, lambda0=1 - 1 / LAM if truth else 0.0,
            theta_law=AdaptiveLaw(gamma=gamma, projection=BallProjection(radius=10.0),
                                  memory=memory, gain=gain),
            lambda_law=AdaptiveLaw(gamma=1e-12 if truth else 2.0,
                                   projection=IntervalProjection(low=-2.0, high=0.9)),
        )  # fmt: skip
        return Augmented(baseline=BASE, adaptive=aug), LAM, TH
    assert name == "aug_l1" and gain is None
    aug = AugmentedL1(A=A, B=B, K=20.0, gammas=(gamma,) * 4, ts=TS, omega_bounds=(0.2, 2.0),
                      lambda_bounds=(-2.0, 2.0), theta_bounds=(-10.0, 10.0), sigma_bound=5.0,
                      omega0=LAM if truth else None, lambda0=LAM - 1 if truth else 0.0,
                      theta0=LAM * TH if truth else None, memory=memory)  # fmt: skip
    return Augmented(baseline=BASE, adaptive=aug), LAM, LAM * TH


SCHEMES = ("direct", "indirect", "l1", "aug_mrac", "aug_l1")


def _run(ctrl, lam, t_end, ref):
    plant = LTIPlant(A=A, B=B, C=np.eye(2), Lambda=lam, theta=TH)
    loop = Loop(plant=plant, controller=ctrl, reference=ref, command=CommandPath(delay_samples=0))
    return simulate(loop, SimConfig(t_end=t_end, controller_rate=RATE, plant_rate=RATE))


def _pe(t):
    return np.sin(2 * t) + np.sin(0.7 * t)


def _pe_then_constant(t):  # excitation for 8 s, then no PE
    return np.where(t < 8, np.sin(2 * t) + np.sin(0.7 * t), 1.0)


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("mem", list(MEMORY))
def test_memory_data_is_the_plants(scheme, mem):
    # The identification data each scheme supplies is the plant's: with every estimate frozen at
    # its true value (Gamma = 1e-12), the Q-modification residual theta^T q - c (Eq. (6.42)) and
    # the stack residuals theta^T psi_j - Delta_j (Eq. (6.59)) vanish to the sampled-data error,
    # second order in the period with the held inputs kept apart: < 0.5 % of the data (measured
    # 0.01-0.06 %, 0.18 % for AugmentedL1's held regressor u_a; with the held inputs integrated
    # as smooth signals the error was first order, 2-4 %).
    ctrl, lam, _ = _scheme(scheme, 1e-12, memory=MEMORY[mem], truth=True)
    res = _run(ctrl, lam, 10.0, _pe)
    assert res.ok.all()
    if mem == "qmod":
        resid, scale = np.abs(res["q_residual"][0]).max(), np.abs(res["c"][0]).max()
    else:
        assert res["stack_size"][0, -1, 0] == 8
        resid, scale = res["stack_residual_rms"][0, -1, 0], res["stack_rms"][0, -1, 0]
    assert scale > 0.1
    assert resid < 5e-3 * scale


def _options():
    for mem in MEMORY:
        yield mem, MEMORY[mem], None
    yield "cl+covariance", MEMORY["cl"], GAINS["covariance"]
    yield "kalman", None, GAINS["kalman"]
    yield "kalman-sigma", None, GAINS["kalman_sigma"]


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("opt", [o[0] for o in _options()])
def test_option_composes(scheme, opt):
    # Each combination runs, stays finite and changes the estimates (the option is in the loop);
    # a time-varying gain with the element-wise projection of AugmentedL1 is refused instead
    # (Proj_Gamma element-wise is defined for a constant diagonal Gamma).
    name, memory, gain = next(o for o in _options() if o[0] == opt)
    if scheme == "aug_l1" and gain is not None:
        with pytest.raises(ParameterError, match="gain must be None with an IntervalProjection"):
            AdaptiveLaw(gamma=1.0, projection=IntervalProjection(low=-1, high=1), gain=gain)
        return
    ctrl, lam, _ = _scheme(scheme, 1.0, memory=memory, gain=gain)
    plain, _, _ = _scheme(scheme, 1.0)
    res, ref = _run(ctrl, lam, 12.0, _pe_then_constant), _run(plain, lam, 12.0, _pe_then_constant)
    assert res.ok.all()
    th = res["theta"][0]
    assert np.all(np.isfinite(th))
    assert np.abs(th - ref["theta"][0]).max() > 1e-3


@pytest.mark.parametrize(
    ("scheme", "memory", "gain", "ratio"),
    [
        ("direct", MEMORY["cl"], None, 0.05),  # measured 0.0096 / 0.637
        ("direct", MEMORY["cl_smoother"], None, 0.05),  # 0.0164 / 0.637
        ("direct", MEMORY["cl"], GAINS["covariance"], 0.1),  # 0.0206 / 0.637
        ("direct", MEMORY["qmod"], None, 0.4),  # 0.142 / 0.637
        ("aug_l1", MEMORY["cl"], None, 0.05),  # 0.0138 / 0.787
    ],
)
def test_memory_learns_without_pe(scheme, memory, gain, ratio):
    # Sec. 6.2.7 / 6.2.10 and spec tests 6.8 (b), 6.11 (b): excitation for 8 s, then a constant
    # command (no PE); at 30 s the memory term's parameter error is below `ratio` times plain
    # MRAC's at the same Gamma = 1, which stalls. Ratios are the measured values with a margin of
    # 2-5x. Where this holds and where it does not (the schemes that also estimate the input
    # gain) is recorded in docs/reproduction.md, "Law options".
    ctrl, lam, truth = _scheme(scheme, 1.0, memory=memory, gain=gain)
    plain, _, _ = _scheme(scheme, 1.0)
    err = {}
    for key, c in (("opt", ctrl), ("plain", plain)):
        res = _run(c, lam, 30.0, _pe_then_constant)
        err[key] = np.linalg.norm(res["theta"][0, -1] - truth)
    assert err["opt"] < ratio * err["plain"]


def test_kalman_smoother_weights():
    # The smoother's weights differentiate polynomials up to degree 2 exactly (the model is a
    # triple integrator of white jerk, so quadratics are noise-free paths): sum w = 0,
    # sum w t = 1, sum w t^2 = 2 t_c; and on white noise of variance s^2 the derivative's
    # variance s^2 |w|^2 is below the centred difference's s^2 / (2 ts^2) for lag >= 2.
    ts = 0.01
    for lag in (1, 3, 8):
        w = KalmanSmoother(lag=lag, noise_std=1e-2, jerk_psd=10.0).weights(ts)
        t = np.arange(2 * lag + 1) * ts
        assert w.sum() == pytest.approx(0.0, abs=1e-8)
        assert w @ t == pytest.approx(1.0, rel=1e-7)
        assert w @ t**2 == pytest.approx(2 * t[lag], rel=1e-6)
        if lag >= 2:
            assert w @ w < 0.5 * (CentredDifference().weights(ts) @ CentredDifference().weights(ts))
    with pytest.raises(ParameterError, match="lag must be an integer in"):
        KalmanSmoother(lag=0)


def test_f_perp_with_a_matrix_gain():
    # Eq. (6.58) with a matrix Gamma: F_perp is idempotent and annihilates Gamma psi, so the
    # history term never acts along the current-data direction (spec 6.11 (a), 1e-12).
    from adaptflight.laws.memory import ConcurrentLearning as CL

    rng = np.random.default_rng(1)
    N, p = 3, 5
    G = np.array([[2.0, 0.3, 0.0], [0.3, 1.0, 0.1], [0.0, 0.1, 0.5]])[None]
    ms = {"X": rng.normal(size=(1, p, N)), "D": rng.normal(size=(1, p, 1)),
          "count": np.array([[p]])}  # fmt: skip
    psi = rng.normal(size=(1, N))
    theta = rng.normal(size=(1, N, 1))
    term, scaled = CL(stack_size=p).term(theta, psi, ms, G, 0.01)
    assert not scaled
    Gpsi = G[0] @ psi[0]
    assert abs(Gpsi @ term[0, :, 0]) < 1e-12 * np.linalg.norm(Gpsi) * np.linalg.norm(term)


def test_memory_needs_identification_data():
    # a scheme that supplies no data: one clear error at the first step, not a silent no-op
    from adaptflight.controllers import SplitIndirectMRAC

    c = SplitIndirectMRAC(
        A_n=A, B=B, K_r=[[4.0]],
        theta1_law=AdaptiveLaw(gamma=1.0, projection=IntervalProjection(low=-0.5, high=2.0)),
        theta2_law=AdaptiveLaw(gamma=1.0, memory=MEMORY["cl"]),
    )  # fmt: skip
    with pytest.raises(ParameterError, match="memory must be used in a scheme that supplies"):
        _run(c, LAM, 0.1, _pe)
    with pytest.raises(ParameterError, match="memory must be None, QModification"):
        AdaptiveLaw(gamma=1.0, memory="qmod")
