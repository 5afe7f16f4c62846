"""Executing a campaign: shards in-process (batched) or on a Dask cluster, Parquet results, resume.

Layout of the output directory::

    manifest.json          configuration, its SHA-256, the seed, package versions, shard states
    shard-00000.parquet    one row per run: run_id, shard, sampled parameters or swept settings,
    shard-00001.parquet    metrics (units in the names) and status
    ...

A shard is a pure function of (configuration, shard index), written atomically (a temporary file
with a unique name, then rename) and recorded in the manifest with its SHA-256 only when complete;
so an interrupted campaign resumes where it stopped (``resume=True``) and its result equals an
uninterrupted run. A run that fails numerically is a row with its status, never a lost campaign.

Safety: the directory is locked (``.campaign.lock``, :mod:`filelock`) for the whole run, so two
campaigns never mix shards under one manifest; on resume every shard marked done is verified
(present, readable, checksum) and recomputed if it is not, and a missing or damaged manifest is
rebuilt from the configuration and the intact shards. A full disk or any other write failure
stops the campaign with a clear error; what was done stays done and ``--resume`` continues.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from filelock import FileLock, Timeout

from adaptflight._versions import package_versions
from adaptflight.campaigns.config import CampaignConfig
from adaptflight.errors import ResourceLimitError
from adaptflight.scenarios.cases import ConfigError, run_case, with_overrides

__all__ = [
    "CampaignError",
    "CampaignResult",
    "check_scheduler_address",
    "load_results",
    "run_campaign",
    "run_shard",
]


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
    if cfg.kind == "monte_carlo":  # the scenario's own sampling and batch (scenarios.outcome)
        n = stop - start
        sc = case.scenario
        keys = tuple(sc.batch_metric_keys)
        veh = sc.sample(n, _shard_rng(cfg, shard))
        try:
            met = sc.run_batch(case.design, veh)
        except ResourceLimitError:
            raise
        except _RUN_ERRORS as exc:  # the shard's rows record the failure; the campaign goes on
            met = {k: np.full(n, np.nan) for k in keys}
            met["status"] = np.full(n, f"error: {type(exc).__name__}: {exc}"[:200])
        for k, v in veh.items():
            v = np.asarray(v)
            if v.ndim == 2:
                for j, ax in enumerate("xyz"):
                    cols[f"vehicle_{k}_{ax}"] = v[:, j]
            else:
                cols[f"vehicle_{k}"] = v
        cols.update({k: met[k] for k in keys})
        cols["status"] = met["status"]
    else:
        points = cfg.points(start, stop)
        rows = []
        for p in points:
            try:
                res = run_case(with_overrides(case, p))
                rows.append((p, res.metrics, res.status))
            except ResourceLimitError:
                raise
            except _RUN_ERRORS as exc:  # one failed point is a row, not a lost campaign
                rows.append((p, {}, f"error: {type(exc).__name__}: {exc}"[:200]))
        for key in cfg.sweep:
            cols[key] = [p[key] for p, _, _ in rows]
        names = sorted({k for _, m, _ in rows for k, v in m.items() if np.isscalar(v)})
        for k in names:
            cols[k] = np.array([m.get(k, np.nan) for _, m, _ in rows], dtype=float)
        cols["status"] = [s for _, _, s in rows]
    return pa.table(cols)


class CampaignError(ConfigError):
    """A campaign that cannot run or continue (locked directory, failed write, bad address)."""


class CampaignResult:
    """The output directory of a campaign: ``manifest``, ``table()`` and ``to_pandas()``."""

    def __init__(self, out: Path):
        self.out = Path(out)
        self.manifest = _read_manifest(self.out)
        if self.manifest is None:
            raise CampaignError(f"{self.out}: no readable manifest.json")

    def table(self) -> pa.Table:
        """Every complete shard, sorted by ``run_id`` (a pyarrow Table)."""
        return load_results(self.out)

    def to_pandas(self):
        """The same rows as a pandas DataFrame (needs the ``pandas`` extra)."""
        try:
            import pandas  # noqa: F401
        except ImportError:
            raise CampaignError(
                "to_pandas needs pandas: pip install 'adaptflight[pandas]' "
                "(or read the pyarrow table: CampaignResult.table())"
            ) from None
        return self.table().to_pandas()

    @property
    def complete(self) -> bool:
        """Every shard done and their rows cover every run of the campaign."""
        shards = self.manifest["shards"]
        rows = sum(s.get("rows", 0) for s in shards if s["state"] == "done")
        return all(s["state"] == "done" for s in shards) and rows == self.manifest["n_runs"]

    def summary(self) -> dict:
        """Per metric, mean and max over the runs whose status is ``ok`` only, with the counts:
        ``{"runs", "ok", "failed", "metrics": {name: {"mean", "max", "n"}}}``."""
        tab = self.table()
        status = np.asarray(tab.column("status").to_pylist(), dtype=object)
        ok = status == "ok"
        out = {"runs": int(status.size), "ok": int(ok.sum()), "failed": int((~ok).sum())}
        met = {}
        for col in tab.column_names:
            if col.endswith(("_s", "_deg", "_rad_s", "_m", "_pct", "_deg2", "_l2")) and (
                pa.types.is_floating(tab.schema.field(col).type)
            ):
                v = tab.column(col).to_numpy(zero_copy_only=False)[ok]
                v = v[np.isfinite(v)]
                met[col] = {
                    "mean": float(v.mean()) if v.size else None,
                    "max": float(v.max()) if v.size else None,
                    "n": int(v.size),
                }
        out["metrics"] = met
        return out


def load_results(out: str | Path) -> pa.Table:
    """All complete shards of a campaign, sorted by ``run_id``."""
    out = Path(out)
    man = _read_manifest(out)
    if man is None:
        raise CampaignError(
            f"{out}: no readable manifest.json (missing or damaged; run the campaign again with "
            "--resume to rebuild it from its shards)"
        )
    parts = [pq.read_table(out / s["file"]) for s in man["shards"] if s["state"] == "done"]
    if not parts:
        raise ConfigError(f"{out}: no complete shard yet")
    return pa.concat_tables(parts).sort_by("run_id")


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _atomic_write(path: Path, write) -> None:
    """``write(tmp_path)`` into a uniquely named temporary file beside ``path``, then rename:
    a crash or a full disk leaves the old file (or none), never half of a new one."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _write_manifest(out: Path, man: dict) -> None:
    _atomic_write(out / "manifest.json", lambda p: p.write_text(json.dumps(man, indent=2)))


