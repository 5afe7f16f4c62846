"""Augmented MRAC with an observer-like reference model on the DC-8 short period (thesis Sec. 9.5).

Signals in degrees (as the thesis). Baseline R(s) = 5/s G1^-1(s); uncertainty theta = (7.5 M_alpha,
2.5 M_q), Lambda = 0.5; Gamma_1 = 100, Gamma_2 = 10, projection sets [-100, 0]^2 and [-2, 0],
Q = I, open-loop observer, estimates from 0. Controller and plant at 2 kHz (the loop is stiff: the
baseline has a pole at -119.34).
"""

import control
import numpy as np
import pytest

from adaptflight.controllers import Augmented, AugmentedMRAC, LinearBaseline
from adaptflight.errors import ParameterError
from adaptflight.laws import AdaptiveLaw, IntervalProjection
from adaptflight.plants import LTIPlant, dc8_short_period
from adaptflight.signals import PulseWave, SumOfSines
from adaptflight.sim import CommandPath, Loop, SimConfig, check_controller, simulate

SP = dc8_short_period()
THETA, LAM = SP.thesis_uncertainty
RATE = 2000
P_PRINTED = np.array([[0.2518, -0.2970], [-0.2970, 0.7010]])


def _amrac(**kw):
    return AugmentedMRAC(
        A=SP.A,
        B=SP.B,
        ts=1 / RATE,
        theta_law=AdaptiveLaw(gamma=100.0, projection=IntervalProjection(low=-100.0, high=0.0)),
        lambda_law=AdaptiveLaw(gamma=10.0, projection=IntervalProjection(low=-2.0, high=0.0)),
        **kw,
    )


BASE = LinearBaseline(R=SP.thesis_baseline(), C=SP.C, ts=1 / RATE)
PLANT = LTIPlant(A=SP.A, B=SP.B, C=np.eye(2), Lambda=LAM, theta=THETA)


def _run(controller, ref, t_end, log_every=20, plant=PLANT, engine="auto"):
    return simulate(
        Loop(
            plant=plant, controller=controller, reference=ref, command=CommandPath(delay_samples=0)
        ),
        SimConfig(
            t_end=t_end, controller_rate=RATE, plant_rate=RATE, log_every=log_every, engine=engine
        ),
    )


@pytest.fixture(scope="module")
def pulse():
    return _run(Augmented(baseline=BASE, adaptive=_amrac()), PulseWave(period=10.0), 40.0)


@pytest.fixture(scope="module")
def sines():
    return _run(Augmented(baseline=BASE, adaptive=_amrac()), SumOfSines(), 40.0)


def test_baseline_alone_diverges_and_augmentation_tracks(pulse):
    alone = _run(BASE, PulseWave(period=10.0), 5.0)
    assert alone.status[0] != "ok"  # Sec. 9.5: two unstable closed-loop poles
    assert pulse.ok.all()
    # alpha follows the nominal design 5/(s+5) (the observer output): bounded transients at the
    # pulse edges while the estimates learn (0.63, 1.67, 0.66, 0.10 deg on the first four edges of
    # the 1-deg pulse), then tracking within 0.02 deg
    alpha, alpha_hat = pulse["x"][0, :, 0], pulse["x_hat"][0, :, 0]
    err = np.abs(alpha - alpha_hat)
    assert err.max() < 2.0 and err[pulse.t > 20].max() < 0.05
    # between the edges (u_b jumps by -125 deg at each) e decays towards 0 (Barbalat, (9.23))
    window = np.linalg.norm(pulse["e"][0, (pulse.t > 33) & (pulse.t < 35)], axis=1)
    assert window.max() < 5e-3 and window[-1] < 0.5 * window[0]


