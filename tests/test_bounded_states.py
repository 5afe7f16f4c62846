"""Bounded internal states of the augmented L1 and MRAC (issue 32, item 1): the predictor /
observer state bound ``|x_hat - x| <= error_bound`` after each update, and the L1 filter's
output bound ``|u_a| <= u_a_bound`` with its anti-windup (the filter state moved back along
``D``'s output vector), as the L1 PWC scheme already had them.

Expected values are the rules themselves (checked on every tick of random and adversarial
inputs) and, for the anti-windup, the filter's own definition: the output of the corrected state
``Dc . x_D`` is the clipped ``u_a`` (to 1e-12), so nothing beyond the bound is stored and the
output leaves the bound on the first tick the drive reverses. The C module is the Python step
(the export's 1e-9 rule, docs/flight-code.md).
"""

from __future__ import annotations

import dataclasses
import os

import control
import numpy as np
import pytest

from adaptflight.controllers import AugmentedL1, AugmentedMRAC
from adaptflight.errors import ParameterError
from adaptflight.laws import AdaptiveLaw, IntervalProjection


def _l1(**kw):
    return AugmentedL1(A=[[-1.0]], B=[[1.0]], K=20.0, gammas=(10.0, 10.0, 10.0, 100.0),
                       omega_bounds=(0.5, 2.0), lambda_bounds=(-0.5, 0.5),
                       theta_bounds=(-2.0, 2.0), sigma_bound=5.0, L=[[-10.0]], ts=0.01,
                       **kw)  # fmt: skip


def _mrac(**kw):
    law = AdaptiveLaw(gamma=10.0, projection=IntervalProjection(low=-5.0, high=5.0))
    lam = AdaptiveLaw(gamma=10.0, projection=IntervalProjection(low=-0.9, high=0.9))
    return AugmentedMRAC(A=[[-1.0]], B=[[1.0]], theta_law=law, lambda_law=lam, L=[[-10.0]],
                         ts=0.01, **kw)  # fmt: skip


def _inputs(n=2000, seed=5):
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-2, 2, size=(n, 1))
    return rng.normal(size=(n, 1)) * scale, rng.normal(size=(n, 1)) * scale


@pytest.mark.parametrize("make", [_l1, _mrac], ids=["l1", "mrac"])
def test_the_predictor_state_stays_within_its_bound_of_the_measurement(make):
    # x_hat after each update within error_bound of the x it was updated with, on inputs over
    # four decades; the unbounded part leaves that band (the bound is what keeps it)
    ub, x = _inputs()
    for bound, must_leave in ((None, True), (0.05, False)):
        part = make(error_bound=bound)
        st = part.init(1)
        worst = 0.0
        for k in range(ub.shape[0]):
            st, _, _ = part.step(st, ub[k : k + 1], x[k : k + 1])
            worst = max(worst, float(np.abs(st["x_hat"] - x[k : k + 1]).max()))
        if must_leave:
            assert worst > 1.0
        else:
            assert worst <= 0.05 * (1 + 1e-12)


@pytest.mark.parametrize(("D", "leave_within"), [
    (None, 1),  # D = 1/s: the filter state is the output, off the bound on the next tick
    # a lag of 0.05 s (5 ticks) before the integrator: its stored momentum decays in about
    # 3 time constants (measured: 12 ticks)
    (control.tf([1.0], [0.05, 1.0, 0.0]), 15),
], ids=["1/s", "2nd"])  # fmt: skip
def test_the_filter_output_is_bounded_and_its_state_does_not_wind_up(D, leave_within):
    # eta driven one way for 300 ticks (|u_a| reaches the bound), then the other: the corrected
    # filter state gives exactly the clipped output (nothing stored beyond the bound), so u_a
    # leaves the bound soon; unbounded it winds up to ~9.5 and needs 161 ticks (measured) to
    # come back below the bound
    part = _l1(u_a_bound=0.5, D=D)
    free = _l1(D=D)
    n_push = 300
    ub = np.concatenate([np.full(n_push, 3.0), np.full(400, -3.0)])[:, None]
    x = np.zeros_like(ub)
    runs = {}
    for name, p in (("bounded", part), ("free", free)):
        st, ua = p.init(1), []
        for k in range(ub.shape[0]):
            st, u, _ = p.step(st, ub[k : k + 1], x[k : k + 1])
            ua.append(float(u[0, 0]))
            if name == "bounded":
                assert abs(st["u_a"][0, 0]) <= 0.5
                out = float(st["x_D"][0] @ p._m["DcT"][:, 0])
                assert out == pytest.approx(st["u_a"][0, 0], abs=1e-12)  # the state's output
        runs[name] = np.array(ua)
    b, f = runs["bounded"], runs["free"]
    assert np.abs(f[:n_push]).max() > 5.0 and np.isclose(np.abs(b[:n_push]).max(), 0.5)
    off = np.abs(b[n_push:]) < 0.5 - 1e-9
    # u_a is the previous tick's filter output: the first reversed tick still shows the bound
    assert off[leave_within] and not off[0]
    assert np.all(np.abs(f[n_push : n_push + 100]) > 0.5)


