"""Executing a campaign: shards in-process (batched) or on a Dask cluster, Parquet results, resume.

Layout of the output directory::

    manifest.json          configuration, its SHA-256, the seed, package versions, shard states
    shard-00000.parquet    one row per run: run_id, shard, sampled parameters or swept settings,
    shard-00001.parquet    metrics (units in the names) and status
    ...

A shard is a pure function of (configuration, shard index), written atomically (temporary file,
then rename) and recorded in the manifest only when complete; so an interrupted campaign resumes
where it stopped (``resume=True``) and its result equals an uninterrupted run. A run that fails
numerically is a row with its status, never a lost campaign.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from adaptflight._versions import package_versions
from adaptflight.campaigns.config import CampaignConfig
from adaptflight.scenarios.cases import PITCH_METRIC_KEYS, ConfigError, run_case, with_overrides
from adaptflight.scenarios.pitch import run_pitch_batch, sample_vehicles
from adaptflight.scenarios.pitch_designs import pitch_controller

__all__ = ["CampaignResult", "load_results", "run_campaign", "run_shard"]

# the disturbance metrics of run_pitch_batch, under their unit-keyed names
_METRICS = {
    k: PITCH_METRIC_KEYS[k]
    for k in ("reaction_time", "max_error", "average_error", "observer_error_max")
}


# numerical failures a run may raise outside the engine's per-run status (e.g. a singular
# matrix); programming errors (TypeError, KeyError, ...) still stop the campaign loudly
_RUN_ERRORS = (ArithmeticError, ValueError, np.linalg.LinAlgError)


def _shard_rng(cfg: CampaignConfig, shard: int) -> np.random.Generator:
    # child `shard` of SeedSequence(seed): independent of how many shards run, or where
    return np.random.default_rng(np.random.SeedSequence(cfg.seed, spawn_key=(shard,)))


def run_shard(cfg: CampaignConfig, shard: int) -> pa.Table:
    """The rows of shard ``shard`` (a pure function: same inputs, same table)."""
    start = shard * cfg.shard_size
    stop = min(start + cfg.shard_size, cfg.n_runs)
    if not 0 <= start < stop:
        raise ConfigError(f"shard: value {shard!r} is invalid (0 <= shard < {cfg.n_shards})")
    case = cfg.base_case()
    cols: dict[str, object] = {
        "run_id": np.arange(start, stop, dtype=np.int64),
        "shard": np.full(stop - start, shard, dtype=np.int64),
    }
    if cfg.kind == "monte_carlo":
        n = stop - start
        veh = sample_vehicles(_shard_rng(cfg, shard), n, case.scenario.vehicle)
        ctrl = pitch_controller(case.design, prefilter=case.scenario.prefilter,
                                u_sat=case.scenario.u_sat)  # fmt: skip
        try:
            met = run_pitch_batch(case.scenario, ctrl, veh)
        except _RUN_ERRORS as exc:  # the shard's rows record the failure; the campaign goes on
            met = {k: np.full(n, np.nan) for k in _METRICS}
            met["status"] = np.full(n, f"error: {type(exc).__name__}: {exc}"[:200])
        cols.update({f"vehicle_{k}": v for k, v in veh.items()})
        cols.update({_METRICS[k]: met[k] for k in _METRICS})
        cols["status"] = met["status"]
    else:
        points = cfg.points()[start:stop]
        rows = []
        for p in points:
            try:
                res = run_case(with_overrides(case, p))
                rows.append((p, res.metrics, res.status))
            except _RUN_ERRORS as exc:  # one failed point is a row, not a lost campaign
                rows.append((p, {}, f"error: {type(exc).__name__}: {exc}"[:200]))
        for key in cfg.sweep:
            cols[key] = [p[key] for p, _, _ in rows]
        names = sorted({k for _, m, _ in rows for k, v in m.items() if np.isscalar(v)})
        for k in names:
            cols[k] = np.array([m.get(k, np.nan) for _, m, _ in rows], dtype=float)
        cols["status"] = [s for _, _, s in rows]
    return pa.table(cols)


class CampaignResult:
    """The output directory of a campaign: ``manifest`` and ``table()``."""

    def __init__(self, out: Path):
        self.out = Path(out)
        self.manifest = json.loads((self.out / "manifest.json").read_text())

    def table(self) -> pa.Table:
        return load_results(self.out)

    @property
    def complete(self) -> bool:
        return all(s["state"] == "done" for s in self.manifest["shards"])


def load_results(out: str | Path) -> pa.Table:
    """All complete shards of a campaign, sorted by ``run_id``."""
    out = Path(out)
    man = json.loads((out / "manifest.json").read_text())
    parts = [pq.read_table(out / s["file"]) for s in man["shards"] if s["state"] == "done"]
    if not parts:
        raise ConfigError(f"{out}: no complete shard yet")
    return pa.concat_tables(parts).sort_by("run_id")


def _write_manifest(out: Path, man: dict) -> None:
    tmp = out / "manifest.json.tmp"
    tmp.write_text(json.dumps(man, indent=2))
    os.replace(tmp, out / "manifest.json")


def _write_shard(out: Path, shard: int, table: pa.Table) -> str:
    name = f"shard-{shard:05d}.parquet"
    tmp = out / f".{name}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, out / name)
    return name


def _shard_task(cfg_dict: dict, shard: int) -> pa.Table:
    # module-level and fed plain data, so Dask can ship it to any worker
    return run_shard(CampaignConfig(**cfg_dict), shard)


def run_campaign(
    cfg: CampaignConfig,
    out: str | Path,
    *,
    resume: bool = False,
    scheduler: str | None = None,
    progress: bool = False,
    max_shards: int | None = None,
) -> CampaignResult:
    """Run (or resume) ``cfg`` into the directory ``out``.

    Parameters
    ----------
    cfg : CampaignConfig
    out : path
        Output directory; if it already holds a campaign, ``resume=True`` is required and its
        configuration must be the same (SHA-256), so no result is ever overwritten.
    resume : bool
        Skip the shards already done.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``); default: in-process.
    progress : bool
        Progress bar (rich) on the terminal.
    max_shards : int, optional
        Stop after this many new shards (a partial run that ``resume`` completes).
    """
    out = Path(out)
    man_path = out / "manifest.json"
    if man_path.exists():
        man = json.loads(man_path.read_text())
        if not resume:
            raise ConfigError(
                f"{out}: holds a campaign already; pass --resume to continue it (nothing was run)"
            )
        if man["config_sha256"] != cfg.digest:
            raise ConfigError(
                f"{out}: holds a different campaign (configuration SHA-256 "
                f"{man['config_sha256'][:12]} != {cfg.digest[:12]}); nothing was run"
            )
    else:
        out.mkdir(parents=True, exist_ok=True)
        man = {
            "config": cfg.as_dict(),
            "config_sha256": cfg.digest,
            "seed": cfg.seed,
            "seeding": "shard i uses numpy SeedSequence(seed, spawn_key=(i,))",
            "versions": package_versions(),
            "n_runs": cfg.n_runs,
            "shards": [
                {"index": i, "file": f"shard-{i:05d}.parquet", "state": "pending"}
                for i in range(cfg.n_shards)
            ],
        }
        _write_manifest(out, man)
    todo = [s["index"] for s in man["shards"] if s["state"] != "done"]
    if max_shards is not None:
        todo = todo[:max_shards]
    bar = task = None
    if progress and todo:
        from rich.progress import Progress

        bar = Progress(transient=True)
        task = bar.add_task(cfg.name, total=len(todo))
        bar.start()

    def record(i: int, table: pa.Table) -> None:
        name = _write_shard(out, i, table)
        st = table.column("status").to_pylist()
        man["shards"][i].update(
            state="done", file=name, rows=table.num_rows, failed=sum(s != "ok" for s in st)
        )
        _write_manifest(out, man)
        if bar is not None:
            bar.update(task, advance=1)

    try:
        if scheduler is None:
            for i in todo:
                record(i, run_shard(cfg, i))
        else:
            from distributed import Client, as_completed

            with Client(scheduler) as client:
                futs = {client.submit(_shard_task, cfg.as_dict(), i, pure=False): i for i in todo}
                for fut in as_completed(futs):
                    record(futs[fut], fut.result())
    finally:
        if bar is not None:
            bar.stop()
    return CampaignResult(out)