def test_estimates_converge_under_pe_and_stay_in_their_sets(pulse, sines):
    # sum of sines (PE): theta_hat -> theta = (-68.61, -11.475), lambda_hat -> 1 - 1/Lambda = -1
    np.testing.assert_allclose(sines["theta"][0, -1], THETA, rtol=0.02)
    assert sines["lambda"][0, -1, 0] == pytest.approx(1 - 1 / LAM, abs=0.05)
    # pulse wave: tracking without convergence of lambda_hat (it "need not" converge)
    assert abs(pulse["lambda"][0, -1, 0] - (1 - 1 / LAM)) > 0.5
    for res in (pulse, sines):
        th, lam = res["theta"][0], res["lambda"][0]
        assert th.min() >= -100.0 and th.max() <= 0.0 and lam.min() >= -2.0 and lam.max() <= 0.0


def test_error_bound_9_26(pulse, sines):
    # ||e(t)|| <= sqrt(V(0)/lambda_min(P)), V(0) = Lambda (|dtheta(0)|^2/G1 + dlambda(0)^2/G2)
    # with e(0) = 0 (x_hat(0) = x(0)) and zero initial estimates
    P = _amrac().lyapunov_matrix
    V0 = LAM * (np.sum(THETA**2) / 100.0 + (1 - 1 / LAM) ** 2 / 10.0)
    bound = np.sqrt(V0 / np.linalg.eigvalsh(P).min())
    for res in (pulse, sines):
        assert np.linalg.norm(res["e"][0], axis=1).max() <= bound


def test_black_box_baseline_gives_the_same_result():
    # the augmentation only sees u_b: an opaque callable baseline (internals hidden in a closure)
    # gives exactly the same run as the transparent LinearBaseline (both on the generic path:
    # the transparent one would otherwise run compiled, equal only to round-off)
    inner = LinearBaseline(R=SP.thesis_baseline(), C=SP.C, ts=1 / RATE)

    class Opaque:
        n_outputs = 1

        def __init__(self):
            self._step, self._init = inner.step, inner.init

        def init(self, n_runs):
            return self._init(n_runs)

        def step(self, state, t, r, y):
            return self._step(state, t, r, y)

    a = _run(Augmented(baseline=BASE, adaptive=_amrac()), PulseWave(period=10.0), 3.0,
             engine="numpy")  # fmt: skip
    b = _run(Augmented(baseline=Opaque(), adaptive=_amrac()), PulseWave(period=10.0), 3.0)
    np.testing.assert_array_equal(a["u"], b["u"])


def test_switching_on_is_bumpless():
    # engaged at t = 0.5 s (nominal plant, where the baseline alone is fine): at the switch the
    # command changes by the adaptive term's own value only
    nominal = LTIPlant(A=SP.A, B=SP.B, C=np.eye(2))
    res = _run(
        Augmented(baseline=BASE, adaptive=_amrac(), engage=(0.5, 10.0)),
        SumOfSines(),
        1.0,
        log_every=1,
        plant=nominal,
    )
    k = int(round(0.5 * RATE))
    u, ub, ua = res["u"][0, :, 0], res["u_b"][0, :, 0], res["u_a"][0, :, 0]
    np.testing.assert_array_equal(u[:k], ub[:k])
    np.testing.assert_allclose(u[k:], ub[k:] + ua[k:], rtol=1e-12, atol=1e-12)
    assert abs(u[k] - u[k - 1]) <= abs(ua[k]) + abs(ub[k] - ub[k - 1]) + 1e-12


def test_printed_P_run_is_reported_beside_the_design():
    # Sec. 9.5 prints P of the transposed Lyapunov equation; with it the adaptation still tracks
    # here, but e^T P B is not the gradient the proof needs (the run is labelled, not the design)
    good = _run(Augmented(baseline=BASE, adaptive=_amrac()), SumOfSines(), 10.0)
    printed = _run(Augmented(baseline=BASE, adaptive=_amrac(P=P_PRINTED)), SumOfSines(), 10.0)
    assert good.ok.all() and printed.ok.all()
    e_good = np.abs(good["e"][0, good.t > 5]).max()
    e_printed = np.abs(printed["e"][0, printed.t > 5]).max()
    # both bounded here (docs/reproduction.md records the two figures); they are different designs
    assert e_good < 1.0 and e_printed < 1.0 and abs(e_good - e_printed) > 1e-3


