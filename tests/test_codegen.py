"""Flight code (issue 11): the exported C is the Python controller.

Every covered design is exported, compiled with the strict flags (``-std=c99 -Wall -Wextra
-Werror -pedantic -Wconversion -Wdouble-promotion``, double and float), loaded through ctypes and
flown *as the augmentation inside the engine's closed loop* in place of the Python object. The
reference of every comparison is the Python run of the same case; the bounds are the issue's:
double trajectories within 1e-9 (normwise relative, max over the run), float metrics within
1 % of the double run.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import subprocess

import numpy as np
import pytest

from adaptflight.codegen import ExportError, export_c
from adaptflight.codegen.native import WARNING_FLAGS, compiled_controller, find_cc, load_export

# CI installs gcc and sets ADAPTFLIGHT_REQUIRE_CC: there a missing compiler fails, never skips
pytestmark = pytest.mark.skipif(
    find_cc() is None and os.environ.get("ADAPTFLIGHT_REQUIRE_CC") != "1",
    reason="no C compiler (CI installs gcc)",
)

PITCH = [(s, sc) for s in ("mrac", "l1", "l1pwc") for sc in ("S3", "S4")]


def _rel(a, b) -> float:
    """max |a - b| / max |b| over the whole run (normwise relative deviation)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _python_estimates(res, kinds: str, n_axes: int) -> np.ndarray:
    keys = {"mrac": ("theta", "lambda"), "l1": ("omega", "lambda", "theta", "sigma"),
            "l1pwc": ("zeta",)}[kinds]  # fmt: skip
    if n_axes == 1:
        return np.concatenate([res[k] for k in keys], axis=2)
    per = [res[k].reshape(*res[k].shape[:2], n_axes, -1) for k in keys]
    return np.concatenate(per, axis=3).reshape(*res[keys[0]].shape[:2], -1)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """Export (once) the designs of the closed-loop tests."""
    from adaptflight.scenarios.cases import case_controller, get_case
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    root = tmp_path_factory.mktemp("export")
    out = {}
    for s in ("mrac", "l1", "l1pwc"):
        out[s] = export_c(pitch_controller(PitchDesign(scheme=s)), root / s, name=f"pitch_{s}")
    for cid in ("aircraft-mrac-sines", "aircraft-l1-k300", "quad-thrustloss-l1"):
        name = cid.replace("-", "_")
        out[cid] = export_c(case_controller(get_case(cid)), root / name, name=name)
    return out


# -- compilation -----------------------------------------------------------------------------


@pytest.mark.parametrize("key", ["mrac", "l1", "l1pwc", "aircraft-l1-k300", "quad-thrustloss-l1"])
@pytest.mark.parametrize("real", ["double", "float"])
def test_strict_flags_and_replay(exported, key, real, tmp_path):
    # compiles cleanly with the strict flags (warnings are errors, the float build must not
    # promote) and the generated check program replays the Python test vectors
    res = exported[key]
    if real == "float":  # the precision is the export's (fixed by its header)
        res = export_c(res.augmentation.source, tmp_path / "f", name=res.name, real="float")
    d = res.files[0].parent
    exe = tmp_path / "check"
    cmd = [find_cc(), *WARNING_FLAGS, "-O2", str(d / f"check_{res.name}.c"),
           str(d / f"{res.name}.c"), "-lm", "-o", str(exe)]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout
    assert ": ok" in run.stdout


