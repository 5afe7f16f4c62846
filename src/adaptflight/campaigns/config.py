"""Campaign files (TOML), validated before anything runs.

::

    name = "mc-loss-mrac"
    case = "pitch-loss-mrac"        # a registered case (scenarios.cases)
    kind = "monte_carlo"            # or "sweep"
    runs = 20000                    # monte_carlo: number of uncertain vehicles
    shard_size = 2000               # runs per Parquet shard (and per batch)
    seed = 1                        # root of the per-shard random streams

    [set]                           # optional overrides of the case, as `adaptflight run --set`
    "scenario.t_end" = 15.0

    [sweep]                         # kind = "sweep": the Cartesian grid of these settings
    "design.K" = [5.0, 9.0, 20.0]

Monte Carlo draws the pitch axis's inertia, damping, motor time constant and effectiveness from
the thesis's uncertainty model (Table 12.1, Sec. 12.3.3; ``UncertaintyModel.sample``), or for an
autopilot case (``px4-*``, ``ardupilot-*``) the vehicle file's mass, inertia, motor time constant
and thrust coefficient within its ``[uncertainty]`` ranges (``Vehicle.sample``), one
``SeedSequence`` child per shard, so a shard is reproducible on its own (resume, Dask).
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from adaptflight.errors import ResourceLimitError
from adaptflight.scenarios.cases import (
    Case,
    ConfigError,
    case_memory_bytes,
    check_case_design,
    get_case,
    with_overrides,
)
from adaptflight.scenarios.outcome import monte_carlo_reason
from adaptflight.schema import validate_file
from adaptflight.sim.engine import check_memory
from adaptflight.validate import read_toml_file

__all__ = ["CampaignConfig", "load_campaign"]

_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")
_MAX_RUNS = 10_000_000
_KEYS = {"name", "case", "kind", "runs", "shard_size", "seed", "set", "sweep"}


@dataclass(frozen=True)
class CampaignConfig:
    """A validated campaign (see the module notes for the file format)."""

    name: str
    case: str
    kind: str = "monte_carlo"
    runs: int | None = None
    shard_size: int = 1000
    seed: int = 0
    set: dict = field(default_factory=dict)
    sweep: dict = field(default_factory=dict)

    def __post_init__(self):
        def bad(key, rule, value):
            raise ConfigError(f"{key}: value {value!r} is invalid ({rule})")

        # the file's schema (types, ranges, unknown keys) is the API's too
        validate_file(_campaign_model(), {k: getattr(self, k) for k in _KEYS}, "", ConfigError)
        if not _NAME.fullmatch(self.name):
            bad("name", "1-64 letters, digits, '.', '_' or '-', not starting with '.' "
                "(it names the output directory: no path separators)", self.name)  # fmt: skip
        if self.kind == "sweep" and self.runs is not None:
            bad("runs", "absent for kind = 'sweep' (its size is the grid's)", self.runs)
        base = self.base_case()  # the case exists and the overrides are valid
        if self.kind == "monte_carlo":
            why = monte_carlo_reason(base.scenario)
            if why is not None:
                bad("case", "a pitch disturbance case (pitch-load-*, pitch-loss-*) or an "
                    f"autopilot case (px4-*, ardupilot-*) for Monte Carlo; it needs {why}",
                    self.case)  # fmt: skip
            if self.sweep:
                bad("sweep", "empty for kind = 'monte_carlo'", self.sweep)
        else:
            if not self.sweep:
                bad("sweep", "at least one setting with a list of values", self.sweep)
            size = math.prod(len(v) for v in self.sweep.values())  # before building the grid
            if size > _MAX_RUNS:
                bad("sweep", f"a grid of at most {_MAX_RUNS} points", size)
            cases = _validated_sweep(base, self.sweep)
        self._check_memory(base, cases if self.kind == "sweep" else ())

    def _check_memory(self, base: Case, cases) -> None:
        # one shard is one batch (Monte Carlo: disturbed runs and their twins, metrics online,
        # the engine's per-run tick arrays); a sweep point is one full-log run of its case
        sc = base.scenario
        ticks = round(float(getattr(sc, "t_end", None) or 60.0) * 100)
        if self.kind == "monte_carlo":
            est = 2 * min(self.shard_size, self.n_runs) * ticks * 8
        else:
            est = max(case_memory_bytes(c) for c in cases)
        try:
            check_memory(est, "one shard")
        except ResourceLimitError as exc:
            raise ConfigError(f"shard_size: {exc}") from None

    def base_case(self) -> Case:
        return with_overrides(get_case(self.case), self.set, origin="set: ")

    def points(self, start: int = 0, stop: int | None = None) -> list[dict]:
        """The sweep's grid points ``start:stop`` (row-major), each a dict of settings (only
        those are built)."""
        keys = list(self.sweep)
        grid = itertools.islice(itertools.product(*self.sweep.values()), start, stop)
        return [dict(zip(keys, vals, strict=True)) for vals in grid]

    @property
    def n_runs(self) -> int:
        if self.kind == "monte_carlo":
            return 1000 if self.runs is None else self.runs
        return math.prod(len(v) for v in self.sweep.values())

    @property
    def n_shards(self) -> int:
        return -(-self.n_runs // self.shard_size)

    def as_dict(self) -> dict:
        return {
            "name": self.name, "case": self.case, "kind": self.kind,
            **({"runs": self.n_runs} if self.kind == "monte_carlo" else {}),
            "shard_size": self.shard_size, "seed": self.seed, "set": self.set,
            "sweep": self.sweep,
        }  # fmt: skip

    @property
    def digest(self) -> str:
        """SHA-256 of the canonical configuration (the manifest's identity)."""
        text = json.dumps(self.as_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()


def _validated_sweep(base: Case, sweep: dict) -> list[Case]:
    """Every point of the grid is a valid case, checked in work proportional to the distinct
    settings, not the points: each distinct combination of the scenario's settings and each of
    the design's is validated once (their types and their dataclasses' own rules), and each
    distinct design is built with each distinct prefilter (the one rule that spans both).
    Returns the distinct scenario cases (their sizes give the memory estimate)."""
    by_head: dict[str, list[str]] = {"scenario": [], "design": []}
    for path in sweep:
        head = path.partition(".")[0]
        if head not in by_head:  # with_overrides names the setting and the rule
            with_overrides(base, {path: sweep[path][0]})
        by_head[head].append(path)

    def sub_grid(keys):
        return [dict(zip(keys, vals, strict=True))
                for vals in itertools.product(*(sweep[k] for k in keys))]  # fmt: skip

    scen = [with_overrides(base, pt) for pt in sub_grid(by_head["scenario"])]
    designs = [with_overrides(base, pt) for pt in sub_grid(by_head["design"])]
    if by_head["scenario"] and by_head["design"]:  # the designs under each distinct prefilter
        for prefilter in {bool(getattr(c.scenario, "prefilter", True)) for c in scen}:
            for d in designs:
                check_case_design(d.design, prefilter)
    return scen


@functools.lru_cache(maxsize=1)
def _campaign_model():
    """The campaign file's schema (the module notes' layout), the API's too."""
    from typing import Annotated, Any, Literal

    from pydantic import Field

    from adaptflight.schema import FileModel, Text

    Runs = Annotated[int, Field(strict=True, ge=1, le=_MAX_RUNS)]

    class CampaignFile(FileModel):
        name: Text
        case: Text
        kind: Literal["monte_carlo", "sweep"] = "monte_carlo"
        runs: Runs | None = None
        shard_size: Runs = 1000
        seed: Annotated[int, Field(strict=True, ge=0)] = 0
        set: dict[str, Any] = {}
        sweep: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}

    return CampaignFile


def load_campaign(path: str | Path) -> CampaignConfig:
    """Read and validate a campaign file against its schema, then its case and grid; errors
    name the file, the key, the value and the rule."""
    p = Path(path)
    data = read_toml_file(p, ConfigError)
    model = validate_file(_campaign_model(), data, f"{p}: ", ConfigError)
    try:
        return CampaignConfig(**model.model_dump())
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
