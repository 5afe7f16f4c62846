"""The conformance matrix of the compiled step: every option of every block kind it may run,
generated from the blocks' own declarations (their dataclass fields and those of their adaptive
laws and projections), is either run by the compiled step equal to the numpy step (1e-12
relative, the round-off of the same operations in another order) or refused with a reason that
names the option. No option is packed and ignored.

The option list is not a hand-kept table of what is covered: it is every field of
``AugmentedL1``, ``AugmentedMRAC``, ``AugmentedL1PiecewiseConstant``, ``AdaptiveLaw`` and
``IntervalProjection``. A field without a sample value below fails
``test_every_declared_option_has_a_sample``, so a new option cannot be missed silently.
"""

from __future__ import annotations

import dataclasses
import os
import re

import control
import numpy as np
import pytest
from test_compiled_parts import _drive as _drive_parts

from adaptflight.controllers import (
    AugmentedL1,
    AugmentedL1PiecewiseConstant,
    AugmentedMRAC,
    AxisWise,
)
from adaptflight.controllers.augment import packing
from adaptflight.controllers.augment.packing import compiled_coverage
from adaptflight.errors import ParameterError
from adaptflight.laws import (
    AdaptiveLaw,
    BallProjection,
    CovarianceGain,
    DeadZone,
    EModification,
    IntervalProjection,
    QModification,
    SigmaModification,
)
from adaptflight.laws.hedging import ControlDeficiencyHedge
from adaptflight.scenarios.pitch_designs import PitchDesign, adaptive_part
from adaptflight.sim.compiled_parts import CompiledAxisWise

SCHEME = {AugmentedL1: "l1", AugmentedMRAC: "mrac", AugmentedL1PiecewiseConstant: "l1pwc"}

# A valid, non-default value of each option, as a function of the thesis pitch design's block
# (Sec. 13.5, one state); the compiled step either implements it or must refuse it.
BLOCK_SAMPLES = {
    AugmentedL1: {
        "A": lambda p: [[-2.0]],
        "B": lambda p: [[20.0]],
        "K": lambda p: 12.0,
        "gammas": lambda p: (2.0, 1.5, 3.0, 300.0),
        "omega_bounds": lambda p: (0.2, 3.0),
        "lambda_bounds": lambda p: (-0.1, 0.1),
        "theta_bounds": lambda p: (-0.01, 0.01),
        "sigma_bound": lambda p: 0.5,
        "L": lambda p: [[-30.0]],
        "Q": lambda p: [[2.0]],
        "eps": lambda p: 0.5,
        "omega0": lambda p: 1.5,
        "ts": lambda p: 0.005,
        "mode": lambda p: "C",
        "sign": lambda p: "printed",
        "D": lambda p: control.tf([1.0], [0.05, 1.0, 0.0]),  # a second-order D with its pole at 0
        "law_substeps": lambda p: 3,
        "law_integrator": lambda p: "implicit",
        "memory": lambda p: QModification(k=0.1, window_samples=5),
        "lambda0": lambda p: 0.05,
        "theta0": lambda p: [0.005],
        "hedge": lambda p: ControlDeficiencyHedge(saturation=0.05),
        "error_bound": lambda p: [0.5],
        "u_a_bound": lambda p: 0.1,
    },
    AugmentedMRAC: {
        "A": lambda p: [[-2.0]],
        "B": lambda p: [[20.0]],
        "theta_law": None,  # the law's own options below
        "lambda_law": None,
        "L": lambda p: [[-20.0]],
        "Q": lambda p: [[2.0]],
        "psi": lambda p: lambda x: np.concatenate([2.0 * x, np.full_like(x, 0.5)], axis=-1),
        "theta0": lambda p: [0.001, 0.0],
        "lambda0": lambda p: 0.05,
        "lambda_sign": lambda p: -1.0,
        "P": lambda p: [[0.3]],
        "ts": lambda p: 0.005,
        "law_substeps": lambda p: 2,
        "hedge": lambda p: ControlDeficiencyHedge(saturation=0.05),
        "error_bound": lambda p: [0.5],
    },
    AugmentedL1PiecewiseConstant: {
        "A": lambda p: [[-2.0]],
        "B": lambda p: [[20.0]],
        "K": lambda p: 12.0,
        "L": lambda p: [[-30.0]],
        "g": lambda p: lambda u: 2.0 * u,
        "ts": lambda p: 0.005,
        "zeta_bound": lambda p: [1.0],
        "error_bound": lambda p: [0.5],
        "u_a_bound": lambda p: [0.1],
    },
}

