"""Hedging done fully (issue 17, item 2): the control-deficiency hedge with saturation, rate limit
and actuator dynamics (thesis Eq. (6.75)-(6.82)), pseudo-control hedging (Eq. (6.86)-(6.87)), in
the MRAC reference model and the augmented schemes' observer / predictor."""

import control
import numpy as np
import pytest

from adaptflight.controllers import DirectMRAC
from adaptflight.errors import ParameterError
from adaptflight.laws import AdaptiveLaw, ControlDeficiencyHedge, PseudoControlHedge
from adaptflight.plants import ActuatorLimits, LTIPlant
from adaptflight.scenarios.law_examples import (
    HEDGE_A,
    HEDGE_B,
    LawExampleScenario,
    run_law_example,
)
from adaptflight.sim import CommandPath, Loop, SimConfig, simulate


def hedging_demo(scheme, actuator, hedged):
    out = run_law_example(
        LawExampleScenario(example="hedging", scheme=scheme, actuator=actuator, hedged=hedged)
    )
    return out.result, out.truth


def test_deficiency_is_zero_inside_the_limits():
    # spec 6.14 (b): Delta u = 0 when the actuator is not limited (slow, small commands)
    h = ControlDeficiencyHedge(saturation=2.0, rate_limit=10.0, ts=0.01)
    s = h.init(1, 1)
    for k in range(300):
        u = np.array([[np.sin(0.01 * k)]])  # |u'| <= 1 /s, |u| <= 1
        s_new, drive, g = h.step(s, u, None, np.array([[1.0]]))
        if k:  # the limiter starts at rest at 0: |u(0)| = 0 is within one step
            assert g[0, 0] == u[0, 0] and drive[0, 0] == 0.0
        s = s_new


def test_saturation_and_rate_limit_model():
    # analytic: clip to 1, then at most 2 /s * 0.01 s = 0.02 per step
    h = ControlDeficiencyHedge(saturation=1.0, rate_limit=2.0, ts=0.01)
    s = h.init(1, 1)
    outs = []
    for _ in range(60):
        s, _, g = h.step(s, np.array([[5.0]]), None, np.array([[1.0]]))
        outs.append(g[0, 0])
    assert outs[:3] == pytest.approx([0.02, 0.04, 0.06], abs=1e-15)
    assert outs[-1] == 1.0 and max(outs) == 1.0


def test_dynamic_hedge_with_the_exact_actuator_model():
    # spec 6.14 (c), Eq. (6.81)-(6.82): a first-order actuator C_act = 1/(tau s + 1), tau = 0.1 s,
    # theta_hat = theta (no adaptation): with the actuator's model in the hedge the error model
    # (6.78) holds again, e = 0 up to the sampled hedge (the deficiency held over the period):
    # O(ts), 10x smaller at 1 kHz than at 100 Hz within a factor 2, and tiny next to the
    # unhedged error (measured ratios in the asserts' comments)
    tau = 0.1

    def run(hedged, rate):
        # plant states [x, a]: x' = -2 x + a, a' = (u - a)/tau; the controller sees x
        plant = LTIPlant(A=[[-2.0, 1.0], [0.0, -1 / tau]], B=[[0.0], [1 / tau]],
                         C=[[1.0, 0.0]])  # fmt: skip
        hedge = (ControlDeficiencyHedge(dynamics=control.tf([1.0], [tau, 1.0]), ts=1 / rate)
                 if hedged else None)  # fmt: skip
        c = DirectMRAC(A_n=[[-2.0]], B=[[1.0]], K_r=[[2.0]], theta_law=AdaptiveLaw(gamma=1e-12),
                       kr0=[[2.0]], hedge=hedge, ts=1 / rate)  # fmt: skip
        loop = Loop(plant=plant, controller=c, reference=lambda t: np.sign(np.sin(t)),
                    command=CommandPath(delay_samples=0))  # fmt: skip
        return np.abs(simulate(loop, SimConfig(t_end=8.0, controller_rate=rate,
                                               plant_rate=rate))["e"]).max()  # fmt: skip

    free, e100, e1000 = run(False, 100), run(True, 100), run(True, 1000)
    assert free > 0.05
    assert e100 < 0.1 * free
    assert e1000 < 0.2 * e100


def test_pseudo_control_hedge_algebra():
    # spec 6.15: Delta v = 0 for an ideal actuator; for a saturated actuator and a linear
    # f_hat = A x + B u, Delta v = B (u - sat(u)) (f_hat_u times the deficiency)
    A, B = HEDGE_A, HEDGE_B

    def f_hat(x, u):
        return x @ A.T + u @ B.T

    x = np.array([[0.3, -0.2]])
    ideal = PseudoControlHedge(f_hat=f_hat, actuator=ControlDeficiencyHedge(ts=0.01))
    _, mdv, g = ideal.step(ideal.init(1, 1), np.array([[4.0]]), x, B)
    assert np.array_equal(g, [[4.0]]) and np.all(mdv == 0.0)
    sat = PseudoControlHedge(f_hat=f_hat, actuator=ControlDeficiencyHedge(saturation=1.5, ts=0.01))
    u = np.array([[4.0]])
    _, mdv, g = sat.step(sat.init(1, 1), u, x, B)
    assert sat.delta_v(x, u, g) == pytest.approx((u - 1.5) @ B.T, abs=1e-15)
    assert mdv == pytest.approx(-((u - 1.5) @ B.T), abs=1e-15)