def test_validation_and_conformance():
    with pytest.raises(ParameterError, match="A \\+ L must be Hurwitz"):
        _amrac(L=np.eye(2) * 10)
    with pytest.raises(ParameterError, match="theta0 must be inside its projection set"):
        _amrac(theta0=[[5.0], [0.0]])
    with pytest.raises(ParameterError, match="lambda0 must be inside"):
        _amrac(lambda0=1.0)
    check_controller(Augmented(baseline=BASE, adaptive=_amrac()), 2)


def _l1(K, rate=5000, **kw):
    from adaptflight.controllers import AugmentedL1

    return AugmentedL1(
        A=SP.A,
        B=SP.B,
        K=K,
        gammas=(1e4, 1e2, 1e2, 1e2),
        omega_bounds=(0.5, 1.0),
        lambda_bounds=kw.pop("lambda_bounds", (-0.5, 0.0)),
        theta_bounds=(-50.0, 0.0),
        sigma_bound=1.0,
        ts=1 / rate,
        **kw,
    )


def _l1_run(K, t_end, rate=5000, **kw):
    base = LinearBaseline(R=SP.thesis_baseline(), C=SP.C, ts=1 / rate)
    l1 = _l1(K, rate, **kw)
    cfg = SimConfig(t_end=t_end, controller_rate=rate, plant_rate=rate, log_every=10)
    res = simulate(
        Loop(
            plant=PLANT,
            controller=Augmented(baseline=base, adaptive=l1),
            reference=PulseWave(period=10.0),
            command=CommandPath(delay_samples=0),
        ),
        cfg,
    )
    nom = simulate(
        Loop(
            plant=LTIPlant(A=SP.A, B=SP.B, C=np.eye(2)),
            controller=base,
            reference=PulseWave(period=10.0),
            command=CommandPath(delay_samples=0),
        ),
        cfg,
    )
    return res, np.abs(res["x"][0, :, 0] - nom["x"][0, :, 0])


def test_augmented_l1_dc8_k300():
    # Sec. 10.6 with the spec's [R] (mode "KD", corrected sign): K = 300 tracks the nominal
    # response, max |alpha - alpha_n| on [0, 10) 0.427 deg and 0.082 deg on [15, 20) (spec [R]);
    # estimates stay in Lambda in [0.5, 1], lambda in [-0.5, 0], theta in [-50, 0]^2
    res, d = _l1_run(300.0, 20.0)
    assert res.ok.all()
    assert d[res.t < 10].max() == pytest.approx(0.427, rel=0.15)
    assert d[res.t > 15].max() == pytest.approx(0.082, rel=0.25)
    w, lam, th = res["omega"][0], res["lambda"][0], res["theta"][0]
    assert w.min() >= 0.5 and w.max() <= 1.0 and lam.min() >= -0.5 and lam.max() <= 0.0
    assert th.min() >= -50.0 and th.max() <= 0.0


def test_augmented_l1_dc8_k55_is_unstable():
    # spec [R]: K = 55 in mode "KD" (true bandwidth omega K = 27.5, below the reference-system
    # minimum) grows as a ~0.5 s oscillation: growth over 5 s > 10x
    res, d = _l1_run(55.0, 5.0)
    early = d[res.t < 0.25].max()
    late = d[(res.t >= 4.75)].max() if res.ok.all() else np.inf
    assert late > 10 * early


