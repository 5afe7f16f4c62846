"""Ch. 14 experiments replayed on a simulated pitch rig (spec part 4 Sec. 11, items 35-36)."""

import pytest

from adaptflight.errors import ParameterError
from adaptflight.scenarios.rig import RigScenario, ThrottleModel, run_rig


def test_throttle_model_eq_14_1_to_14_6():
    # spec item 35: m = 6.063, q = 78.86 -> T_h(Omega_0) = 50.96 % (abs 0.01), gamma^2(-12) = 0.660
    # (abs 0.002): the "about 34 % thrust loss" of Sec. 14.1
    tm = ThrottleModel()
    assert tm.hover_throttle == pytest.approx(50.96, abs=0.01)
    assert tm.gamma(-12.0) ** 2 == pytest.approx(0.660, abs=0.002)
    assert tm.gamma(0.0) == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(ParameterError, match="d must be an offset keeping Omega >= 0"):
        tm.gamma(-100.0)


@pytest.fixture(scope="module")
def rig():
    return {
        (exp, ad): run_rig(RigScenario(experiment=exp, adaptive=ad))
        for exp in ("steady", "pulse")
        for ad in (True, False)
    }


def test_e1_steady_state(rig):
    # spec item 36 (qualitative): MSE_adaptive / MSE_nominal < 1 (thesis 40/50.2 = 0.797, printed
    # 0.72); control L2 norms within 10 % of each other (thesis 3.42/3.49 = 0.98)
    a, n = rig["steady", True].metrics, rig["steady", False].metrics
    assert a["status"] == n["status"] == "ok"
    assert a["mse_deg2"] / n["mse_deg2"] < 1.0
    assert 0.9 <= a["control_l2"] / n["control_l2"] <= 1.1


def test_e2_pulse_control_norms(rig):
    # thesis 4.08/3.90 = 1.05: within 10 % (spec item 36)
    a, n = rig["pulse", True].metrics, rig["pulse", False].metrics
    assert 0.9 <= a["control_l2"] / n["control_l2"] <= 1.1


@pytest.mark.xfail(
    strict=True,
    reason="Sec. 14.3: E2 MSE 19.43 vs 23.77 (ratio 0.82); ours 1.005. The thesis attributes the"
    " nominal's failure at 28 deg to the nonlinearity (hover assumption broken); the linear pitch"
    " model has none, and its MSE is dominated by the tracking lag of the pulse edges",
)
def test_e2_pulse_mse(rig):
    a, n = rig["pulse", True].metrics, rig["pulse", False].metrics
    assert a["mse_deg2"] / n["mse_deg2"] < 1.0


def test_rig_estimates_stay_in_the_sec_14_2_bounds(rig):
    # Eq. (14.8)-(14.11): alpha1, alpha2 in [-0.2, 0.2], lambda in [0.8, 1.2], sigma in [-0.4, 0.4]
    r = rig["steady", True].result
    assert 0.8 <= r["omega"].min() and r["omega"].max() <= 1.2
    assert -0.2 <= r["lambda"].min() and r["lambda"].max() <= 0.2
    assert -0.2 <= r["theta"].min() and r["theta"].max() <= 0.2
    assert -0.4 <= r["sigma"].min() and r["sigma"].max() <= 0.4


def test_rig_validation():
    with pytest.raises(ParameterError, match="experiment must be one of 'steady', 'pulse'"):
        RigScenario(experiment="hover")
    with pytest.raises(ParameterError, match="0 <= t_on < t_off <= t_end"):
        RigScenario(t_on=35.0)  # refused at construction, before anything runs


def test_rig_gains_exceed_the_sampled_law_stability(rig):
    # analytic: per-tick loop gain of the sigma law ts * Gamma * P B * K_n (1 - e^{A_e ts})/|A_e|
    # = 0.01 * 1e5 * 0.1131 * 0.0162 = 18 > 2, so the estimate cannot settle: it switches between
    # its projection bounds (+-0.4) tick after tick while the offset is on (docs/reproduction.md)
    import math

    gain = 0.01 * 1e5 * 0.1131 * 28.57 * (1 - math.exp(-126.31 * 0.01)) / 126.31
    assert gain == pytest.approx(18.3, abs=0.1)
    r = rig["steady", True].result
    w = (r.t > 12) & (r.t < 28)
    sig = r["sigma"][0, w, 0]
    assert sig.max() > 0.39 and sig.min() < -0.39
    assert (abs(sig.mean()) < 0.2) and (abs(sig.std()) > 0.2)
