"""The full 6-DOF vehicle with L1 on three axes (thesis Sec. 13.4, Figs. 13.17-13.20).

The thesis's position/velocity loops are not given, so the position figures are soft (spec part 4
Sec. 17 item 32); what does not depend on them is checked hard.
"""

import numpy as np
import pytest

from adaptflight.errors import ParameterError
from adaptflight.scenarios.full_vehicle import FullVehicleScenario, run_full_vehicle


@pytest.fixture(scope="module")
def runs():
    return {
        (ad, noise): run_full_vehicle(FullVehicleScenario(adaptive=ad, noise=noise))
        for ad, noise in ((True, False), (True, True), (False, False))
    }


def test_l1_keeps_the_vehicle_and_the_baseline_alone_loses_it(runs):
    # FS1: 50 % thrust loss of motor 1 at 7 s. With L1 the run stays ok and the altitude returns
    # towards 1 m (integral action of the vertical loop: within 0.1 m at 15 s); the baseline alone
    # loses attitude and falls to the ground (our finding; the thesis shows the adaptive run
    # only): "crashed" at the ground contact, whatever the plant rate (issue 13: at 4 kHz the
    # crash stayed under the divergence limit and the run was "ok" before the ground rule)
    good = runs[True, False]
    assert good.result.ok.all()
    assert -good.result["y"][0, -1, 2] == pytest.approx(1.0, abs=0.1)
    bad = runs[False, False].result
    assert bad.status[0] == "crashed" and 7.0 < bad.failed_at[0] < 15.0


def test_observer_error_fig_13_20(runs):
    # Sec. 13.4: max |e_p|, |e_q|, |e_r| about 0.12 rad/s; rel 50 % (spec item 32). Ours peaks at
    # the fault instant on p and q; r stays smaller (the yaw moment lost is small)
    e = runs[True, False].metrics["observer_error_max_rad_s"]
    assert e[0] == pytest.approx(0.12, rel=0.5) and e[1] == pytest.approx(0.12, rel=0.5)
    assert e[2] < e[0]


def test_roll_and_pitch_estimates_agree_by_symmetry(runs):
    # Sec. 13.4: the X and Y estimates are identical by symmetry (motor 1 sits on the diagonal)
    r = runs[True, False].result
    assert np.allclose(r["sigma"][0, :, 0], r["sigma"][0, :, 1], rtol=0.02, atol=1e-4)


def test_sensor_noise_changes_little(runs):
    # Ch. 15: the L1 design was run with additive sensor noise (levels unstated, ours [A]): the
    # metrics move by less than 10 %
    a, b = runs[True, False].metrics, runs[True, True].metrics
    for k in ("position_error_max_m", "altitude_drop_m", "horizontal_drift_m"):
        assert b[k] == pytest.approx(a[k], rel=0.1)


@pytest.mark.xfail(
    strict=True,
    reason="Sec. 13.4: altitude drop about 0.8 m and North/East nearly fixed (spec item 32: abs"
    " 0.3, < 0.1 m); ours 0.30 m and 1.1 m. The thesis's position loops are not given: the drop"
    " is set by our vertical gains, the drift by the 8-9 deg attitude transient at the fault"
    " (docs/reproduction.md)",
)
def test_position_figures_13_17(runs):
    m = runs[True, False].metrics
    assert m["altitude_drop_m"] == pytest.approx(0.8, abs=0.3)
    assert m["horizontal_drift_m"] < 0.1


def test_validation():
    with pytest.raises(ParameterError, match="motor must be one of 1, 2, 3, 4"):
        FullVehicleScenario(motor=5)
    with pytest.raises(ParameterError, match="loss must be a finite number >= 0 and < 1"):
        FullVehicleScenario(loss=1.0)


def test_batched_runs_are_the_single_run():
    # run_full_vehicle(n_runs=) (issue 15, item 2): the batch of identical FS1 runs gives the
    # single run's metrics in every entry (to 1e-12: the same arithmetic per run), and with
    # sensor noise each run draws its own stream (the runs differ)
    from adaptflight.scenarios.full_vehicle import FullVehicleScenario, run_full_vehicle

    sc = FullVehicleScenario(t_end=9.0)
    one = run_full_vehicle(sc).metrics
    many = run_full_vehicle(sc, n_runs=3).metrics
    for k in ("position_error_max_m", "altitude_drop_m", "horizontal_drift_m"):
        assert many[k].shape == (3,)
        assert np.allclose(many[k], one[k], rtol=1e-12, atol=0), k
    # log=(): only the signals the metrics read are kept, and the metrics are the same
    lean = run_full_vehicle(sc, n_runs=3, log=())
    assert set(lean.result.signals) == {"y", "e"}
    for k, v in many.items():
        np.testing.assert_array_equal(lean.metrics[k], v, err_msg=k)
    assert list(many["status"]) == ["ok"] * 3
    noisy = run_full_vehicle(FullVehicleScenario(t_end=9.0, noise=True), n_runs=2).metrics
    assert noisy["horizontal_drift_m"][0] != noisy["horizontal_drift_m"][1]
