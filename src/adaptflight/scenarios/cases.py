"""Named cases: a scenario, a design and the thesis's values, run by one function.

Ids follow ``<vehicle>-<scenario>-<scheme>``: ``pitch-load-mrac``, ``pitch-loss-l1pwc``,
``pitch-step-nominal``, ``aircraft-l1-k300``, ``quad-thrustloss-l1``, ``rig-steady-l1``, ...
(:func:`list_cases`). Every metric key carries its unit (``reaction_time_s``,
``max_error_deg``, ...). :func:`with_overrides` changes any field of the scenario or the design
by a dotted path (``scenario.t_end``, ``design.K``), validated against the field's type (pydantic)
and then by the dataclass itself; :func:`load_case_file` reads the same from a TOML file.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import tomllib
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from adaptflight._json import jsonable
from adaptflight.errors import ConfigError, ParameterError, describe
from adaptflight.scenarios.autopilot import (
    AP_SCHEMES,
    AutopilotScenario,
)
from adaptflight.scenarios.dc8 import DC8Scenario
from adaptflight.scenarios.full_vehicle import (
    FullVehicleScenario,
)
from adaptflight.scenarios.law_examples import (
    LawExampleScenario,
)
from adaptflight.scenarios.outcome import CaseScenario
from adaptflight.scenarios.pitch import PitchScenario
from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
from adaptflight.scenarios.rig import RigScenario
from adaptflight.sim.engine import check_memory
from adaptflight.validate import read_toml_file

__all__ = [
    "CASES",
    "Case",
    "CaseResult",
    "PITCH_METRIC_KEYS",
    "ConfigError",
    "ALIASES",
    "case_controller",
    "case_memory_bytes",
    "check_case_design",
    "get_case",
    "load_case",
    "list_cases",
    "load_case_file",
    "run_case",
    "with_overrides",
]


@dataclass(frozen=True)
class Case:
    """A runnable case.

    Attributes
    ----------
    id : str
    description : str
        One line.
    scenario : PitchScenario, DC8Scenario, FullVehicleScenario, RigScenario,
        AutopilotScenario or LawExampleScenario
    design : PitchDesign, optional
        Pitch cases only.
    thesis : mapping of str -> float
        Thesis values by metric key (same keys and units as the metrics).
    source : str
        Where the thesis values are printed.
    """

    id: str
    description: str
    scenario: object
    design: PitchDesign | None = None
    thesis: Mapping[str, float] = field(default_factory=dict)
    source: str = ""


@dataclass(frozen=True)
class CaseResult:
    """``status`` (``ok``, ``diverged``, ``nonfinite``), ``metrics`` (unit in each key) and the
    simulation ``result``."""

    case: Case
    status: str
    metrics: dict
    result: object

    def as_dict(self, versions: dict | None = None) -> dict:
        """``{"scenario", "status", "metrics", "thesis", "config", "versions"}`` (JSON-ready)."""
        return {
            "scenario": self.case.id,
            "status": self.status,
            "metrics": jsonable(self.metrics),
            "thesis": {k: float(v) for k, v in self.case.thesis.items()},
            "thesis_source": self.case.source,
            "config": config_dict(self.case),
            "versions": versions or {},
        }


def config_dict(case: Case) -> dict:
    """The scenario's and design's fields (JSON-ready)."""
    out = {"scenario": {"type": type(case.scenario).__name__, **jsonable(case.scenario)}}
    if case.design is not None:
        d = jsonable(case.design)
        d.pop("params", None)
        out["design"] = d
    return out


# -- the registry ------------------------------------------------------------------------------

_S3 = PitchScenario(
    name="S3",
    vehicle="worst",
    reference="pulse",
    amplitude_deg=30.0,
    prefilter=True,
    disturbance="load",
    t_end=20.0,
)
_S4 = dataclasses.replace(_S3, name="S4", disturbance="loss")
_TABLES = {  # (reaction s, max deg, average deg, sup e rad/s or None), source
    ("load", "baseline"): ((1.07, 4.61, 2.80, None), "Table 13.1"),
    ("loss", "baseline"): ((1.11, 14.03, 8.53, None), "Table 13.2"),
    ("load", "mrac"): ((0.32, 0.91, 0.25, 0.12), "Table 13.1, Sec. 13.2.5"),
    ("loss", "mrac"): ((0.31, 2.71, 1.04, None), "Table 13.2 (sup e printed 3.5: erratum)"),
    ("load", "l1"): ((0.35, 0.93, 0.37, 0.04), "Table 13.4"),
    ("loss", "l1"): ((0.36, 2.78, 1.10, 0.11), "Table 13.5"),
    ("load", "l1pwc"): ((0.48, 0.91, 0.40, 0.19), "Table 13.7"),
    ("loss", "l1pwc"): ((0.47, 2.71, 1.20, 0.2), "Table 13.8"),
}
_SCHEME_TEXT = {
    "baseline": "the cascaded PID baseline alone",
    "mrac": "MRAC with the observer-like reference model (Sec. 13.2)",
    "l1": "L1 with the observer-like predictor (Sec. 13.3)",
    "l1pwc": "L1 piecewise constant (Sec. 13.5)",
    "backstepping": "the backstepping baseline alone (Sec. 13.7.1)",
    "backstepping-l1pwc": "backstepping + L1 piecewise constant (Sec. 13.7.3)",
}


def _pitch_cases() -> dict[str, Case]:
    out = {
        "pitch-step-nominal": Case(
            "pitch-step-nominal",
            "S1: 10-deg pitch step, nominal vehicle, baseline (Fig. 12.6)",
            PitchScenario(name="S1", vehicle="nominal"),
            PitchDesign(scheme="baseline"),
            {"settling_time_s": 1.8},
            "Fig. 12.6 (about 1.8 s)",
        ),
        "pitch-step-worst": Case(
            "pitch-step-worst",
            "S2: 10-deg pitch step, worst-case vehicle (Table 12.8), baseline",
            PitchScenario(name="S2", vehicle="worst"),
            PitchDesign(scheme="baseline"),
        ),
    }
    for kind, sc in (("load", _S3), ("loss", _S4)):
        what = "0.077 N m load" if kind == "load" else "30 % thrust loss of motor 1"
        for scheme, text in _SCHEME_TEXT.items():
            cid = f"pitch-{kind}-{scheme}"
            vals, src = _TABLES.get((kind, scheme), ((None,) * 4, ""))
            keys = (
                "reaction_time_s",
                "max_error_deg",
                "mean_error_deg",
                "observer_error_max_rad_s",
            )
            thesis = {k: v for k, v in zip(keys, vals, strict=True) if v is not None}
            out[cid] = Case(
                cid, f"{sc.name}: {what} at 7 s, worst case, {text}", sc,
                PitchDesign(scheme=scheme), thesis, src,
            )  # fmt: skip
    return out


def _other_cases() -> dict[str, Case]:
    return {
        "aircraft-baseline": Case(
            "aircraft-baseline",
            "DC-8 short period, uncertain plant, baseline alone (diverges, Sec. 9.5)",
            DC8Scenario(design="baseline", t_end=5.0),
        ),
        "aircraft-mrac-pulse": Case(
            "aircraft-mrac-pulse",
            "DC-8: augmented MRAC, 1-deg pulse wave (Sec. 9.5)",
            DC8Scenario(design="mrac", reference="pulse", t_end=40.0),
        ),
        "aircraft-mrac-sines": Case(
            "aircraft-mrac-sines",
            "DC-8: augmented MRAC, sum of sines (PE; estimates converge, Sec. 9.5)",
            DC8Scenario(design="mrac", reference="sines", t_end=40.0),
        ),
        **{
            f"aircraft-l1-k{int(k)}": Case(
                f"aircraft-l1-k{int(k)}",
                f"DC-8: augmented L1, D(s) = 1/s (C(s) = omega K/(s + omega K)), "
                f"K = {int(k)} (Sec. 10.6)",
                DC8Scenario(design="l1", K=k, t_end=5.0 if k == 55 else 20.0),
            )
            for k in (55.0, 300.0, 1000.0)
        },
        "quad-thrustloss-l1": Case(
            "quad-thrustloss-l1",
            "6-DOF: climb to 1 m, 50 % thrust loss of motor 1 at 7 s, L1 on 3 axes (Sec. 13.4)",
            FullVehicleScenario(adaptive=True),
            thesis={"altitude_drop_m": 0.8, "observer_error_max_rad_s": 0.12},
            source="Sec. 13.4, Figs. 13.17-13.20",
        ),
        **{
            f"quad-gust-{s}": Case(
                f"quad-gust-{s}",
                "6-DOF thesis vehicle: climb to 1 m, 8 m/s 1-cosine gust at 7 s with drag, "
                + ("L1 on 3 axes" if s == "l1" else "baseline alone")
                + " (our case)",
                FullVehicleScenario(adaptive=s == "l1", loss=0.0, gust=8.0),
                source="our case (the thesis has no wind)",
            )
            for s in ("baseline", "l1")
        },
        **{
            f"quad-{kind}-{s}": Case(
                f"quad-{kind}-{s}",
                f"6-DOF thesis vehicle: climb to 1 m, {text} at 7 s, "
                + ("L1 on 3 axes" if s == "l1" else "baseline alone")
                + " (our case)",
                FullVehicleScenario(adaptive=s == "l1", **fields),
                source="our case",
            )
            for kind, text, fields in (
                (
                    "payload",
                    "0.5 kg payload 5 cm ahead of the CG",
                    {"loss": 0.0, "payload_mass": 0.5},
                ),
                (
                    "noisy",
                    "50 % thrust loss of motor 1, IMU noise + Mahony estimator",
                    {"sensors": True},
                ),
            )
            for s in ("baseline", "l1")
        },
        "quad-thrustloss-baseline": Case(
            "quad-thrustloss-baseline",
            "6-DOF: the same fault, baseline alone",
            FullVehicleScenario(adaptive=False),
        ),
        **{
            f"rig-{exp}-{s}": Case(
                f"rig-{exp}-{s}",
                f"Pitch rig (Ch. 14), {'steady state' if exp == 'steady' else '28-deg pulse'},"
                f" -12 % throttle on motor 2, {'L1 (Sec. 14.2)' if s == 'l1' else 'baseline'}",
                RigScenario(experiment=exp, adaptive=s == "l1"),
            )
            for exp in ("steady", "pulse")
            for s in ("l1", "baseline")
        },
    }


def _law_cases() -> dict[str, Case]:
    """Part II's examples: the drift of Sec. 6.1 (Figs. 6.1-6.3) and hedging (Sec. 6.4)."""
    out = {
        "law-drift-g0.1": Case(
            "law-drift-g0.1",
            "Sec. 6.1 drift example, unmodelled actuator, Gamma = 0.1: converges (Figs. 6.1-6.3)",
            LawExampleScenario(example="drift", gamma=0.1),
            source="Figs. 6.1-6.3 (plots, no printed values)",
        ),
        "law-drift-g40": Case(
            "law-drift-g40",
            "Sec. 6.1 drift example, Gamma = 40: the estimate bursts (Figs. 6.1-6.3)",
            LawExampleScenario(example="drift", gamma=40.0),
            source="Figs. 6.1-6.3 (plots, no printed values)",
        ),
    }
    for mod, text in (("sigma", "sigma"), ("e", "e"), ("optimal", "optimal")):
        cid = f"law-drift-g40-{mod}mod"
        out[cid] = Case(
            cid,
            f"Sec. 6.1 drift example, Gamma = 40 with the {text}-modification (sigma = 1)",
            LawExampleScenario(example="drift", gamma=40.0, modification=mod),
            source="Sec. 6.2 (no printed values)",
        )
    for act in ("saturation", "rate"):
        for scheme, text in (("direct", "MRAC"), ("aug_mrac", "augmented MRAC"),
                             ("aug_l1", "augmented L1")):  # fmt: skip
            cid = f"law-hedge-{'sat' if act == 'saturation' else 'rate'}-{scheme.replace('_', '')}"
            out[cid] = Case(
                cid,
                f"Sec. 6.4 hedging: {text} behind a "
                + ("saturating" if act == "saturation" else "rate-limited")
                + " actuator, hedged (--set scenario.hedged=false: unhedged) (our case)",
                LawExampleScenario(example="hedging", scheme=scheme, actuator=act),
                source="our case (the thesis has no numbers)",
            )
    return out


