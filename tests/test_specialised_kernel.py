"""The linear-plant loop's kernel specialised to a loop's sizes and modes (issue 15) is the same
controller as the generic kernel: one source, so every signal and metric must agree to round-off
(the same operations in the same order; the tolerance 1e-12 is the suite's equal-path bound)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptflight.errors import ParameterError
from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
from adaptflight.sim import _lti_kernel as kern
from adaptflight.sim import fused


def _capture_args(monkeypatch, run):
    """The kernel arguments of the one batch ``run()`` simulates."""
    seen = []
    real = fused._kernel_for

    def spy(k, args, run_ticks):
        seen.append(args)
        return real(k, args, run_ticks)

    monkeypatch.setattr(fused, "_kernel_for", spy)
    run()
    monkeypatch.undo()
    assert len(seen) == 1
    return seen[0]


def _both(monkeypatch, run):
    """``run()`` on the generic kernel and on the specialised one (``ADAPTFLIGHT_SPECIALISE``)."""
    out = {}
    for mode in ("never", "always"):
        monkeypatch.setenv("ADAPTFLIGHT_SPECIALISE", mode)
        out[mode] = run()
    monkeypatch.delenv("ADAPTFLIGHT_SPECIALISE")
    return out["never"], out["always"]


def test_campaign_shape_same_on_the_specialised_kernel(monkeypatch):
    # the 10k campaign's shape (S4, MRAC, uncertain vehicles, twins, online metrics), 30 runs
    from adaptflight.scenarios import get_scenario, run_pitch_batch, sample_vehicles

    sc = get_scenario("S4")
    ctrl = pitch_controller(PitchDesign(scheme="mrac"))
    veh = sample_vehicles(np.random.default_rng(3), 30, sc.vehicle)
    n_before = len(kern._SPECIALISED)
    a, b = _both(monkeypatch, lambda: run_pitch_batch(sc, ctrl, veh))
    assert len(kern._SPECIALISED) >= max(n_before, 1)  # a specialised kernel was built and run
    assert list(a["status"]) == list(b["status"])
    for k in ("reaction_time_s", "max_error_deg", "mean_error_deg", "observer_error_max_rad_s"):
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-12, err_msg=k)
    assert np.all(np.isfinite(a["max_error_deg"])) and np.nanmax(a["max_error_deg"]) > 0.1


def test_logged_l1_loop_same_on_the_specialised_kernel(monkeypatch):
    # every logged signal of an L1 loop with per-run command delays (the delay rings, the
    # actuator model, the filter state and the logs all run in the specialised code)
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios.pitch import vehicle
    from adaptflight.signals import Step
    from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

    loop = Loop(
        plant=PitchAxisPlant(params=vehicle("worst")),
        controller=pitch_controller(PitchDesign(scheme="l1")),
        reference=Step(amplitude=math.radians(10.0)),
        command=CommandPath(delay_samples=1, extra_delay_samples=np.array([0, 2, 5])),
    )
    cfg = SimConfig(t_end=3.0, engine="compiled")
    a, b = _both(monkeypatch, lambda: simulate(loop, cfg, n_runs=3))
    assert list(a.status) == list(b.status) == ["ok"] * 3
    assert set(a.signals) == set(b.signals) and "x_hat" in a.signals
    for k in a.signals:
        x = a[k]
        assert np.max(np.abs(b[k] - x)) <= 1e-12 * max(1.0, np.max(np.abs(x))), k


def test_the_size_rule_and_its_override(monkeypatch):
    # generic below SPECIALISE_RUN_TICKS run-ticks, specialised from it; the override wins
    from adaptflight.scenarios import get_scenario, run_pitch_batch, sample_vehicles

    sc = get_scenario("S4")
    ctrl = pitch_controller(PitchDesign(scheme="mrac"))
    veh = sample_vehicles(np.random.default_rng(1), 2, sc.vehicle)
    args = _capture_args(monkeypatch, lambda: run_pitch_batch(sc, ctrl, veh))
    big = int(fused.SPECIALISE_RUN_TICKS)
    spec = kern.spec_of(args)
    assert spec[kern.SPEC_FIELDS.index("kind")] == kern.KIND_MRAC
    assert spec[kern.SPEC_FIELDS.index("n")] == args[kern._ARG_NAMES.index("x0")].shape[1]
    monkeypatch.delenv("ADAPTFLIGHT_SPECIALISE", raising=False)
    assert fused._kernel_for(kern, args, big - 1) is kern.lti_loop
    assert fused._kernel_for(kern, args, big) is kern.specialised(spec)  # built, not yet run
    monkeypatch.setenv("ADAPTFLIGHT_SPECIALISE", "never")
    assert fused._kernel_for(kern, args, 10 * big) is kern.lti_loop
    monkeypatch.setenv("ADAPTFLIGHT_SPECIALISE", "always")
    assert fused._kernel_for(kern, args, 1) is kern.specialised(spec)


def test_a_bad_override_is_refused_by_name(monkeypatch):
    monkeypatch.setenv("ADAPTFLIGHT_SPECIALISE", "sometimes")
    with pytest.raises(
        ParameterError, match=r"ADAPTFLIGHT_SPECIALISE must be one of .*'sometimes'"
    ):
        fused._kernel_for(kern, (), 1)