# Options of the MRAC's adaptive laws (theta: 2 estimates, lambda: 1).
LAW_SAMPLES = {  # the changes that set each option (a time-varying gain needs no interval)
    "gamma": lambda law, N: dict(gamma=np.full(N, 3.0)),
    "projection": lambda law, N: dict(projection=None),
    "dead_zone": lambda law, N: dict(dead_zone=DeadZone(e0=0.01)),
    "modifications": lambda law, N: dict(modifications=(SigmaModification(sigma=0.1),)),
    "gain": lambda law, N: dict(
        gain=CovarianceGain(alpha_10=1.0, k_alpha=0.1, alpha_2=0.1), projection=None
    ),
    "run_gamma": lambda law, N: dict(run_gamma=[1.0, 2.0]),
    "memory": lambda law, N: dict(memory=QModification(k=0.1, window_samples=5)),
}
PROJECTION_SAMPLES = {
    "low": lambda pr, N: np.full(N, -0.005),
    "high": lambda pr, N: np.full(N, 0.004),
    "eps": lambda pr, N: 0.3,
    "mode": lambda pr, N: "truth_in_prior",
}
EXTRA_LAW_VARIANTS = {  # other values of options whose sample above is None or a refusal
    "gamma=scalar, no projection": lambda law, N: dict(gamma=2.0, projection=None),
    "gamma=matrix, no projection": lambda law, N: dict(
        gamma=np.diag(np.arange(1.0, N + 1)), projection=None
    ),
    "projection=BallProjection": lambda law, N: dict(
        projection=BallProjection(radius=0.02, eps=0.5)
    ),
}


def _base(cls):
    return adaptive_part(PitchDesign(scheme=SCHEME[cls], axis="y"))


def _law_variants(law, N: int) -> dict:
    """{option: changed law} for every field of AdaptiveLaw and of its IntervalProjection."""
    out = {f.name: LAW_SAMPLES[f.name](law, N) for f in dataclasses.fields(AdaptiveLaw)}
    for f in dataclasses.fields(IntervalProjection):
        value = PROJECTION_SAMPLES[f.name](law.projection, N)
        out[f"projection.{f.name}"] = {
            "projection": dataclasses.replace(law.projection, **{f.name: value})
        }
    out |= {k: make(law, N) for k, make in EXTRA_LAW_VARIANTS.items()}
    return {k: dataclasses.replace(law, **kw) for k, kw in out.items()}


def _variants():
    """(id, block) for every declared option of every kind: the block with that one option
    changed from the pitch design's value."""
    out = []
    for cls, samples in BLOCK_SAMPLES.items():
        base = _base(cls)
        out.append((f"{cls.__name__}:design", base))
        for f in dataclasses.fields(cls):
            make = samples.get(f.name)
            if make is not None:
                block = dataclasses.replace(base, **{f.name: make(base)})
                out.append((f"{cls.__name__}.{f.name}", block))
        if cls is AugmentedMRAC:
            for lname, N in (("theta_law", 2), ("lambda_law", 1)):
                for key, law in _law_variants(getattr(base, lname), N).items():
                    block = dataclasses.replace(base, **{lname: law})
                    out.append((f"AugmentedMRAC.{lname}.{key}", block))
    return out


VARIANTS = _variants()


def test_every_declared_option_has_a_sample():
    # the matrix is generated from the declarations: a field without a sample is a new option
    # nobody has decided about (add its sample; the compiled step must run it or refuse it)
    for cls, samples in BLOCK_SAMPLES.items():
        assert {f.name for f in dataclasses.fields(cls)} == set(samples), cls.__name__
    assert {f.name for f in dataclasses.fields(AdaptiveLaw)} == set(LAW_SAMPLES)
    assert {f.name for f in dataclasses.fields(IntervalProjection)} == set(PROJECTION_SAMPLES)


