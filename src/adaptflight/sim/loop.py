"""The rules every execution path of the engine shares: the loop's description, the reference
shaped per run, the events of a tick, the noise blocks and the memory check. The generic engine
(:mod:`adaptflight.sim.engine`) and the compiled paths (:mod:`adaptflight.sim.fused`,
:mod:`adaptflight.sim.fused_six_dof`) all take them from here, so they cannot drift apart.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from adaptflight.errors import DimensionError, ParameterError, ResourceLimitError, describe
from adaptflight.signals.events import DisturbanceStep
from adaptflight.sim.config import CommandPath, Measurement
from adaptflight.validate import MEMORY_LIMIT_ENV, memory_limit_bytes

__all__ = [
    "NOISE_BLOCK",
    "Loop",
    "apply_tick_events",
    "check_memory",
    "numba_available",
    "reference_array",
    "tick_groups",
]

#: Ticks of measurement noise drawn at a time (the engine and the compiled paths draw alike).
NOISE_BLOCK = 512


@dataclass(frozen=True, kw_only=True)
class Loop:
    """A closed loop: plant, controller, reference, command and measurement paths, events.

    Parameters
    ----------
    plant : object
        ``init(n_runs, ts, substeps)``, ``output(state)``, ``advance(state, u, d)``,
        ``apply_event``;
        attributes ``n_inputs``, ``n_disturbances``, ``n_outputs``.
    controller : object
        ``init(n_runs)``, ``step(state, t, r, y) -> (state, u, extras)``.
    reference : callable
        ``r(t)`` for the array of tick times; returns shape ``(n_ticks,)``, ``(n_ticks, n_r)``
        or per run ``(n_runs, n_ticks[, n_r])``.
    command, measurement : CommandPath, Measurement
    events : sequence of events
    """

    plant: object
    controller: object
    reference: Callable[[np.ndarray], np.ndarray]
    command: CommandPath = field(default_factory=CommandPath)
    measurement: Measurement = field(default_factory=Measurement)
    events: Sequence = ()


def reference_array(loop: Loop, t: np.ndarray, n_runs: int) -> np.ndarray:
    """The loop's reference at the tick times ``t``, shaped ``(n_runs, n_ticks, n_r)``; a
    DimensionError for any other shape, a ParameterError for non-finite values."""
    r = np.asarray(loop.reference(t), dtype=float)
    n = t.size
    if r.shape == (n,):
        r = r[None, :, None]
    elif r.ndim == 2 and r.shape[0] == n:
        r = r[None]
    elif r.shape == (n_runs, n):
        r = r[:, :, None]
    elif not (r.ndim == 3 and r.shape[:2] == (n_runs, n)):
        raise DimensionError(
            describe(
                "reference(t)", f"of shape ({n},), ({n}, n_r) or ({n_runs}, {n}[, n_r])", r.shape
            )
        )
    if not np.all(np.isfinite(r)):
        raise ParameterError(describe("reference(t)", "finite", "NaN or inf values"))
    return r


def apply_tick_events(plant, ps: dict, d: np.ndarray, evs) -> tuple[dict, np.ndarray]:
    """The events of one tick, in order: a :class:`DisturbanceStep` adds to the disturbance
    input ``d`` ``(n_runs, q)`` (a new array), any other event goes to ``plant.apply_event``.
    Returns the new plant state and ``d``. The engine and the compiled paths' event segments
    both apply events through this."""
    for ev in evs:
        if isinstance(ev, DisturbanceStep):
            if not 0 <= ev.channel < d.shape[1]:
                raise ParameterError(
                    describe("DisturbanceStep.channel", f"in [0, {d.shape[1]})", ev.channel)
                )
            d = d.copy()
            d[:, ev.channel] += np.broadcast_to(np.asarray(ev.value, float), (d.shape[0],))
        else:
            ps = plant.apply_event(ps, ev)
    return ps, d


def tick_groups(events):
    """``[(k, [events at tick k]), ...]`` of :func:`event_ticks`' sorted ``(k, event)`` list."""
    groups = []
    for k, ev in events:
        if groups and groups[-1][0] == k:
            groups[-1][1].append(ev)
        else:
            groups.append((k, [ev]))
    return groups


def check_memory(n_bytes: float, what: str) -> None:
    """Refuse an allocation over :func:`~adaptflight.validate.memory_limit_bytes`.

    Raises ResourceLimitError naming the estimate, the limit and how to change it, so an absurd
    horizon or batch fails at once instead of exhausting the machine's memory.
    """
    limit = memory_limit_bytes()
    if n_bytes > limit:
        raise ResourceLimitError(
            f"estimated memory of {what} is {n_bytes / 2**30:.3g} GiB, over the limit of "
            f"{limit / 2**30:.3g} GiB ({MEMORY_LIMIT_ENV}); shorten t_end, log fewer signals "
            "(SimConfig.log, log_every) or split the batch"
        )


def numba_available() -> bool:
    """True if numba imports (the compiled paths need it; without it every loop runs generic)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True