@pytest.mark.parametrize("mode", ["KD", "C"])
def test_augmented_l1_filter_structures(mode):
    # spec Sec. 3.3 / check 22: with the estimates frozen (e = 0 each tick) the map from
    # v = -(lambda_hat u_b)/omega_hat to u_a has DC gain 1; mode "C" is C(s) = K/(s + K) (exact
    # ZOH), mode "KD" is u_a' = -K eta, bandwidth omega_hat K (forward Euler, error O(K ts))
    K, ts = 50.0, 1e-4
    l1 = _l1(K, rate=1 / ts, lambda_bounds=(-0.5, -0.1), mode=mode)
    st = l1.init(1)
    x, u_b = np.zeros((1, 2)), np.ones((1, 1))
    out = []
    for _ in range(2000):
        st["x_hat"] = None  # x_hat = x: e = 0, the estimates stay at their initial values
        st, u_a, ex = l1.step(st, u_b, x)
        out.append(u_a[0, 0])
    w, lam = ex["omega"][0, 0], ex["lambda"][0, 0]
    assert (w, lam) == (0.75, -0.1)
    t = ts * np.arange(2000)
    v = -lam / w
    pole = K if mode == "C" else w * K
    expected = v * (1 - np.exp(-pole * t))
    assert np.allclose(out, expected, atol=1e-12 if mode == "C" else 2e-3 * v)


def test_augmented_l1_k1000_kd():
    # spec [R] (mode "KD", K = 1000): max |alpha - alpha_n| 0.446 deg on [0, 10) (tolerance 15 %:
    # LSODA vs 5 kHz ZOH); spec check 27: bounded, late error < 0.2 deg (the spec's window is
    # [40, 50), 0.024 deg; we run 20 s and check [15, 20)); lambda_hat at the end -0.499 (+-0.02)
    res, d = _l1_run(1000.0, 20.0)
    assert res.ok.all()
    assert d[res.t < 10].max() == pytest.approx(0.446, rel=0.15)
    assert d[res.t >= 15].max() < 0.2
    assert res["lambda"][0, -1, 0] == pytest.approx(-0.499, abs=0.02)


def test_augmented_l1_mode_c_bounded():
    # spec check 27: K = 300 bounded in mode "C" too, with the thesis's forward-Euler law at
    # 5 kHz (not converged in the step: ~0.4 deg on every pulse edge; the converged law matches
    # the spec's 0.442 / 0.063, tests/test_converged.py), so only boundedness and the first-pulse
    # error (spec 0.442 deg, factor-2 tolerance of the spec) are checked here
    res, d = _l1_run(300.0, 20.0, mode="C")
    assert res.ok.all() and d.max() < 1.0
    assert 0.442 / 2 < d[res.t < 10].max() < 0.442 * 2


@pytest.mark.xfail(
    strict=True,
    reason="spec [R] mode C, K = 55: max alpha 1.245; the forward-Euler law at 5 kHz gives 1.038: "
    "the sampled omega law is unstable per tick (check_design: 4.3) and the result depends on "
    "the step. The converged law (implicit, 10 sub-steps: the DC-8 scenario's default) gives "
    "1.241 (tests/test_converged.py, docs/reproduction.md)",
)
def test_augmented_l1_mode_c_k55_overshoot():
    res, d = _l1_run(55.0, 10.0, mode="C")
    assert res.ok.all()
    assert 1.15 <= res["x"][0, :, 0].max() <= 1.35


def test_augmented_l1_printed_sign_diverges():
    # spec [R]: K = 300 with the printed law sign (-Gamma Proj(., -e^T P B ...)) diverges within
    # the first 5 s (the estimates pinned to their bounds cannot hold the plant); the engine reports
    # the failed run instead of raising
    res, d = _l1_run(300.0, 5.0, sign="printed")
    assert (not res.ok.all()) or d.max() > 1e3


def test_augmented_l1_option_validation():
    with pytest.raises(ParameterError, match="mode must be 'KD' or 'C'"):
        _l1(300.0, mode="D")
    with pytest.raises(ParameterError, match="sign must be 'corrected' or 'printed'"):
        _l1(300.0, sign="minus")