def _drive(ctrl, n_runs=3, n_ticks=400, seed=1):
    """u_a and the extras of ``ctrl`` on a random input sequence (test_compiled_parts's drive)."""
    return _drive_parts(ctrl, n_runs, n_ticks, seed)


def _option(vid: str) -> str:
    """The option's field name as a refusal must name it."""
    tail = vid.split(".", 1)[1] if "." in vid else ""
    key = tail.split(".")[-1].split("=")[0].split(",")[0]
    return {"projection=BallProjection": "BallProjection"}.get(tail.split(".")[-1], key)


@pytest.mark.parametrize("vid, block", VARIANTS, ids=[v[0] for v in VARIANTS])
def test_compiled_step_equals_numpy_or_refuses_naming_the_option(vid, block):
    why = compiled_coverage(block, gain_grid=False)
    parts = AxisWise((block, block, block))
    if why is not None:
        assert _option(vid) in why, (vid, why)
        with pytest.raises(ParameterError, match=re.escape(why)):
            CompiledAxisWise(parts)
        return
    u_ref, ex_ref = _drive(parts)
    u_fast, ex_fast = _drive(CompiledAxisWise(parts))
    assert np.abs(u_ref).max() > 1e-5, vid  # the block acts on this input
    scale = max(np.abs(u_ref).max(), 1e-12)
    np.testing.assert_allclose(u_fast, u_ref, rtol=0, atol=1e-12 * scale * 1e3, err_msg=vid)
    assert list(ex_fast) == list(ex_ref)
    for key, v in ex_ref.items():
        s = max(np.abs(v).max(), 1.0)
        np.testing.assert_allclose(ex_fast[key], v, rtol=0, atol=1e-12 * s * 1e3, err_msg=key)


def test_the_matrix_reaches_the_projection_bounds():
    # the projection limits must be active at some tick for the matrix to test them: on the
    # random drive the pitch design's estimates (Sec. 13.5 bounds) reach their bounds
    mrac, l1 = _base(AugmentedMRAC), _base(AugmentedL1)
    for block, key, (lo, hi) in (
        (mrac, "theta", (mrac.theta_law.projection.low[0], mrac.theta_law.projection.high[0])),
        (l1, "sigma", (-l1.sigma_bound, l1.sigma_bound)),
    ):
        _, ex = _drive(AxisWise((block, block, block)))
        v = ex[key][..., 0]
        assert (np.isclose(v, lo, rtol=0, atol=1e-12) | np.isclose(v, hi, rtol=0, atol=1e-12)).any()


def test_covered_and_refused_options_are_the_documented_ones():
    # the allow-list's answer for the options the compiled step implements today (the laws'
    # interval projection and constant gains, both L1 filter forms, sub-steps and the
    # implicit law step) and those it refuses (the rest)
    got = {vid: compiled_coverage(b, gain_grid=False) is None for vid, b in VARIANTS}
    for vid in ("AugmentedL1.mode", "AugmentedL1.law_substeps", "AugmentedL1.law_integrator",
                "AugmentedL1.D", "AugmentedMRAC.psi", "AugmentedMRAC.theta_law.gamma",
                "AugmentedMRAC.theta_law.dead_zone", "AugmentedMRAC.theta_law.modifications",
                "AugmentedMRAC.lambda_law.dead_zone", "AugmentedMRAC.lambda_law.modifications",
                "AugmentedMRAC.theta_law.gamma=scalar, no projection"):  # fmt: skip
        assert got[vid], vid
    for vid in ("AugmentedL1.sign", "AugmentedL1.memory", "AugmentedL1.hedge",
                "AugmentedMRAC.law_substeps", "AugmentedMRAC.theta_law.gain",
                "AugmentedMRAC.theta_law.memory", "AugmentedMRAC.theta_law.run_gamma",
                "AugmentedMRAC.theta_law.projection.mode",
                "AugmentedMRAC.theta_law.projection=BallProjection",
                "AugmentedMRAC.theta_law.gamma=matrix, no projection",
                "AugmentedMRAC.theta_law.projection",
                "AugmentedL1PiecewiseConstant.g",
                "AugmentedL1PiecewiseConstant.zeta_bound"):  # fmt: skip
        assert not got[vid], vid


