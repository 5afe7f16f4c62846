"""Autopilot parameter files users already have, validated and mapped onto the baselines.

Readers (each returns a :class:`ParamFile`; any defect raises :class:`ParamFileError` naming the
file, the line, the parameter, the value and the rule):

* :func:`read_px4_params` — a QGroundControl/PX4 ``.params`` file (``# comments``; data lines
  ``vehicle-id <TAB> component-id <TAB> NAME <TAB> value <TAB> type``, type 6 int32, 9 float);
* :func:`read_ulog_params` — the initial parameters of a PX4 ULog (``pyulog``);
* :func:`read_ardupilot_params` — an ArduPilot ``.param`` (``NAME,VALUE``, Mission Planner) or
  ``.parm`` (``NAME VALUE``, MAVProxy) file;
* :func:`read_params` — by extension.

Mappings: :func:`px4_baseline` and :func:`ardupilot_baseline` build the baseline and its
allocator from a file and a :class:`~adaptflight.io.vehicle.Vehicle`. Each parameter the mapping
uses is checked against the range of its firmware documentation (PX4 ``*_params.yaml``;
ArduPilot ``@Range``); a name that is not one of them but is within 0.9 (difflib ratio) of one
is refused as a likely misspelling; a required parameter the file lacks is refused; an optional
one (introduced by later firmware) takes its default and is listed in the report.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path

from adaptflight.errors import ParameterError

__all__ = [
    "AP_SCHEMA",
    "PX4_SCHEMA",
    "MappingReport",
    "ParamFile",
    "ParamFileError",
    "ardupilot_baseline",
    "px4_baseline",
    "read_ardupilot_params",
    "read_params",
    "read_px4_params",
    "read_ulog_params",
]

_MAX_BYTES = 4 * 2**20


class ParamFileError(ParameterError):
    """A parameter file that cannot be read or mapped (names file, line, parameter, rule)."""


@dataclass(frozen=True)
class Spec:
    """One parameter the mapping reads: default, documented range, required or optional."""

    default: float
    lo: float
    hi: float
    required: bool = True
    integer: bool = False


def _px4_schema() -> dict[str, Spec]:
    inf = math.inf
    s: dict[str, Spec] = {}
    for ax, pmax, d in (("ROLL", 0.5, 0.003), ("PITCH", 0.6, 0.003), ("YAW", 0.6, 0.0)):
        p, i = (0.2, 0.1) if ax == "YAW" else (0.15, 0.2)
        s[f"MC_{ax}RATE_P"] = Spec(p, 0.0 if ax == "YAW" else 0.01, pmax)
        s[f"MC_{ax}RATE_I"] = Spec(i, 0.0, inf)
        s[f"MC_{ax}RATE_D"] = Spec(d, 0.0, 0.01 if ax == "ROLL" else inf)
        s[f"MC_{ax}RATE_FF"] = Spec(0.0, 0.0, inf)
        s[f"MC_{ax}RATE_K"] = Spec(1.0, 0.01, 5.0, required=False)  # PX4 >= 1.10
        s[f"MC_{ax}RATE_MAX"] = Spec(200.0 if ax == "YAW" else 220.0, 0.0, 1800.0)
    for name in ("MC_RR_INT_LIM", "MC_PR_INT_LIM", "MC_YR_INT_LIM"):
        s[name] = Spec(0.3, 0.0, inf, required=False)  # PX4 >= 1.8
    s["MC_ROLL_P"] = Spec(4.0, 0.0, 12.0)
    s["MC_PITCH_P"] = Spec(4.0, 0.0, 12.0)
    s["MC_YAW_P"] = Spec(2.8, 0.0, 5.0)
    s["MC_YAW_WEIGHT"] = Spec(0.4, 0.0, 1.0, required=False)
    s["MC_YAW_TQ_CUTOFF"] = Spec(0.0, 0.0, 10.0, required=False)  # PX4 >= 1.14 (default 2)
    s["MC_AIRMODE"] = Spec(0, 0, 2, required=False, integer=True)
    s["IMU_GYRO_CUTOFF"] = Spec(40.0, 0.0, 1000.0, required=False)
    s["IMU_DGYRO_CUTOFF"] = Spec(30.0, 0.0, 1000.0, required=False)
    s["IMU_GYRO_RATEMAX"] = Spec(400, 100, 2000, required=False, integer=True)
    s["MPC_THR_HOVER"] = Spec(0.5, 0.1, 0.8)
    s["THR_MDL_FAC"] = Spec(0.0, 0.0, 1.0, required=False)  # PX4 >= 1.7
    s["CA_ROTOR_COUNT"] = Spec(0, 0, 12, required=False, integer=True)
    for i in range(12):
        for k, (dflt, lo, hi) in {
            "PX": (0.0, -100.0, 100.0), "PY": (0.0, -100.0, 100.0),
            "KM": (0.05, -1.0, 1.0), "CT": (6.5, 0.0, 100.0),
        }.items():  # fmt: skip
            s[f"CA_ROTOR{i}_{k}"] = Spec(dflt, lo, hi, required=False)
    return s


def _ap_schema() -> dict[str, Spec]:
    s: dict[str, Spec] = {}
    for ax in ("RLL", "PIT", "YAW"):
        yaw = ax == "YAW"
        s[f"ATC_RAT_{ax}_P"] = Spec(0.18 if yaw else 0.135, 0.0, 2.5 if yaw else 0.5)
        s[f"ATC_RAT_{ax}_I"] = Spec(0.018 if yaw else 0.135, 0.0, 2.0)
        s[f"ATC_RAT_{ax}_D"] = Spec(0.0 if yaw else 0.0036, 0.0, 0.05)
        s[f"ATC_RAT_{ax}_FF"] = Spec(0.0, 0.0, 0.5)
        s[f"ATC_RAT_{ax}_IMAX"] = Spec(0.5, 0.0, 1.0)
        s[f"ATC_RAT_{ax}_FLTT"] = Spec(20.0, 0.0, 100.0, required=False)  # Copter >= 4.0
        s[f"ATC_RAT_{ax}_FLTE"] = Spec(2.5 if yaw else 0.0, 0.0, 100.0, required=False)
        s[f"ATC_RAT_{ax}_FLTD"] = Spec(0.0 if yaw else 20.0, 0.0, 100.0, required=False)
        s[f"ATC_RAT_{ax}_SMAX"] = Spec(0.0, 0.0, 200.0, required=False)
        s[f"ATC_ANG_{ax}_P"] = Spec(4.5, 0.0, 12.0)
    s["ATC_ACCEL_R_MAX"] = Spec(110000.0, 0.0, 180000.0)
    s["ATC_ACCEL_P_MAX"] = Spec(110000.0, 0.0, 180000.0)
    s["ATC_ACCEL_Y_MAX"] = Spec(27000.0, 0.0, 72000.0)
    for a in ("R", "P", "Y"):
        s[f"ATC_RATE_{a}_MAX"] = Spec(0.0, 0.0, 1080.0, required=False)
    s["ATC_THR_MIX_MAX"] = Spec(0.5, 0.5, 0.9, required=False)
    s["MOT_THST_EXPO"] = Spec(0.65, -1.0, 1.0)
    s["MOT_SPIN_MIN"] = Spec(0.15, 0.0, 0.3)
    s["MOT_SPIN_MAX"] = Spec(0.95, 0.9, 1.0)
    s["MOT_THST_HOVER"] = Spec(0.35, 0.125, 0.6875)
    s["MOT_YAW_HEADROOM"] = Spec(200, 0, 500, required=False, integer=True)
    s["SCHED_LOOP_RATE"] = Spec(400, 50, 2000, required=False, integer=True)
    s["FRAME_CLASS"] = Spec(1, 0, 20, required=False, integer=True)
    return s


#: Real parameters near the mapped names that the mapping does not use (not misspellings).
_PX4_UNUSED = {f"CA_ROTOR{i}_{k}" for i in range(12) for k in ("AX", "AY", "AZ", "PZ", "TILT")}
_AP_UNUSED = {
    f"ATC_RAT_{a}_{k}" for a in ("RLL", "PIT", "YAW") for k in ("NEF", "NTF", "PDMX", "D_FF")
}

#: The PX4 parameters the mapping reads, with their defaults and ranges (PX4 ``*_params.yaml``:
#: mc_rate_control @e87d6af, mc_att_control @4f0eb72, control_allocator, sensors).
PX4_SCHEMA = _px4_schema()
#: The ArduPilot parameters the mapping reads (Copter 4.x defaults and ``@Range``).
AP_SCHEMA = _ap_schema()


@dataclass(frozen=True)
class ParamFile:
    """Parameters read from one file: ``values`` by name, ``lines`` (1-based; 0 for a ULog)."""

    path: str
    kind: str
    values: dict[str, float]
    lines: dict[str, int] = field(default_factory=dict)

    def where(self, name: str) -> str:
        line = self.lines.get(name, 0)
        return f"{self.path}:{line}" if line else f"{self.path}"

    def __contains__(self, name: str) -> bool:
        return name in self.values


def _text(path: Path) -> str:
    try:
        if path.is_dir():
            raise ParamFileError(f"{path}: is a directory, not a parameter file")
        if path.stat().st_size > _MAX_BYTES:
            raise ParamFileError(f"{path}: larger than 4 MiB; not a parameter file")
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ParamFileError(f"{path}: no such file") from None
    except OSError as exc:
        raise ParamFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if b"\x00" in raw:
        raise ParamFileError(f"{path}: binary data; a parameter file is text")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ParamFileError(f"{path}: not UTF-8 text (byte {exc.start})") from None


def _value(path, lineno, name, text) -> float:
    try:
        if "_" in text:  # Python's float() reads 0.1_5 as 0.15; no autopilot writes that
            raise ValueError(text)
        v = float(text)
    except ValueError:
        raise ParamFileError(f"{path}:{lineno}: {name} must be a number; got {text!r}") from None
    if not math.isfinite(v):
        raise ParamFileError(f"{path}:{lineno}: {name} must be finite; got {text!r}")
    return v


def _store(path, values, lines, lineno, name, v):
    if not name or not all(c.isalnum() or c == "_" for c in name):
        raise ParamFileError(
            f"{path}:{lineno}: parameter name must be letters, digits and _; got {name!r}"
        )
    if name in values:
        raise ParamFileError(f"{path}:{lineno}: {name} is set twice (first at line {lines[name]})")
    values[name] = v
    lines[name] = lineno


def read_px4_params(path: str | Path) -> ParamFile:
    """A QGroundControl ``.params`` file (tab-separated; 5 fields per data line)."""
    p = Path(path)
    values: dict[str, float] = {}
    lines: dict[str, int] = {}
    for n, raw in enumerate(_text(p).splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split("\t") if "\t" in line else line.split()
        if len(parts) != 5:
            raise ParamFileError(
                f"{p}:{n}: a data line must have 5 fields (vehicle, component, name, value, "
                f"type); got {len(parts)}: {line[:60]!r}"
            )
        name, text, typ = parts[2], parts[3], parts[4]
        v = _value(p, n, name, text)
        if typ.strip() not in ("1", "2", "3", "4", "5", "6", "7", "8", "9"):
            raise ParamFileError(f"{p}:{n}: {name} type must be a MAVLink type 1-9; got {typ!r}")
        if typ.strip() in ("1", "2", "3", "4", "5", "6", "7", "8") and v != int(v):
            raise ParamFileError(f"{p}:{n}: {name} is an integer parameter; got {text!r}")
        _store(p, values, lines, n, name, v)
    if not values:
        raise ParamFileError(f"{p}: no parameters (is this a QGroundControl .params file?)")
    return ParamFile(str(p), "px4", values, lines)


_ULOG_MAGIC = b"ULog\x01\x12\x35"


def open_ulog(p: Path):
    """The ULog at ``p`` opened for reading, after checking its magic bytes (a clear error for a
    file that is not a ULog, and no file handle left open by the parser)."""
    try:
        fh = open(p, "rb")  # noqa: SIM115 - returned to a with-block
    except FileNotFoundError:
        raise ParamFileError(f"{p}: no such file") from None
    except OSError as exc:
        raise ParamFileError(f"{p}: cannot be read ({exc.strerror or exc})") from None
    if fh.read(7) != _ULOG_MAGIC:
        fh.close()
        raise ParamFileError(f"{p}: not a readable ULog (no ULog header)")
    fh.seek(0)
    return fh


def read_ulog_params(path: str | Path) -> ParamFile:
    """The initial parameters of a PX4 ULog."""
    p = Path(path)
    try:
        from pyulog import ULog

        with open_ulog(p) as fh:
            ulog = ULog(fh, message_name_filter_list=[])
    except ParamFileError:
        raise
    except Exception as exc:  # pyulog raises bare exceptions on a corrupt header
        raise ParamFileError(f"{p}: not a readable ULog ({type(exc).__name__}: {exc})") from None
    values = {k: float(v) for k, v in ulog.initial_parameters.items()}
    if not values:
        raise ParamFileError(f"{p}: the ULog has no initial parameters")
    return ParamFile(str(p), "px4", values, {})


def read_ardupilot_params(path: str | Path) -> ParamFile:
    """An ArduPilot ``NAME,VALUE`` or ``NAME VALUE`` file (``#`` comments)."""
    p = Path(path)
    values: dict[str, float] = {}
    lines: dict[str, int] = {}
    for n, raw in enumerate(_text(p).splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = [x for x in line.replace(",", " ").split() if x]
        if len(parts) != 2:
            raise ParamFileError(
                f"{p}:{n}: a line must be NAME,VALUE or NAME VALUE; got {line[:60]!r}"
            )
        _store(p, values, lines, n, parts[0], _value(p, n, parts[0], parts[1]))
    if not values:
        raise ParamFileError(f"{p}: no parameters (is this an ArduPilot .param file?)")
    return ParamFile(str(p), "ardupilot", values, lines)


def read_params(path: str | Path) -> ParamFile:
    """By extension: ``.params`` (PX4/QGC), ``.ulg`` (ULog), ``.param``/``.parm`` (ArduPilot)."""
    suffix = Path(path).suffix.lower()
    readers = {".params": read_px4_params, ".ulg": read_ulog_params,
               ".param": read_ardupilot_params, ".parm": read_ardupilot_params}  # fmt: skip
    if suffix not in readers:
        raise ParamFileError(f"{path}: extension must be one of {sorted(readers)}; got {suffix!r}")
    return readers[suffix](path)


@dataclass
class MappingReport:
    """What a mapping did: parameters taken from the file, defaulted, or from the vehicle."""

    used: dict[str, float] = field(default_factory=dict)
    defaulted: dict[str, float] = field(default_factory=dict)
    from_vehicle: list[str] = field(default_factory=list)


class _Reader:
    def __init__(self, pf: ParamFile, schema: dict[str, Spec], families: tuple[str, ...], unused):
        self.pf, self.schema, self.report = pf, schema, MappingReport()
        known = list(schema)
        for name in pf.values:
            if name in schema or name in unused or not name.startswith(families):
                continue
            close = difflib.get_close_matches(name, known, n=1, cutoff=0.9)
            if close and abs(len(close[0]) - len(name)) <= 1:
                raise ParamFileError(
                    f"{pf.where(name)}: {name} is not a parameter this mapping knows "
                    f"(did you mean {close[0]}?)"
                )

    def get(self, name: str) -> float:
        spec = self.schema[name]
        if name not in self.pf:
            if spec.required:
                raise ParamFileError(f"{self.pf.path}: {name} is missing (the mapping needs it)")
            self.report.defaulted[name] = spec.default
            return spec.default
        v = self.pf.values[name]
        if not spec.lo <= v <= spec.hi or (spec.integer and v != int(v)):
            kind = "an integer " if spec.integer else ""
            raise ParamFileError(
                f"{self.pf.where(name)}: {name} must be {kind}in [{spec.lo:g}, {spec.hi:g}] "
                f"(its documented range); got {v:g}"
            )
        self.report.used[name] = v
        return v

    def triple(self, fmt: str, axes=("ROLL", "PITCH", "YAW")) -> tuple[float, float, float]:
        return tuple(self.get(fmt.format(a)) for a in axes)  # type: ignore[return-value]


def px4_baseline(pf: ParamFile, vehicle, *, rate: int | None = None, attitude_divider: int = 4):
    """PX4's multicopter baseline and allocator from ``pf`` for ``vehicle``.

    Returns ``(PX4Multicopter, PX4Allocator, MappingReport)``. ``rate`` (Hz) overrides
    ``IMU_GYRO_RATEMAX``. Without ``CA_ROTOR*`` parameters (PX4 before control allocation,
    1.13) the allocator's geometry, ``CT`` and ``KM`` come from the vehicle.
    """
    from adaptflight.controllers.baseline.position import PositionLoops
    from adaptflight.controllers.baseline.px4 import (
        PX4Allocator,
        PX4AttitudeControl,
        PX4Multicopter,
        PX4RateControl,
    )
    from adaptflight.vehicle.geometry import RotorGeometry

    if pf.kind != "px4":
        raise ParamFileError(f"{pf.path}: a PX4 parameter file is needed; got an {pf.kind} file")
    r = _Reader(pf, PX4_SCHEMA, ("MC_", "CA_ROTOR", "IMU_", "MPC_THR", "THR_MDL"), _PX4_UNUSED)
    hz = int(r.get("IMU_GYRO_RATEMAX")) if rate is None else rate
    rc = PX4RateControl(
        p=r.triple("MC_{}RATE_P"), i=r.triple("MC_{}RATE_I"), d=r.triple("MC_{}RATE_D"),
        ff=r.triple("MC_{}RATE_FF"), k=r.triple("MC_{}RATE_K"),
        int_lim=r.triple("MC_{}_INT_LIM", ("RR", "PR", "YR")),
        gyro_cutoff=min(r.get("IMU_GYRO_CUTOFF"), 0.45 * hz),
        dgyro_cutoff=min(r.get("IMU_DGYRO_CUTOFF"), 0.45 * hz),
        yaw_torque_cutoff=r.get("MC_YAW_TQ_CUTOFF"), rate=hz,
    )  # fmt: skip
    att = PX4AttitudeControl(
        p=r.triple("MC_{}_P"),
        yaw_weight=r.get("MC_YAW_WEIGHT"),
        rate_max=tuple(math.radians(v) for v in r.triple("MC_{}RATE_MAX")),
    )
    n = int(r.get("CA_ROTOR_COUNT"))
    if n:
        if n != vehicle.n_rotors:
            raise ParamFileError(
                f"{pf.where('CA_ROTOR_COUNT')}: CA_ROTOR_COUNT must match the vehicle's "
                f"{vehicle.n_rotors} rotors; got {n}"
            )
        km = [r.get(f"CA_ROTOR{i}_KM") for i in range(n)]
        try:
            geom = RotorGeometry(
                positions=[(r.get(f"CA_ROTOR{i}_PX"), r.get(f"CA_ROTOR{i}_PY")) for i in range(n)],
                directions=[1 if k > 0 else -1 for k in km],
                name="CA_ROTOR*",
            )
        except ParameterError as exc:  # name the file and its fields, not only the rule
            raise ParamFileError(
                f"{pf.where('CA_ROTOR0_PX')}: CA_ROTORi_PX/PY/KM (i < {n}): {exc}"
            ) from None
        ct = [r.get(f"CA_ROTOR{i}_CT") for i in range(n)]
        km = [abs(k) for k in km]
    else:
        geom, ct, km = vehicle.rotors, vehicle.thrust_max, vehicle.k_torque / vehicle.k_thrust
        r.report.from_vehicle += ["rotor geometry", "CA_ROTORi_CT", "CA_ROTORi_KM"]
    alloc = PX4Allocator(
        rotors=geom, ct=ct, km=km, thrust_curve=r.get("THR_MDL_FAC"),
        airmode=int(r.get("MC_AIRMODE")),
    )  # fmt: skip
    base = PX4Multicopter(
        rate=rc, attitude=att, attitude_divider=attitude_divider,
        position=PositionLoops(mass=vehicle.mass, g=vehicle.g, ts=1.0 / hz),
        hover_thrust=r.get("MPC_THR_HOVER"),
    )  # fmt: skip
    return base, alloc, r.report


def ardupilot_baseline(pf: ParamFile, vehicle, *, rate: int | None = None):
    """ArduCopter's baseline and mixer from ``pf`` for ``vehicle``: ``(ArduCopter,
    APMotorsMatrix, MappingReport)``; the frame geometry comes from the vehicle (``FRAME_CLASS``
    must agree: 1 quad, 2 hexa). ``rate`` (Hz) overrides ``SCHED_LOOP_RATE``."""
    from adaptflight.controllers.baseline.ardupilot import (
        APAttitudeControl,
        APMotorsMatrix,
        APRatePID,
        ArduCopter,
    )
    from adaptflight.controllers.baseline.position import PositionLoops

    if pf.kind != "ardupilot":
        raise ParamFileError(
            f"{pf.path}: an ArduPilot parameter file is needed; got a {pf.kind} file"
        )
    r = _Reader(pf, AP_SCHEMA, ("ATC_", "MOT_", "SCHED_"), _AP_UNUSED)
    hz = int(r.get("SCHED_LOOP_RATE")) if rate is None else rate
    frame = int(r.get("FRAME_CLASS"))
    rotors = {1: 4, 2: 6, 3: 8}.get(frame)
    if rotors != vehicle.n_rotors:
        raise ParamFileError(
            f"{pf.where('FRAME_CLASS')}: FRAME_CLASS must match the vehicle's {vehicle.n_rotors} "
            f"rotors (1 quad, 2 hexa, 3 octa); got {frame}"
        )
    axes = ("RLL", "PIT", "YAW")
    pid = APRatePID(
        p=r.triple("ATC_RAT_{}_P", axes), i=r.triple("ATC_RAT_{}_I", axes),
        d=r.triple("ATC_RAT_{}_D", axes), ff=r.triple("ATC_RAT_{}_FF", axes),
        imax=r.triple("ATC_RAT_{}_IMAX", axes), flt_t=r.triple("ATC_RAT_{}_FLTT", axes),
        flt_e=r.triple("ATC_RAT_{}_FLTE", axes), flt_d=r.triple("ATC_RAT_{}_FLTD", axes),
        smax=r.triple("ATC_RAT_{}_SMAX", axes), rate=hz,
    )  # fmt: skip
    att = APAttitudeControl(
        p=r.triple("ATC_ANG_{}_P", axes),
        accel_max=tuple(math.radians(v / 100) for v in r.triple("ATC_ACCEL_{}_MAX", "RPY")),
        rate_max=tuple(math.radians(v) for v in r.triple("ATC_RATE_{}_MAX", "RPY")),
        rate=hz,
    )
    hover = r.get("MOT_THST_HOVER")
    mix = APMotorsMatrix(
        rotors=vehicle.rotors, expo=r.get("MOT_THST_EXPO"), spin_min=r.get("MOT_SPIN_MIN"),
        spin_max=r.get("MOT_SPIN_MAX"), yaw_headroom=r.get("MOT_YAW_HEADROOM") / 1000.0,
        throttle_hover=hover, thr_mix=r.get("ATC_THR_MIX_MAX"),
    )  # fmt: skip
    r.report.from_vehicle.append("frame geometry")
    base = ArduCopter(
        rate=pid, attitude=att, throttle_hover=hover,
        position=PositionLoops(mass=vehicle.mass, g=vehicle.g, ts=1.0 / hz),
    )  # fmt: skip
    return base, mix, r.report
