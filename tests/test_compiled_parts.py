"""The compiled per-axis augmentation of the generic tick loop (issue 15): the same controller as
the numpy AxisWise, to round-off, on every registered 6-DOF case and on direct steps of every
covered variant."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from adaptflight.controllers import (
    AugmentedL1,
    AugmentedL1PiecewiseConstant,
    AugmentedMRAC,
    AxisWise,
)
from adaptflight.errors import ParameterError
from adaptflight.scenarios.pitch_designs import PitchDesign, adaptive_part
from adaptflight.sim.compiled_parts import CompiledAxisWise, compiled_reason, with_compiled_parts


def _parts(scheme, **kw):
    return tuple(adaptive_part(PitchDesign(scheme=scheme, axis=a, **kw)) for a in "xyz")


def _l1_variant(mode, integrator, substeps):
    return tuple(
        dataclasses.replace(p, mode=mode, law_integrator=integrator, law_substeps=substeps)
        for p in _parts("l1")
    )


VARIANTS = {
    "l1": _parts("l1"),
    "l1-mode-c": _l1_variant("C", "euler", 1),
    "l1-implicit-4-substeps": _l1_variant("KD", "implicit", 4),
    "mrac": _parts("mrac"),
    "l1pwc": _parts("l1pwc"),
}


def _drive(ctrl, n_runs, n_ticks, seed=0):
    """Step ``ctrl`` on a random input sequence; returns u_a, the extras and the final state."""
    rng = np.random.default_rng(seed)
    st = ctrl.init(n_runs)
    us, ex = [], []
    for _ in range(n_ticks):
        u_b = rng.normal(0.0, 0.05, (n_runs, 3))
        x = rng.normal(0.0, 0.3, (n_runs, 3))
        st, u_a, extras = ctrl.step(st, u_b, x)
        us.append(u_a)
        ex.append(extras)
    return np.stack(us), {k: np.stack([e[k] for e in ex]) for k in ex[0]}


@pytest.mark.parametrize("name", list(VARIANTS))
def test_direct_steps_equal_the_numpy_parts(name):
    # the compiled step and the numpy AxisWise on one random input sequence (300 ticks, 4 runs):
    # u_a and every extra equal to round-off (1e-12 absolute on signals of order 0.01-1)
    ref = AxisWise(VARIANTS[name])
    fast = CompiledAxisWise(ref)
    u_ref, ex_ref = _drive(ref, 4, 300)
    u_fast, ex_fast = _drive(fast, 4, 300)
    assert np.abs(u_ref).max() > 1e-4  # the augmentation does act on this sequence
    np.testing.assert_allclose(u_fast, u_ref, rtol=0, atol=1e-12)
    assert list(ex_fast) == list(ex_ref)  # the same signals, in the same order
    for key, v in ex_ref.items():
        np.testing.assert_allclose(ex_fast[key], v, rtol=0, atol=1e-12, err_msg=key)


def test_uncovered_parts_keep_the_numpy_step_and_name_the_reason():
    from adaptflight.laws import AdaptiveLaw

    mixed = AxisWise((*_parts("l1")[:2], _parts("mrac")[2]))
    assert compiled_reason(mixed) == "the parts are of different kinds"
    with pytest.raises(ParameterError, match="different kinds"):
        CompiledAxisWise(mixed)
    printed = AxisWise(tuple(dataclasses.replace(p, sign="printed") for p in _parts("l1")))
    assert "printed" in compiled_reason(printed)
    bounded = AxisWise(_parts("l1pwc", pwc_bounds=True))
    assert "zeta_bound" in compiled_reason(bounded)
    grid = tuple(
        dataclasses.replace(p, theta_law=dataclasses.replace(p.theta_law, run_gamma=[1.0, 2.0]))
        for p in _parts("mrac")
    )
    assert "gain grid" in compiled_reason(AxisWise(grid))
    # the C layout has no sub-stepped MRAC yet (the export refuses it): the numpy step keeps it
    assert "law_substeps" in compiled_reason(AxisWise(_parts("mrac", law_substeps=3)))
    assert isinstance(grid[0].theta_law, AdaptiveLaw)
    # the tree walk leaves an uncovered AxisWise (and everything else) as it was
    ctrl, n = with_compiled_parts(mixed)
    assert n == 0 and ctrl is mixed
    assert isinstance(_parts("l1")[0], AugmentedL1)
    assert isinstance(_parts("mrac")[0], AugmentedMRAC)
    assert isinstance(_parts("l1pwc")[0], AugmentedL1PiecewiseConstant)


def _six_dof_cases():
    from adaptflight.scenarios.cases import list_cases

    # every thesis-vehicle case and every autopilot case
    return [c for c, _ in list_cases() if c.startswith(("quad", "px4", "ardupilot"))]


@pytest.mark.parametrize("cid", _six_dof_cases())
def test_every_registered_six_dof_case_same_compiled(cid, monkeypatch):
    # issue 15 "done when": every registered 6-DOF case gives the same metrics on the compiled
    # paths as on the numpy one (1e-9 relative), and does use them: the full vehicle's own
    # loop (sim.fused_six_dof) where it covers the case, else the compiled parts (the PX4 or
    # ArduPilot stack, the per-axis augmentation).
    # Shortened: the case's event at 0.5 s, 1.5 s in all (the same code runs every tick).
    import adaptflight.scenarios.autopilot as ap_mod
    import adaptflight.scenarios.full_vehicle as fv_mod
    from adaptflight.scenarios.cases import get_case, run_case, with_overrides

    case = get_case(cid)
    sc = case.scenario
    event = "scenario.t_loss" if hasattr(sc, "t_loss") else "scenario.t_fault"
    case = with_overrides(case, {event: 0.5, "scenario.t_end": 1.5})
    out, used = {}, []
    for engine in ("numpy", "auto"):
        for mod in (ap_mod, fv_mod):
            real = mod.simulate

            def patched(loop, cfg, _e=engine, _real=real, **kw):
                res = _real(loop, dataclasses.replace(cfg, engine=_e), **kw)
                used.append((_e, res.metadata.get("engine"), res.metadata["compiled_parts"]))
                return res

            monkeypatch.setattr(mod, "simulate", patched)
        out[engine] = run_case(case)
        monkeypatch.undo()
    assert {(eng, n) for e, eng, n in used if e == "numpy"} == {(None, 0)}
    auto = {(eng, n) for e, eng, n in used if e == "auto"}
    # the compiled parts: the PX4 stack (CompiledPX4Multicopter) and the augmentation
    n_parts = int(cid.startswith(("px4", "ardupilot"))) + int(not cid.endswith("baseline"))
    allowed = {("compiled", 0), (None, n_parts)}
    assert auto and auto <= allowed, auto
    if cid.startswith("quad") and "gust" not in cid and "noisy" not in cid:
        assert auto == {("compiled", 0)}  # no wind model, no estimator: the fused loop
    a, b = out["numpy"], out["auto"]
    assert a.metrics and list(a.metrics) == list(b.metrics)
    for k, v in a.metrics.items():
        va, vb = np.asarray(v), np.asarray(b.metrics[k])
        if va.dtype.kind in "fc":
            np.testing.assert_allclose(vb, va, rtol=1e-9, atol=1e-12, err_msg=k)
        else:
            assert vb.tolist() == va.tolist(), k


def _drive_stacks(ref, fast, n_flags, seed):
    """Step ``ref`` and ``fast`` on one random sequence (400 ticks, 5 runs): attitudes up to
    +-1.2 rad, yaw errors up to +-3 rad, ``n_flags`` random allocator flags; every output and
    extra equal to 1e-12 (the same operations in the same order). Returns the peak torque."""
    rng = np.random.default_rng(seed)
    sa, sb = ref.init(5), fast.init(5)
    peak = 0.0
    for k in range(400):
        y = np.concatenate([rng.normal(0, 2.0, (5, 6)), rng.uniform(-1.2, 1.2, (5, 2)),
                            rng.uniform(-3, 3, (5, 1)), rng.normal(0, 1.0, (5, 3)),
                            (rng.random((5, n_flags)) < 0.3).astype(float)], axis=1)  # fmt: skip
        r = rng.normal(0, 3.0, (5, 4))
        sa, ua, ea = ref.step(sa, k * ref.ts, r, y)
        sb, ub, eb = fast.step(sb, k * ref.ts, r, y)
        np.testing.assert_allclose(ub, ua, rtol=0, atol=1e-12)
        assert list(eb) == list(ea)
        for key in ea:
            np.testing.assert_allclose(eb[key], ea[key], rtol=0, atol=1e-12, err_msg=key)
        peak = max(peak, np.abs(ua[:, 1:]).max())
    return peak


@pytest.mark.parametrize("divider", [1, 4])
def test_compiled_px4_stack_equals_the_numpy_step(divider):
    # CompiledPX4Multicopter against PX4Multicopter (_drive_stacks): the reduced-attitude and
    # yaw-weight branches, the integrator freeze of random saturation flags, a rate setpoint
    # held between attitude ticks
    from adaptflight.controllers.baseline.px4 import PX4Multicopter
    from adaptflight.sim.compiled_parts import CompiledPX4Multicopter

    ref = PX4Multicopter(attitude_divider=divider)
    assert _drive_stacks(ref, CompiledPX4Multicopter(ref), 6, 3) > 0.05  # torques exercised


def test_compiled_ardupilot_stack_equals_the_numpy_step():
    # CompiledArduCopter against ArduCopter (_drive_stacks): the square-root controller's both
    # branches, the integrator's freeze on random mixer limit flags, a slew limit on (SMAX) so
    # its modifier acts; then the P+D limit, the derivative and yaw feed-forwards, the
    # elliptical rate limit and the heading limit (random attitudes reach the 30/60 deg yaw
    # override too)
    from adaptflight.controllers.baseline.ardupilot import APAttitudeControl, APRatePID, ArduCopter
    from adaptflight.sim.compiled_parts import CompiledArduCopter

    ref = ArduCopter(rate=APRatePID(smax=(5.0, 5.0, 0.0)))
    assert _drive_stacks(ref, CompiledArduCopter(ref), 3, 4) > 0.05  # outputs exercised
    ref = ArduCopter(
        rate=APRatePID(smax=(5.0, 0.0, 2.0), pdmax=(0.2, 0.0, 0.1), d_ff=(0.01, 0.0, 0.02),
                       ff=(0.05, 0.05, 0.1)),
        attitude=APAttitudeControl(rate_max=(2.0, 3.0, 1.0)),
    )  # fmt: skip
    assert math.isfinite(ref.attitude.heading_error_max(ref.rate.p[2]))
    assert _drive_stacks(ref, CompiledArduCopter(ref), 3, 5) > 0.05


def test_compiled_stacks_refuse_another_controller_naming_it():
    # bad input: the compiled stacks name the parameter, the rule and what they were given
    from adaptflight.controllers.baseline.px4 import PX4Multicopter
    from adaptflight.sim.compiled_parts import CompiledArduCopter, CompiledPX4Multicopter

    with pytest.raises(ParameterError, match=r"source must be a PX4Multicopter.*AxisWise"):
        CompiledPX4Multicopter(AxisWise(_parts("l1")))
    with pytest.raises(ParameterError, match=r"source must be an ArduCopter.*PX4Multicopter"):
        CompiledArduCopter(PX4Multicopter())


def _drive_held(ref, fast, n_flags, n_ticks, integ, lim):
    """Step both stacks on a held measurement and reference (a constant attitude error, zero
    body rates, no saturation flags): the rate integrators wind up to their bound. Returns how
    many (run, axis) integrators sat on the bound at some tick; every output equal to 1e-12."""
    rng = np.random.default_rng(0)
    n = 4
    y = np.concatenate([rng.normal(0, 0.5, (n, 6)), rng.uniform(-0.3, 0.3, (n, 3)),
                        np.zeros((n, 3)), np.zeros((n, n_flags))], axis=1)  # fmt: skip
    r = rng.normal(0, 1.0, (n, 4))
    sa, sb = ref.init(n), fast.init(n)
    hit = np.zeros((n, 3), bool)
    for k in range(n_ticks):
        sa, ua, _ = ref.step(sa, k * ref.ts, r, y)
        sb, ub, _ = fast.step(sb, k * ref.ts, r, y)
        np.testing.assert_allclose(ub, ua, rtol=0, atol=1e-12)
        hit |= np.abs(np.abs(integ(sa)) - lim) <= 1e-15
    return int(hit.sum())


def test_compiled_stacks_equal_numpy_with_the_integrator_on_its_bound():
    # the rate integrators' clamps active (PX4 RateControl: |I| <= MC_*_INT_LIM; ArduPilot
    # AC_PID: |I| <= IMAX) for several ticks of several runs: deleting either clamp from the
    # compiled step makes the outputs differ (0.46 for PX4's, measured)
    from adaptflight.controllers.baseline.ardupilot import ArduCopter
    from adaptflight.controllers.baseline.px4 import PX4Multicopter
    from adaptflight.sim.compiled_parts import CompiledArduCopter, CompiledPX4Multicopter

    px4 = PX4Multicopter(land_detector=None)  # held outputs would read as landed: the gate
    on = _drive_held(px4, CompiledPX4Multicopter(px4), 6, 3000, lambda s: s["rate"]["int"],
                     np.asarray(px4.rate.int_lim))  # fmt: skip
    assert on >= 3
    ap = ArduCopter()
    on = _drive_held(ap, CompiledArduCopter(ap), 3, 6000, lambda s: s["rate"]["integ"],
                     np.asarray(ap.rate.imax))  # fmt: skip
    assert on >= 3