@functools.lru_cache(maxsize=1)
def _manifest_model():
    """The manifest's schema: ``n_runs`` an integer >= 1; ``shards`` a non-empty list of tables,
    each with its ``index``, ``file`` and ``state`` (pending or done), a done shard with its
    ``rows``, ``sha256`` and ``failed``; the other keys (config, digest...) as written."""
    from typing import Annotated, Literal

    from pydantic import ConfigDict, Field, model_validator

    from adaptflight.schema import FileModel, Text

    Count = Annotated[int, Field(strict=True, ge=0)]

    class Shard(FileModel):
        model_config = ConfigDict(extra="allow", frozen=True)
        index: Count
        file: Text
        state: Literal["pending", "done"]
        rows: Count | None = None
        sha256: Text | None = None
        failed: Count | None = None

        @model_validator(mode="after")
        def _done_has_its_record(self):
            if self.state == "done" and None in (self.rows, self.sha256, self.failed):
                raise ValueError("is done but lacks rows, sha256 or failed")
            return self

    class Manifest(FileModel):
        model_config = ConfigDict(extra="allow", frozen=True)
        n_runs: Annotated[int, Field(strict=True, ge=1)]
        shards: Annotated[list[Shard], Field(min_length=1)]

    return Manifest


def _manifest_problem(man) -> str | None:
    """Why ``man`` is not a campaign manifest (its schema, :func:`_manifest_model`, then the
    shards' order and count), or None."""
    import pydantic

    from adaptflight.schema import first_error

    if not isinstance(man, dict):
        return "it is not a JSON table"
    try:
        m = _manifest_model().model_validate(man)
    except pydantic.ValidationError as exc:
        return first_error(exc, _manifest_model())[:200]
    n, shards = m.n_runs, m.shards
    size = man.get("config", {}).get("shard_size") if isinstance(man.get("config"), dict) else None
    if isinstance(size, int) and size >= 1 and len(shards) != -(-n // size):
        return f"shards must have {-(-n // size)} entries ({n} runs of {size}); got {len(shards)}"
    for i, e in enumerate(shards):
        if e.index != i:
            return f"shards[{i}] must have index {i}; got {e.index}"
    return None


def _read_manifest(out: Path) -> dict | None:
    """The manifest, or None if it is missing, truncated or not a campaign manifest (checked
    against its schema, :func:`_manifest_problem`: a hand-damaged one is healed on --resume)."""
    try:
        man = json.loads((out / "manifest.json").read_text())
    except (OSError, ValueError):
        return None
    return None if _manifest_problem(man) is not None else man


def _write_shard(out: Path, shard: int, table: pa.Table) -> tuple[str, str]:
    name = f"shard-{shard:05d}.parquet"
    _atomic_write(out / name, lambda p: pq.write_table(table, p))
    return name, _sha256(out / name)


def _shard_intact(out: Path, entry: dict) -> bool:
    """A done shard is present, has the recorded checksum and reads as Parquet."""
    path = out / entry.get("file", "")
    try:
        if not path.is_file() or _sha256(path) != entry.get("sha256"):
            return False
        return pq.read_metadata(path).num_rows == entry.get("rows")
    except (OSError, pa.ArrowException):
        return False


def _new_manifest(cfg: CampaignConfig) -> dict:
    return {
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


def _shard_task(cfg_dict: dict, shard: int) -> pa.Table:
    # module-level and fed plain data, so Dask can ship it to any worker
    return run_shard(CampaignConfig(**cfg_dict), shard)


_ADDRESS = re.compile(r"(tcp|tls|inproc|ucx|ws|wss)://[A-Za-z0-9._\-\[\]:]+(:[0-9]{1,5})?/?")


def check_scheduler_address(address: str) -> str:
    """A Dask scheduler address ``tcp://host:port`` (also tls, inproc, ucx, ws, wss).

    Checked before anything connects or runs; the port must be in [1, 65535].
    """
    if not (isinstance(address, str) and _ADDRESS.fullmatch(address)):
        raise CampaignError(
            f"--scheduler: value {address!r} is invalid (a Dask address such as "
            "tcp://127.0.0.1:8786)"
        )
    port = address.rstrip("/").rsplit(":", 1)[-1]
    if address.startswith(("tcp", "tls")) and (not port.isdigit() or not 1 <= int(port) <= 65535):
        raise CampaignError(f"--scheduler: value {address!r} is invalid (port in [1, 65535])")
    return address


def _prepare(cfg: CampaignConfig, out: Path, resume: bool) -> tuple[dict, list[str]]:
    """The manifest to continue from and what was repaired (the caller holds the lock)."""
    repaired = []
    man_path = out / "manifest.json"
    if man_path.exists():
        man = _read_manifest(out)
        if not resume:
            raise CampaignError(
                f"{out}: holds a campaign already; pass --resume to continue it (nothing was run)"
            )
        if man is not None and len(man["shards"]) != cfg.n_shards:
            man = None  # a manifest of another shape than this configuration: rebuild it
        if man is None:  # truncated or damaged: rebuild it, then adopt the intact shards
            man = _new_manifest(cfg)
            repaired.append("manifest.json was unreadable: rebuilt from the configuration")
            for entry in man["shards"]:
                path = out / entry["file"]
                if path.is_file():
                    try:
                        tab = pq.read_table(path)
                        ok = (
                            tab.num_rows > 0
                            and "status" in tab.column_names
                            and tab.column("shard").to_pylist()[0] == entry["index"]
                        )
                    except (OSError, pa.ArrowException, KeyError):
                        ok = False
                    if ok:
                        st = tab.column("status").to_pylist()
                        entry.update(state="done", rows=tab.num_rows, sha256=_sha256(path),
                                     failed=sum(s != "ok" for s in st))  # fmt: skip
            _write_manifest(out, man)
        elif man.get("config_sha256") != cfg.digest:
            raise CampaignError(
                f"{out}: holds a different campaign (configuration SHA-256 "
                f"{str(man.get('config_sha256'))[:12]} != {cfg.digest[:12]}); nothing was run"
            )
        for entry in man["shards"]:
            if entry["state"] == "done" and not _shard_intact(out, entry):
                repaired.append(f"{entry['file']} was missing, truncated or corrupt: recomputed")
                entry.update(state="pending")
                entry.pop("sha256", None)
    else:
        if out.exists() and not out.is_dir():
            raise CampaignError(f"{out}: exists and is not a directory")
        man = _new_manifest(cfg)
        _write_manifest(out, man)
    return man, repaired


def run_campaign(
    cfg: CampaignConfig,
    out: str | Path,
    *,
    resume: bool = False,
    scheduler: str | None = None,
    progress: bool = False,
    max_shards: int | None = None,
    lock_timeout: float = 0.0,
) -> CampaignResult:
    """Run (or resume) ``cfg`` into the directory ``out``.

    Parameters
    ----------
    cfg : CampaignConfig
    out : path
        Output directory; if it already holds a campaign, ``resume=True`` is required and its
        configuration must be the same (SHA-256), so no result is ever overwritten.
    resume : bool
        Skip the shards already done (after verifying them; damaged ones are recomputed).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``); default: in-process.
    progress : bool
        Progress bar (rich) on stderr.
    max_shards : int, optional
        Stop after this many new shards (>= 1; a partial run that ``resume`` completes).
    lock_timeout : float
        Seconds to wait for another campaign holding ``out`` (default: refuse at once).

    Raises
    ------
    CampaignError
        ``out`` is locked by another campaign, holds a different one, a write failed (e.g. a
        full disk: the shards done so far stay done; resume continues), or a bad address.
    """
    from adaptflight._env import check_environment

    check_environment()  # a bad variable is the campaign's error, not every run's
    if max_shards is not None and not (
        isinstance(max_shards, int) and not isinstance(max_shards, bool) and max_shards >= 1
    ):
        raise CampaignError(f"max_shards: value {max_shards!r} is invalid (an integer >= 1)")
    if scheduler is not None:
        check_scheduler_address(scheduler)
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise CampaignError("--scheduler needs Dask: pip install 'adaptflight[dask]'") from None
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise CampaignError(f"{out}: exists and is not a directory") from None
    except OSError as exc:
        raise CampaignError(f"{out}: cannot create the directory ({exc.strerror})") from None
    lock = FileLock(out / ".campaign.lock", timeout=lock_timeout)
    try:
        lock.acquire()
    except Timeout:
        raise CampaignError(
            f"{out}: another campaign is running in this directory (lock {lock.lock_file}); "
            "nothing was run"
        ) from None
    except OSError as exc:
        raise CampaignError(f"{out}: cannot take the lock ({exc.strerror})") from None
    try:
        try:
            man, repaired = _prepare(cfg, out, resume)
            _execute(cfg, out, man, scheduler, progress, max_shards)
        except OSError as exc:
            raise CampaignError(
                f"{out}: writing failed ({exc.strerror or exc}); the shards recorded as done "
                "are intact: free the space or fix the directory, then run again with --resume"
            ) from None
        res = CampaignResult(out)
        res.repaired = repaired
        return res
    finally:
        lock.release()


def _execute(cfg, out: Path, man: dict, scheduler, progress: bool, max_shards) -> None:
    todo = [s["index"] for s in man["shards"] if s["state"] != "done"]
    if max_shards is not None:
        todo = todo[:max_shards]
    bar = task = None
    if progress and todo:
        from rich.console import Console
        from rich.progress import Progress

        bar = Progress(transient=True, console=Console(stderr=True))
        task = bar.add_task(cfg.name, total=len(todo))
        bar.start()

    def record(i: int, table: pa.Table) -> None:
        name, digest = _write_shard(out, i, table)
        st = table.column("status").to_pylist()
        man["shards"][i].update(
            state="done", file=name, rows=table.num_rows, sha256=digest,
            failed=sum(s != "ok" for s in st),
        )  # fmt: skip
        _write_manifest(out, man)
        if bar is not None:
            bar.update(task, advance=1)

    try:
        if scheduler is None:
            for i in todo:
                record(i, run_shard(cfg, i))
        else:
            from distributed import Client, as_completed

            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise CampaignError(
                    f"--scheduler: cannot connect to {scheduler} ({exc}); nothing was run"
                ) from None
            with client:
                futs = {client.submit(_shard_task, cfg.as_dict(), i, pure=False): i for i in todo}
                for fut in as_completed(futs):
                    record(futs[fut], fut.result())
    finally:
        if bar is not None:
            bar.stop()
