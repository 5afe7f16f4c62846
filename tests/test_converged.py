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
    a, b = _pair(DC8Scenario(design=design, K=K, mode=mode, t_end=t_end, rate=rate))
    tol = 1e-12 if rate is None else 1e-10
    assert set(a.signals) == set(b.signals)
    assert list(a.status) == list(b.status)
    np.testing.assert_array_equal(np.isnan(a.failed_at), np.isnan(b.failed_at))
    for k in a.signals:
        scale = max(1.0, float(np.nanmax(np.abs(a[k]))))
        assert np.nanmax(np.abs(a[k] - b[k])) <= tol * scale, k


def test_compiled_path_law_substeps_agree():
    sc = DC8Scenario(K=300.0, mode="C", t_end=0.01, law_substeps=3)
    a, b = _pair(sc)
    for k in a.signals:
        assert np.nanmax(np.abs(a[k] - b[k])) <= 1e-11 * max(1.0, np.nanmax(np.abs(a[k]))), k


def test_compiled_engine_refuses_an_uncovered_loop():
    with pytest.raises(ParameterError, match="engine"):
        SimConfig(t_end=1.0, engine="gpu")
    # the pitch loop (cascade PID) has no compiled kernel yet: 'compiled' names why
    from adaptflight.plants.quadrotor import nominal_params
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch_designs import pitch_controller
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, simulate

    loop = Loop(
        plant=PitchAxisPlant(params=nominal_params()),
        controller=pitch_controller(PitchDesign()),
        reference=Step(amplitude=0.1),
    )
    with pytest.raises(ParameterError, match="not an LTIPlant"):
        simulate(loop, SimConfig(t_end=0.1, engine="compiled"))
    auto = simulate(loop, SimConfig(t_end=0.1, engine="auto"))  # falls back to numpy
    assert auto.ok.all() and "engine" not in auto.metadata


def test_law_substeps_equal_the_finer_law_with_held_inputs():
    # AugmentedL1(ts, law_substeps=M): one tick = M steps of the same law at ts/M with x and u_b
    # held (the definition), checked against AugmentedL1(ts/M) stepped M times: 1e-13
    base = dc8_controller(DC8Scenario(K=300.0, mode="C")).adaptive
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


def test_law_substeps_validation_and_export():
    with pytest.raises(ParameterError, match="law_substeps must be an integer >= 1"):
        DC8Scenario(law_substeps=0)
    with pytest.raises(ParameterError, match="law_substeps must be 1 for scheme 'l1pwc'"):
        PitchDesign(scheme="l1pwc", law_substeps=2)
    ad = dc8_controller(DC8Scenario(law_substeps=2)).adaptive
    with pytest.raises(ExportError, match="law_substeps = 2"):
        block_of(ad)
    assert block_of(ad, for_export=False).kind == "AugmentedL1"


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


@pytest.mark.xfail(
    strict=True,
    reason="mode C (C(s) = K/(s+K) on -(...)/omega_hat) converges to the continuous loop far more "
    "slowly than first order (K = 300, max error on [0, 1] s: 0.071, 0.034, 0.023 deg at 5, 50, "
    "200 kHz; K = 55, max alpha on [0, 1] s: 1.124, 1.162, 1.177 at 50 kHz, 200 kHz, 1 MHz): "
    "the sampled K = 55 overshoot does not settle within 2 points of the continuous 25.0 % "
    "(docs/reproduction.md, issue 13)",
)
def test_mode_c_k55_overshoot_converges_to_the_continuous_loop():
    # continuous-time system (dc8_continuous, LSODA; Radau agrees): max alpha 1.2502 on the
    # first pulse (spec [R]: 1.245). Target: within 2 points at 200 kHz on the first second
    sc = DC8Scenario(K=55.0, mode="C", t_end=1.0, rate=200_000, engine="compiled")
    o = run_dc8(sc, log_every=200)
    assert abs(o.result["x"][0, :, 0].max() - 1.2502) < 0.02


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