def test_reference_system_thresholds_fig_10_1_10_2():
    # Theorem 10.4.2 thresholds (smallest K with a stable reference system, C = K/(s + K)).
    # Thesis: 223 (Lambda = 0.5, theta~ = (-50, -50)), ~225.5 (Lambda = 1), ~25 (true values).
    # From the stated lambda~ = Lambda - 1 = -0.5: 228.2 and 28.9; with the sign flipped (+0.5),
    # 223.2 and 24.5: the thesis most likely used lambda~ = +0.5 (docs/reproduction.md).
    from adaptflight.analysis.augmentation import l1_reference_threshold

    R = SP.thesis_baseline()
    K = np.linspace(1, 400, 400)

    def k_min(lam_t, th):
        return l1_reference_threshold(SP.A, SP.B, SP.C, R, lam_t, th, K).K_min

    assert k_min(0.0, [-50, -50]) == pytest.approx(225.5, abs=0.5)  # Lambda = 1: unaffected
    assert k_min(-0.5, [-50, -50]) == pytest.approx(228.2, abs=0.1)  # stated definition
    assert k_min(+0.5, [-50, -50]) == pytest.approx(223.0, abs=0.5)  # flipped sign = thesis
    assert k_min(-0.5, 0.5 * THETA) == pytest.approx(28.9, abs=0.1)  # stated definition
    assert k_min(+0.5, 0.5 * THETA) == pytest.approx(25.0, abs=1.0)  # flipped sign ~ thesis


def test_reference_norms_theorems_10_4_1_and_10_4_2():
    import control

    from adaptflight.analysis.augmentation import l1_reference_norms

    R = SP.thesis_baseline()

    def norms(K, lam_t, th):
        return l1_reference_norms(SP.A, SP.B, SP.C, R, control.tf([K], [1.0, K]), lam_t, th)

    # no uncertainty: G_d = I, so ||G_d G_1|| = ||G_1|| = ||H R|| = ||T_xr||_L1 = 7.8054 (Sec. 9.5)
    n0 = norms(1000.0, 0.0, [0.0, 0.0])
    assert n0.GdG1 == pytest.approx(7.8054, abs=1e-3) and n0.G1 == pytest.approx(n0.GdG1, rel=1e-6)
    # with the Fig. 10.1 set the small-gain condition (10.15) fails even where Theorem 10.4.2
    # certifies stability (K = 300, 1000 > 228): (10.15) is far more conservative
    for K in (300.0, 1000.0):
        n = norms(K, -0.5, [-50.0, -50.0])
        assert n.small_gain > 1 and np.isfinite(n.GdG1)
    assert norms(100.0, -0.5, [-50.0, -50.0]).GdG1 == np.inf  # below the threshold
    # G_3 = H M shrinks as the filter widens (M -> 0)
    assert norms(1000.0, -0.5, [-50, -50]).G3 < norms(300.0, -0.5, [-50, -50]).G3


def test_baseline_assumptions_theorems_8_1_1_and_8_1_3():
    from adaptflight.analysis.augmentation import baseline_assumptions

    ok = baseline_assumptions(SP.A, SP.B, SP.C, SP.thesis_baseline())
    # Sec. 9.5: ||T_xr|| = 7.8 (abs 0.05), ||T_ur|| finite (250.64; the printed 1.2 is an erratum)
    assert ok.satisfied and ok.closed_loop_stable
    assert ok.T_xr == pytest.approx(7.8, abs=0.05) and ok.T_ur == pytest.approx(250.64, abs=0.01)
    assert ok.HR == pytest.approx(ok.T_xr, rel=1e-9)  # Lemma 8.1.2: T_xr = H R
    # the uncertain plant with the same baseline violates them (two unstable poles)
    A_unc = SP.A + LAM * SP.B @ THETA[None, :]
    bad = baseline_assumptions(A_unc, LAM * SP.B, SP.C, SP.thesis_baseline())
    assert not bad.satisfied and not bad.closed_loop_stable