def test_sanitizer_build(exported, tmp_path):
    # one build with AddressSanitizer and UBSan: no out-of-bounds access, no undefined behaviour
    res = exported["quad-thrustloss-l1"]
    d = res.files[0].parent
    exe = tmp_path / "check_san"
    cmd = [find_cc(), *WARNING_FLAGS, "-g", "-fsanitize=address,undefined",
           "-fno-sanitize-recover=all", str(d / f"check_{res.name}.c"), str(d / f"{res.name}.c"),
           "-lm", "-o", str(exe)]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_check_program_fails_on_a_mismatch(exported, tmp_path):
    # the replay check can fail: change one parameter of the module and it must exit non-zero
    res = exported["l1pwc"]
    d = tmp_path / "m"
    shutil.copytree(res.files[0].parent, d)
    src = (d / f"{res.name}.c").read_text()
    i = src.index("/* a */")  # the filter pole exp(-K ts) of the PWC block
    j = src.index("R_(", i) + 3
    (d / f"{res.name}.c").write_text(src[:j] + "0.5*" + src[j:])
    exe = tmp_path / "c"
    subprocess.run([find_cc(), "-std=c99", str(d / f"check_{res.name}.c"),
                    str(d / f"{res.name}.c"), "-lm", "-o", str(exe)], check=True)  # fmt: skip
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 1 and "MISMATCH" in run.stdout


# -- the C code is the Python controller, in closed loop ----------------------------------------


@pytest.mark.parametrize(("scheme", "sc"), PITCH)
def test_pitch_closed_loop_equivalence(exported, scheme, sc):
    from adaptflight.scenarios import get_scenario, run_pitch
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    py = run_pitch(get_scenario(sc), pitch_controller(PitchDesign(scheme=scheme)))
    c = run_pitch(get_scenario(sc), compiled_controller(exported[scheme]))
    for k in ("x", "y", "u", "u_a", "e"):
        assert _rel(c.result[k], py.result[k]) <= 1e-9, k
    est = _python_estimates(py.result, scheme, 1)
    assert _rel(c.result["estimates"], est) <= 1e-9
    cf = run_pitch(get_scenario(sc), compiled_controller(exported[scheme], "float"))
    for k, v in py.metrics.items():  # float build: every metric within 1 % of the double run
        assert cf.metrics[k] == pytest.approx(v, rel=0.01), k


def test_dc8_mrac_sines_closed_loop_equivalence(exported):
    from adaptflight.scenarios.cases import get_case
    from adaptflight.scenarios.dc8 import run_dc8

    sc = get_case("aircraft-mrac-sines").scenario
    py = run_dc8(sc)
    c = run_dc8(sc, controller=compiled_controller(exported["aircraft-mrac-sines"]))
    for k in ("x", "u", "u_a", "e"):
        assert _rel(c.result[k], py.result[k]) <= 1e-9, k
    assert _rel(c.result["estimates"], _python_estimates(py.result, "mrac", 1)) <= 1e-9
    cf = run_dc8(sc, controller=compiled_controller(exported["aircraft-mrac-sines"], "float"))
    assert cf.window_max(0, sc.t_end) == pytest.approx(py.window_max(0, sc.t_end), rel=0.01)


def test_dc8_l1_k300_equivalence(exported):
    """The DC-8 L1 at 5 kHz (Gamma_omega = 1e4) is sensitive to round-off itself: a 4e-19
    difference of the predictor update at tick 4 (numpy's matmul rounds differently) grows to
    about 1e-5, inside the adaptive part itself (its estimates, u_a and x_hat feed back within
    it). So the 1e-9 bound over the whole run cannot hold for any two implementations; what is
    tested instead: (1) fed the Python run's inputs, the C step equals the Python one to 1e-9
    over the first 200 ticks (before round-off has grown); (2) in closed loop the C deviates
    from Python no more than Python deviates from itself when K changes by one part in 1e15;
    (3) the metric agrees to 1 %."""
    from adaptflight.scenarios.cases import get_case
    from adaptflight.scenarios.dc8 import run_dc8

    res = exported["aircraft-l1-k300"]
    sc = dataclasses.replace(get_case("aircraft-l1-k300").scenario, t_end=10.0)
    py = run_dc8(sc, log_every=1)
    # (1) teacher-forced: every tick from the Python state's inputs
    comp = load_export(res)
    st = comp.init_states(1)
    u_b, x = py.result["u_b"][0], py.result["x"][0]
    ua = np.zeros_like(py.result["u_a"][0])
    for k in range(200):
        ua[k] = comp.step(st, u_b[k][None], x[k][None], res.augmentation.ts, 1)["u_a"][0]
    assert _rel(ua[:200], py.result["u_a"][0, :200]) <= 1e-9
    # (2) closed loop against Python's own sensitivity
    c = run_dc8(sc, log_every=1, controller=compiled_controller(res))
    assert c.result.status[0] == "ok"
    twin = run_dc8(dataclasses.replace(sc, K=300.0 * (1 + 1e-15)), log_every=1)
    own = _rel(twin.result["x"], py.result["x"])
    ours = _rel(c.result["x"], py.result["x"])
    assert ours <= 10 * own, (ours, own)
    # (3) spec [R] 0.427 deg on [0, 10) (ours 0.409): C within 1 % of Python
    assert c.window_max(0, 10) == pytest.approx(py.window_max(0, 10), rel=0.01)


