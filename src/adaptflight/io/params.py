"""Autopilot parameter files users already have, validated and mapped onto the baselines.

Readers (each returns a :class:`ParamFile`; any defect raises :class:`ParamFileError` naming the
file, the line, the parameter, the value and the rule):

* :func:`read_px4_params` — a QGroundControl/PX4 ``.params`` file (``# comments``; data lines
  ``vehicle-id <TAB> component-id <TAB> NAME <TAB> value <TAB> type``, type 6 int32, 9 float);
* :func:`read_ulog_params` — the initial parameters of a PX4 ULog (``pyulog``);
* :func:`read_ardupilot_params` — an ArduPilot ``.param`` (``NAME,VALUE``, Mission Planner) or
  ``.parm`` (``NAME VALUE``, MAVProxy) file, e.g. a ``Tools/Frame_params`` delta;
* :func:`read_px4_airframe` — a PX4 airframe file (``ROMFS/.../airframes/4001_gz_x500``: its
  ``param set-default NAME VALUE`` lines);
* :func:`read_params` — by extension (a file without one is read as an airframe file when it
  has ``param set`` lines).

Mappings: :func:`px4_baseline` and :func:`ardupilot_baseline` build the baseline and its
allocator from a file and a :class:`~adaptflight.io.vehicle.Vehicle`. Each parameter the mapping
uses is checked against the range of its firmware documentation (PX4 ``*_params.yaml``;
ArduPilot ``@Range``). Every parameter of the file is accounted for in the
:class:`MappingReport`: used, read but not modelled (with why, and a warning where the value
changes the controller), outside the modelled loops, or refused -- an unknown name of a modelled
family, with the nearest known one. What the file does not set comes from the defaults of the
stated firmware version (partial files: airframe files, frame deltas, subsets) and is listed.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from adaptflight.errors import ParameterError
from adaptflight.io.files import ParamFile, ParamFileError, open_ulog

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
    "read_px4_airframe",
    "read_px4_params",
    "read_ulog_params",
]

_MAX_BYTES = 4 * 2**20


@dataclass(frozen=True)
class Spec:
    """One parameter the mapping reads: default, documented range; ``required``: every
    firmware version the mapping reads has it (an optional one came with a later version)."""

    default: float
    lo: float
    hi: float
    required: bool = True
    integer: bool = False
    #: ArduPilot does not enforce ``@Range`` (autotune goes beyond it): outside [lo, hi] but
    #: within [hard_lo, hard_hi] is flown with a warning; None: the range is a hard one
    hard: tuple[float, float] | None = None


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
    # the land detector's gate on the rate integrator (px4_land.PX4LandDetector)
    s["MPC_THR_MIN"] = Spec(0.12, 0.05, 1.0, required=False)
    # @min 0.6 in current PX4; older logs carry 0.5, and the detector floors it at 0.1
    s["MPC_LAND_SPEED"] = Spec(0.7, 0.1, 10.0, required=False)
    s["LNDMC_Z_VEL_MAX"] = Spec(0.25, 0.0, 10.0, required=False)
    s["LNDMC_XY_VEL_MAX"] = Spec(1.5, 0.0, 10.0, required=False)
    s["LNDMC_ROT_MAX"] = Spec(20.0, 0.0, 360.0, required=False)
    s["LNDMC_TRIG_TIME"] = Spec(1.0, 0.1, 10.0, required=False)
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
        soft = (0.0, 100.0)  # ArduPilot does not enforce @Range: autotune goes beyond it
        s[f"ATC_RAT_{ax}_P"] = Spec(0.18 if yaw else 0.135, 0.0, 2.5 if yaw else 0.5, hard=soft)
        s[f"ATC_RAT_{ax}_I"] = Spec(0.018 if yaw else 0.135, 0.0, 2.0, hard=soft)
        s[f"ATC_RAT_{ax}_D"] = Spec(0.0 if yaw else 0.0036, 0.0, 0.05, hard=soft)
        s[f"ATC_RAT_{ax}_FF"] = Spec(0.0, 0.0, 0.5, hard=soft)
        s[f"ATC_RAT_{ax}_IMAX"] = Spec(0.5, 0.0, 1.0)
        s[f"ATC_RAT_{ax}_FLTT"] = Spec(20.0, 0.0, 100.0, required=False)  # Copter >= 4.0
        s[f"ATC_RAT_{ax}_FLTE"] = Spec(2.5 if yaw else 0.0, 0.0, 100.0, required=False)
        s[f"ATC_RAT_{ax}_FLTD"] = Spec(20.0, 0.0, 100.0, required=False)
        s[f"ATC_RAT_{ax}_SMAX"] = Spec(0.0, 0.0, 200.0, required=False)
        s[f"ATC_RAT_{ax}_PDMX"] = Spec(0.0, 0.0, 1.0, required=False, hard=(0.0, 100.0))
        s[f"ATC_RAT_{ax}_D_FF"] = Spec(0.0, 0.0, 0.02, required=False, hard=(0.0, 100.0))
        s[f"ATC_ANG_{ax}_P"] = Spec(4.5, 3.0, 12.0, hard=(0.0, 100.0))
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
    s["INS_GYRO_FILTER"] = Spec(20.0, 0.0, 256.0, required=False)  # AP_InertialSensor
    s["FRAME_CLASS"] = Spec(1, 0, 20, required=False, integer=True)
    return s


@dataclass(frozen=True)
class Known:
    """A family of real parameters the model does not use: ``pattern`` (a full-match regex),
    why it does not matter, and ``warn(value)`` -> the warning where a value does matter."""

    pattern: str
    why: str
    warn: object = None

    def matches(self, name: str) -> bool:
        return re.fullmatch(self.pattern, name) is not None


def _nonzero(msg):
    return lambda v: msg if v != 0 else None


#: PX4 parameters of the modelled families that are real but not modelled (read in the PX4 tree:
#: mc_rate_control/mc_rate_control_params.yaml, mc_acro_params.yaml, mc_att_control_params.yaml,
#: control_allocator, sensors/vehicle_angular_velocity; older names from PX4 1.8-1.13 logs).
PX4_KNOWN = (
    Known(r"MC_ACRO_\w+", "acro-mode stick mapping (no pilot in the model)"),
    Known(r"MC_AT_\w+", "the autotuner (not run)"),
    Known(
        r"MC_SLOW_\w+|MC_MAN_TILT_TAU|MC_ORBIT_RAD_MAX|MC_YAWRAUTO_MAX|MC_RATT_TH",
        "flight-task and manual-mode limits (no pilot, no flight task in the model)",
    ),
    Known(
        r"MC_BAT_SCALE_EN",
        "battery-voltage scaling of the rate loop (no battery model)",
        _nonzero(
            "MC_BAT_SCALE_EN = 1 scales the rate loop's output with the battery voltage; "
            "the model flies a full battery"
        ),
    ),
    Known(
        r"MC_TPA_BREAK_\w",
        "thrust PID attenuation break (PX4 < 1.12; 1: off)",
        lambda v: (
            None
            if v >= 1
            else "thrust PID attenuation (MC_TPA_*, PX4 < 1.12) lowers the rate gains above the "
            "break "
            "thrust; not modelled"
        ),
    ),
    Known(r"MC_TPA_\w+", "thrust PID attenuation (PX4 < 1.12)"),
    Known(
        r"MC_(ROLL|PITCH)_TC",
        "attitude time constants (PX4 < 1.11; 0.2 s leaves the gains)",
        lambda v: (
            None
            if abs(v - 0.2) < 1e-6
            else f"an attitude time constant of {v:g} s (not 0.2) scales PX4 < 1.11's gains; "
            "the model "
            "uses the gains as written"
        ),
    ),
    Known(
        r"MC_YAW_FF",
        "yaw feed-forward of PX4 < 1.11",
        _nonzero("MC_YAW_FF feeds the yaw setpoint rate forward in PX4 < 1.11; not modelled"),
    ),
    Known(
        r"MC_REF_\w+",
        "the attitude reference model",
        lambda v: (
            "PX4's attitude reference model (MC_REF_*) smooths the attitude setpoint and "
            "feeds its rate forward; the model's attitude loop acts on the raw setpoint"
        ),
    ),
    Known(r"CA_ROTOR\d+_(AX|AY|AZ|PZ|TILT)", "rotor axes and heights (vertical rotors assumed)"),
    Known(
        r"CA_(AIRFRAME|METHOD|FAILURE_MODE|R_REV|MAX_SVO_THROW)",
        "the allocator's configuration (a multirotor, pseudo-inverse)",
    ),
    Known(
        r"CA_(R|SV)\d+_SLEW",
        "actuator slew limits (0: off)",
        _nonzero("an actuator slew limit (CA_*_SLEW) is set; the model's motors have none"),
    ),
    Known(
        r"IMU_GYRO_NF\d?_(FRQ|FREQ)",
        "static notch filters (0 Hz: off)",
        _nonzero("a notch filter in the rate loop (IMU_GYRO_NF*) is set; not modelled"),
    ),
    Known(r"IMU_GYRO_NF\d?_BW", "the static notches' bandwidths"),
    Known(
        r"IMU_GYRO_DNF_EN|IMU_GYRO_FFT_EN",
        "dynamic notches (0: off)",
        _nonzero(
            "a dynamic notch (IMU_GYRO_DNF_EN / IMU_GYRO_FFT_EN) filters the rate loop's "
            "gyro; not modelled"
        ),
    ),
    Known(r"IMU_GYRO_DNF_\w+|IMU_GYRO_FFT_\w+", "the dynamic notches' settings"),
    Known(
        r"IMU_ACCEL_CUTOFF|IMU_GYRO_CAL_EN|IMU_INTEG_RATE|IMU_\w+",
        "sensor processing outside the rate loop's gyro and D-term filters",
    ),
    Known(r"MPC_\w+", "the position controller: the model flies adaptflight's own position loops"),
    Known(r"LNDMC_\w+", "the land detector's other settings (altitude limits, free-fall test)"),
)
#: ArduPilot parameters of the modelled families that are real but not modelled
#: (AC_AttitudeControl, AC_AttitudeControl_Multi, AP_MotorsMulticopter var_info; Copter 4.x).
AP_KNOWN = (
    Known(
        r"ATC_RAT_(RLL|PIT|YAW)_(NEF|NTF)",
        "the rate PID's notch filters (0: off)",
        _nonzero("a notch filter on a rate PID (ATC_RAT_*_NEF/NTF) is set; not modelled"),
    ),
    Known(
        r"ATC_RATE_FF_ENAB",
        "the attitude controller's input shaping (0 in the model)",
        _nonzero(
            "ATC_RATE_FF_ENAB = 1 (the Copter default): the firmware shapes the "
            "attitude target with ATC_ACCEL_*_MAX and feeds its rate forward; the model "
            "flies ATC_RATE_FF_ENAB = 0"
        ),
    ),
    Known(
        r"ATC_(SLEW_YAW|ANG_LIM_TC|INPUT_TC|THR_MIX_MIN|THR_MIX_MAN|THR_G_BOOST|HOVR_ROL_TRM|"
        r"LAND_[RPY]_MULT|RATE_WPY_MAX|ANGLE_BOOST)",
        "pilot-input shaping, landing and throttle-mix limits outside the modelled loops",
    ),
    Known(
        r"MOT_(PWM_TYPE|PWM_MIN|PWM_MAX|SAFE_DISARM|SAFE_TIME|SPOOL_TIME|SPOOL_TIM_DN|SPIN_ARM|"
        r"BAT_\w+|HOVER_LEARN|BOOST_SCALE|YAW_SV_ANGLE|OPTIONS|THST_LIN|SPIN_MIN_DN)",
        "the ESC protocol, arming, spool-up and battery compensation (outside the flight)",
    ),
    Known(
        r"MOT_SLEW_(UP|DN)_TIME",
        "motor slew limits (0: off)",
        _nonzero("a motor slew limit (MOT_SLEW_*) is set; the model's motors have none"),
    ),
    Known(
        r"INS_(HNTCH|HNTC2|NOTCH)_ENABLE",
        "harmonic and static notches (0: off)",
        _nonzero("a notch filter on the gyro (INS_*NTCH*_ENABLE = 1) is on; not modelled"),
    ),
    Known(r"INS_\w+", "sensor configuration and calibration outside the rate loop"),
    Known(r"PSC_\w+", "the position controller: the model flies adaptflight's own position loops"),
    Known(r"SCHED_\w+", "the scheduler's other settings"),
)

#: Firmware defaults of parameters the model does not use but that change the controller:
#: a file that does not set them flies them (and gets their warning).
AP_UNSET_DEFAULTS = {"ATC_RATE_FF_ENAB": 1.0}
PX4_UNSET_DEFAULTS: dict[str, float] = {}

#: Both spellings of a parameter across firmware versions: the new name -> (the old one, the
#: factor from the new units to the old). Copter 4.6 renamed ATC_ACCEL_*_MAX (centidegrees/s^2)
#: to ATC_ACC_*_MAX (degrees/s^2), e.g. Tools/Frame_params/Holybro-X500v2-bdshot.param.
AP_ALIASES = {f"ATC_ACC_{a}_MAX": (f"ATC_ACCEL_{a}_MAX", 100.0) for a in "RPY"}

#: Defaults that changed between firmware versions: name -> [(first version, default), ...];
#: the schema's default applies before the first entry.
PX4_VERSION_DEFAULTS = {
    "IMU_DGYRO_CUTOFF": [((1, 16), 20.0)],  # 30 Hz up to 1.15
    "MC_YAW_TQ_CUTOFF": [((1, 14), 2.0)],  # the filter came in 1.14
}
#: The firmware whose defaults fill what a file does not set.
PX4_CURRENT, AP_CURRENT = "1.16", "4.6"


#: The PX4 parameters the mapping reads, with their defaults and ranges (PX4 ``*_params.yaml``:
#: mc_rate_control @e87d6af, mc_att_control @4f0eb72, control_allocator, sensors).
PX4_SCHEMA = _px4_schema()
#: The ArduPilot parameters the mapping reads (Copter 4.x defaults and ``@Range``).
AP_SCHEMA = _ap_schema()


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


def read_ulog_params(path: str | Path) -> ParamFile:
    """The initial parameters of a PX4 ULog."""
    from adaptflight.io.ulog_integrity import ulog_integrity

    p = Path(path)
    try:
        from pyulog import ULog

        with open_ulog(p) as fh:
            ulog = ULog(fh, message_name_filter_list=[])
    except ParamFileError:
        raise
    except Exception as exc:  # pyulog raises bare exceptions on a corrupt header
        why = "; ".join(ulog_integrity(p).notes())
        raise ParamFileError(
            f"{p}: not a readable ULog ({type(exc).__name__}: {exc}){'; ' + why if why else ''}"
        ) from None
    notes = tuple(n for n in ulog_integrity(p).notes() if "dropped" not in n)
    values = {k: float(v) for k, v in ulog.initial_parameters.items()}
    if not values:
        why = f" ({'; '.join(notes)})" if notes else ""
        raise ParamFileError(f"{p}: the ULog has no initial parameters{why}")
    return ParamFile(str(p), "px4", values, {}, notes)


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


_AIRFRAME_LINE = re.compile(r"\s*param\s+(set-default|set)\s+(\S+)\s+(\S+)\s*(#.*)?$")


def read_px4_airframe(path: str | Path) -> ParamFile:
    """A PX4 airframe file: its ``param set-default NAME VALUE`` (and ``param set``) lines; the
    rest of the shell script is not parameters."""
    p = Path(path)
    values: dict[str, float] = {}
    lines: dict[str, int] = {}
    for n, raw in enumerate(_text(p).splitlines(), 1):
        m = _AIRFRAME_LINE.match(raw)
        if m is None:
            if re.match(r"\s*param\s+set", raw):
                raise ParamFileError(f"{p}:{n}: a param line must be 'param set-default NAME "
                                     f"VALUE'; got {raw.strip()[:60]!r}")  # fmt: skip
            continue
        _store(p, values, lines, n, m.group(2), _value(p, n, m.group(2), m.group(3)))
    if not values:
        raise ParamFileError(f"{p}: no 'param set-default' lines (is this a PX4 airframe file?)")
    return ParamFile(str(p), "px4", values, lines)


def _read_bin(path) -> ParamFile:
    from adaptflight.io.dataflash import read_dataflash_params

    return read_dataflash_params(path)


def read_params(path: str | Path) -> ParamFile:
    """By extension: ``.params`` (PX4/QGC), ``.ulg`` (ULog), ``.param``/``.parm`` (ArduPilot),
    ``.bin`` (an ArduPilot DataFlash log); a file without an extension (a PX4 airframe file) by
    its ``param set-default`` lines."""
    suffix = Path(path).suffix.lower()
    readers = {".params": read_px4_params, ".ulg": read_ulog_params,
               ".param": read_ardupilot_params, ".parm": read_ardupilot_params,
               ".bin": _read_bin}  # fmt: skip
    if suffix not in readers:
        if suffix == "" or suffix.lstrip(".").isdigit() or "_" in suffix:  # 4001_gz_x500
            return read_px4_airframe(path)
        raise ParamFileError(
            f"{path}: extension must be one of {sorted(readers)} (or none: a PX4 airframe "
            f"file); got {suffix!r}"
        )
    return readers[suffix](path)


@dataclass
class MappingReport:
    """Every parameter of a file, accounted for: used by the mapping (``from_file``, range
    checked), absent from the file and taken from the firmware defaults of ``firmware``
    (``defaults``), read but not modelled (``not_modelled``: name -> (value, why)), outside the
    loops the model covers (``outside``: other subsystems, by name), or from the vehicle file
    (``from_vehicle``); ``warnings`` where a value changes the controller the model flies."""

    firmware: str = ""
    from_file: dict[str, float] = field(default_factory=dict)
    defaults: dict[str, float] = field(default_factory=dict)
    not_modelled: dict[str, tuple[float, str]] = field(default_factory=dict)
    outside: list[str] = field(default_factory=list)
    from_vehicle: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def used(self) -> dict[str, float]:
        """The parameters the mapping took from the file (``from_file``)."""
        return self.from_file

    @property
    def defaulted(self) -> dict[str, float]:
        """The parameters the mapping took from the firmware defaults (``defaults``)."""
        return self.defaults

    def as_dict(self) -> dict:
        return {
            "firmware": self.firmware,
            "from_file": dict(self.from_file),
            "defaults": dict(self.defaults),
            "not_modelled": {k: {"value": v, "why": w} for k, (v, w) in self.not_modelled.items()},
            "outside": list(self.outside),
            "from_vehicle": list(self.from_vehicle),
            "warnings": list(self.warnings),
        }

    def describe(self) -> str:
        """The report as text: counts, the defaulted names, the warnings."""
        lines = [
            f"{len(self.from_file)} parameters from the file, {len(self.defaults)} from the "
            f"{self.firmware} defaults, {len(self.not_modelled)} read but not modelled, "
            f"{len(self.outside)} outside the modelled loops"
        ]
        if self.defaults:
            lines.append("defaults: " + ", ".join(f"{k}={v:g}" for k, v in self.defaults.items()))
        if self.from_vehicle:
            lines.append("from the vehicle: " + ", ".join(self.from_vehicle))
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)


def _version(text: str, what: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in str(text).lstrip("v").split(".")[:2])
    except ValueError:
        raise ParamFileError(
            f"firmware: {text!r} must be a version such as 1.15 ({what})"
        ) from None


class _Reader:
    """Accounts for every parameter of ``pf`` (see :class:`MappingReport`) and reads the
    mapping's parameters, merging the firmware defaults for what the file does not set."""

    def __init__(self, pf: ParamFile, schema: dict[str, Spec], refuse: tuple[str, ...],
                 known: tuple, firmware: str, *, aliases=None, version_defaults=None,
                 unset=None):  # fmt: skip
        self.pf, self.schema = pf, schema
        self.report = MappingReport(firmware=firmware)
        self.version = _version(firmware.split()[-1], firmware)
        self.version_defaults = version_defaults or {}
        values, self.lines = dict(pf.values), dict(pf.lines)
        for new, (old, factor) in (aliases or {}).items():
            if new in values:
                v = values.pop(new) * factor
                if old in values and abs(values[old] - v) > 1e-9 * max(1.0, abs(v)):
                    raise ParamFileError(
                        f"{pf.where(new)}: {new} = {v / factor:g} and {old} = {values[old]:g} "
                        f"are one parameter (two firmware spellings, {old} = {factor:g} x {new}); "
                        "give one, or equal values"
                    )
                values[old] = v
                self.lines[old] = pf.lines.get(new, 0)
                self.report.not_modelled[new] = (v / factor, f"read as {old} = {v:g}")
        self.values = values
        for name, v in values.items():
            if name in schema:
                continue
            k = next((k for k in known if k.matches(name)), None)
            if k is not None:
                self.report.not_modelled[name] = (v, k.why)
                msg = k.warn(v) if k.warn is not None else None
                if msg:
                    self.report.warnings.append(f"{name} = {v:g}: {msg}")
                continue
            if name.startswith(refuse):
                close = difflib.get_close_matches(name, list(schema), n=1, cutoff=0.6)
                hint = f" (did you mean {close[0]}?)" if close else ""
                raise ParamFileError(
                    f"{pf.where(name)}: {name} is not a parameter of the loops this mapping "
                    f"models{hint}; remove it or correct its name"
                )
            self.report.outside.append(name)
        for name, v in (unset or {}).items():  # the firmware flies its default of these
            if name not in values:
                k = next(k for k in known if k.matches(name))
                msg = k.warn(v)
                if msg:
                    self.report.warnings.append(f"{name} (not set; the default {v:g}): {msg}")

    def where(self, name: str) -> str:
        line = self.lines.get(name, 0)
        return f"{self.pf.path}:{line}" if line else f"{self.pf.path}"

    def default(self, name: str) -> float:
        """The firmware default of ``name`` for the report's firmware version."""
        d = self.schema[name].default
        for first, value in self.version_defaults.get(name, ()):
            if self.version >= first:
                d = value
        return d

    def get(self, name: str) -> float:
        spec = self.schema[name]
        if name not in self.values:  # a partial file merges onto the firmware defaults
            d = self.default(name)
            self.report.defaults[name] = d
            return d
        v = self.values[name]
        lo, hi = spec.hard if spec.hard is not None else (spec.lo, spec.hi)
        if not lo <= v <= hi or (spec.integer and v != int(v)):
            kind = "an integer " if spec.integer else ""
            which = (
                "the range the firmware flies" if spec.hard is not None else "its documented range"
            )
            raise ParamFileError(
                f"{self.where(name)}: {name} must be {kind}in [{lo:g}, {hi:g}] ({which}); got {v:g}"
            )
        if not spec.lo <= v <= spec.hi:
            self.report.warnings.append(
                f"{name} = {v:g} is outside its documented range [{spec.lo:g}, {spec.hi:g}] "
                "(the firmware accepts it; flown as given)"
            )
        self.report.from_file[name] = v
        return v

    def triple(self, fmt: str, axes=("ROLL", "PITCH", "YAW")) -> tuple[float, float, float]:
        return tuple(self.get(fmt.format(a)) for a in axes)  # type: ignore[return-value]