def test_augmented_mrac_with_unmeasured_actuator_sec_9_4():
    # plant x' = -x + (F(s) u + theta x + xi), F = 1/(0.05 s + 1) unmeasured, theta = 0.5,
    # xi = 0.3 (constant); PI baseline; the observer runs on F_b = F(s) u_b. Slow adaptation
    # (F u_a ~ u_a, Eq. (9.29)): theta_hat -> 0.5, xi_hat -> 0.3 up to that approximation
    import control

    from adaptflight.controllers import AugmentedMRACActuator
    from adaptflight.signals import DisturbanceStep

    tau, rate = 0.05, 1000
    plant = LTIPlant(
        A=np.array([[-0.5, 1.0], [0.0, -1 / tau]]),
        B=np.array([[0.0], [1 / tau]]),
        C=np.array([[1.0, 0.0]]),
        E=np.array([[1.0], [0.0]]),
    )
    law = dict(A=[[-1.0]], B=[[1.0]], F=control.tf([1.0], [tau, 1.0]), ts=1 / rate)
    aug = AugmentedMRACActuator(
        theta_law=AdaptiveLaw(gamma=2.0, projection=IntervalProjection(low=-2.0, high=2.0)),
        xi_law=AdaptiveLaw(gamma=2.0, projection=IntervalProjection(low=-1.0, high=1.0)),
        **law,
    )
    base = LinearBaseline(R=control.tf([2.0, 2.0], [1.0, 0.0]), C=[[1.0]], ts=1 / rate)
    res = simulate(
        Loop(
            plant=plant,
            controller=Augmented(baseline=base, adaptive=aug),
            reference=SumOfSines(),
            command=CommandPath(delay_samples=0),
            events=(DisturbanceStep(time=0.0, value=0.3),),
        ),
        SimConfig(t_end=60.0, controller_rate=rate, plant_rate=rate, log_every=10),
    )
    assert res.ok.all()
    assert res["theta"][0, -1, 0] == pytest.approx(0.5, abs=0.05)
    assert res["xi"][0, -1, 0] == pytest.approx(0.3, abs=0.05)
    assert np.abs(res["e"][0, res.t > 55]).max() < 0.05
    with pytest.raises(ParameterError, match="with a projection"):
        AugmentedMRACActuator(
            theta_law=AdaptiveLaw(gamma=1.0), xi_law=AdaptiveLaw(gamma=1.0), **law
        )


def _l1_actuator_runs(K, tau=0.05, rate=1000, t_end=60.0):
    from adaptflight.controllers import AugmentedL1Actuator
    from adaptflight.signals import DisturbanceStep

    def plant(a11):
        return LTIPlant(
            A=np.array([[a11, 1.0], [0.0, -1 / tau]]),
            B=np.array([[0.0], [1 / tau]]),
            C=np.array([[1.0, 0.0]]),
            E=np.array([[1.0], [0.0]]),
        )

    aug = AugmentedL1Actuator(
        A=[[-1.0]],
        B=[[1.0]],
        F=control.tf([1.0], [tau, 1.0]),
        K=K,
        gammas=(100.0, 100.0, 100.0),
        omega_bounds=(0.5, 1.5),
        theta_bounds=(-2.0, 2.0),
        sigma_bound=2.0,
        ts=1 / rate,
    )
    base = LinearBaseline(R=control.tf([2.0, 2.0], [1.0, 0.0]), C=[[1.0]], ts=1 / rate)
    cfg = SimConfig(t_end=t_end, controller_rate=rate, plant_rate=rate, log_every=10)
    xi = (DisturbanceStep(time=0.0, value=0.3),)

    def run(p, ctrl, events):
        loop = Loop(
            plant=p,
            controller=ctrl,
            reference=SumOfSines(),
            command=CommandPath(delay_samples=0),
            events=events,
        )
        return simulate(loop, cfg)

    res = run(plant(-0.5), Augmented(baseline=base, adaptive=aug), xi)
    nominal = run(plant(-1.0), base, ())
    alone = run(plant(-0.5), base, xi)
    return res, nominal, alone