def test_full_vehicle_three_axis_l1_closed_loop_equivalence(exported):
    from adaptflight.scenarios.full_vehicle import FullVehicleScenario, run_full_vehicle

    sc = FullVehicleScenario()
    py = run_full_vehicle(sc)
    c = run_full_vehicle(sc, controller=compiled_controller(exported["quad-thrustloss-l1"]))
    for k in ("x", "u", "u_a", "e"):
        assert _rel(c.result[k], py.result[k]) <= 1e-9, k
    assert _rel(c.result["estimates"], _python_estimates(py.result, "l1", 3)) <= 1e-9
    cf = run_full_vehicle(sc, controller=compiled_controller(exported["quad-thrustloss-l1"],
                                                             "float"))  # fmt: skip
    for k in ("altitude_drop_m", "position_error_max_m", "horizontal_drift_m"):
        assert cf.metrics[k] == pytest.approx(py.metrics[k], rel=0.01), k


def test_engage_is_bumpless_and_equal_to_python(tmp_path):
    # engaged on [3, 12) s only: while off u = u_b exactly and the laws keep running; the C
    # module with the engage flag is the Python Augmented(engage=...) to 1e-9
    from adaptflight.scenarios import get_scenario, run_pitch
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    ctrl = dataclasses.replace(pitch_controller(PitchDesign(scheme="l1")), engage=(3.0, 12.0))
    res = export_c(ctrl, tmp_path, name="pitch_l1_engage")
    py = run_pitch(get_scenario("S4"), ctrl)
    c = run_pitch(get_scenario("S4"), compiled_controller(res))
    for k in ("x", "u", "u_a"):
        assert _rel(c.result[k], py.result[k]) <= 1e-9, k
    t = c.result.t
    off = (t < 3.0) | (t >= 12.0)
    assert np.array_equal(c.result["u"][0, off], c.result["u_b"][0, off])
    assert np.abs(c.result["u_a"][0, off]).max() > 0  # the augmentation kept running


def test_instances_are_independent(exported):
    # no global mutable state: two instances stepped in turn give what each gives alone
    comp = load_export(exported["l1"])
    rng = np.random.default_rng(3)
    ub, x = rng.normal(size=(200, 2, 1)) * 0.1, rng.normal(size=(200, 2, 1)) * 0.3
    both = comp.init_states(2)
    alone = [comp.init_states(1), comp.init_states(1)]
    for k in range(200):
        o2 = comp.step(both, ub[k], x[k], 0.01, 1)
        for i in range(2):
            o1 = comp.step(alone[i], ub[k, i : i + 1], x[k, i : i + 1], 0.01, 1)
            assert np.array_equal(o1["u_a"][0], o2["u_a"][i])


# -- robustness of the C step ------------------------------------------------------------------


