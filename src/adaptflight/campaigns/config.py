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
the thesis's uncertainty model (Table 12.1, Sec. 12.3.3; ``UncertaintyModel.sample``), one
``SeedSequence`` child per shard, so a shard is reproducible on its own (resume, Dask).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from adaptflight.scenarios.cases import Case, ConfigError, get_case, with_overrides
from adaptflight.scenarios.pitch import PitchScenario

__all__ = ["CampaignConfig", "load_campaign"]

_KEYS = {"name", "case", "kind", "runs", "shard_size", "seed", "set", "sweep"}


@dataclass(frozen=True)
class CampaignConfig:
    """A validated campaign (see the module notes for the file format)."""

    name: str
    case: str
    kind: str = "monte_carlo"
    runs: int = 1000
    shard_size: int = 1000
    seed: int = 0
    set: dict = field(default_factory=dict)
    sweep: dict = field(default_factory=dict)

    def __post_init__(self):
        def bad(key, rule, value):
            raise ConfigError(f"{key}: value {value!r} is invalid ({rule})")

        if not isinstance(self.name, str) or not self.name:
            bad("name", "a non-empty string", self.name)
        if self.kind not in ("monte_carlo", "sweep"):
            bad("kind", "'monte_carlo' or 'sweep'", self.kind)
        for key in ("runs", "shard_size"):
            v = getattr(self, key)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                bad(key, "an integer >= 1", v)
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            bad("seed", "an integer >= 0", self.seed)
        base = self.base_case()  # the case exists and the overrides are valid
        if self.kind == "monte_carlo":
            sc = base.scenario
            if not (isinstance(sc, PitchScenario) and sc.disturbance in ("load", "loss")):
                bad("case", "a pitch disturbance case (pitch-load-*, pitch-loss-*) for Monte Carlo",
                    self.case)  # fmt: skip
            if self.sweep:
                bad("sweep", "empty for kind = 'monte_carlo'", self.sweep)
        else:
            if not self.sweep:
                bad("sweep", "at least one setting with a list of values", self.sweep)
            for path, values in self.sweep.items():
                if not isinstance(values, list) or not values:
                    bad(f"sweep.{path}", "a non-empty list of values", values)
            for point in self.points():  # every grid point must be a valid case
                with_overrides(base, point)

    def base_case(self) -> Case:
        return with_overrides(get_case(self.case), self.set, origin="set: ")

    def points(self) -> list[dict]:
        """The sweep's grid points (row-major), each a dict of settings."""
        keys = list(self.sweep)
        return [
            dict(zip(keys, vals, strict=True)) for vals in itertools.product(*self.sweep.values())
        ]

    @property
    def n_runs(self) -> int:
        return self.runs if self.kind == "monte_carlo" else len(self.points())

    @property
    def n_shards(self) -> int:
        return -(-self.n_runs // self.shard_size)

    def as_dict(self) -> dict:
        return {
            "name": self.name, "case": self.case, "kind": self.kind, "runs": self.runs,
            "shard_size": self.shard_size, "seed": self.seed, "set": self.set,
            "sweep": self.sweep,
        }  # fmt: skip

    @property
    def digest(self) -> str:
        """SHA-256 of the canonical configuration (the manifest's identity)."""
        text = json.dumps(self.as_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()


def load_campaign(path: str | Path) -> CampaignConfig:
    """Read and validate a campaign file; errors name the file, the key, the value and the rule."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({exc})") from None
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise ConfigError(f"{p}: {unknown[0]}: unknown key; allowed: {sorted(_KEYS)}")
    for key in ("name", "case"):
        if key not in data:
            raise ConfigError(f"{p}: {key}: required")
    for key in ("set", "sweep"):
        if key in data and not isinstance(data[key], dict):
            raise ConfigError(f"{p}: {key}: must be a table, got {data[key]!r}")
    try:
        return CampaignConfig(**data)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