def test_pch_with_the_linear_model_is_the_deficiency_hedge():
    # with f_hat = A_n x + B u, Eq. (6.87) is the reference model of Eq. (6.77): the two hedges
    # give the same closed loop to rounding (1e-12)
    A, B = HEDGE_A, HEDGE_B

    def run(hedge):
        plant = ActuatorLimits(plant=LTIPlant(A=A, B=B, C=np.eye(2), theta=[1.5, -0.7]),
                               saturation=3.0)  # fmt: skip
        c = DirectMRAC(A_n=A, B=B, K_r=[[4.0]], theta_law=AdaptiveLaw(gamma=5.0), kr0=[[4.0]],
                       ts=0.01, hedge=hedge)  # fmt: skip
        loop = Loop(plant=plant, controller=c, reference=lambda t: 1.5 * np.sign(np.sin(t)),
                    command=CommandPath(delay_samples=0))  # fmt: skip
        return simulate(loop, SimConfig(t_end=10.0, controller_rate=100, plant_rate=100))

    act = ControlDeficiencyHedge(saturation=3.0, ts=0.01)
    a = run(act)
    b = run(PseudoControlHedge(f_hat=lambda x, u: x @ A.T + u @ B.T, actuator=act))
    assert np.abs(a["u"]).max() > 3.0  # the command does exceed the actuator
    for k in ("x", "theta", "x_ref"):
        assert np.abs(a[k] - b[k]).max() <= 1e-12 * max(1.0, np.abs(a[k]).max()), k


@pytest.mark.parametrize(
    ("scheme", "actuator", "ratio"),
    [
        ("direct", "saturation", 0.01),  # measured final |theta_hat - theta| 0.033 / 16.4
        ("direct", "rate", 0.01),  # 0.005 / 6.72
        ("aug_mrac", "saturation", 0.1),  # 1.06 / 20.7
        ("aug_mrac", "rate", 0.3),  # 3.09 / 18.2
        ("aug_l1", "saturation", 0.05),  # 0.558 / 25.6
        ("aug_l1", "rate", 0.2),  # 3.00 / 27.4
    ],
)
def test_hedged_estimates_stop_drifting(scheme, actuator, ratio):
    # The test (the law-hedge-* cases, the figure in the report):
    # under a saturating or rate-limited actuator the unhedged estimates drift far from the
    # truth; hedged they stay near it. Asserted: the final parameter error hedged is below
    # `ratio` times the unhedged one (measured values in the comments, margins 2-3x), and, but
    # for the augmented schemes behind the rate limit, the hedged error does not grow over the
    # last 20 s. There it still creeps (MRAC 2.5 -> 3.1, L1 2.6 -> 3.0 over the last 20 s): the
    # hedge takes the actuator's gain as known (Eq. (6.72)), while this plant's is 0.6, so a
    # part of the deficiency still reaches the laws (docs/reproduction.md, "Hedging").
    free, truth = hedging_demo(scheme, actuator, hedged=False)
    hedged, _ = hedging_demo(scheme, actuator, hedged=True)
    assert free.ok.all() and hedged.ok.all()
    e_free = np.linalg.norm(free["theta"][0] - truth, axis=1)
    e_hedged = np.linalg.norm(hedged["theta"][0] - truth, axis=1)
    assert e_hedged[-1] < ratio * e_free[-1]
    if not (scheme != "direct" and actuator == "rate"):
        half = e_hedged.size // 2
        assert e_hedged[half:].max() <= 1.05 * e_hedged[: half + 1].max()


def test_hedge_validation_and_export():
    from adaptflight.codegen import ExportError
    from adaptflight.codegen.blocks import block_of
    from adaptflight.controllers import AugmentedMRAC
    from adaptflight.laws import BallProjection, IntervalProjection

    with pytest.raises(ParameterError, match="dynamics must be with DC gain 1"):
        ControlDeficiencyHedge(dynamics=control.tf([2.0], [1.0, 1.0]))
    with pytest.raises(ParameterError, match="dynamics must be stable"):
        ControlDeficiencyHedge(dynamics=control.tf([-1.0], [1.0, -1.0]))
    with pytest.raises(ParameterError, match="saturation must be None or finite numbers > 0"):
        ControlDeficiencyHedge(saturation=0.0)
    with pytest.raises(ParameterError, match="hedge must be None, a callable f"):
        DirectMRAC(A_n=[[-1.0]], B=[[1.0]], K_r=[[1.0]], theta_law=AdaptiveLaw(gamma=1.0),
                   hedge=3.0)  # fmt: skip
    with pytest.raises(ParameterError, match="rate_limit must be None or finite numbers > 0"):
        ActuatorLimits(plant=LTIPlant(A=[[-1.0]], B=[[1.0]], C=[[1.0]]), rate_limit=-1.0)
    ad = AugmentedMRAC(
        A=HEDGE_A, B=HEDGE_B, ts=0.01, hedge=ControlDeficiencyHedge(saturation=1.0, ts=0.01),
        theta_law=AdaptiveLaw(gamma=1.0, projection=BallProjection(radius=5.0)),
        lambda_law=AdaptiveLaw(gamma=1.0, projection=IntervalProjection(low=-1.0, high=0.5)),
    )  # fmt: skip
    with pytest.raises(ExportError, match="AugmentedMRAC.hedge: hedging is not covered"):
        block_of(ad)