@pytest.mark.parametrize("key", ["mrac", "l1", "quad-thrustloss-l1"])
def test_fuzz_never_nonfinite_nor_outside_the_sets(exported, key):
    """Random and adversarial inputs (huge, NaN, inf, a wrong dt): u_a stays finite, every
    estimate stays in its projection set, and a faulted step leaves the state untouched."""
    res = exported[key]
    aug = res.augmentation
    comp = load_export(res)
    lo, hi = _bounds(aug)
    rng = np.random.default_rng(11)
    st = comp.init_states(1)
    specials = [np.nan, np.inf, -np.inf, 1e300, -1e300, 1e30, 0.0]
    faults = set()
    for k in range(3000):
        scale = 10.0 ** rng.uniform(-3, 8)
        ub = rng.normal(size=(1, aug.n_ub)) * scale
        x = rng.normal(size=(1, aug.n_x)) * scale
        if k % 7 == 0:
            ub.flat[rng.integers(ub.size)] = specials[rng.integers(len(specials))]
        if k % 11 == 0:
            x.flat[rng.integers(x.size)] = specials[rng.integers(len(specials))]
        dt = aug.ts if k % 13 else aug.ts * rng.choice([0.5, 2.0, np.nan])
        before = st.copy()
        o = comp.step(st, ub, x, dt, int(k % 5 != 0))
        faults.add(int(o["fault"][0]))
        assert np.all(np.isfinite(o["u_a"])) and np.all(np.isfinite(o["u"][np.isfinite(ub)]))
        if o["fault"][0]:  # refused: state untouched, u_a = 0 (the other outputs are zero)
            assert np.array_equal(st, before) and not np.any(o["u_a"])
            continue
        est = o["estimates"][0]
        ok = np.isnan(lo) | ((est >= lo) & (est <= hi))
        assert ok.all(), (k, est, lo, hi)
    assert {0, 1, 2} <= faults  # the inputs reached every guarded path


def _bounds(aug):
    """Projection bounds of every estimate (NaN where there is none)."""
    lo, hi = [], []
    for b in aug.blocks:
        p = {f.name: f.values for f in b.params}
        if b.kind == "AugmentedL1":
            lo += list(p[f"{b.prefix}pl_lo"])
            hi += list(p[f"{b.prefix}pl_hi"])
        elif b.kind == "AugmentedMRAC":
            lo += list(p[f"{b.prefix}tl_lo"]) + list(p[f"{b.prefix}ll_lo"])
            hi += list(p[f"{b.prefix}tl_hi"]) + list(p[f"{b.prefix}ll_hi"])
        else:
            lo += [math.nan] * b.n_est
            hi += [math.nan] * b.n_est
    return np.array(lo), np.array(hi)


# -- what is not covered says so -----------------------------------------------------------------


