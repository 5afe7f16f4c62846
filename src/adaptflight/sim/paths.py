"""The engine's execution paths: :func:`~adaptflight.sim.simulate` is a dispatcher over them.

An execution path is an object with a ``name``, a ``plan(loop, metrics, keep_state)`` that
returns what its ``run`` needs of the loop or :class:`NotCovered` with the reason, and a
``run(loop, config, plan, *, n_runs, run_ids, seed, metrics) -> SimResult`` that returns what
the generic path would (to round-off). Under ``engine="auto"`` the first path whose plan covers
the loop runs it; when none does, the generic numpy tick loop runs it and the result's
``metadata["engine_fallback"]`` says why each path declined. ``engine="compiled"`` refuses a
loop no path covers, with those reasons.

The built-in paths (the compiled linear-plant loop, :mod:`adaptflight.sim.fused`, and the
compiled full vehicle, :mod:`adaptflight.sim.fused_six_dof`) are imported on first use, so
importing the engine compiles nothing. :func:`register_path` adds another path ahead of them.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["FunctionPath", "NotCovered", "execution_paths", "register_path"]


@dataclass(frozen=True)
class NotCovered:
    """A path's answer for a loop it does not run: the reason, in words."""

    reason: str


@dataclass(frozen=True)
class FunctionPath:
    """An execution path made of two functions: ``plan_fn(loop, metrics, keep_state)`` (a plan
    or :class:`NotCovered`) and ``run_fn(loop, config, plan, *, n_runs, run_ids, seed,
    metrics)``."""

    name: str
    plan_fn: object
    run_fn: object

    def plan(self, loop, metrics=(), keep_state=False):
        return self.plan_fn(loop, metrics, keep_state)

    def run(self, loop, config, plan, **kw):
        return self.run_fn(loop, config, plan, **kw)


#: The built-in compiled paths, in the order they are asked: "module:attribute".
_BUILTIN = ("adaptflight.sim.fused:LINEAR_PLANT", "adaptflight.sim.fused_six_dof:SIX_DOF")
_registered: list = []


def register_path(path) -> None:
    """Ask ``path`` first, before the built-in paths (it must have ``name``, ``plan`` and
    ``run``; see the module docstring)."""
    for attr in ("name", "plan", "run"):
        if not hasattr(path, attr):
            from adaptflight.errors import ParameterError, describe

            raise ParameterError(describe("path", f"an execution path with {attr!r}", path))
    _registered.insert(0, path)


def execution_paths() -> list:
    """The compiled paths in the order the engine asks them (registered ones first)."""
    paths = list(_registered)
    for spec in _BUILTIN:
        module, attr = spec.split(":")
        paths.append(getattr(importlib.import_module(module), attr))
    return paths