def test_bounds_are_validated():
    with pytest.raises(ParameterError, match=r"error_bound must be None or finite numbers > 0"):
        _l1(error_bound=[0.1, 0.2])
    with pytest.raises(ParameterError, match=r"u_a_bound must be None or finite numbers > 0"):
        _l1(u_a_bound=0.0)
    with pytest.raises(ParameterError, match=r"error_bound must be None or finite numbers > 0"):
        _mrac(error_bound=np.inf)


@pytest.mark.parametrize("make", [_l1, _mrac], ids=["l1", "mrac"])
def test_the_compiled_engine_runs_the_bounds_as_the_numpy_step(make):
    # the saturating loop of tests/test_pwc_bounds.py (a disturbance beyond the actuator's
    # authority) with active bounds: the compiled engine equals the numpy step (1e-12, the
    # conformance matrix's rule) and implements them (no refusal)
    from test_pwc_bounds import BASE, PLANT, RATE

    from adaptflight.controllers import Augmented
    from adaptflight.controllers.augment.packing import compiled_coverage
    from adaptflight.signals import DisturbanceStep
    from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

    kw = dict(error_bound=0.02) | (dict(u_a_bound=0.3) if make is _l1 else {})
    part = make(**kw)
    assert compiled_coverage(part) is None
    loop = Loop(plant=PLANT, controller=Augmented(baseline=BASE, adaptive=part),
                reference=lambda t: np.zeros_like(t),
                command=CommandPath(delay_samples=0, saturation=1.0),
                events=(DisturbanceStep(time=1.0, value=1.5),
                        DisturbanceStep(time=4.0, value=-1.5)))  # fmt: skip
    runs = {e: simulate(loop, SimConfig(t_end=6.0, controller_rate=RATE, plant_rate=RATE,
                                        engine=e)) for e in ("numpy", "compiled")}  # fmt: skip
    a, b = runs["compiled"]["u"], runs["numpy"]["u"]
    assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b))
    free = simulate(dataclasses.replace(loop, controller=Augmented(baseline=BASE,
                                                                   adaptive=make())),
                    SimConfig(t_end=6.0, controller_rate=RATE, plant_rate=RATE))  # fmt: skip
    assert not np.allclose(free["u"], b)  # the bounds are active in this loop


@pytest.mark.skipif(
    __import__("adaptflight.codegen.native", fromlist=["find_cc"]).find_cc() is None
    and os.environ.get("ADAPTFLIGHT_REQUIRE_CC") != "1",
    reason="no C compiler (CI installs gcc)",
)
@pytest.mark.parametrize("scheme", ["l1", "mrac"])
def test_the_c_module_bounds_its_states_as_python(scheme, tmp_path):
    # the thesis pitch designs with bounds tight enough to be active in scenario S4: the C
    # module flown in the loop in place of the Python part, within the export's 1e-9
    from adaptflight.codegen import export_c
    from adaptflight.codegen.native import compiled_controller
    from adaptflight.scenarios import get_scenario, run_pitch
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    c = pitch_controller(PitchDesign(scheme=scheme))
    kw = dict(error_bound=0.002) | (dict(u_a_bound=0.05) if scheme == "l1" else {})
    ctrl = dataclasses.replace(c, adaptive=dataclasses.replace(c.adaptive, **kw))
    res = export_c(ctrl, tmp_path, name=f"bounded_{scheme}")
    sc = get_scenario("S4")
    py = run_pitch(sc, ctrl).result
    cc = run_pitch(sc, compiled_controller(res)).result
    free = run_pitch(sc, c).result
    if scheme == "l1":  # the bound is active: unbounded, u_a goes beyond it
        assert np.abs(free["u_a"]).max() > 0.05 and np.abs(py["u_a"]).max() <= 0.05
    # the predictor bound is active too (measured peak |e|: L1 0.116 free, 0.0725 bounded;
    # MRAC 0.336 and 0.073)
    assert np.abs(free["e"]).max() > 1.3 * np.abs(py["e"]).max()
    for key in ("x", "u", "u_a"):
        a, b = np.asarray(cc[key], float), np.asarray(py[key], float)
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), key
