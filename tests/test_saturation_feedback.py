"""Motor saturation made visible to the thesis cascade and its augmentation (issue 16, item 3).

FS1 of Sec. 13.4 (the thesis vehicle climbs to 1 m, motor 1 loses thrust at 7 s) with the motor
speeds limited to ``omega_max = 560 rad/s`` (``data/vehicles/thesis.toml``, assumed: full thrust
2.1x hover). The thesis mixer becomes a ``WrenchAllocator`` that reports the undelivered wrench;
``saturation_feedback`` routes that report to the rate PIDs' anti-windup and to the L1
augmentation (the measured-deficiency hedge).
"""

import numpy as np
import pytest

from adaptflight.controllers.allocation import WrenchAllocator
from adaptflight.errors import ParameterError
from adaptflight.plants.quadrotor import Quadrotor6DOF, nominal_params
from adaptflight.scenarios.full_vehicle import FullVehicleScenario, run_full_vehicle
from adaptflight.vehicle.mixer import mixer_matrix


def _alloc(**kw):
    p = nominal_params()
    return WrenchAllocator(k_thrust=p.k_thrust, k_torque=p.k_torque, arm=p.arm, omega_max=560.0,
                           **kw)  # fmt: skip


def test_allocator_inside_and_outside_the_limits():
    # inside the limits the wrench is delivered exactly (chi chi^-1 = I, Eq. (11.30)-(11.32)):
    # no deficiency; a yaw command beyond the motors' range is clipped, and the deficiency is
    # the command minus chi Omega^2 of the clipped speeds (analytic)
    p = nominal_params()
    a = _alloc()
    hover = np.array([[p.mass * p.g, 0.01, -0.02, 0.003]])
    fb, s, ex = a.allocate(a.init(1), hover)
    assert np.abs(fb).max() < 1e-12 and np.all((s > 0) & (s < 1))
    big = np.array([[p.mass * p.g, 0.0, 0.0, 5.0]])
    fb, s, ex = a.allocate(a.init(1), big)
    sq = np.clip(s * 560.0**2, 0, 560.0**2)
    chi = mixer_matrix(p.k_thrust, p.k_torque, p.arm)
    assert np.allclose(ex["achieved"][0], chi @ sq[0], rtol=1e-12)
    assert np.allclose(fb, big - ex["achieved"], rtol=0, atol=1e-12)
    assert fb[0, 3] > 0 and s.min() == 0.0 and s.max() == 1.0
    with pytest.raises(ParameterError, match="omega_min must be in"):
        _alloc(omega_min=600.0)


def test_limits_without_feedback_are_the_plants_own_clipping():
    # The allocator + per-motor commands equal the plant's wrench mode with the same omega_max
    # (which clips the same speeds silently): the FS1 trajectories agree to 1e-9 at 48 % loss,
    # where the motors do saturate (measured 15 % of the ticks after the fault).
    sc = FullVehicleScenario(loss=0.48, motor_limits=True, saturation_feedback="none")
    limited = run_full_vehicle(sc)
    assert limited.metrics["motor_saturation_pct"] > 5.0
    from adaptflight.scenarios.full_vehicle import full_vehicle_controller

    plant = Quadrotor6DOF(params=nominal_params(), omega_max=560.0)  # wrench mode, clipped
    ctrl = full_vehicle_controller(FullVehicleScenario(loss=0.48))  # no allocator
    ref = run_full_vehicle(sc, controller=ctrl, plant=plant)
    x0, x1 = ref.result["x"][0], limited.result["x"][0]
    assert np.abs(x1 - x0).max() <= 1e-9 * np.abs(x0).max()


def test_saturation_reaches_the_baseline_and_the_augmentation():
    # 48 % loss, L1 on (measured, docs/reproduction.md "The world"):
    # * the rate PIDs' anti-windup on the delivered moments (k_aw = 10 1/s) cuts the share of
    #   saturated ticks from 15.1 % to 7.4 % (but the position error rises from 1.72 to 6.58 m:
    #   the integrator that holds the vehicle against the lost motor is bled); with the
    #   thesis's k_aw = 0.01 it changes little (position error 1.724 vs 1.720 m; asserted to
    #   1 %), as its weak gain says;
    # * the measured-deficiency hedge keeps the L1 predictor consistent: at 50 % loss (past the
    #   limit: the vehicle comes down either way) the predictor error peaks at 0.92 rad/s with
    #   it and 7.2 rad/s without (the estimates learn the saturation as uncertainty).
    def fly(loss, fb, k_aw):
        return run_full_vehicle(
            FullVehicleScenario(loss=loss, motor_limits=True, saturation_feedback=fb, k_aw=k_aw)
        ).metrics

    off, on = fly(0.48, "none", 10.0), fly(0.48, "baseline", 10.0)
    assert on["motor_saturation_pct"] < 0.7 * off["motor_saturation_pct"]
    weak_off, weak_on = fly(0.48, "none", 0.01), fly(0.48, "baseline", 0.01)
    assert weak_on["position_error_max_m"] == pytest.approx(weak_off["position_error_max_m"],
                                                            rel=1e-2)  # fmt: skip
    past_off, past_on = fly(0.5, "none", 0.01), fly(0.5, "augmentation", 0.01)
    assert past_off["status"] == past_on["status"] == "crashed"
    assert max(past_on["observer_error_max_rad_s"]) < 0.3 * max(
        past_off["observer_error_max_rad_s"]
    )


def test_options_validate():
    with pytest.raises(ParameterError, match="omega_min must be 0 unless motor_limits"):
        FullVehicleScenario(omega_min=50.0)
    with pytest.raises(ParameterError, match="k_aw must be"):
        FullVehicleScenario(k_aw=-1.0)