def test_augmented_l1_unmodelled_actuator_sec_10_5():
    # Sec. 10.5 on the Sec. 9.4 example (theta = 0.5, xi = 0.3, unmeasured actuator 1/(0.05 s + 1),
    # model F(s) the same): the augmentation brings x back to the nominal closed loop. No thesis
    # figure exists; the expected behaviour is the section's claim, checked against the baseline
    # alone: late error (t > 50 s) under 30 % of the baseline's (measured 0.042 vs 0.217),
    # prediction error < 0.05, estimates inside their sets (projection)
    res, nominal, alone = _l1_actuator_runs(10.0)
    assert res.ok.all()
    late = res.t > 50
    d = np.abs(res["x"][0, late, 0] - nominal["x"][0, late, 0]).max()
    d_alone = np.abs(alone["x"][0, late, 0] - nominal["x"][0, late, 0]).max()
    assert d < 0.3 * d_alone
    assert np.abs(res["e"][0, late]).max() < 0.05
    assert 0.5 <= res["omega"][0].min() and res["omega"][0].max() <= 1.5
    assert np.abs(res["theta"][0]).max() <= 2.0 and np.abs(res["sigma"][0]).max() <= 2.0


def test_augmented_l1_actuator_needs_strictly_proper_model():
    from adaptflight.controllers import AugmentedL1Actuator

    with pytest.raises(ParameterError, match="F must be strictly proper"):
        AugmentedL1Actuator(
            A=[[-1.0]],
            B=[[1.0]],
            F=control.tf([0.5, 1.0], [0.05, 1.0]),
            K=10.0,
            gammas=(1.0, 1.0, 1.0),
            omega_bounds=(0.5, 1.5),
            theta_bounds=(-2.0, 2.0),
        )
    # engine protocol on the DC-8 model (2 states)
    dc8 = AugmentedL1Actuator(
        A=SP.A,
        B=SP.B,
        F=control.tf([1.0], [0.05, 1.0]),
        K=10.0,
        gammas=(1.0, 1.0, 1.0),
        omega_bounds=(0.5, 1.5),
        theta_bounds=(-50.0, 0.0),
    )
    check_controller(Augmented(baseline=BASE, adaptive=dc8), 2)


def test_augmented_l1_piecewise_constant_gains_sec_13_5():
    # spec part 4 Sec. 10.4 [D]: Y axis K_n A_n = 28.57 * (-0.046), K_n = 28.57, t_s = 0.01,
    # L = -50: zeta_hat = -2.6785 e + 4.4745 h; L = -14: -3.2388, 3.7748 (tolerance 1e-3: the
    # spec rounds K_n A_n)
    from adaptflight.controllers import AugmentedL1PiecewiseConstant

    for L, ge, gh in ((-50.0, -2.6785, 4.4745), (-14.0, -3.2388, 3.7748)):
        c = AugmentedL1PiecewiseConstant(A=[[28.57 * -0.046]], B=[[28.57]], K=9.0, L=[[L]], ts=0.01)
        Ge, Gh = c.gains
        assert Ge[0, 0] == pytest.approx(ge, abs=1e-3) and Gh[0, 0] == pytest.approx(gh, abs=1e-3)