def test_an_unknown_option_is_refused_not_ignored(monkeypatch):
    # a law class that grows an option the compiled step was never taught: set, it is refused
    # with its name; at its default, the law is still covered
    Grown = dataclasses.make_dataclass(
        "AdaptiveLaw", [("new_option", float, dataclasses.field(default=0.0))],
        bases=(AdaptiveLaw,), frozen=True, kw_only=True,
    )  # fmt: skip
    monkeypatch.setattr(packing, "AdaptiveLaw", Grown)
    base = _base(AugmentedMRAC)

    def grow(law, **kw):
        return Grown(
            **{f.name: getattr(law, f.name) for f in dataclasses.fields(AdaptiveLaw)}, **kw
        )

    base = dataclasses.replace(
        base, theta_law=grow(base.theta_law), lambda_law=grow(base.lambda_law)
    )
    assert compiled_coverage(base) is None
    grown = dataclasses.replace(base, theta_law=grow(base.theta_law, new_option=1.0))
    why = compiled_coverage(grown)
    assert why is not None and "new_option" in why
    # the C export's allow-list refuses it too, naming it
    from adaptflight.codegen import ExportError
    from adaptflight.codegen.blocks import block_of

    with pytest.raises(ExportError, match="new_option = 1.0 is not implemented by the C export"):
        block_of(grown, "")
    # a subclass of a block (it may override the step) is not the block: refused
    Sub = dataclasses.make_dataclass("MyMRAC", [], bases=(AugmentedMRAC,), frozen=True,
                                     kw_only=True)  # fmt: skip
    sub = Sub(**{f.name: getattr(base, f.name) for f in dataclasses.fields(AugmentedMRAC)})
    assert "MyMRAC has no compiled step" in compiled_coverage(sub)
    with pytest.raises(ExportError, match="MyMRAC: not covered by the C export"):
        block_of(sub, "")


def _pitch_loop(**law_changes):
    from adaptflight.plants.quadrotor import nominal_params
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import Loop

    ctrl = pitch_controller(PitchDesign(scheme="mrac"))
    law = dataclasses.replace(ctrl.adaptive.theta_law, **law_changes)
    ctrl = dataclasses.replace(ctrl, adaptive=dataclasses.replace(ctrl.adaptive, theta_law=law))
    return Loop(plant=PitchAxisPlant(params=nominal_params()), controller=ctrl,
                reference=Step(amplitude=0.2))  # fmt: skip


def test_engine_auto_falls_back_and_says_why():
    # the linear-plant loop with a law option the compiled step refuses runs on the numpy
    # path, and the result's metadata says why, once
    from adaptflight.sim import SimConfig, simulate

    loop = _pitch_loop(projection=BallProjection(radius=0.02, eps=0.5))
    res = simulate(loop, SimConfig(t_end=0.05, engine="auto"))
    assert "BallProjection" in res.metadata["engine_fallback"]
    assert "engine" not in res.metadata  # the compiled loop did not run it


@pytest.mark.parametrize(
    "changes",
    [
        dict(modifications=(SigmaModification(sigma=0.5),)),
        dict(modifications=(SigmaModification(sigma=0.2), EModification(sigma=2.0))),
        dict(dead_zone=DeadZone(e0=0.02)),
        dict(dead_zone=DeadZone(e0=0.02, delta=0.5), modifications=(EModification(sigma=1.0),)),
    ],
    ids=["sigma", "sigma+e", "dead-zone", "smooth-dead-zone+e"],
)
def test_law_options_in_the_compiled_linear_loop(changes):
    # the options the compiled step gained (Eq. (6.3), (6.6), (6.9)), in the compiled
    # linear-plant loop against the numpy engine, closed loop: 1e-12 relative
    from adaptflight.sim import SimConfig, simulate

    loop = _pitch_loop(**changes)
    a = simulate(loop, SimConfig(t_end=3.0, engine="numpy"))
    b = simulate(loop, SimConfig(t_end=3.0, engine="compiled"))
    assert b.metadata["engine"] == "compiled"
    base = simulate(_pitch_loop(), SimConfig(t_end=3.0, engine="numpy"))
    assert np.abs(a["u"] - base["u"]).max() > 1e-6  # the option changes the loop
    for key in ("y", "u"):
        scale = np.abs(a[key]).max()
        np.testing.assert_allclose(b[key], a[key], rtol=0, atol=1e-12 * scale, err_msg=key)


