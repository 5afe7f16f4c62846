"""Batched evaluators of the pitch-axis adaptive designs for grid searches (analysis.tuning).

Each evaluator maps a batch of gain points to metrics with one simulation batch (per-run gains
through ``AdaptiveLaw.run_gamma``):

* :func:`disturbance_evaluator`: S3/S4 on the worst-case vehicle; ``e_inf`` = sup |e| of the
  observer (rad/s; the thesis's criterion, Sec. 13.2.4), ``max_error_deg`` = peak
  ``|Theta - Theta_des|`` after the onset with the nominal cascade's undisturbed response as
  ``Theta_des`` (``PitchScenario.desired = "nominal"``).
* :func:`delay_margin_evaluator`: the simulated time-delay margin of every point (points x
  candidate delays in one batch), ``tdm_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.analysis.delay_margin import simulated_delay_margins
from adaptflight.errors import ConfigError, ParameterError, describe
from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
from adaptflight.scenarios.pitch import run_pitch_batch, vehicle
from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
from adaptflight.scenarios.registry import get_scenario
from adaptflight.signals import Step
from adaptflight.sim import Loop, SimConfig

__all__ = [
    "DESIGN_FIELDS",
    "GAIN_AXES",
    "TuneConfig",
    "load_tune_file",
    "run_tune",
    "delay_margin_evaluator",
    "design_evaluator",
    "disturbance_evaluator",
    "thesis_gain_axes",
]

#: Gain names of each scheme, in :class:`PitchDesign` order.
GAIN_AXES = {"mrac": ("g1", "g2", "g3", "g4"), "l1": ("g1", "g2", "g3", "g4", "g5")}


def thesis_gain_axes(scheme: str = "mrac", n: int = 10) -> dict[str, np.ndarray]:
    """``np.logspace(-4, 1, n)`` for every gain of ``scheme`` (Sec. 13.2.4)."""
    if scheme not in GAIN_AXES:
        raise ParameterError(describe("scheme", f"one of {sorted(GAIN_AXES)}", scheme))
    return {k: np.logspace(-4, 1, n) for k in GAIN_AXES[scheme]}


def _design(scheme: str, points: dict, base: PitchDesign | None) -> tuple[PitchDesign, int]:
    names = GAIN_AXES[scheme]
    missing = [k for k in names if k not in points]
    if missing:
        raise ParameterError(describe("points", f"values for {names}", sorted(points)))
    n = int(np.size(points[names[0]]))
    d = (base or PitchDesign(scheme=scheme)).with_(
        scheme=scheme, gammas=tuple(np.asarray(points[k], float) for k in names)
    )
    return d, n


def disturbance_evaluator(scenario: str = "S4", scheme: str = "mrac", base=None):
    """Evaluator of ``scheme`` in the registered pitch ``scenario`` (S3 or S4)."""
    sc = get_scenario(scenario)
    if getattr(sc, "disturbance", None) not in ("load", "loss"):
        raise ParameterError(
            describe("scenario", "a pitch disturbance scenario (S3, S4)", scenario)
        )
    sc = sc.with_(desired="nominal")  # one desired response (the nominal cascade) for all points

    def evaluate(points: dict) -> dict[str, np.ndarray]:
        d, n = _design(scheme, points, base)
        ctrl = pitch_controller(d, prefilter=sc.prefilter, u_sat=sc.u_sat)
        met = run_pitch_batch(sc, ctrl, n_runs=n)
        ok = met["status"] == "ok"
        return {
            "e_inf": np.where(ok, met["observer_error_max_rad_s"], np.inf),
            "max_error_deg": np.where(ok, met["max_error_deg"], np.inf),
        }

    return evaluate


def delay_margin_evaluator(
    scheme: str = "mrac",
    case: str = "worst",
    *,
    max_extra: int = 20,
    subdivide: int = 2,
    t_end: float = 40.0,
    band: float = 0.05,
    window: float = 5.0,
    base=None,
):
    """Evaluator of the simulated time-delay margin ``tdm_s`` of each gain point.

    :func:`~adaptflight.analysis.delay_margin.simulated_delay_margins` of a 10-deg step
    (final value within ``band`` over the last ``window`` s), candidates ``0 .. max_extra`` fine
    ticks of ``ts / subdivide``; all points x candidates run as one batch.
    """
    m = max_extra + 1

    def evaluate(points: dict) -> dict[str, np.ndarray]:
        d, n = _design(scheme, points, base)
        rep = {k: np.repeat(np.asarray(points[k], float), m) for k in GAIN_AXES[scheme]}
        d = d.with_(gammas=tuple(rep[k] for k in GAIN_AXES[scheme]))
        loop = Loop(
            plant=PitchAxisPlant(params=vehicle(case)),
            controller=pitch_controller(d, prefilter=False),
            reference=Step(amplitude=math.radians(10.0)),
        )
        margin, *_ = simulated_delay_margins(
            loop, SimConfig(t_end=t_end), n, max_extra_samples=max_extra, band=band,
            window=window, subdivide=subdivide,
        )  # fmt: skip
        return {"tdm_s": margin}

    return evaluate


#: Design fields a tuner may set besides the gains (one simulation batch per distinct value).
DESIGN_FIELDS = ("L", "K", "sigma_bound", "eps")


def design_evaluator(scenario: str = "S4", scheme: str = "mrac", base=None):
    """Evaluator of any pitch design fields for :func:`~adaptflight.analysis.tuning.optimize`.

    Points may set the gains (``g1``.. of :data:`GAIN_AXES`, per run: one batch) and the fields
    of :data:`DESIGN_FIELDS` (one batch per distinct combination). Metrics: ``e_inf`` (sup |e|,
    rad/s), ``max_error_deg`` (S3/S4 with the nominal cascade's response as the desired one)
    and ``sampled_radius`` (the largest per-tick spectral radius of the sampled law's
    constant-regressor channels; < 1 is stable). An invalid design (e.g. ``A + L`` not Hurwitz)
    gets ``inf`` everywhere.
    """
    from adaptflight.analysis.sampled import sampled_radius

    sc = get_scenario(scenario)
    if getattr(sc, "disturbance", None) not in ("load", "loss"):
        raise ParameterError(
            describe("scenario", "a pitch disturbance scenario (S3, S4)", scenario)
        )
    sc = sc.with_(desired="nominal")
    gains = GAIN_AXES.get(scheme, ())
    base_design = (base or PitchDesign(scheme=scheme)).with_(scheme=scheme)

    def evaluate(points: dict) -> dict[str, np.ndarray]:
        unknown = sorted(set(points) - set(gains) - set(DESIGN_FIELDS))
        if unknown:
            raise ParameterError(
                describe("points", f"fields among {[*gains, *DESIGN_FIELDS]}", unknown)
            )
        n = int(np.size(next(iter(points.values()))))
        out = {k: np.full(n, np.inf) for k in ("e_inf", "max_error_deg", "sampled_radius")}
        fields = [k for k in DESIGN_FIELDS if k in points]
        keys = [tuple(float(points[k][i]) for k in fields) for i in range(n)]
        default = base_design.gammas or (
            (1.0, 1.0, 1.0, 5.0) if scheme == "mrac" else (1.0, 1.0, 1.0, 1.0, 500.0)
        )
        for key in sorted(set(keys)):
            idx = np.array([i for i in range(n) if keys[i] == key])
            g = tuple(
                np.asarray(points[name], float)[idx] if name in points
                else np.full(idx.size, float(default[j]))
                for j, name in enumerate(gains)
            )  # fmt: skip
            try:
                d = base_design.with_(**dict(zip(fields, key, strict=True)), gammas=g or None)
                ctrl = pitch_controller(d, prefilter=sc.prefilter, u_sat=sc.u_sat)
            except ParameterError:
                continue  # an invalid design point: inf (infeasible)
            met = run_pitch_batch(sc, ctrl, n_runs=idx.size)
            ok = met["status"] == "ok"
            out["e_inf"][idx] = np.where(ok, met["observer_error_max_rad_s"], np.inf)
            out["max_error_deg"][idx] = np.where(ok, met["max_error_deg"], np.inf)
            for j, i in enumerate(idx):
                single = d.with_(gammas=tuple(float(gg[j]) for gg in g) or None)
                out["sampled_radius"][i] = sampled_radius(
                    pitch_controller(single, prefilter=sc.prefilter, u_sat=sc.u_sat)
                )
        return out

    return evaluate


# -- tuning files (adaptflight tune FILE.toml) -------------------------------------------------

_METRICS = ("e_inf", "max_error_deg", "sampled_radius")


@dataclass(frozen=True)
class TuneConfig:
    """A validated tuning file (see ``docs/guide.md``); the sampled-law stability constraint
    ``sampled_radius < 1`` is always added."""

    case: str
    space: tuple
    objective: str = "e_inf"
    maximize: bool = False
    trials: int = 200
    batch: int = 50
    seed: int = 0
    storage: str | None = None
    constraints: tuple = ()

    @property
    def scheme_and_scenario(self) -> tuple[str, str]:
        from adaptflight.scenarios.cases import get_case

        c = get_case(self.case)
        return c.design.scheme, c.scenario.name


def _tune_models():
    """The tuning file's schema (built on first use: pydantic is imported lazily)."""
    from typing import Annotated, Literal

    from pydantic import Field, StrictBool

    from adaptflight.schema import FileModel, Real, Text

    Count = Annotated[int, Field(strict=True, ge=1, le=100_000)]

    class Dim(FileModel):
        low: Real
        high: Real
        log: StrictBool = False
        integer: StrictBool = False

    class TuneFile(FileModel):
        case: Text
        description: Text = ""
        objective: Literal["e_inf", "max_error_deg", "sampled_radius"] = "e_inf"
        maximize: StrictBool = False
        trials: Count = 200
        batch: Count = 50
        seed: Annotated[int, Field(strict=True, ge=0, le=100_000)] = 0
        storage: Annotated[str, Field(strict=True, min_length=1)] | None = None
        space: Annotated[dict[str, Dim], Field(min_length=1)]
        constraints: dict[str, tuple[Literal["<=", ">=", "<", ">"], Real]] = {}

    return TuneFile


def load_tune_file(path) -> TuneConfig:
    """Read and validate a tuning file against its schema, then against the case it tunes;
    errors name the file, the key, the value and the rule."""
    from pathlib import Path

    from adaptflight.analysis.tuning import Dimension
    from adaptflight.scenarios.cases import get_case
    from adaptflight.schema import validate_file
    from adaptflight.validate import read_toml_file

    p = Path(path)
    f = validate_file(_tune_models(), read_toml_file(p, ConfigError), f"{p}: ", ConfigError)

    def bad(key, rule, value):
        raise ConfigError(f"{p}: {key}: value {value!r} is invalid ({rule})")

    try:
        case = get_case(f.case)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
    scheme = getattr(case.design, "scheme", None)
    if scheme not in GAIN_AXES or getattr(case.scenario, "disturbance", None) is None:
        bad("case", "a pitch-load-* or pitch-loss-* case of the mrac or l1 scheme", f.case)
    allowed = [*GAIN_AXES[scheme], *DESIGN_FIELDS]
    space = []
    for name, spec in f.space.items():
        if name not in allowed:
            bad(f"space.{name}", f"a field among {allowed}", spec.model_dump())
        try:
            space.append(Dimension(name, spec.low, spec.high, spec.log, spec.integer))
        except ParameterError as exc:  # fmt: skip
            raise ConfigError(f"{p}: {exc}") from None
    cons = {}
    for name, (op, bound) in f.constraints.items():
        if name not in _METRICS:
            bad(f"constraints.{name}", f"a metric among {list(_METRICS)}", [op, bound])
        cons[name] = (op, float(bound))
    cons.setdefault("sampled_radius", ("<", 1.0))  # the sampled law must be stable
    return TuneConfig(
        case=f.case, space=tuple(space), objective=f.objective, maximize=f.maximize,
        trials=f.trials, batch=f.batch, seed=f.seed, storage=f.storage,
        constraints=tuple(cons.items()),
    )  # fmt: skip


def _check_storage_file(db) -> None:
    """The study file: an SQLite database or a new file in a writable directory (a directory,
    an unwritable place or another kind of file is refused here, with the remedy, instead of
    as SQLAlchemy's OperationalError or DatabaseError)."""
    import os

    if db.is_dir():
        raise ConfigError(f"storage: {str(db)!r} is a directory; give a file name for the study")
    if db.exists():
        try:
            head = db.read_bytes()[:16]
        except OSError as exc:
            raise ConfigError(f"storage: {str(db)!r} cannot be read ({exc.strerror})") from None
        if head and head != b"SQLite format 3\x00":
            raise ConfigError(
                f"storage: {str(db)!r} is not an SQLite file; give a new file name for the study"
            )
        if not os.access(db, os.W_OK):
            raise ConfigError(f"storage: {str(db)!r} is not writable")
    elif not (db.parent.is_dir() and os.access(db.parent, os.W_OK)):
        raise ConfigError(f"storage: cannot create {str(db)!r} (its directory is missing or not "
                          "writable)")  # fmt: skip


def run_tune(cfg: TuneConfig, *, progress: bool = False, base_dir=None):
    """Run (or resume, with ``storage``) the study of ``cfg``; returns an ``OptimizeResult``."""
    from pathlib import Path

    from adaptflight.analysis.tuning import optimize
    from adaptflight.scenarios.cases import get_case

    case = get_case(cfg.case)
    ev = design_evaluator(case.scenario.name, case.design.scheme, base=case.design)
    storage = None
    if cfg.storage is not None:
        db = Path(base_dir or ".") / cfg.storage
        _check_storage_file(db)
        storage = f"sqlite:///{db}"
    return optimize(
        ev, list(cfg.space), cfg.objective, maximize=cfg.maximize,
        constraints=dict(cfg.constraints), n_trials=cfg.trials, batch=cfg.batch, seed=cfg.seed,
        storage=storage, study_name=cfg.case, progress=progress,
    )  # fmt: skip
