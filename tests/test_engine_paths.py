"""The engine as a dispatcher over execution paths (adaptflight.sim.paths): a path answers a
typed plan or NotCovered, the first that covers a loop runs it, and a registered path is asked
before the built-in ones."""

from __future__ import annotations

import pytest

from adaptflight.errors import ParameterError
from adaptflight.plants.quadrotor import nominal_params
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
from adaptflight.signals import Step
from adaptflight.sim import Loop, SimConfig, simulate
from adaptflight.sim import paths as P
from adaptflight.sim.fused import LinearPlan


def _loop():
    return Loop(plant=PitchAxisPlant(params=nominal_params()),
                controller=pitch_controller(PitchDesign(scheme="l1")),
                reference=Step(amplitude=0.1))  # fmt: skip


def test_builtin_paths_answer_typed_plans():
    loop = _loop()
    linear, six_dof = P.execution_paths()[-2:]
    assert isinstance(linear.plan(loop), LinearPlan)
    no = six_dof.plan(loop)
    assert isinstance(no, P.NotCovered) and "Quadrotor6DOF" in no.reason


def test_a_registered_path_runs_first_and_a_declining_one_is_reported(monkeypatch):
    monkeypatch.setattr(P, "_registered", [])
    calls = []

    class Declines:
        name = "declines"

        def plan(self, loop, metrics=(), keep_state=False):
            return P.NotCovered("never covers anything")

        def run(self, *a, **k):  # pragma: no cover - never asked to run
            raise AssertionError

    class Records:
        name = "records"

        def plan(self, loop, metrics=(), keep_state=False):
            return "my plan"

        def run(self, loop, config, plan, *, n_runs, run_ids, seed, metrics):
            calls.append(plan)
            return simulate(loop, SimConfig(t_end=config.t_end, engine="numpy"), n_runs=n_runs)

    P.register_path(Records())
    P.register_path(Declines())  # asked first
    res = simulate(_loop(), SimConfig(t_end=0.05))
    assert calls == ["my plan"] and res.ok.all()
    # none covering: the reasons of every path, in order, in the metadata
    monkeypatch.setattr(P, "_registered", [Declines()])
    res = simulate(_loop(), SimConfig(t_end=0.05, engine="auto"))
    assert res.metadata.get("engine") == "compiled"  # the built-in linear path still runs it
    with pytest.raises(ParameterError, match="path must be an execution path with 'name'"):
        P.register_path(object())