_AP_TEXT = {"px4": "PX4", "ardupilot": "ArduPilot"}
#: case kind -> (the scenario's fields, description)
_FAULT_TEXT = {
    "motorloss": ({"fault": "motor_loss"}, "30 % thrust loss of motor 1 at 4 s"),
    "payload": ({"fault": "payload"}, "0.5 kg payload 5 cm ahead of the CG at 4 s"),
    "gust": (
        {"fault": "none", "wind": "gust", "aero": True},
        "8 m/s 1-cosine gust over 2 s at 4 s, with drag",
    ),
    "noisy": (
        {"fault": "motor_loss", "sensors": True},
        "30 % loss of motor 1 at 4 s, IMU noise + Mahony estimator",
    ),
}


def _autopilot_cases() -> dict[str, Case]:
    """Our cases (not the thesis's): the x500 with its PX4 / ArduPilot parameter files."""
    out = {}
    for ap, ap_text in _AP_TEXT.items():
        for fid, (fields, text) in _FAULT_TEXT.items():
            for s in AP_SCHEMES:
                cid = f"{ap}-{fid}-{s}"
                aug = (
                    "baseline alone" if s == "baseline" else f"+ {s.upper()} at the torque setpoint"
                )
                out[cid] = Case(
                    cid,
                    f"x500, {ap_text} rate/attitude loops from its parameter file: {text}, {aug}",
                    AutopilotScenario(autopilot=ap, scheme=s, **fields),
                    source="our case (docs/reproduction.md, autopilot section)",
                )
    return out


