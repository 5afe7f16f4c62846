"""Runtime assurance in the exported C (issue 32, item 5): the module's monitors and policy are
the Python :class:`~adaptflight.controllers.Assurance`, shown in closed loop through a sensor
fault, the ramp out, the dwell and the re-engage.

References and tolerances: the Python run of the same design and scenario. Double: every
transition (``ra_event``, ``ra_mode``, ``ra_reason``) on the same tick, trajectories within
1e-9 (normwise relative, the export's rule, docs/flight-code.md). Float: the same transition
ticks (the counters and ramp levels are integers) and the trajectories within the float
module's 2e-3. Fuzzed: random and adversarial inputs give the Python step's outputs (the C
guard's dt check has no Python counterpart, so dt is always the design's here) and the policy's
invariants (gain in [0, 1], at most one ramp level per tick, a guard fault trips at once).
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest

from adaptflight.codegen import ExportError, export_c
from adaptflight.codegen.native import compiled_controller, find_cc, load_export
from adaptflight.controllers import Assurance, InputGuard
from adaptflight.controllers.augment.assurance import (
    EVENT_OFF,
    EVENT_ON,
    EVENT_REENGAGE,
    EVENT_TRIP,
    MODE_ENGAGED,
    MODE_RAMP_IN,
    REASON_GUARD,
    REASON_STALE,
)
from adaptflight.controllers.sensor_faults import FaultedSensors, SensorFault

pytestmark = pytest.mark.skipif(
    find_cc() is None and os.environ.get("ADAPTFLIGHT_REQUIRE_CC") != "1",
    reason="no C compiler (CI installs gcc)",
)

TRANSITIONS = ("ra_event", "ra_mode", "ra_reason")


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _pitch(scheme: str, **policy):
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    base = pitch_controller(PitchDesign(scheme=scheme))
    asr = Assurance(ts=base.adaptive.ts, ua_max=10.0, estimate_rate_max=1e3, stale_time=0.05,
                    trip_time=0.02, ramp_time=0.1, reengage_time=1.0, **policy)  # fmt: skip
    return dataclasses.replace(base, assurance=asr)


def _events(res) -> list:
    ev = res["ra_event"][0, :, 0]
    return [int(ev[k]) for k in np.nonzero(ev)[0]]


@pytest.mark.parametrize("scheme", ["l1", "mrac", "l1pwc"])
def test_pitch_through_a_stuck_gyro_and_a_reengage(scheme, tmp_path):
    # the pitch-rate measurement sticks at 3 s for 0.5 s: stale trip, ramp out, reset, dwell
    # of 1 s once clear, ramp in; C and Python on every tick
    from adaptflight.scenarios import get_scenario, run_pitch

    ctrl = _pitch(scheme)
    res = export_c(ctrl, tmp_path, name=f"pitch_ra_{scheme}")
    fault = (SensorFault(kind="stuck", time=3.0, channels=(1,), duration=0.5),)
    sc = get_scenario("S4")
    py = run_pitch(sc, FaultedSensors(controller=ctrl, faults=fault)).result
    c = run_pitch(sc, FaultedSensors(controller=compiled_controller(res), faults=fault)).result
    assert _events(py) == [EVENT_TRIP, EVENT_OFF, EVENT_REENGAGE, EVENT_ON]
    k = int(np.nonzero(py["ra_event"][0, :, 0] == EVENT_TRIP)[0][0])
    assert int(py["ra_reason"][0, k, 0]) == REASON_STALE
    for key in TRANSITIONS:
        assert np.array_equal(c[key], py[key]), key
    for key in ("x", "u", "u_a", "ra_gain", "ra_u_a"):
        assert _rel(c[key], py[key]) <= 1e-9, key
    cf = run_pitch(sc, FaultedSensors(controller=compiled_controller(res, "float"),
                                      faults=fault)).result  # fmt: skip
    for key in TRANSITIONS:
        assert np.array_equal(cf[key], py[key]), key
    assert _rel(cf["x"], py["x"]) <= 2e-3


@pytest.mark.parametrize("while_off", ["freeze", "run"])
def test_the_other_policies_replay_in_c(while_off, tmp_path):
    # "freeze" holds the adaptive state while off, "run" keeps it adapting: the check program
    # replays the Python vectors (a held x trips the stale monitor) with every transition
    import subprocess

    from adaptflight.codegen.native import WARNING_FLAGS

    res = export_c(_pitch("l1", while_off=while_off), tmp_path, name=f"pitch_ra_{while_off}")
    ref = res.augmentation
    from adaptflight.codegen.export import replay_inputs, replay_length

    n = replay_length(ref, 400)
    _, _, _, py = replay_inputs(ref, n)
    ev = py["ra"][:, 2]
    assert [int(v) for v in ev[ev != 0]] == [EVENT_TRIP, EVENT_OFF, EVENT_REENGAGE, EVENT_ON]
    exe = tmp_path / "check"
    cc = find_cc()
    src = [str(p) for p in res.files if p.name in (f"{res.name}.c", f"check_{res.name}.c")]
    subprocess.run([cc, "-std=c99", *WARNING_FLAGS, "-O2", *src, "-lm", "-o", str(exe)],
                   check=True, capture_output=True, text=True)  # fmt: skip
    out = subprocess.run([str(exe)], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout


def test_ardupilot_x500_stuck_gyro_closed_loop_equivalence(tmp_path):
    # the shipped design: ArduPilot's rate loop on the x500 with the three-axis L1 and its
    # calibrated assurance (autopilot.scenario_assurance); the roll gyro sticks at 4 s for
    # 0.5 s. The C module in the same stack (sensors, allocation) makes the Python transitions
    from adaptflight.scenarios.autopilot import (
        AutopilotScenario,
        autopilot_controller,
        run_autopilot,
    )

    sc = AutopilotScenario(autopilot="ardupilot", wind="turbulence", fault="none", scheme="l1",
                           assurance=True)  # fmt: skip
    stack = autopilot_controller(sc)
    aug = stack.controller
    res = export_c(aug, tmp_path, name="ap_x500_ra", templates=False)
    fault = (SensorFault(kind="stuck", time=4.0, channels=(9,), duration=0.5),)

    def flown(inner):
        return dataclasses.replace(stack, controller=FaultedSensors(controller=inner,
                                                                    faults=fault))  # fmt: skip

    py = run_autopilot(sc, controller=flown(aug)).result
    c = run_autopilot(sc, controller=flown(compiled_controller(res))).result
    ev = _events(py)
    assert ev[:2] == [EVENT_TRIP, EVENT_OFF] and EVENT_REENGAGE in ev and EVENT_ON in ev
    for key in TRANSITIONS:
        assert np.array_equal(c[key], py[key]), key
    for key in ("y", "u", "ra_gain"):
        assert _rel(c[key], py[key]) <= 1e-9, key


def _replay_ctrl():
    """A pitch L1 with an input envelope and every monitor on (saturation included)."""
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    base = pitch_controller(PitchDesign(scheme="l1"))
    guard = InputGuard(u_b_max=50.0, x_max=5.0, reset_after=3, origin="test")
    asr = Assurance(ts=base.adaptive.ts, error_max=0.5, ua_max=2.0, estimate_rate_max=50.0,
                    saturation_level=3.0, saturation_max=0.3, stale_time=0.04, trip_time=0.03,
                    ramp_time=0.05, reengage_time=0.1, max_trips=1000)  # fmt: skip
    return dataclasses.replace(base, guard=guard, assurance=asr)


def test_fuzz_c_is_the_python_step_and_never_steps_the_gain(tmp_path):
    # random inputs across 11 decades, NaN/inf/huge entries, held stretches (stale), the engage
    # flag toggled: the C outputs are the Python Augmented's (same guard, same assurance) on
    # every tick (the states exactly, the reals to the export's 1e-9), and the policy's
    # invariants hold
    ctrl = _replay_ctrl()
    res = export_c(ctrl, tmp_path, name="pitch_ra_fuzz", templates=False)
    aug = res.augmentation
    comp = load_export(res)
    n_ramp = aug.assurance.ticks["ramp"]
    rng = np.random.default_rng(32)
    specials = [np.nan, np.inf, -np.inf, 1e300, 1e30, 0.0]
    n = 3000
    phase = np.arange(n) % 400  # per 400 ticks: 150 wild, a held stretch, then quiet
    wild = phase < 150
    ub = rng.normal(size=(n, aug.n_ub)) * 10.0 ** rng.uniform(-3, 1, size=(n, 1))
    x = rng.normal(size=(n, aug.n_x)) * 10.0 ** rng.uniform(-4, 0.5, size=(n, 1))
    ub[~wild] *= 1e-3
    x[~wild] *= 1e-3
    for k in np.nonzero(wild)[0]:
        if k % 7 == 0:
            ub[k, rng.integers(aug.n_ub)] = specials[rng.integers(len(specials))]
        if k % 11 == 3:
            x[k, rng.integers(aug.n_x)] = specials[rng.integers(len(specials))]
    for s in range(200, n, 400):  # held measurements, long enough to trip the stale monitor
        x[s : s + 8] = x[s - 1]
    engage = (np.arange(n) // 50) % 4 != 3

    class Replay:
        n_outputs = aug.n_ub

        def init(self, n_runs):
            return {}

        def step(self, state, t, r, y):
            return state, ub[int(round(t / aug.ts))][None, :].copy(), {}

    st_py = None
    st_c = comp.init_states(1)
    gains, seen = [1.0], set()
    for k in range(n):
        # the exported unit as Python flies it (its actuator model too), on the replayed u_b
        py_ctrl = dataclasses.replace(
            ctrl,
            baseline=Replay(),
            state_of=lambda y: y,
            engage=(0.0, np.inf) if engage[k] else (1e9, 2e9),
        )
        st_py = py_ctrl.init(1) if st_py is None else st_py
        st_py, u_py, ex = py_ctrl.step(st_py, k * aug.ts, None, x[k][None, :])
        o = comp.step(st_c, ub[k][None, :], x[k][None, :], aug.ts, int(engage[k]))
        ra = o["ra"][0]
        # the export's replay rule for reals, |c - py| <= 1e-9 (1 + |py|); the states exactly
        for c_v, p_v in ((o["u_a"][0], ex["u_a"][0]), (o["u"][0], u_py[0]),
                         (ra[:1], ex["ra_gain"][0])):  # fmt: skip
            assert np.all(np.abs(c_v - p_v) <= 1e-9 * (1 + np.abs(p_v))), k
        for j, key in enumerate(("ra_mode", "ra_event", "ra_reason"), start=1):
            assert ra[j] == ex[key][0, 0], (k, key)
        assert int(o["fault"][0]) == int(ex["fault"][0, 0]), k
        g = float(ra[0])
        assert 0.0 <= g <= 1.0 and abs(g - gains[-1]) <= 1.0 / n_ramp + 1e-12, k
        if o["fault"][0] and int(ra[2]) != 0:
            seen.add("fault-event")
        if o["fault"][0] and int(ra[1]) in (MODE_ENGAGED, MODE_RAMP_IN):
            raise AssertionError(f"tick {k}: a guard fault left the augmentation engaged")
        seen.add(int(ra[2]))
        if int(ra[3]) & REASON_GUARD:
            seen.add("guard")
        gains.append(g)
    assert {EVENT_TRIP, EVENT_OFF, EVENT_REENGAGE, EVENT_ON, "guard"} <= seen


def test_export_refuses_a_mismatched_assurance(tmp_path):
    ctrl = _pitch("l1")
    bad = dataclasses.replace(ctrl, assurance=dataclasses.replace(ctrl.assurance, ts=0.02))
    with pytest.raises(ExportError, match=r"Assurance.ts: 0.02 must be the augmentation's period"):
        export_c(bad, tmp_path, name="bad_ts")
    two = dataclasses.replace(
        ctrl, assurance=dataclasses.replace(ctrl.assurance, error_max=[1.0, 2.0, 3.0, 4.0])
    )
    with pytest.raises(ExportError, match=r"Assurance.error_max: 4 bounds"):
        export_c(two, tmp_path, name="bad_e")
    assert not any(tmp_path.iterdir())  # refused before anything is written
