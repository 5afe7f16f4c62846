"""Bounds of the piecewise-constant L1 estimate and anti-windup of ``h`` (issue 17, item 3).

Test loop: ``x' = -x + sat(u) + d``, ``|u| <= 1``, P baseline ``u_b = -2 x``, the augmented L1
PWC of Sec. 13.5 (``A = -1``, ``B = 1``, ``K = 20``, ``L = -10``, 100 Hz), and a disturbance
``d = 1.5`` on [1, 4) s, beyond the actuator's authority: the predictor attributes the input the
saturated actuator did not deliver to the uncertainty, so an unbounded estimate winds up.
"""

from __future__ import annotations

import os

import control
import numpy as np
import pytest

from adaptflight.controllers import Augmented, AugmentedL1PiecewiseConstant, LinearBaseline
from adaptflight.errors import ParameterError
from adaptflight.plants import LTIPlant
from adaptflight.signals import DisturbanceStep
from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

RATE = 100
PLANT = LTIPlant(A=[[-1.0]], B=[[1.0]], C=[[1.0]])
BASE = LinearBaseline(R=control.tf([2.0], [1.0]), C=[[1.0]], ts=1 / RATE)


def _aug(**kw):
    return Augmented(
        baseline=BASE,
        adaptive=AugmentedL1PiecewiseConstant(
            A=[[-1.0]], B=[[1.0]], K=20.0, L=[[-10.0]], ts=1 / RATE, **kw
        ),
    )


def _fly(ctrl):
    loop = Loop(
        plant=PLANT,
        controller=ctrl,
        reference=lambda t: np.zeros_like(t),
        command=CommandPath(delay_samples=0, saturation=1.0),
        events=(DisturbanceStep(time=1.0, value=1.5), DisturbanceStep(time=4.0, value=-1.5)),
    )
    return simulate(loop, SimConfig(t_end=8.0, controller_rate=RATE, plant_rate=RATE))


def _recovery(res) -> float:
    """Seconds after the disturbance ends until |x| stays below 0.05."""
    t, x = res.t, res["x"][0, :, 0]
    late = np.flatnonzero((t >= 4.0) & (np.abs(x) > 0.05))
    return float(t[late[-1]] - 4.0) if late.size else 0.0


def test_unbounded_estimate_winds_up_and_the_bounds_stop_it():
    # Measured (this file's loop): unbounded, zeta_hat reaches 66 (the true d is 1.5) and after
    # the disturbance the state overshoots to 0.80 and takes 3.0 s to settle; with
    # |zeta_hat| <= 2 (a bound above the true 1.5) it stays at the bound, comes back below 2
    # 0.14 s after the disturbance's end (h was reset to the clipped estimate: nothing stored;
    # unbounded: 1.97 s) and the state settles in 0.48 s. Asserted with margins of about 1.5x.
    free, bounded = _fly(_aug()), _fly(_aug(zeta_bound=2.0, u_a_bound=2.0))
    assert np.abs(free["zeta"]).max() > 20.0
    assert _recovery(free) > 2.0
    z = bounded["zeta"][0, :, 0]
    assert np.abs(z).max() <= 2.0 + 1e-12
    assert np.abs(bounded["u_a"]).max() <= 2.0 + 1e-12
    t = bounded.t
    first_inside = t[np.flatnonzero((t >= 4.0) & (np.abs(z) < 2.0 - 1e-9))[0]]
    assert first_inside - 4.0 <= 0.25
    assert _recovery(bounded) < 0.75
    assert (
        np.abs(bounded["x"][0, t >= 4.0, 0]).max() < 0.6 * np.abs(free["x"][0, t >= 4.0, 0]).max()
    )


def test_bounds_change_nothing_while_inside():
    # the same loop without the disturbance: no bound is reached, the runs are identical
    def calm(ctrl):
        loop = Loop(plant=PLANT, controller=ctrl, reference=lambda t: 0.3 * np.sin(t),
                    command=CommandPath(delay_samples=0, saturation=1.0))  # fmt: skip
        return simulate(loop, SimConfig(t_end=5.0, controller_rate=RATE, plant_rate=RATE))

    a, b = calm(_aug()), calm(_aug(zeta_bound=2.0, error_bound=1.0, u_a_bound=2.0))
    for k in ("x", "u", "zeta"):
        assert np.array_equal(a[k], b[k]), k