def _uncovered():
    from adaptflight.controllers import (
        Assurance,
        Augmented,
        AugmentedMRAC,
        DirectMRAC,
        IndirectMRAC,
        L1PiecewiseConstant,
        LinearBaseline,
    )
    from adaptflight.laws import AdaptiveLaw, CovarianceGain, KModification
    from adaptflight.scenarios.cases import case_controller, get_case
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    A, B = [[0.0, 1.0], [-4.0, -2.8]], [[0.0], [1.0]]
    law = AdaptiveLaw(gamma=1.0)
    return [
        (
            lambda: DirectMRAC(
                A_n=A, B=B, K_r=[[4.0]], theta_law=law, ts=0.01, hedge=lambda u: np.clip(u, -1, 1)
            ),
            "hedging",
        ),  # fmt: skip
        (
            lambda: IndirectMRAC(A_n=A, B=B, K_r=[[4.0]], theta_law=law, ts=0.01),
            "IndirectMRAC: not covered",
        ),  # fmt: skip
        (lambda: L1PiecewiseConstant(A_n=A, B_m=B, C=[[1.0, 1.0]], K=20.0), "unmatched"),
        (
            lambda: AugmentedMRAC(
                A=A, B=B, theta_law=law, lambda_law=law, ts=0.01, psi=lambda x: x**2
            ),
            "not affine",
        ),  # fmt: skip
        (
            lambda: AugmentedMRAC(
                A=A,
                B=B,
                lambda_law=law,
                ts=0.01,
                theta_law=AdaptiveLaw(
                    gamma=1.0, gain=CovarianceGain(alpha_10=1.0, k_alpha=10.0, alpha_2=0.1)
                ),
            ),
            "CovarianceGain",
        ),  # fmt: skip
        (
            lambda: AugmentedMRAC(
                A=A,
                B=B,
                lambda_law=law,
                ts=0.01,
                theta_law=AdaptiveLaw(
                    gamma=1.0, modifications=(KModification(sigma=0.1, k=1.0, window_samples=2),)
                ),
            ),
            "KModification",
        ),  # fmt: skip
        (
            lambda: pitch_controller(PitchDesign(scheme="l1", gammas=(np.ones(3),) * 5)),
            "run_gamma",
        ),  # fmt: skip
        (
            lambda: case_controller(
                dataclasses.replace(
                    get_case("aircraft-l1-k300"),
                    scenario=dataclasses.replace(
                        get_case("aircraft-l1-k300").scenario, sign="printed"
                    ),
                )
            ),
            "printed",
        ),  # fmt: skip
        (
            lambda: Augmented(
                baseline=LinearBaseline(
                    R=([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), C=[[1.0, 0.0]], ts=0.01
                ),
                adaptive=AugmentedMRAC(A=A, B=B, lambda_law=law, theta_law=law, ts=0.01),
                assurance=Assurance(ts=0.02, error_max=1.0),
            ),
            "Assurance.ts: 0.02 must be the augmentation's period",
        ),  # fmt: skip
    ]


@pytest.mark.parametrize("i", range(9))
def test_uncovered_components_are_named(tmp_path, i):
    build, needle = _uncovered()[i]
    with pytest.raises(ExportError, match=needle):
        export_c(build(), tmp_path)
    assert not list(tmp_path.iterdir())  # nothing written


def test_cli_export_then_cc(tmp_path):
    # the "done when": export pitch-loss-l1pwc, then cc -c DIR/*.c works
    from typer.testing import CliRunner

    from adaptflight.cli import app

    res = CliRunner().invoke(app, ["export", "pitch-loss-l1pwc", "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    srcs = sorted((tmp_path / "o").glob("*.c"))
    assert {p.name for p in srcs} == {"pitch_loss_l1pwc.c", "check_pitch_loss_l1pwc.c"}
    subprocess.run([find_cc(), "-c", *map(str, srcs)], check=True, cwd=tmp_path)
    for args, needle in [
        (["export", "pitch-loss-baseline", "--out", str(tmp_path / "b")], "baseline alone"),
        (["export", "rig-steady-l1", "--out", str(tmp_path / "r")], "UNSTABLE"),
        (["export", "pitch-loss-l1", "--out", str(tmp_path / "f"), "--real", "half"], "--real"),
        (["export", "pitch-loss-l1", "--out", str(tmp_path / "n"), "--name", "9x"], "name"),
        (
            [
                "export",
                "aircraft-l1-k300",
                "--out",
                str(tmp_path / "p"),
                "--set",
                "scenario.sign=printed",
            ],
            "printed",
        ),  # fmt: skip
    ]:
        bad = CliRunner().invoke(app, args)
        assert bad.exit_code == 2 and needle in bad.output, bad.output
    ok = CliRunner().invoke(
        app, ["export", "rig-steady-l1", "--out", str(tmp_path / "r2"), "--allow-unstable-law"]
    )
    assert ok.exit_code == 0 and "UNSTABLE" in ok.output


def test_memory_of_the_pitch_pwc_module(exported):
    # parameters + state of the pitch L1 PWC export: well under 1 KiB (issue 11)
    comp = load_export(exported["l1pwc"])
    params = sum(f.size for f in exported["l1pwc"].augmentation.params()) * 8
    assert comp.state_size + params < 1024


# -- every law option, the actuator extension and the standalone controllers -----------------------


def _more_designs():
    import control

    from adaptflight.controllers import (
        AugmentedMRAC,
        AugmentedMRACActuator,
        DirectMRAC,
        L1PiecewiseConstant,
    )
    from adaptflight.laws import (
        AdaptiveLaw,
        BallProjection,
        DeadZone,
        EModification,
        IntervalProjection,
        SigmaModification,
    )

    A, B = [[0.0, 1.0], [-4.0, -2.8]], [[0.0], [1.0]]
    return {
        # ball projection + sigma-modification; a K_r law
        "dmrac": lambda: DirectMRAC(
            A_n=A, B=B, K_r=[[4.0]], ts=0.01, kr_law=AdaptiveLaw(gamma=5.0),
            theta_law=AdaptiveLaw(gamma=5.0, projection=BallProjection(radius=3.0, eps=0.1),
                                  modifications=(SigmaModification(sigma=0.1),))),
        # matrix gain, ramp dead zone, e-modification; interval projection, hard dead zone
        "amrac_opts": lambda: AugmentedMRAC(
            A=A, B=B, L=[[-5.0, 0.0], [0.0, -5.0]], ts=0.01,
            theta_law=AdaptiveLaw(gamma=[[2.0, 0.5], [0.5, 1.0]],
                                  dead_zone=DeadZone(e0=0.01, delta=0.5),
                                  modifications=(EModification(sigma=0.2),)),
            lambda_law=AdaptiveLaw(gamma=1.0, projection=IntervalProjection(low=-0.5, high=0.5),
                                   dead_zone=DeadZone(e0=0.005))),
        # Sec. 9.4: observer on F(s) u_b, xi_hat
        "amrac_act": lambda: AugmentedMRACActuator(
            A=A, B=B, F=control.tf([1.0], [0.05, 1.0]), ts=0.01,
            theta_law=AdaptiveLaw(gamma=2.0, projection=BallProjection(radius=2.0)),
            xi_law=AdaptiveLaw(gamma=1.0, projection=IntervalProjection(low=-1.0, high=1.0))),
        # fully actuated piecewise-constant L1 (Sec. 7.3), both laws
        "pwc_modified": lambda: L1PiecewiseConstant(
            A_n=A, B_m=[[0.0, 1.0], [1.0, 0.0]], C=np.eye(2), K=20.0, ts=0.01),
        "pwc_basic": lambda: L1PiecewiseConstant(
            A_n=A, B_m=[[0.0, 1.0], [1.0, 0.0]], C=np.eye(2), K=20.0, ts=0.01, law="basic"),
    }  # fmt: skip


@pytest.mark.parametrize("key", list(_more_designs()))
@pytest.mark.parametrize("real", ["DOUBLE", "FLOAT"])
def test_every_option_replays(tmp_path, key, real):
    res = export_c(_more_designs()[key](), tmp_path, name=key)
    exe = tmp_path / "chk"
    subprocess.run([find_cc(), *WARNING_FLAGS, f"-DADAPTFLIGHT_{real}",
                    str(tmp_path / f"check_{key}.c"), str(tmp_path / f"{key}.c"), "-lm", "-o",
                    str(exe)], check=True, capture_output=True)  # fmt: skip
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0 and ": ok" in run.stdout, run.stdout
    assert res.augmentation.blocks[0].kind in {
        "DirectMRAC", "AugmentedMRAC", "AugmentedMRACActuator", "L1PiecewiseConstant"
    }  # fmt: skip


@pytest.mark.parametrize("key", ["dmrac", "pwc_modified"])
def test_standalone_closed_loop_equivalence(tmp_path, key):
    # the standalone controllers in place of the Python object on an uncertain plant
    from adaptflight.plants import LTIPlant
    from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

    ctrl = _more_designs()[key]()
    res = export_c(ctrl, tmp_path, name=key)
    if key == "dmrac":  # Lambda 0.7 and theta = [-1, 0.5] (matched), unit step
        plant = LTIPlant(A=[[0.0, 1.0], [-4.0, -2.8]], B=[[0.0], [1.0]], C=np.eye(2),
                         Lambda=0.7, theta=[-1.0, 0.5])  # fmt: skip

        def ref(t):
            return np.ones_like(t)
    else:  # a 30 % input-gain loss, two references
        plant = LTIPlant(A=[[0.0, 1.0], [-4.0, -2.8]], B=[[0.0, 1.0], [1.0, 0.0]], C=np.eye(2),
                         Lambda=0.7)  # fmt: skip

        def ref(t):
            return np.stack([np.ones_like(t), 0.5 * np.sin(t)], axis=1)

    cfg = SimConfig(t_end=10.0)
    cmd = CommandPath(delay_samples=0)
    py = simulate(Loop(plant=plant, controller=ctrl, reference=ref, command=cmd), cfg)
    c = simulate(Loop(plant=plant, controller=compiled_controller(res), reference=ref,
                      command=cmd), cfg)  # fmt: skip
    assert py.status[0] == "ok" and c.status[0] == "ok"
    for k in ("x", "u"):
        assert _rel(c[k], py[k]) <= 1e-9, k


def test_mrac_actuator_closed_loop_equivalence(tmp_path):
    # Sec. 9.4 example (test_augment: tau = 0.05 unmeasured actuator, theta 0.5, xi 0.3; PI
    # baseline, 1 kHz): the exported AugmentedMRACActuator in the loop equals the Python one
    import control

    from adaptflight.controllers import Augmented, AugmentedMRACActuator, LinearBaseline
    from adaptflight.laws import AdaptiveLaw, IntervalProjection
    from adaptflight.plants import LTIPlant
    from adaptflight.signals import DisturbanceStep, SumOfSines
    from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

    tau, rate = 0.05, 1000
    plant = LTIPlant(A=np.array([[-0.5, 1.0], [0.0, -1 / tau]]), B=np.array([[0.0], [1 / tau]]),
                     C=np.array([[1.0, 0.0]]), E=np.array([[1.0], [0.0]]))  # fmt: skip
    aug = AugmentedMRACActuator(
        A=[[-1.0]], B=[[1.0]], F=control.tf([1.0], [tau, 1.0]), ts=1 / rate,
        theta_law=AdaptiveLaw(gamma=2.0, projection=IntervalProjection(low=-2.0, high=2.0)),
        xi_law=AdaptiveLaw(gamma=2.0, projection=IntervalProjection(low=-1.0, high=1.0)),
    )  # fmt: skip
    base = LinearBaseline(R=control.tf([2.0, 2.0], [1.0, 0.0]), C=[[1.0]], ts=1 / rate)
    ctrl = Augmented(baseline=base, adaptive=aug)
    res = export_c(ctrl, tmp_path, name="mrac_act")

    def fly(c):
        loop = Loop(plant=plant, controller=c, reference=SumOfSines(),
                    command=CommandPath(delay_samples=0),
                    events=(DisturbanceStep(time=0.0, value=0.3),))  # fmt: skip
        return simulate(loop, SimConfig(t_end=20.0, controller_rate=rate, plant_rate=rate))

    py, c = fly(ctrl), fly(compiled_controller(res))
    for k in ("x", "u", "u_a", "e"):
        assert _rel(c[k], py[k]) <= 1e-9, k
    est = np.concatenate([py["theta"], py["xi"]], axis=2)
    assert _rel(c["estimates"], est) <= 1e-9
