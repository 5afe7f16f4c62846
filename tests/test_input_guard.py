"""The input guard (``controllers.augment.input_guard``), in Python and in the exported C alike.

Expected behaviour is the guard's definition (its module docstring): a non-finite input gives
fault 1, a finite input outside the envelope fault 8, a step whose new state would not be finite
fault 4 -- each with ``u = u_b``, ``u_a = 0`` and the adaptive state untouched -- and the
``reset_after``-th state fault in a row re-initialises the state (fault 20 = 4 + 16), so no
fault latches. The Python and the C controller are driven by the same input sequences and must
agree on the fault code of every tick (double; exactly) and on the command (1e-9 relative, the
export's double rule).
"""

from __future__ import annotations

import dataclasses
import os
import shutil

import numpy as np
import pytest

from adaptflight.codegen import export_c
from adaptflight.controllers import Augmented, InputGuard, augmentation_of
from adaptflight.errors import ParameterError


class _Replay:
    """A baseline that returns a recorded command, tick by tick."""

    def __init__(self, ub, ts):
        self.ub, self.ts, self.n_outputs = ub, ts, ub.shape[1]

    def init(self, n_runs):
        return {}

    def step(self, state, t, r, y):
        return state, self.ub[int(round(t / self.ts))][None, :].copy(), {}


def _design(case_id: str):
    from adaptflight.scenarios.cases import case_controller, get_case

    return augmentation_of(case_controller(get_case(case_id)))


def _python(aug, guard, ub, x):
    """The Python controller with ``guard`` on the recorded inputs: per tick u, u_a, fault."""
    py = Augmented(baseline=_Replay(ub, aug.adaptive_ts), adaptive=aug.adaptive,
                   input_model=aug.input_model, channels=aug.channels, guard=guard,
                   state_of=lambda y: y)  # fmt: skip
    st = py.init(1)
    u, ua, f = [], [], []
    with np.errstate(all="ignore"):
        for k in range(ub.shape[0]):
            st, uk, ex = py.step(st, k * aug.adaptive_ts, None, x[k][None, :])
            u.append(uk[0])
            ua.append(ex["u_a"][0])
            f.append(int(ex["fault"][0, 0]))
    return np.array(u), np.array(ua), np.array(f)


@dataclasses.dataclass
class _Aug:
    """The parts of an Augmented the tests drive, with its period."""

    adaptive: object
    input_model: object
    channels: object
    adaptive_ts: float


def _parts(case_id):
    from adaptflight.codegen.c_module import augmentation_of as unit_of

    aug = _design(case_id)
    return aug, _Aug(aug.adaptive, aug.input_model, aug.channels, unit_of(aug).ts)


def test_guard_validates_its_configuration():
    for bad in (dict(u_b_max=0.0), dict(x_max=[-1.0]), dict(u_b_max=np.nan),
                dict(reset_after=0), dict(origin=3)):  # fmt: skip
        with pytest.raises(ParameterError):
            InputGuard(**bad)
    g = InputGuard(u_b_max=[1.0, 2.0])
    with pytest.raises(ParameterError, match="u_b_max: 2 bounds for 3 components"):
        g.bound("u_b", 3)
    with pytest.raises(ParameterError, match="guard"):
        ad = _design("pitch-load-l1").adaptive
        Augmented(baseline=_Replay(np.zeros((1, 1)), 0.01), adaptive=ad, guard="yes")