def test_augmented_l1_piecewise_constant_rejects_a_matched_load():
    # Sec. 13.5 scheme on a rate axis w' = K_n A_n w + K_n (u + d) with a P baseline (which leaves a
    # steady error under the load d): with the augmentation zeta_hat -> d and w returns to the
    # nominal response (compared with the simulated nominal loop; tolerance 1 % of the load's
    # effect on the baseline alone, and zeta_hat within 1 % of d)
    from adaptflight.controllers import AugmentedL1PiecewiseConstant
    from adaptflight.signals import DisturbanceStep, Step

    a, b, d = 28.57 * -0.046, 28.57, 0.05
    plant = LTIPlant(A=[[a]], B=[[b]], C=[[1.0]], E=[[b]])
    base = LinearBaseline(R=control.tf([0.3], [1.0]), C=[[1.0]], ts=0.01)
    aug = AugmentedL1PiecewiseConstant(A=[[a]], B=[[b]], K=9.0, L=[[-50.0]], ts=0.01)
    cfg = SimConfig(t_end=10.0, controller_rate=100, plant_rate=1000, log_every=1)

    def run(ctrl, events):
        loop = Loop(
            plant=plant,
            controller=ctrl,
            reference=Step(amplitude=1.0),
            command=CommandPath(delay_samples=0),
            events=events,
        )
        return simulate(loop, cfg)

    load = (DisturbanceStep(time=3.0, value=d),)
    res = run(Augmented(baseline=base, adaptive=aug), load)
    nominal = run(base, ())
    alone = run(base, load)
    late = res.t > 8
    shift = np.abs(alone["x"][0, late, 0] - nominal["x"][0, late, 0]).max()
    err = np.abs(res["x"][0, late, 0] - nominal["x"][0, late, 0]).max()
    assert res.ok.all() and shift > 0.1
    assert err < 0.01 * shift
    assert res["zeta"][0, -1, 0] == pytest.approx(d, rel=0.01)


def test_augmented_l1_user_filter_D():
    # Eq. (10.8)-(10.9): any strictly proper D(s) with a pole at 0 (C(0) = 1) and C(s) stable over
    # the omega set. D = 1/s given explicitly is the default (exact); adding a pole at 2e4 rad/s,
    # 60x above the bandwidth omega K <= 300, changes alpha by < 2 % of its 1-deg step (continuity
    # of the loop in the filter, first 3 s)
    s = control.tf("s")
    res0, _ = _l1_run(300.0, 3.0)
    res1, _ = _l1_run(300.0, 3.0, D=1 / s)
    res2, _ = _l1_run(300.0, 3.0, D=2e4 / (s * (s + 2e4)))
    a0 = res0["x"][0, :, 0]
    assert np.array_equal(a0, res1["x"][0, :, 0])
    assert res2.ok.all() and np.abs(res2["x"][0, :, 0] - a0).max() < 0.02


def test_augmented_l1_rejects_bad_filters():
    # Eq. (10.8)-(10.9): C(0) = 1 needs a pole of D at 0; C stable for every omega; strictly proper
    s = control.tf("s")
    with pytest.raises(ParameterError, match="pole at s = 0 so that C\\(0\\) = 1"):
        _l1(300.0, D=1 / (s + 1))
    with pytest.raises(ParameterError, match="C\\(s\\) is stable for omega = 0.5"):
        _l1(300.0, D=1 / s**2)
    with pytest.raises(ParameterError, match="D must be strictly proper"):
        _l1(300.0, D=(s + 1) / s)
    with pytest.raises(ParameterError, match="omega0 must be inside omega_bounds"):
        _l1(300.0, omega0=2.0)


def test_augmented_l1_approaches_mrac_as_K_grows():
    # Sec. 10.6: "the L1 response approaches the MRAC response as K grows". Measured on the pulse
    # wave (both at 5 kHz, 20 s): max |alpha_L1 - alpha_MRAC| 0.422 deg at K = 300, 0.369 deg at
    # K = 1000 (0.354 at K = 3000, 20 kHz: the limit is set by the different adaptation gains,
    # docs/reproduction.md). Checked: strictly decreasing, by at least 10 %.
    from adaptflight.scenarios import DC8Scenario, run_dc8

    ref = run_dc8(DC8Scenario(design="mrac", t_end=20.0, rate=5000)).result["x"][0, :, 0]
    dist = [
        np.abs(run_dc8(DC8Scenario(design="l1", K=K, t_end=20.0)).result["x"][0, :, 0] - ref).max()
        for K in (300.0, 1000.0)
    ]
    assert dist[1] < 0.9 * dist[0]
    assert dist[0] == pytest.approx(0.422, rel=0.1)
