"""The batched sampled-data engine: the generic tick loop and the dispatch over execution paths.

Per controller tick ``k`` (``t_k = k / controller_rate``, integer counters throughout):

1. events scheduled at tick ``k`` are applied (disturbance steps, parameter changes, faults);
2. the plant output is measured (measurement delay line, then noise from the run's stream);
3. the controller steps (discrete, explicit state);
4. command path: saturation -> ``n``-sample delay line -> plant input, held over the period (ZOH);
5. signals are logged (every ``log_every`` ticks) and online metrics updated;
6. the plant advances one period (exactly if linear, RK4 substeps if not);
7. runs whose state is not finite or exceeds ``divergence_limit`` are marked and frozen; once
   every run of the batch has failed it stops (the later log rows stay NaN, and
   ``metadata["stopped_at"]`` says when), so a diverged run never costs its whole horizon.

Every array carries the batch axis first; one code path serves one run or ten thousand.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from adaptflight._random import run_streams
from adaptflight._threads import with_limited_blas
from adaptflight._versions import sim_versions
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.lti.discrete import DelayLine, saturate
from adaptflight.signals.events import event_ticks
from adaptflight.sim.config import SimConfig
from adaptflight.sim.loop import (
    NOISE_BLOCK,
    Loop,
    apply_tick_events,
    check_memory,
    reference_array,
    tick_groups,
)
from adaptflight.sim.paths import NotCovered, execution_paths
from adaptflight.sim.result import STATUS_DIVERGED, STATUS_NONFINITE, STATUS_OK, SimResult

__all__ = ["Loop", "check_memory", "simulate"]


def _mask(new, old, keep: np.ndarray, n_runs: int):
    """Where ``keep`` is False, keep ``old`` (freezes failed runs), recursing into dicts."""
    if isinstance(new, dict):
        return {k: _mask(v, old[k], keep, n_runs) if k in old else v for k, v in new.items()}
    if (
        isinstance(new, np.ndarray)
        and new.ndim >= 1
        and new.shape[0] == n_runs
        and isinstance(old, np.ndarray)
        and old.shape == new.shape
    ):
        return np.where(keep.reshape((-1,) + (1,) * (new.ndim - 1)), new, old)
    return new


@with_limited_blas
def simulate(
    loop: Loop,
    config: SimConfig,
    *,
    n_runs: int = 1,
    seed: int | None = None,
    run_ids: Sequence[int] | None = None,
    metrics: Sequence = (),
    keep_state: bool = False,
) -> SimResult:
    """Simulate ``n_runs`` closed loops in one batch.

    Parameters
    ----------
    loop : Loop
    config : SimConfig
    n_runs : int
        Batch size; per-run parameters of the plant must have this length.
    seed : int, optional
        Root of the per-run random streams (noise). Recorded in the metadata; when noise is on
        and ``seed`` is None a fresh seed is drawn and recorded.
    run_ids : sequence of int, optional
        Stream index of each run (default ``range(n_runs)``): a single run with
        ``run_ids=[i]`` reproduces run ``i`` of a batch exactly.
    metrics : sequence of online metrics
        Objects with ``name``, ``init(n_runs)``, ``update(state, k, t, signals)``,
        ``result(state)``; computed while running so memory stays bounded.
    keep_state : bool
        Keep the final explicit states in ``metadata["final_state"]`` (``plant``,
        ``controller``, ``command``, ``measurement``, ``d``, ``k``): the operating point of a
        linearisation (:mod:`adaptflight.analysis.frozen`).

    Returns
    -------
    SimResult
    """
    if not (isinstance(n_runs, int) and n_runs >= 1):
        raise ParameterError(describe("n_runs", "an integer >= 1", n_runs))
    run_ids = list(range(n_runs)) if run_ids is None else list(run_ids)
    if len(run_ids) != n_runs:
        raise DimensionError(describe("run_ids", f"of length n_runs = {n_runs}", len(run_ids)))
    plant, ctrl = loop.plant, loop.controller
    ts, n_ticks = config.ts, config.n_ticks
    # refuse before allocating: the tick grid and one reference channel per run at least
    check_memory(n_runs * n_ticks * 8 + n_ticks * 16, "the horizon and batch")
    why = None  # why no compiled path runs the whole loop (metadata under engine="auto")
    if config.engine != "numpy":
        reasons = []
        for path in execution_paths():
            plan = path.plan(loop, metrics, keep_state)
            if not isinstance(plan, NotCovered):
                return path.run(loop, config, plan, n_runs=n_runs, run_ids=run_ids, seed=seed,
                                metrics=metrics)  # fmt: skip
            reasons.append(f"{path.name}: {plan.reason}")
        why = "; ".join(reasons)
        if config.engine == "compiled":
            raise ParameterError(
                describe(
                    "engine",
                    f"'numpy' or 'auto' for this loop (not compiled: {why})",
                    config.engine,
                )  # fmt: skip
            )
    n_compiled = 0
    if config.engine != "numpy" and not keep_state:  # the per-axis augmentations, compiled
        from adaptflight.sim.compiled_parts import with_compiled_parts

        ctrl, n_compiled = with_compiled_parts(ctrl)
    t = np.arange(n_ticks) * ts
    r_all = reference_array(loop, t, n_runs)
    events = event_ticks(loop.events, config.controller_rate, n_ticks)

    ps = plant.init(n_runs, ts, config.substeps)
    cs = ctrl.init(n_runs)
    n_out, n_u = plant.n_outputs, plant.n_inputs
    cmd = DelayLine(loop.command.delay_samples + np.asarray(loop.command.extra_delay_samples), n_u)
    cmd_state = cmd.init(n_runs)
    meas = DelayLine(loop.measurement.delay_samples, n_out)
    meas_state = meas.init(n_runs)
    d = np.zeros((n_runs, plant.n_disturbances))
    std = np.broadcast_to(np.asarray(loop.measurement.noise_std, float), (n_out,))
    noisy = bool(np.any(std > 0))
    if noisy and seed is None:
        seed = int(np.random.SeedSequence().entropy % (2**63))
    gens = run_streams(seed, run_ids) if noisy else []
    noise = None

    status = np.full(n_runs, STATUS_OK, dtype=object)
    failed_at = np.full(n_runs, np.nan)
    active = np.ones(n_runs, dtype=bool)
    log_names = config.log
    logs: dict[str, np.ndarray] = {}
    n_log = (n_ticks + config.log_every - 1) // config.log_every
    mstates = [m.init(n_runs) for m in metrics]
    at_tick = dict(tick_groups(events))
    limit = config.divergence_limit
    stopped_at = None

    for k in range(n_ticks):
        if k in at_tick:
            ps, d = apply_tick_events(plant, ps, d, at_tick[k])
        y = plant.output(ps)
        meas_state, y_m = meas.step(meas_state, y)
        if noisy:
            j = k % NOISE_BLOCK
            if j == 0:
                m = min(NOISE_BLOCK, n_ticks - k)
                noise = np.stack([g.standard_normal((m, n_out)) for g in gens]) * std
            y_m = y_m + noise[:, j]
        r = (
            r_all[:, k]
            if r_all.shape[0] == n_runs
            else np.broadcast_to(r_all[0, k], (n_runs, r_all.shape[2]))
        )
        cs_new, u, extras = ctrl.step(cs, t[k], r, y_m)
        u_sat = saturate(u, loop.command.saturation)
        cmd_state, u_app = cmd.step(cmd_state, u_sat)
        sig = {
            "y": y,
            "y_meas": y_m,
            "r": r,
            "u": u_sat,
            "u_applied": u_app,
            "x": ps["x"],
            "d": d,
            **extras,
        }
        for mi, m in enumerate(metrics):
            mstates[mi] = m.update(mstates[mi], k, t[k], sig)
        if k % config.log_every == 0:
            row = k // config.log_every
            if not logs:
                names = [n for n in sig if log_names is None or n in log_names]
                width = sum(sig[n].shape[1] for n in names)
                check_memory(n_runs * n_log * width * 8, f"the logs ({width} channels)")
                logs = {n: np.full((n_runs, n_log, sig[n].shape[1]), np.nan) for n in names}
            for name, arr in logs.items():
                arr[:, row] = sig[name]
        ps_new = plant.advance(ps, u_app, d)
        x = ps_new["x"]
        # one reduction on the fast path; NaN fails the comparison too
        if not np.abs(x).max() <= limit:
            finite = np.isfinite(x).all(axis=1)
            big = finite & (np.abs(x) > limit).any(axis=1)
            bad = (~finite | big) & active
            status[bad & ~finite] = STATUS_NONFINITE
            status[bad & big] = STATUS_DIVERGED
            failed_at[bad] = t[k] + ts
            active = active & ~bad
        if not active.all():
            ps_new = _mask(ps_new, ps, active, n_runs)
            cs_new = _mask(cs_new, cs, active, n_runs)
            if not active.any():  # every run has failed: nothing left to simulate
                stopped_at = float(t[k] + ts)
                break
        ps, cs = ps_new, cs_new

    meta = {
        "config": config,
        "seed": seed,
        "run_ids": run_ids,
        "n_runs": n_runs,
        "compiled_parts": n_compiled,
        "versions": sim_versions(),
    }
    if why is not None:
        meta["engine_fallback"] = why
    if stopped_at is not None:  # the later log rows stay NaN
        meta["stopped_at"] = stopped_at
    if keep_state:
        meta["final_state"] = {
            "plant": ps, "controller": cs, "command": cmd_state, "measurement": meas_state,
            "d": d, "k": n_ticks, "r": r_all[:, -1] if r_all.shape[0] == n_runs else r_all[0, -1],
        }  # fmt: skip
    return SimResult(
        t=t[:: config.log_every],
        signals=logs,
        status=status.astype(str),
        failed_at=failed_at,
        metrics={m.name: m.result(s) for m, s in zip(metrics, mstates, strict=True)},
        metadata=meta,
    )