def test_python_guard_codes_and_untouched_state():
    # fault 1 (non-finite), 8 (outside the envelope) with u = u_b, u_a = 0 and the state as it
    # was; a normal tick then adapts exactly as if the refused tick had not happened
    aug, parts = _parts("pitch-load-l1")
    g = InputGuard(u_b_max=10.0, x_max=5.0, reset_after=3)
    n = 40
    t = np.arange(n) * parts.adaptive_ts
    ub = 0.2 * np.sin(3 * t)[:, None]
    x = 0.3 * np.cos(5 * t)[:, None]
    clean = _python(parts, g, ub, x)
    ub_g, x_g = ub.copy(), x.copy()
    ub_g[10, 0], x_g[11, 0], ub_g[12, 0], x_g[13, 0] = np.nan, np.inf, 11.0, -6.0
    keep = [k for k in range(n) if k not in (10, 11, 12, 13)]
    glitched = _python(parts, g, ub_g, x_g)
    assert list(glitched[2][10:14]) == [1, 1, 8, 8]
    assert np.all(glitched[1][10:14] == 0.0)
    assert glitched[0][10, 0] == 0.0 and glitched[0][12, 0] == 11.0  # u_b passed (NaN as 0)
    # the refused ticks did not move the state: the run without them is the same run
    short = _python(parts, g, ub[keep], x[keep])
    np.testing.assert_array_equal(glitched[1][keep], short[1])
    assert not np.any(clean[2])


def test_state_fault_does_not_latch():
    # inputs that make the next state non-finite (1.7e308 with no envelope): 4 per tick, then
    # the reset_after-th in a row re-initialises (20), and normal inputs adapt again (0)
    aug, parts = _parts("pitch-load-mrac")
    g = InputGuard(reset_after=4)
    n = 60
    ub = np.full((n, 1), 0.1)
    x = np.full((n, 1), 0.2)
    ub[20:30, 0] = 1.7e308
    _, ua, f = _python(parts, g, ub, x)
    faults = f[20:40]
    assert set(faults[:10]) <= {0, 4, 20} and 20 in faults[:10]
    run = 0
    for code in faults[:10]:  # never more than reset_after - 1 state faults then a reset
        run = run + 1 if code == 4 else 0
        assert run < 4
    assert not np.any(f[32:]) and np.all(np.isfinite(ua))


needs_cc = pytest.mark.skipif(
    shutil.which("gcc") is None and os.environ.get("ADAPTFLIGHT_REQUIRE_CC") != "1",
    reason="no C compiler (CI installs gcc)",
)