def px4_baseline(
    pf: ParamFile,
    vehicle,
    *,
    rate: int | None = None,
    attitude_divider: int = 4,
    firmware: str = PX4_CURRENT,
):
    """PX4's multicopter baseline and allocator from ``pf`` for ``vehicle``.

    Returns ``(PX4Multicopter, PX4Allocator, MappingReport)``. ``rate`` (Hz) overrides
    ``IMU_GYRO_RATEMAX``. Without ``CA_ROTOR*`` parameters (PX4 before control allocation,
    1.13) the allocator's geometry, ``CT`` and ``KM`` come from the vehicle. A partial file
    (an airframe's ``param set-default`` lines, a subset) merges onto the defaults of PX4
    ``firmware``; every parameter is accounted for in the report, an unknown one of the modelled
    families (``MC_``, ``CA_``, ``IMU_``) is refused with the nearest known name.
    """
    from adaptflight.controllers.baseline.position import PositionLoops
    from adaptflight.controllers.baseline.px4 import (
        PX4Allocator,
        PX4AttitudeControl,
        PX4Multicopter,
        PX4RateControl,
    )
    from adaptflight.controllers.baseline.px4_land import PX4LandDetector
    from adaptflight.vehicle.geometry import RotorGeometry

    if pf.kind != "px4":
        raise ParamFileError(f"{pf.path}: a PX4 parameter file is needed; got an {pf.kind} file")
    r = _Reader(
        pf,
        PX4_SCHEMA,
        ("MC_", "CA_", "THR_MDL"),
        PX4_KNOWN,
        f"PX4 {firmware}",
        version_defaults=PX4_VERSION_DEFAULTS,
        unset=PX4_UNSET_DEFAULTS,
    )
    r.report.warnings += [f"{pf.path}: {n}; its parameters may be incomplete" for n in pf.notes]
    hz = int(r.get("IMU_GYRO_RATEMAX")) if rate is None else rate
    for name in ("IMU_GYRO_CUTOFF", "IMU_DGYRO_CUTOFF"):
        f = r.get(name)
        if f > 0.45 * hz:
            r.report.warnings.append(
                f"{name} = {f:g} Hz is above 0.45 x the {hz} Hz loop: the model filters at the "
                f"loop rate with the cutoff clamped to {0.45 * hz:g} Hz (the firmware filters at "
                "the gyro's own sample rate, and disables a filter at half of it)"
            )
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
                f"{r.where('CA_ROTOR_COUNT')}: CA_ROTOR_COUNT must match the vehicle's "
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
                f"{r.where('CA_ROTOR0_PX')}: CA_ROTORi_PX/PY/KM (i < {n}): {exc}"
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
    land = PX4LandDetector(
        z_vel_max=r.get("LNDMC_Z_VEL_MAX"), xy_vel_max=r.get("LNDMC_XY_VEL_MAX"),
        rot_max=r.get("LNDMC_ROT_MAX"), trig_time=r.get("LNDMC_TRIG_TIME"),
        land_speed=r.get("MPC_LAND_SPEED"), thr_min=r.get("MPC_THR_MIN"), g=vehicle.g,
    )  # fmt: skip
    base = PX4Multicopter(
        rate=rc, attitude=att, attitude_divider=attitude_divider,
        position=PositionLoops(mass=vehicle.mass, g=vehicle.g, ts=1.0 / hz),
        hover_thrust=r.get("MPC_THR_HOVER"), land_detector=land,
    )  # fmt: skip
    return base, alloc, r.report