def _assured_cases() -> dict[str, Case]:
    """Our cases of runtime assurance (issue 32): ArduPilot's x500 with its roll gyro stuck at
    4 s (the baseline survives it, the L1 augmentation alone does not), the baseline alone, the
    L1 alone and the L1 with its calibrated monitors; PX4's x500 with its 30 % motor loss (what
    the augmentation is for) with the monitors, which must not trip."""
    gyro = "x500, ArduPilot rate/attitude loops from its parameter file: roll gyro stuck at 4 s"
    monitored = "with runtime assurance (monitors calibrated on the design's own flights)"
    out = {}
    for cid, scheme, assured, what in (
        ("ardupilot-stuckgyro-baseline", "baseline", False, "baseline alone"),
        ("ardupilot-stuckgyro-l1", "l1", False, "+ L1 at the torque setpoint, no monitors"),
        ("ardupilot-stuckgyro-l1-assured", "l1", True, f"+ L1 {monitored}"),
    ):
        out[cid] = Case(
            cid,
            f"{gyro}, {what}",
            AutopilotScenario(
                autopilot="ardupilot",
                scheme=scheme,
                fault="none",
                wind="turbulence",
                sensor_fault="gyro_stuck",
                assurance=assured,
            ),  # fmt: skip
            source="our case (docs/reproduction.md, runtime assurance)",
        )
    out["px4-motorloss-l1-assured"] = Case(
        "px4-motorloss-l1-assured",
        "x500, PX4 rate/attitude loops from its parameter file: 30 % thrust loss of motor 1 at "
        f"4 s, + L1 {monitored}",
        AutopilotScenario(autopilot="px4", scheme="l1", fault="motor_loss", assurance=True),
        source="our case (docs/reproduction.md, runtime assurance)",
    )
    return out


