"""The scenario protocol: what every scenario kind answers, so that the case runner, the memory
estimate and the command line call the scenario instead of switching on its type.

A scenario kind (``PitchScenario``, ``DC8Scenario``, ``RigScenario``, ``FullVehicleScenario``,
``AutopilotScenario``, ``LawExampleScenario``, or a user's own) is a validated, frozen dataclass
with:

* ``log_channels`` (class attribute) and ``log_ticks()``: an upper bound of what one case run
  logs, for the memory check before it runs;
* ``case_controller(design=None)``: the controller a case flies (the baseline without a
  design);
* ``case_run(design=None, controller=None) -> CaseRun``: run it to one outcome shape, the
  metrics (units in the keys), the result and the status of every loop of the run (its twin or
  nominal loop too). ``controller`` flies in place of ``case_controller(design)`` (e.g. the same
  design compiled to C); a kind that cannot swap its controller refuses one (ParameterError).

``refinements(design, factor)`` gives the overrides that run a case ``factor`` times finer in
its step (``run --check-rate``), or None when nothing in it depends on a step.

A kind that defines a Monte Carlo adds ``monte_carlo_reason()`` (None), ``batch_metric_keys``,
``sample(n, rng) -> vehicles`` (one signature for every kind: per-run parameters, arrays of
length ``n`` or ``(n, 3)``) and ``run_batch(design, vehicles) -> {metric: (n,), "status":
(n,)}``; :func:`monte_carlo_reason` answers for any scenario.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from adaptflight.errors import ParameterError, describe
from adaptflight.sim import SimResult

__all__ = ["CaseRun", "CaseScenario", "monte_carlo_reason", "refuse_controller"]


@dataclass(frozen=True)
class CaseRun:
    """One case run: ``metrics`` (name with unit -> value), the main ``result`` and the status
    arrays of every loop it ran (``statuses``: the run, its undisturbed twin or nominal loop)."""

    metrics: dict
    result: SimResult
    statuses: tuple

    @property
    def status(self) -> str:
        """``ok``, or the first status of a run that is not (a failed run has no metrics)."""
        return next((str(s) for st in self.statuses for s in st if s != "ok"), "ok")


@runtime_checkable
class CaseScenario(Protocol):
    """What a scenario kind implements (see the module docstring)."""

    log_channels: int

    def log_ticks(self) -> float: ...

    def case_controller(self, design=None): ...

    def case_run(self, design=None, controller=None) -> CaseRun: ...


def monte_carlo_reason(scenario) -> str | None:
    """None if ``scenario`` defines a Monte Carlo (``sample`` and ``run_batch``), else why not."""
    ask = getattr(scenario, "monte_carlo_reason", None)
    if ask is None:
        return f"a scenario kind with a Monte Carlo ({type(scenario).__name__} has none)"
    return ask()


def refuse_controller(controller, kind: str) -> None:
    """For a kind whose loop builds its own controller: a ``controller`` given to ``case_run``
    is refused, never ignored."""
    if controller is not None:
        raise ParameterError(
            describe(
                "controller", f"None: {kind} flies its own controller", type(controller).__name__
            )
        )