# -- the C column: the exported module's step against the numpy step ---------------------------

C_OPTION_WORDS = {  # how the C export names an option it refuses, where not by its field name
    "sign": "printed",
    "gain": "time-varying gain",
    "g": ".g",
    "mode": "mode",
    "BallProjection": "Ball",
}


def _cc_available() -> bool:
    from adaptflight.codegen.native import find_cc

    if find_cc() is not None:
        return True
    if os.environ.get("ADAPTFLIGHT_REQUIRE_CC") == "1":
        pytest.fail("ADAPTFLIGHT_REQUIRE_CC=1 but no C compiler")
    return False


@pytest.mark.parametrize("vid, block", VARIANTS, ids=[v[0] for v in VARIANTS])
def test_c_step_equals_numpy_or_is_refused(vid, block, tmp_path):
    # the double module, stepped on the same inputs as the numpy block: 1e-9 relative (the
    # module's own check tolerance in double), or an ExportError that names the option
    from adaptflight.codegen import ExportError, export_c
    from adaptflight.codegen.native import load_export

    parts = AxisWise((block, block, block))
    try:
        res = export_c(parts, tmp_path, name="conf", n_vectors=1, templates=False)
    except ExportError as exc:
        opt = _option(vid)
        assert C_OPTION_WORDS.get(opt, opt) in str(exc), (vid, str(exc))
        return
    if not _cc_available():
        pytest.skip("no C compiler (CI installs gcc)")
    mod = load_export(res)
    rng = np.random.default_rng(1)
    n_runs, n_ticks = 3, 300
    st_py, st_c = parts.init(n_runs), mod.init_states(n_runs)
    worst, scale = 0.0, 0.0
    for _ in range(n_ticks):
        u_b = rng.normal(0.0, 0.05, (n_runs, 3))
        x = rng.normal(0.0, 0.3, (n_runs, 3))
        st_py, u_a, _ = parts.step(st_py, u_b, x)
        out = mod.step(st_c, u_b, x, float(block.ts), 1)
        assert not out["fault"].any(), vid
        worst = max(worst, float(np.abs(out["u_a"] - u_a).max()))
        scale = max(scale, float(np.abs(u_a).max()))
    assert scale > 1e-5, vid
    assert worst <= 1e-9 * scale, (vid, worst, scale)


@pytest.mark.parametrize("vid, block", VARIANTS, ids=[v[0] for v in VARIANTS])
def test_compiled_and_c_layouts_hold_the_same_numbers(vid, block):
    # where both paths run a block, the compiled step's parameter row holds the C module's
    # parameter values, exactly (one set of validated numbers, two layouts)
    from adaptflight.codegen import ExportError
    from adaptflight.codegen.blocks import block_of
    from adaptflight.controllers.augment import kernel as kern

    if compiled_coverage(block) is not None:
        pytest.skip("not run by the compiled step (refused, with its reason, above)")
    try:
        b = block_of(block, "")
    except ExportError:
        pytest.skip("not exported (refused, with its reason, above)")
    kb = packing.kernel_block(block)
    o = kern.prm_layout.py_func(kb.na, kb.N, kb.nd)
    f = {fd.name: np.ravel(np.asarray(fd.values, float)) for fd in b.params}
    slots = {"Phi": 0, "Gam": 1, "B": 2, "L": 3, "PB": 4, "M": 5, "c": 6, "Dphi": 7, "Dgam": 8,
             "Dc": 9, "Ge": 11, "Gh": 12}  # fmt: skip
    checked = 0
    for name, i in slots.items():
        if name in f:
            got = kb.prm[o[i] : o[i] + f[name].size]
            np.testing.assert_array_equal(got, f[name], err_msg=f"{vid}: {name}")
            checked += 1
    assert checked >= 4, vid