def _fuzz_inputs(n_ub, n_x, ts, n, rng, env):
    t = np.arange(n) * ts
    ub = 0.2 * np.sin(3 * t[:, None] + np.arange(n_ub))
    x = 0.3 * np.cos(5 * t[:, None] + np.arange(n_x))
    for k in rng.choice(np.arange(200, n), size=n // 10, replace=False):
        kind = rng.integers(5)
        j = rng.integers(n_ub)
        if kind == 0:
            ub[k, j] = rng.choice([np.nan, np.inf, -np.inf])
        elif kind == 1:
            x[k, rng.integers(n_x)] = np.nan
        elif kind == 2:
            ub[k, j] = 1.5 * env * rng.choice([-1, 1])  # outside the envelope
        elif kind == 3:
            ub[k, j] = rng.choice([1e300, 1.7e308, 1e30]) * rng.choice([-1, 1])
        else:
            x[k, rng.integers(n_x)] = 1e200 * rng.choice([-1, 1])
    return ub, x


@needs_cc
@pytest.mark.parametrize("case_id", ["pitch-load-l1", "pitch-load-mrac", "pitch-load-l1pwc",
                                     "quad-gust-l1", "aircraft-mrac-sines"])  # fmt: skip
@pytest.mark.parametrize("env", [np.inf, 1e3])
def test_c_and_python_agree_on_every_fault(case_id, env, tmp_path):
    # one fuzzed sequence (non-finite, outside the envelope, huge finite inputs that overflow
    # the state) into both: the same fault code on every tick and the same command
    from adaptflight.codegen.native import load_export

    aug, parts = _parts(case_id)
    g = InputGuard(u_b_max=env, x_max=env, reset_after=5)
    res = export_c(dataclasses.replace(aug, guard=g), tmp_path, name="g", templates=False)
    comp = load_export(res)
    a = res.augmentation
    ub, x = _fuzz_inputs(a.n_ub, a.n_x, a.ts, 1500, np.random.default_rng(3), min(env, 1e6))
    u_py, ua_py, f_py = _python(parts, g, ub, x)
    st = comp.init_states(1)
    f_c, u_c = [], []
    for k in range(ub.shape[0]):
        o = comp.step(st, ub[k][None, :], x[k][None, :], a.ts, 1)
        f_c.append(int(o["fault"][0]))
        u_c.append(o["u"][0])
    f_c, u_c = np.array(f_c), np.array(u_c)
    np.testing.assert_array_equal(f_c, f_py)
    expected = {1, 4} if env == np.inf else {1, 8}
    assert expected <= set(f_c)  # the sequence reached the guard's paths
    # the commands: equal while the state is in a normal range (with no envelope, a huge finite
    # input that is accepted drives it to ~1e200, where numpy's and C's summation orders differ
    # by far more than 1e-9 after cancellation: compared up to the first such input)
    with np.errstate(invalid="ignore"):
        huge = (
            np.isfinite(ub).all(1)
            & np.isfinite(x).all(1)
            & ((np.abs(ub).max(1) >= 1e6) | (np.abs(x).max(1) >= 1e6))
        )
    stop = int(np.argmax(huge)) if (huge.any() and env == np.inf) else len(f_c)
    assert stop >= 200
    ok = np.isfinite(u_py[:stop])
    scale = np.max(np.abs(u_py[:stop][ok]))
    assert np.max(np.abs(u_c[:stop][ok] - u_py[:stop][ok])) <= 1e-9 * scale


@needs_cc
@pytest.mark.parametrize("real", ["double", "float"])
def test_no_latch_after_a_glitch_in_a_long_run(real, tmp_path):
    # the case: one finite but huge u_b (3e38 float, 1.7e308 double), then 9,900
    # normal ticks. With the envelope the glitch is refused and the run is the clean run; with
    # none, the state fault recovers within reset_after ticks and never comes back
    from adaptflight.codegen.native import load_export

    aug, parts = _parts("quad-gust-l1")
    huge = 3e38 if real == "float" else 1.7e308
    n = 10_000
    a_ts = parts.adaptive_ts
    t = np.arange(n) * a_ts
    ub = 0.2 * np.sin(3 * t[:, None] + np.arange(4))
    x = 0.3 * np.cos(5 * t[:, None] + np.arange(3))
    glitched = ub.copy()
    glitched[100, 2] = huge
    for env, label in ((10.0, "envelope"), (np.inf, "none")):
        g = InputGuard(u_b_max=env, x_max=env, reset_after=10)
        res = export_c(dataclasses.replace(aug, guard=g), tmp_path / label, name="q",
                       real=real, templates=False)  # fmt: skip
        comp = load_export(res)
        runs = {}
        skip = np.arange(n) != 100
        for key, seq, xs in (("clean", ub, x), ("glitch", glitched, x),
                             ("without", ub[skip], x[skip])):  # fmt: skip
            st = comp.init_states(1)
            m = seq.shape[0]
            f, ua = np.zeros(m, int), np.zeros((m, 3))
            for k in range(m):
                o = comp.step(st, seq[k][None, :], xs[k][None, :], a_ts, 1)
                f[k], ua[k] = o["fault"][0], o["u_a"][0]
            runs[key] = (f, ua)
        f, ua = runs["glitch"]
        assert not np.any(runs["clean"][0])
        if label == "envelope":
            assert list(np.flatnonzero(f)) == [100] and f[100] == 8
            # the refused tick left the state as it was: the run is the run without that tick
            np.testing.assert_array_equal(ua[skip], runs["without"][1])
        else:
            bad = np.flatnonzero(f)
            assert bad.size <= 10 and bad.max() < 100 + 10 + 3, bad  # recovered, no latch
            peak = np.max(np.abs(runs["clean"][1]))
            assert np.all(np.isfinite(ua)) and np.max(np.abs(ua[200:])) <= 2 * peak