def ardupilot_baseline(
    pf: ParamFile, vehicle, *, rate: int | None = None, firmware: str = AP_CURRENT
):
    """ArduCopter's baseline and mixer from ``pf`` for ``vehicle``: ``(ArduCopter,
    APMotorsMatrix, MappingReport)``; the frame geometry comes from the vehicle (``FRAME_CLASS``
    must agree: 1 quad, 2 hexa). ``rate`` (Hz) overrides ``SCHED_LOOP_RATE``. A partial file
    (``Tools/Frame_params`` deltas, a subset) merges onto the Copter ``firmware`` defaults;
    ``ATC_ACC_*_MAX`` and ``ATC_ACCEL_*_MAX`` are the same parameters; every parameter is
    accounted for in the report, an unknown ``ATC_``/``MOT_`` one is refused with the nearest
    known name."""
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
    r = _Reader(
        pf,
        AP_SCHEMA,
        ("ATC_", "MOT_"),
        AP_KNOWN,
        f"ArduCopter {firmware}",
        aliases=AP_ALIASES,
        unset=AP_UNSET_DEFAULTS,
    )
    hz = int(r.get("SCHED_LOOP_RATE")) if rate is None else rate
    frame = int(r.get("FRAME_CLASS"))
    rotors = {1: 4, 2: 6, 3: 8}.get(frame)
    if rotors != vehicle.n_rotors:
        raise ParamFileError(
            f"{r.where('FRAME_CLASS')}: FRAME_CLASS must match the vehicle's {vehicle.n_rotors} "
            f"rotors (1 quad, 2 hexa, 3 octa); got {frame}"
        )
    axes = ("RLL", "PIT", "YAW")
    gyro_filter = r.get("INS_GYRO_FILTER")
    if gyro_filter > 0.45 * hz:
        r.report.warnings.append(
            f"INS_GYRO_FILTER = {gyro_filter:g} Hz is above 0.45 x the {hz} Hz loop: the model "
            f"filters at the loop rate with the cutoff clamped to {0.45 * hz:g} Hz (the firmware "
            "filters at the gyro's own sample rate)"
        )
        gyro_filter = 0.45 * hz
    pid = APRatePID(
        p=r.triple("ATC_RAT_{}_P", axes), i=r.triple("ATC_RAT_{}_I", axes),
        d=r.triple("ATC_RAT_{}_D", axes), ff=r.triple("ATC_RAT_{}_FF", axes),
        imax=r.triple("ATC_RAT_{}_IMAX", axes), flt_t=r.triple("ATC_RAT_{}_FLTT", axes),
        flt_e=r.triple("ATC_RAT_{}_FLTE", axes), flt_d=r.triple("ATC_RAT_{}_FLTD", axes),
        smax=r.triple("ATC_RAT_{}_SMAX", axes), pdmax=r.triple("ATC_RAT_{}_PDMX", axes),
        d_ff=r.triple("ATC_RAT_{}_D_FF", axes), rate=hz, gyro_filter=gyro_filter,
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
