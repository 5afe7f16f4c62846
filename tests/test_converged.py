"""Converged simulation (issue 13, item 2): law sub-steps, the compiled LTI path, the
continuous-time DC-8 reference and ``run --check-rate``."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from adaptflight.cli import app
from adaptflight.codegen.blocks import ExportError, block_of
from adaptflight.errors import ParameterError
from adaptflight.scenarios.case_analysis import RATE_TOLERANCE, check_rate
from adaptflight.scenarios.cases import get_case
from adaptflight.scenarios.dc8 import DC8Scenario, dc8_continuous, dc8_controller, run_dc8
from adaptflight.scenarios.pitch_designs import PitchDesign
from adaptflight.sim import SimConfig

numba = pytest.importorskip("numba")


def _pair(sc: DC8Scenario, log_every: int = 1):
    a = run_dc8(dataclasses.replace(sc, engine="numpy"), log_every=log_every).result
    b = run_dc8(dataclasses.replace(sc, engine="compiled"), log_every=log_every).result
    return a, b


@pytest.mark.parametrize(
    "design, K, mode, t_end, rate",
    [("baseline", 300.0, "KD", 2.0, None), ("mrac", 300.0, "KD", 20.0, None),
     ("l1", 300.0, "KD", 0.01, None), ("l1", 300.0, "C", 0.01, None),
     ("l1", 55.0, "C", 0.01, None), ("l1", 300.0, "KD", 0.1, 50_000),
     ("l1", 55.0, "C", 0.1, 50_000)],  # 5000 ticks of a stiff law: 1e-10 there (see below)
)  # fmt: skip
def test_compiled_path_agrees_with_numpy(design, K, mode, t_end, rate):
    # the same equations, two summation orders: agreement to round-off (1e-12 relative). The
    # L1 runs are short: at 5 kHz the sampled omega law is unstable per tick (check_design:
    # radius 4.3) and the loop amplifies round-off within 0.2 s (docs/reproduction.md); at
    # 50 kHz it is stable but stiff (gain Gamma u_a^2 ~ 2e8), round-off grows to ~6e-12 in 0.1 s
    sc = DC8Scenario(design=design, K=K, mode=mode, t_end=t_end, rate=rate)
    if rate is None and design == "l1":  # the thesis's sampled law, as well as the default
        a, b = _pair(dataclasses.replace(sc, law_substeps=1, law_integrator="euler"))
        for k in a.signals:
            assert np.nanmax(np.abs(a[k] - b[k])) <= 1e-12 * max(1.0, np.nanmax(np.abs(a[k])))
    a, b = _pair(sc)
    tol = 1e-12 if rate is None else 1e-10
    assert set(a.signals) == set(b.signals)
    assert list(a.status) == list(b.status)
    np.testing.assert_array_equal(np.isnan(a.failed_at), np.isnan(b.failed_at))
    for k in a.signals:
        scale = max(1.0, float(np.nanmax(np.abs(a[k]))))
        assert np.nanmax(np.abs(a[k] - b[k])) <= tol * scale, k


def test_compiled_path_law_substeps_agree():
    sc = DC8Scenario(K=300.0, mode="C", t_end=0.01, law_substeps=3, law_integrator="euler")
    a, b = _pair(sc)
    for k in a.signals:
        assert np.nanmax(np.abs(a[k] - b[k])) <= 1e-11 * max(1.0, np.nanmax(np.abs(a[k]))), k


def test_compiled_engine_refuses_an_uncovered_loop():
    from adaptflight.plants.quadrotor import nominal_params
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, simulate

    with pytest.raises(ParameterError, match="engine"):
        SimConfig(t_end=1.0, engine="gpu")
    # the bounded PWC law has no compiled step: 'compiled' names why, 'auto' falls back
    loop = Loop(
        plant=PitchAxisPlant(params=nominal_params()),
        controller=pitch_controller(PitchDesign(scheme="l1pwc", pwc_bounds=True)),
        reference=Step(amplitude=0.1),
    )
    with pytest.raises(ParameterError, match=r"PiecewiseConstant\.zeta_bound = .* not implemented"):
        simulate(loop, SimConfig(t_end=0.1, engine="compiled"))
    auto = simulate(loop, SimConfig(t_end=0.1, engine="auto"))
    assert auto.ok.all() and "zeta_bound" in auto.metadata["engine_fallback"]


@pytest.mark.parametrize("axis, prefilter, u_sat", [("y", False, 0.05), ("x", True, None)])
def test_backstepping_baseline_compiled_equals_numpy(axis, prefilter, u_sat):
    # the compiled backstepping (Eq. (13.77)-(13.78)) against its numpy step: raw or prefiltered
    # reference, saturated or not, on the pitch axis and embedded as the roll axis; 1e-12
    from adaptflight.controllers.baseline import SingleAxis
    from adaptflight.plants.quadrotor import nominal_params
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, simulate

    ctrl = pitch_controller(PitchDesign(scheme="backstepping"), prefilter=prefilter, u_sat=u_sat)
    if axis != "y":
        ctrl = SingleAxis(controller=ctrl.controller, axis=axis)
    loop = Loop(plant=PitchAxisPlant(params=nominal_params()), controller=ctrl,
                reference=Step(amplitude=0.3, t0=0.1))  # fmt: skip
    a, b = (simulate(loop, SimConfig(t_end=3.0, engine=e)) for e in ("numpy", "compiled"))
    assert b.metadata["engine"] == "compiled" and a.ok.all()
    assert set(a.signals) == set(b.signals)
    for k in a.signals:
        assert np.max(np.abs(a[k] - b[k])) <= 1e-12 * max(1.0, np.max(np.abs(a[k]))), k
    if u_sat is not None:  # the limit is reached at the step's edge
        assert np.max(np.abs(a["u"])) == pytest.approx(u_sat, rel=1e-12)


def _covered_cases():
    from adaptflight.scenarios.cases import list_cases

    return [c for c, _ in list_cases() if c.startswith(("pitch", "rig", "aircraft"))]


@pytest.mark.parametrize("cid", _covered_cases())
def test_every_registered_case_same_on_both_engines(cid, monkeypatch):
    # issue 15 "done when": every registered case gives the same metrics on the compiled and the
    # generic path (1e-9 relative; the signals to round-off growth: 1e-10 of their range; failed
    # runs compared up to their failure), and the cases it covers do run compiled
    import adaptflight.scenarios.dc8 as dc8_mod
    import adaptflight.scenarios.pitch as pitch_mod
    import adaptflight.scenarios.rig as rig_mod
    from adaptflight.scenarios.cases import run_case

    case = get_case(cid)
    if cid.startswith("aircraft-l1"):  # the numpy path at 10 law sub-steps costs ~45 s per 20 s
        from adaptflight.scenarios.cases import with_overrides

        case = with_overrides(case, {"scenario.t_end": 4.0})
    out, engines = {}, []
    for engine in ("numpy", "auto"):
        real = pitch_mod.simulate

        def patched(loop, cfg, _e=engine, _real=real, **kw):
            res = _real(loop, dataclasses.replace(cfg, engine=_e), **kw)
            engines.append(res.metadata.get("engine", "numpy"))
            return res

        for mod in (pitch_mod, rig_mod, dc8_mod):
            monkeypatch.setattr(mod, "simulate", patched)
        out[engine] = run_case(case)
        monkeypatch.undo()
    a, b = out["numpy"], out["auto"]
    for k, v in a.metrics.items():
        np.testing.assert_allclose(np.asarray(b.metrics[k], float), np.asarray(v, float),
                                   rtol=1e-9, atol=1e-12, err_msg=k)  # fmt: skip
    ra, rb = a.result, b.result
    assert set(ra.signals) == set(rb.signals)
    assert list(ra.status) == list(rb.status)
    keep = ra.t < np.nanmin(np.append(ra.failed_at, np.inf))
    for k in ra.signals:
        x, y = ra[k][:, keep], rb[k][:, keep]
        assert np.nanmax(np.abs(x - y), initial=0.0) <= 1e-10 * max(1.0, np.nanmax(np.abs(x))), k
    assert "compiled" in engines, engines  # every one of these cases runs compiled


@pytest.mark.parametrize("integrator", ["euler", "implicit"])
def test_law_substeps_equal_the_finer_law_with_held_inputs(integrator):
    # AugmentedL1(ts, law_substeps=M): one tick = M steps of the same law at ts/M with x and u_b
    # held (the definition), checked against AugmentedL1(ts/M) stepped M times: 1e-12
    sc = DC8Scenario(K=300.0, mode="C", law_substeps=1, law_integrator=integrator)
    base = dc8_controller(sc).adaptive
    M = 4
    sub = dataclasses.replace(base, law_substeps=M)
    fine = dataclasses.replace(base, ts=base.ts / M)
    rng = np.random.default_rng(1)
    s_sub, s_fine = sub.init(3), fine.init(3)
    for _ in range(20):
        u_b, x = rng.normal(size=(3, 1)), rng.normal(size=(3, 2))
        s_sub, ua_sub, _ = sub.step(s_sub, u_b, x)
        ua0 = None
        for j in range(M):
            s_fine, ua, _ = fine.step(s_fine, u_b, x)
            ua0 = ua if j == 0 else ua0
        assert np.allclose(ua_sub, ua0, rtol=0, atol=1e-13)
        for key in ("x_hat", "u_a", "x_D"):
            assert np.allclose(s_sub[key], s_fine[key], rtol=0, atol=1e-12), key
        assert np.allclose(s_sub["p"]["theta"], s_fine["p"]["theta"], rtol=0, atol=1e-12)


def test_implicit_law_step_solves_the_end_of_step_error():
    # the implicit step's error s must equal P B . (x_hat+ - x) of the step it produces, with
    # x_hat+ the predictor advanced with the *new* estimates (no projection active: small step)
    sc = DC8Scenario(K=300.0, law_substeps=1, law_integrator="implicit")
    ad = dc8_controller(sc).adaptive
    st = ad.init(1)
    x0, u_b = np.array([[0.01, -0.02]]), np.array([[0.3]])
    st, _, _ = ad.step(st, u_b, x0)  # x_hat(0) = x0
    x1 = np.array([[0.012, -0.018]])
    st["p"]["theta"][0, :, 0] = [0.75, -0.25, -25.0, -25.0, 0.0]  # the sets' centres
    p_before = st["p"]["theta"][0, :, 0].copy()
    new, _, _ = ad.step(st, u_b, x1)
    reg = np.concatenate([st["u_a"][0], u_b[0], x1[0], [1.0]])
    G = np.diag(ad._m["law"]._gamma(reg.size))
    s = (new["x_hat"][0] - x1[0]) @ ad._m["PB"][:, 0]
    dp = new["p"]["theta"][0, :, 0] - p_before
    # tolerance: round-off of p_new - p_old with |p| ~ 25 (25 * 2.2e-16 ~ 6e-15)
    assert np.allclose(dp, -ad.law_ts * G * reg * s, rtol=1e-9, atol=1e-13)


def test_law_substeps_validation_and_export(tmp_path):
    from adaptflight.codegen import export_c

    with pytest.raises(ParameterError, match="law_substeps must be an integer >= 1"):
        DC8Scenario(law_substeps=0)
    with pytest.raises(ParameterError, match="law_substeps must be 1 for scheme 'l1pwc'"):
        PitchDesign(scheme="l1pwc", law_substeps=2)
    with pytest.raises(ParameterError, match="law_integrator must be 'euler' with sign"):
        DC8Scenario(sign="printed", law_integrator="implicit")
    # the converged default (10 implicit sub-steps) is exported: its C layout carries the step
    b = block_of(dc8_controller(DC8Scenario()).adaptive)
    assert {"h", "GB", "c1"} <= {f.name for f in b.params}
    assert "10 law sub-step(s)" in b.equations
    from adaptflight.controllers import AugmentedMRAC  # noqa: F401

    mrac = dc8_controller(DC8Scenario(design="mrac", law_substeps=2)).adaptive
    with pytest.raises(ExportError, match="law_substeps = 2"):
        block_of(mrac)
    assert export_c


def test_continuous_reference_and_first_order_convergence_of_mode_kd():
    # mode KD (u_a' = -K eta) converges to the continuous-time loop at first order in the step
    # (forward-Euler law, ZOH elsewhere): 10x the rate, about 1/10 the error (bound 0.15)
    sc = DC8Scenario(K=300.0, mode="KD", t_end=1.0)
    t, alpha = dc8_continuous(sc, rtol=1e-8)
    err = {}
    for rate in (5000, 50000):
        o = run_dc8(dataclasses.replace(sc, rate=rate, engine="compiled"), log_every=rate // 1000)
        err[rate] = np.abs(o.result["x"][0, :, 0] - np.interp(o.result.t, t, alpha)).max()
    assert err[5000] < 1e-2
    assert err[50000] < 0.15 * err[5000]


def test_forward_euler_mode_c_converges_slowly_and_the_implicit_law_first_order():
    # issue 13: mode C (C(s) = K/(s+K) on -(...)/omega_hat), K = 300, on [0, 1] s against the
    # continuous-time loop (dc8_continuous). Forward-Euler law: the error falls far slower than
    # the step (measured 0.071, 0.034 deg at 5, 50 kHz: omega_hat jumps between its bounds);
    # implicit law: about first order (bound: 10x the rate, at most 0.3 of the error)
    sc = DC8Scenario(K=300.0, mode="C", t_end=1.0)
    t, alpha = dc8_continuous(sc, rtol=1e-8)

    def err(rate, integrator):
        s = dataclasses.replace(sc, rate=rate, law_substeps=1, law_integrator=integrator)
        o = run_dc8(s, log_every=rate // 1000)
        return np.abs(o.result["x"][0, :, 0] - np.interp(o.result.t, t, alpha)).max()

    e_euler = err(5000, "euler"), err(50000, "euler")
    e_imp = err(20000, "implicit"), err(200000, "implicit")
    assert e_euler[1] > 0.3 * e_euler[0]  # slower than first order
    assert e_imp[1] < 0.3 * e_imp[0]


def test_dc8_mode_c_reproduces_the_continuous_loop_and_the_spec():
    # issue 13 "done when": K = 55 mode C overshoot within 2 points of the continuous-time
    # system (dc8_continuous: 25.0 %; spec [R] 1.245, i.e. 24.5 %) and K = 300 mode C the
    # spec's windows 0.442 / 0.0626 deg (tolerances of the KD test: 15 % / 25 %), at the
    # scenario's default (5 kHz loop, 10 implicit law sub-steps)
    o55 = run_dc8(DC8Scenario(K=55.0, mode="C", t_end=10.0), log_every=5)
    overshoot = 100 * (o55.result["x"][0, :, 0].max() - 1.0)
    assert abs(overshoot - 25.0) < 2.0 and abs(overshoot - 24.5) < 2.0
    o300 = run_dc8(DC8Scenario(K=300.0, mode="C", t_end=20.0), log_every=5)
    assert o300.window_max(0.0, 10.0) == pytest.approx(0.442, rel=0.15)
    assert o300.window_max(15.0, 20.0) == pytest.approx(0.0626, rel=0.25)


def test_check_rate_dc8_mrac_and_an_exact_case():
    rc = check_rate(get_case("aircraft-mrac-pulse"))
    assert set(rc.runs) == {1, 2, 4}
    assert rc.runs[2][0]["scenario.rate"] == 4000
    # the MRAC window error moves by 0.3 % from 2 to 8 kHz (< 2 %: converged in that metric)
    assert rc.change["max_error_deg"] < RATE_TOLERANCE
    exact = check_rate(get_case("pitch-load-baseline"))
    assert exact.reason and exact.converged is None and not exact.runs
    with pytest.raises(ParameterError, match="factors"):
        check_rate(get_case("aircraft-mrac-pulse"), factors=(1,))


def test_cli_check_rate_json():
    res = CliRunner().invoke(app, ["run", "aircraft-mrac-pulse", "--check-rate", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    cr = doc["check_rate"]
    assert set(cr["runs"]) == {"1", "2", "4"}
    assert cr["tolerance"] == RATE_TOLERANCE
    assert cr["flagged"] == [k for k, v in cr["relative_change"].items() if v > RATE_TOLERANCE]


def test_refinements_per_case_kind():
    from adaptflight.scenarios.case_analysis import _refinements

    assert _refinements(get_case("aircraft-l1-k300"), 2) == {
        "scenario.rate": 10000, "scenario.engine": "auto"}  # fmt: skip
    assert _refinements(get_case("pitch-load-mrac"), 4) == {"design.law_substeps": 4}
    assert _refinements(get_case("quad-thrustloss-l1"), 2) == {
        "scenario.plant_rate": 2000, "scenario.law_substeps": 2}  # fmt: skip
    assert _refinements(get_case("rig-steady-l1"), 2) == {"scenario.law_substeps": 2}
    for cid in ("pitch-load-l1pwc", "pitch-step-nominal", "rig-steady-baseline"):
        assert _refinements(get_case(cid), 2) is None


def test_pitch_mrac_law_substeps_converged_and_relative_change_rules():
    from adaptflight.scenarios.case_analysis import _relative_change

    # pitch MRAC (100 Hz, the thesis's loop): the law at 200/400 Hz moves every metric < 1 %
    rc = check_rate(get_case("pitch-load-mrac"))
    assert rc.converged and max(rc.change.values()) < 0.01
    # a failed value against a finite one is an infinite change; failed at both is consistent
    assert _relative_change(1.0, float("nan")) == float("inf")
    assert _relative_change(float("nan"), float("nan")) == 0.0
    assert _relative_change([1.0, 2.0], [1.0, 2.1]) == pytest.approx(0.05)
    assert _relative_change("ok", "ok") is None


def test_report_convergence_section(tmp_path, monkeypatch):
    from adaptflight.report import convergence as conv
    from adaptflight.report.html import write_report

    two = [("aircraft-mrac-pulse", ""), ("pitch-load-baseline", "")]
    monkeypatch.setattr(conv, "list_cases", lambda: two)
    checks = conv.convergence_checks()
    h, j = write_report([], tmp_path, {}, {}, convergence=checks)
    page = h.read_text()
    assert "Convergence in the step" in page and "NOT converged" in page  # final_lambda 3.5 %
    doc = json.loads(j.read_text())
    by = {c["case"]: c for c in doc["convergence"]}
    assert by["aircraft-mrac-pulse"]["flagged"] == ["final_lambda"]
    assert by["pitch-load-baseline"]["converged"] is None and by["pitch-load-baseline"]["reason"]


@pytest.mark.parametrize(
    "scheme, desired",
    [
        ("mrac", "self"),
        ("l1", "self"),
        ("l1pwc", "self"),
        ("mrac", "nominal"),
        ("baseline", "self"),
    ],
)
def test_batch_online_metrics_same_on_both_engines(scheme, desired, monkeypatch):
    # the campaign shape (uncertain vehicles, twins or a desired array, online metrics) on the
    # compiled kernel equals the numpy path: metrics to 1e-12 (round-off), status identical
    import adaptflight.scenarios.pitch as pitch_mod
    from adaptflight.scenarios.pitch import run_pitch_batch, sample_vehicles
    from adaptflight.scenarios.pitch_designs import pitch_controller

    sc = dataclasses.replace(get_case("pitch-loss-mrac").scenario, desired=desired)
    veh = sample_vehicles(np.random.default_rng(0), 40)
    ctrl = None if scheme == "baseline" else pitch_controller(PitchDesign(scheme=scheme))
    out = {}
    for engine in ("numpy", "compiled"):
        real = pitch_mod.SimConfig
        monkeypatch.setattr(
            pitch_mod, "SimConfig", lambda _e=engine, _r=real, **kw: _r(engine=_e, **kw)
        )
        out[engine] = run_pitch_batch(sc, ctrl, veh)
        monkeypatch.undo()
    a, b = out["numpy"], out["compiled"]
    assert list(a["status"]) == list(b["status"])
    for k in ("reaction_time_s", "max_error_deg", "mean_error_deg", "observer_error_max_rad_s"):
        np.testing.assert_allclose(b[k], a[k], rtol=1e-12, atol=1e-12, err_msg=k)


@pytest.mark.parametrize("scheme", ["mrac", "l1"])
def test_gain_grid_same_on_both_engines(scheme, monkeypatch):
    # a gain grid (one adaptation gain per run, AdaptiveLaw.run_gamma) runs in the compiled
    # kernel ("compiled" refuses a loop it does not cover) and equals the numpy path to 1e-12
    # (round-off: the same equations); 2 values per gain of the thesis's axes (Sec. 13.2.3)
    import adaptflight.scenarios.pitch as pitch_mod
    from adaptflight.analysis.tuning import grid_search
    from adaptflight.scenarios.pitch_tuning import disturbance_evaluator, thesis_gain_axes

    axes = {k: v[[0, -1]] for k, v in thesis_gain_axes(scheme).items()}
    ev = disturbance_evaluator("S4", scheme)
    out = {}
    for engine in ("numpy", "compiled"):
        real = pitch_mod.SimConfig
        monkeypatch.setattr(
            pitch_mod, "SimConfig", lambda _e=engine, _r=real, **kw: _r(engine=_e, **kw)
        )
        out[engine] = grid_search(ev, axes, "e_inf")
        monkeypatch.undo()
    a, b = out["numpy"], out["compiled"]
    assert a.best_index == b.best_index
    for k in a.metrics:
        np.testing.assert_allclose(b.metrics[k], a.metrics[k], rtol=1e-12, atol=1e-12, err_msg=k)


def test_compiled_gain_grid_checks_the_number_of_runs():
    # run_gamma of 5 runs in a batch of 3: the law's own shape error, named, on the kernel too
    from adaptflight.errors import DimensionError
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch import vehicle
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, simulate

    d = PitchDesign(scheme="mrac", gammas=(np.ones(5), 1.0, 1.0, 1.0))
    loop = Loop(plant=PitchAxisPlant(params=vehicle("worst")), controller=pitch_controller(d),
                reference=Step(amplitude=0.1))  # fmt: skip
    with pytest.raises(DimensionError, match="run_gamma must be of shape"):
        simulate(loop, SimConfig(t_end=0.1, engine="compiled"), n_runs=3)


def test_per_run_command_delays_same_on_both_engines():
    # the compiled loop keeps its delay rings' slots without a division; against the engine's
    # DelayLine: four runs with 1 + (0, 1, 3, 6) ticks of command delay behind the MRAC design's
    # actuator model (its own one-tick delay), every signal equal to 1e-12 of its range
    import math

    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch import vehicle
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import CommandPath, Loop, simulate

    loop = Loop(
        plant=PitchAxisPlant(params=vehicle("worst")),
        controller=pitch_controller(PitchDesign(scheme="mrac")),
        reference=Step(amplitude=math.radians(10.0)),
        command=CommandPath(delay_samples=1, extra_delay_samples=np.array([0, 1, 3, 6])),
    )
    res = {e: simulate(loop, SimConfig(t_end=3.0, engine=e), n_runs=4) for e in ("numpy", "auto")}
    assert res["auto"].metadata.get("engine") == "compiled"
    a, b = res["numpy"], res["auto"]
    assert list(a.status) == list(b.status)
    for k in a.signals:
        x = a[k]
        assert np.max(np.abs(b[k] - x)) <= 1e-12 * max(1.0, np.max(np.abs(x))), k
    # the delays act: the applied command of the longest-delayed run lags the shortest's
    assert np.max(np.abs(a["u_applied"][3] - a["u_applied"][0])) > 1e-3


@pytest.mark.parametrize("scheme, subdivide", [("mrac", 1), ("l1", 1), ("mrac", 4), ("l1", 2)])
def test_simulated_delay_margin_same_on_both_engines(scheme, subdivide):
    # the delay-margin search's online peak (OnlinePeak of y over the final window) runs in the
    # compiled kernel and equals the numpy path: every candidate's tail error to 1e-12 of its
    # size, the unstable ones (failed runs, inf) and the margin identical; 0..40 extra ticks of
    # delay take the S4 worst-case loop past its margin, so frozen failed runs are covered
    import math

    from adaptflight.analysis.delay_margin import simulated_delay_margins
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch import vehicle
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import Loop

    loop = Loop(
        plant=PitchAxisPlant(params=vehicle("worst")),
        controller=pitch_controller(PitchDesign(scheme=scheme)),
        reference=Step(amplitude=math.radians(10.0)),
    )
    out = {}
    for engine in ("numpy", "compiled"):
        cfg = SimConfig(t_end=6.0, engine=engine)
        out[engine] = simulated_delay_margins(
            loop, cfg, 1, max_extra_samples=40 * subdivide, window=2.0, subdivide=subdivide
        )  # subdivide > 1: the controller held over `subdivide` finer ticks (HeldController)
    (ma, _, sa, ea), (mb, _, sb, eb) = out["numpy"], out["compiled"]
    assert np.array_equal(sa, sb) and np.array_equal(ma, mb)
    assert sa.any() and not sa.all()  # stable and unstable candidates both present
    fin = np.isfinite(ea)
    assert np.array_equal(fin, np.isfinite(eb))
    ok, grow = sa[0], fin[0] & ~sa[0]
    assert np.all(np.abs(eb[0][ok] - ea[0][ok]) <= 1e-12 * np.maximum(1.0, np.abs(ea[0][ok])))
    # the unstable candidates still finite grow from 0.17 rad to ~5e4: the two paths' round-off
    # (1e-16 relative) grows with them, by up to ~3e5, hence 1e-9 relative there
    assert np.all(np.abs(eb[0][grow] - ea[0][grow]) <= 1e-9 * np.abs(ea[0][grow]))


def test_online_peak_of_a_diverging_run_same_on_both_engines():
    # OnlinePeak's peak and its time (the frozen state of a run that failed keeps counting, as
    # in the engine): a run with the actuator pole moved far unstable diverges at once
    import math

    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch import vehicle
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import CommandPath, Loop, simulate
    from adaptflight.sim.metrics import OnlinePeak

    loop = Loop(
        plant=PitchAxisPlant(params=vehicle("worst")),
        controller=pitch_controller(PitchDesign(scheme="mrac")),
        reference=Step(amplitude=math.radians(10.0)),
        command=CommandPath(delay_samples=1, extra_delay_samples=np.array([0, 60])),
    )
    pk = OnlinePeak("pk", "y", channel=1, t_from=1.0, t_to=9.0, offset=0.01)
    res = {
        e: simulate(loop, SimConfig(t_end=10.0, engine=e), n_runs=2, metrics=[pk])
        for e in ("numpy", "auto")
    }
    assert res["auto"].metadata.get("engine") == "compiled"
    a, b = res["numpy"], res["auto"]
    assert list(a.status) == list(b.status) and a.status[1] != "ok"
    np.testing.assert_allclose(b.metrics["pk"], a.metrics["pk"], rtol=1e-12, atol=0)


@pytest.mark.parametrize("design", ["cascade", "cascade+mrac", "backstepping"])
def test_controller_at_its_own_period_same_on_both_engines(design):
    # a controller designed for 0.01 s run by a 200 Hz engine: each block integrates with its
    # own period on the numpy path (DiscretePID.ts, BacksteppingAttitude.ts), and so must the
    # compiled one (it used the engine's tick: 17 mrad apart in 2 s before the fix); 1e-12
    import math

    from adaptflight.controllers.baseline import CascadeAxisController
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch import vehicle
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, simulate

    if design == "cascade":
        ctrl = CascadeAxisController(ts=0.01, prefilter_bandwidth=2 * math.pi)
    else:
        ctrl = pitch_controller(PitchDesign(scheme=design.removeprefix("cascade+")))
    loop = Loop(plant=PitchAxisPlant(params=vehicle("worst")), controller=ctrl,
                reference=Step(amplitude=0.1, t0=0.05))  # fmt: skip
    a, b = (simulate(loop, SimConfig(t_end=2.0, controller_rate=200, engine=e))
            for e in ("numpy", "compiled"))  # fmt: skip
    assert b.metadata["engine"] == "compiled" and list(a.status) == list(b.status)
    for k in a.signals:
        assert np.max(np.abs(a[k] - b[k])) <= 1e-12 * max(1.0, np.max(np.abs(a[k]))), k
    if design == "cascade":  # the period matters: the cascade designed for 0.005 s differs
        fast = dataclasses.replace(loop, controller=dataclasses.replace(ctrl, ts=0.005))
        y_fast = simulate(fast, SimConfig(t_end=2.0, controller_rate=200))["y"]
        assert np.max(np.abs(a["y"] - y_fast)) > 1e-3


def test_held_controller_same_on_both_engines():
    # a HeldController (factor 4) of the MRAC design on a 4x finer engine tick: every logged
    # signal held between the controller's steps equal to the numpy path to 1e-12 of its
    # range, per-run command delays (in fine ticks), and a run that diverges (its status and
    # failure time equal; signals compared up to its failure)
    import math

    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch import vehicle
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import CommandPath, Loop, simulate
    from adaptflight.sim.metrics import OnlineAbsMax, OnlinePeak
    from adaptflight.sim.multirate import HeldController

    loop = Loop(
        plant=PitchAxisPlant(params=vehicle("worst")),
        controller=HeldController(pitch_controller(PitchDesign(scheme="mrac")), 4),
        reference=Step(amplitude=math.radians(10.0), t0=0.02),
        command=CommandPath(delay_samples=4, extra_delay_samples=np.array([0, 4, 150])),
    )
    metrics = [OnlinePeak("pk", "y", channel=0, t_from=1.0), OnlineAbsMax("obs", "e", n=3)]
    cfg = {e: SimConfig(t_end=4.0, controller_rate=400, divergence_limit=5.0, engine=e)
           for e in ("numpy", "compiled")}  # fmt: skip
    a, b = (simulate(loop, cfg[e], n_runs=3, metrics=metrics) for e in ("numpy", "compiled"))
    assert b.metadata["engine"] == "compiled"
    assert list(a.status) == list(b.status) and a.status[2] != "ok" and a.ok[:2].all()
    np.testing.assert_allclose(b.failed_at, a.failed_at, rtol=0, atol=1e-12)
    upto = np.where(np.isnan(a.failed_at), np.inf, a.failed_at)
    for k in a.signals:
        for i in range(3):
            rows = a.t < upto[i] - 1e-9
            x = a[k][i, rows]
            assert np.max(np.abs(b[k][i, rows] - x)) <= 1e-12 * max(1.0, np.max(np.abs(x))), (k, i)
    for name in ("pk", "obs"):
        np.testing.assert_allclose(b.metrics[name][:2], a.metrics[name][:2], rtol=1e-12, atol=0)
    # held: u_b changes only on the controller's ticks
    du = np.abs(np.diff(a["u_b"][0, :, 0]))
    assert np.all(du[np.arange(du.size) % 4 != 3] == 0) and du.max() > 0