CASES: dict[str, Case] = {
    **_pitch_cases(), **_other_cases(), **_autopilot_cases(), **_assured_cases(), **_law_cases()
}  # fmt: skip


#: The thesis-section names, kept as aliases of the registered cases.
ALIASES = {
    "S1": "pitch-step-nominal",
    "S2": "pitch-step-worst",
    "S3": "pitch-load-baseline",
    "S4": "pitch-loss-baseline",
    "DC8-baseline": "aircraft-baseline",
    "DC8-MRAC-pulse": "aircraft-mrac-pulse",
    "DC8-MRAC-sines": "aircraft-mrac-sines",
    "DC8-L1-K55": "aircraft-l1-k55",
    "DC8-L1-K300": "aircraft-l1-k300",
    "DC8-L1-K1000": "aircraft-l1-k1000",
}


def get_case(case_id: str) -> Case:
    """The registered case ``case_id`` (an id of :func:`list_cases` or an alias, e.g. ``S4``)."""
    if not isinstance(case_id, str):
        raise ConfigError(describe("scenario", "a case id (a string)", case_id))
    try:
        return CASES[ALIASES.get(case_id, case_id)]
    except KeyError:
        close = difflib.get_close_matches(case_id, [*CASES, *ALIASES], n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(
            describe("scenario", f"a registered id (see 'adaptflight list'){hint}", case_id)
        ) from None


def load_case(ref: str, overrides: list[str] | Mapping | None = None) -> Case:
    """A case from a registered id, an alias or a TOML case file, then ``--set`` overrides."""
    case = load_case_file(ref) if str(ref).endswith(".toml") else get_case(ref)
    if overrides:
        items = parse_set(list(overrides)) if not isinstance(overrides, Mapping) else overrides
        case = with_overrides(case, items)
    return case


def list_cases() -> list[tuple[str, str]]:
    """``(id, description)`` of every registered case, sorted."""
    return [(k, CASES[k].description) for k in sorted(CASES)]


# -- running ---------------------------------------------------------------------------------

#: The unit-keyed names of the pitch metrics (run_pitch / run_pitch_batch use them too).
#: The pitch cases' metrics: the disturbance metrics of a batch, then the step response's.
PITCH_METRIC_KEYS = (*PitchScenario.batch_metric_keys, "settling_time_s", "overshoot_pct")


def _kind(case: Case):
    sc = case.scenario
    if not isinstance(sc, CaseScenario):
        rule = "a scenario kind (log_ticks, case_controller, case_run: scenarios.outcome)"
        raise ConfigError(describe("scenario", rule, type(sc).__name__))
    return sc


def case_memory_bytes(case: Case) -> float:
    """An upper estimate of the memory :func:`run_case` allocates for its logs, bytes."""
    sc = _kind(case)
    return sc.log_ticks() * sc.log_channels * 8


def case_controller(case: Case):
    """The controller :func:`run_case` flies for ``case`` (an ``Augmented`` for the adaptive
    cases, the baseline alone otherwise)."""
    return _kind(case).case_controller(case.design)


def run_case(case: Case) -> CaseResult:
    """Run ``case`` and return its metrics (units in the keys).

    A run that is not ``ok`` (it, its undisturbed twin or its nominal loop diverged or went
    non-finite) has NaN metrics and that status. A case whose estimated memory exceeds the
    limit is refused before it runs (ResourceLimitError).
    """
    sc = _kind(case)
    check_memory(case_memory_bytes(case), f"case {case.id!r}")
    run = sc.case_run(case.design)
    met, status = run.metrics, run.status
    if status != "ok":  # a failed run has no metrics: it must never look good
        met = {k: _nan_like(v) for k, v in met.items()}
    return CaseResult(case, status, met, run.result)


def _nan_like(v):
    if isinstance(v, list | tuple):
        return [_nan_like(x) for x in v]
    return float("nan") if isinstance(v, int | float) and not isinstance(v, bool) else v


# -- overrides and files -----------------------------------------------------------------------


def _field_types(obj) -> dict:
    return _types_of(type(obj))


@functools.lru_cache(maxsize=64)
def _types_of(cls) -> dict:
    """A dataclass's init fields and their types (resolved once per class: a sweep validates
    thousands of points)."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}


@functools.lru_cache(maxsize=256)
def _adapter(tp):
    """The pydantic validator of a field type (built once per type)."""
    import pydantic  # 37 ms to import: only overrides need it, not 'adaptflight list'

    return pydantic.TypeAdapter(tp)


def check_case_design(design, prefilter: bool, origin: str = "") -> None:
    """The design builds with the scenario's prefilter (its own rules, e.g. a Hurwitz
    ``A + L``), or ConfigError naming it; each distinct design and prefilter built once."""
    if design is None:
        return
    try:
        try:
            _built(design, prefilter)
        except TypeError:  # a design holding an unhashable value: built without the cache
            pitch_controller(design, prefilter=prefilter)
    except ParameterError as exc:
        raise ConfigError(f"{origin}design: {exc}") from None


@functools.lru_cache(maxsize=4096)
def _built(design, prefilter: bool) -> bool:
    pitch_controller(design, prefilter=prefilter)
    return True


def _set_fields(obj, changes: Mapping[str, object], where: str, origin: str):
    types = _field_types(obj)
    new = {}
    for name, value in changes.items():
        if name not in types or name in ("params", "name"):
            allowed = sorted(k for k in types if k not in ("params", "name"))
            raise ConfigError(
                f"{origin}{where}.{name}: unknown field (value {value!r}); fields: {allowed}"
            )
        if isinstance(value, list):  # TOML arrays are lists; the dataclasses hold tuples
            value = tuple(value)
        import pydantic

        try:
            new[name] = _adapter(types[name]).validate_python(value, strict=True)
        except pydantic.ValidationError as exc:
            rule = exc.errors()[0]["msg"]
            raise ConfigError(
                f"{origin}{where}.{name}: value {value!r} is invalid ({rule}; type {types[name]})"
            ) from None
        if isinstance(new[name], list):
            new[name] = tuple(new[name])
    try:
        return dataclasses.replace(obj, **new)
    except ParameterError as exc:
        raise ConfigError(f"{origin}{where}: {exc}") from None


def with_overrides(case: Case, overrides: Mapping[str, object], origin: str = "") -> Case:
    """``case`` with fields changed by dotted paths (``scenario.t_end``, ``design.K``).

    Every change is validated (type of the field, then the dataclass's own rules, e.g. a
    Hurwitz ``A + L``) before anything runs; errors name the field, the value and the rule.
    """
    groups: dict[str, dict] = {"scenario": {}, "design": {}}
    for path, value in overrides.items():
        head, _, name = path.partition(".")
        if head not in groups or not name or "." in name:
            raise ConfigError(
                f"{origin}{path}: unknown setting (value {value!r}); use scenario.FIELD or "
                "design.FIELD"
            )
        groups[head][name] = value
    sc = _set_fields(case.scenario, groups["scenario"], "scenario", origin)
    design = case.design
    if groups["design"]:
        if design is None:
            raise ConfigError(f"{origin}design: case {case.id!r} has no design to change")
        if design.scheme in ("baseline", "backstepping") and "scheme" not in groups["design"]:
            names = sorted(groups["design"])
            raise ConfigError(
                f"{origin}design.{names[0]}: case {case.id!r} runs the {design.scheme} alone, "
                "which has no adaptive design to change (set design.scheme too, or pick an "
                "augmented case)"
            )
        design = _set_fields(design, groups["design"], "design", origin)
    if design is not None and isinstance(sc, PitchScenario) and abs(design.ts - 0.01) > 1e-12:
        raise ConfigError(
            f"{origin}design.ts: value {design.ts!r} is invalid (the pitch loop's controller "
            "runs at 100 Hz: ts must be 0.01 s)"
        )
    if design is not None and design is not case.design:
        check_case_design(design, bool(getattr(sc, "prefilter", True)), origin)
    return dataclasses.replace(case, scenario=sc, design=design)


def parse_set(items: list[str]) -> dict[str, object]:
    """``["scenario.t_end=30", "design.K=5"]`` -> typed values (TOML syntax; bare words are
    strings)."""
    out = {}
    for item in items:
        path, eq, raw = item.partition("=")
        if not eq or not path.strip():
            raise ConfigError(f"--set {item!r}: expected PATH=VALUE")
        try:
            value = tomllib.loads(f"v = {raw.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw.strip()
        out[path.strip()] = value
    return out


def load_case_file(path: str | Path) -> Case:
    """A case from a TOML file::

        case = "pitch-loss-mrac"      # a registered case to start from (required)
        [scenario]
        t_end = 25.0
        [design]
        K = 5.0

    Unknown keys, wrong types and invalid values are reported with the file and field; nothing
    runs until the whole file is valid.
    """
    from adaptflight.schema import validate_file

    p = Path(path)
    origin = f"{p}: "
    f = validate_file(_case_file_model(), read_toml_file(p, ConfigError), origin, ConfigError)
    try:
        base = get_case(f.case)
    except ConfigError as exc:
        raise ConfigError(f"{origin}{exc}") from None
    flat = {f"scenario.{k}": v for k, v in f.scenario.items()}
    flat.update({f"design.{k}": v for k, v in f.design.items()})
    case = with_overrides(base, flat, origin)  # the tables against the dataclasses' own fields
    if f.description is not None:
        case = dataclasses.replace(case, description=f.description)
    return case


@functools.lru_cache(maxsize=1)
def _case_file_model():
    """The case file's top level (its ``scenario`` and ``design`` tables are checked against
    the dataclasses' own field declarations by :func:`with_overrides`)."""
    from typing import Any

    from adaptflight.schema import FileModel, Text

    class CaseFile(FileModel):
        case: Text
        description: Text | None = None
        scenario: dict[str, Any] = {}
        design: dict[str, Any] = {}

    return CaseFile