def test_error_bound_holds():
    res = _fly(_aug(error_bound=0.05))
    # the bound applies after each update, relative to the measurement it was computed with
    e_next = res["x_hat"][0, 1:, 0] - res["x"][0, :-1, 0]
    assert np.abs(e_next).max() <= 0.05 + 1e-12


@pytest.mark.parametrize("name", ["zeta_bound", "error_bound", "u_a_bound"])
def test_bound_validation(name):
    for bad in (0.0, -1.0, float("nan"), [1.0, 2.0]):
        with pytest.raises(ParameterError, match=f"{name} must be None or finite numbers > 0"):
            _aug(**{name: bad})


@pytest.mark.skipif(
    __import__("adaptflight.codegen.native", fromlist=["find_cc"]).find_cc() is None
    and os.environ.get("ADAPTFLIGHT_REQUIRE_CC") != "1",
    reason="no C compiler (CI installs gcc)",
)
def test_bounded_pwc_exports_as_simulated(tmp_path):
    # the C module with the bounds, flown in the loop above while they clip: the Python
    # trajectories within 1e-9 (normwise relative, the bound of tests/test_codegen.py)
    from adaptflight.codegen import export_c
    from adaptflight.codegen.native import compiled_controller

    ctrl = _aug(zeta_bound=2.0, error_bound=0.3, u_a_bound=2.0)
    res = export_c(ctrl, tmp_path, name="pwc_bounded")
    py, c = _fly(ctrl), _fly(compiled_controller(res))
    assert np.abs(py["zeta"]).max() == pytest.approx(2.0)  # the bound is active
    for k in ("x", "u", "u_a"):
        den = max(np.linalg.norm(py[k]), 1e-300)
        assert np.linalg.norm(c[k] - py[k]) / den <= 1e-9, k


def test_six_dof_motor_limits_with_and_without_bounds():
    # The PX4 x500 (6-DOF, motor limits, PX4 allocation) with L1 PWC on each rate axis, motor 1
    # losing thrust at 4 s. At 40 % loss the motors saturate (measured 13 % of the time after the
    # fault) but the estimate stays far inside the bound (|zeta_hat| 0.16 of 1.022, Eq. (13.28)),
    # so the bounded run is the unbounded one, sample for sample. At 60 % the vehicle is past
    # what it can hold (both crash later, as the baseline does from 44 %): the yaw motors
    # saturate for good and the unbounded yaw estimate winds up linearly (4.5 at 7 s, 16 before
    # the crash, measured) while the bounded one stays at its bound.
    from adaptflight.scenarios.autopilot import AutopilotScenario, run_autopilot

    def fly(loss, bounds):
        sc = AutopilotScenario(scheme="l1pwc", loss=loss, t_end=7.0, estimate_bounds=bounds)
        return run_autopilot(sc)

    free, bounded = fly(0.4, False), fly(0.4, True)
    assert free.metrics["motor_saturation_pct"] > 5.0
    assert np.abs(free.result["zeta"]).max() < 0.5 * 1.022
    assert np.array_equal(free.result["x"], bounded.result["x"])
    free, bounded = fly(0.6, False), fly(0.6, True)
    assert np.nanmax(np.abs(free.result["zeta"][..., 2])) > 3.0
    assert np.nanmax(np.abs(bounded.result["zeta"])) <= 1.022 + 1e-9


def test_bounds_options_name_their_scheme():
    from adaptflight.scenarios.autopilot import AutopilotScenario
    from adaptflight.scenarios.pitch_designs import PitchDesign

    with pytest.raises(ParameterError, match="pwc_bounds must be false for scheme 'l1'"):
        PitchDesign(scheme="l1", pwc_bounds=True)
    with pytest.raises(ParameterError, match="estimate_bounds must be false for scheme 'mrac'"):
        AutopilotScenario(scheme="mrac", estimate_bounds=True)
