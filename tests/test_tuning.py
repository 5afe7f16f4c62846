"""Batched grid search (analysis.tuning) and the pitch-axis evaluators (thesis Sec. 13.2.4)."""

import numpy as np
import pytest

from adaptflight.analysis.tuning import grid_search
from adaptflight.errors import ParameterError


def _bowl(points):
    # analytic objective: minimum at (a, b) = (0.1, 3); "peak" = a + b for the constraint
    a, b = points["a"], points["b"]
    return {"cost": np.log10(a / 0.1) ** 2 + (b - 3.0) ** 2, "peak": a + b, "margin": -a}


def test_grid_search_finds_the_analytic_optimum_in_chunks():
    axes = {"a": np.logspace(-3, 1, 9), "b": np.arange(6.0)}
    r = grid_search(_bowl, axes, "cost", chunk=7)
    assert r.best == {"a": 0.1, "b": 3.0}
    assert r.best_value == 0.0
    assert r.points["a"].size == 54 and np.isfinite(r.metrics["cost"]).all()


def test_grid_search_constraints_and_maximize():
    axes = {"a": np.logspace(-3, 1, 9), "b": np.arange(6.0)}
    # maximise "margin" (= -a) subject to peak <= 2.5: smallest a, then any b <= 2.5 - a
    r = grid_search(_bowl, axes, "margin", maximize=True, constraints={"peak": ("<=", 2.5)})
    assert r.best["a"] == pytest.approx(1e-3)
    assert r.best["b"] <= 2.5 - 1e-3
    assert not r.feasible[r.metrics["peak"] > 2.5].any()
    r2 = grid_search(_bowl, axes, "cost", constraints={"peak": ("<", 0.0)})
    assert r2.best_index == -1 and r2.best == {}


def test_grid_search_validation():
    with pytest.raises(ParameterError, match="objective must be one of"):
        grid_search(_bowl, {"a": [1.0], "b": [1.0]}, "nope")
    with pytest.raises(ParameterError, match="an op in"):
        grid_search(_bowl, {"a": [1.0], "b": [1.0]}, "cost", constraints={"peak": ("=", 1)})
    with pytest.raises(ParameterError, match="a non-empty 1-D finite array"):
        grid_search(_bowl, {"a": [], "b": [1.0]}, "cost")


def test_disturbance_evaluator_equals_single_runs():
    # a batch of gain points gives each point's own simulation: same sup |e| and peak error as
    # run_pitch with the nominal-controller desired response (tolerance: round-off, 1e-9)
    from adaptflight.scenarios import get_scenario, run_pitch
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
    from adaptflight.scenarios.pitch_tuning import disturbance_evaluator

    pts = {
        "g1": np.array([1.0, 0.01]),
        "g2": np.array([1.0, 3.0]),
        "g3": np.ones(2),
        "g4": np.array([5.0, 0.5]),
    }
    out = disturbance_evaluator("S3")(pts)
    sc = get_scenario("S3").with_(desired="nominal")
    for i in range(2):
        g = tuple(float(pts[k][i]) for k in ("g1", "g2", "g3", "g4"))
        m = run_pitch(sc, pitch_controller(PitchDesign(scheme="mrac", gammas=g))).metrics
        assert out["e_inf"][i] == pytest.approx(m["observer_error_max_rad_s"], rel=1e-9)
        assert out["max_error_deg"][i] == pytest.approx(m["max_error_deg"], rel=1e-9)


def test_delay_margin_evaluator_equals_the_single_search():
    # per-point margins from one batch = simulated_delay_margin of each design (5 ms candidates)
    import math

    from adaptflight.analysis.delay_margin import simulated_delay_margin
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios import vehicle
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
    from adaptflight.scenarios.pitch_tuning import delay_margin_evaluator
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, SimConfig

    pts = {
        "g1": np.array([1.0, 10.0]),
        "g2": np.array([1.0, 10.0]),
        "g3": np.ones(2),
        "g4": np.array([5.0, 10.0]),
    }
    got = delay_margin_evaluator("mrac", "worst", max_extra=20)(pts)["tdm_s"]
    for i in range(2):
        g = tuple(float(pts[k][i]) for k in ("g1", "g2", "g3", "g4"))
        loop = Loop(
            plant=PitchAxisPlant(params=vehicle("worst")),
            controller=pitch_controller(PitchDesign(scheme="mrac", gammas=g), prefilter=False),
            reference=Step(amplitude=math.radians(10)),
        )
        ref = simulated_delay_margin(loop, SimConfig(t_end=40.0), max_extra_samples=20, subdivide=2)
        assert got[i] == pytest.approx(ref.margin, abs=1e-12)
