"""Write a flight (simulated or replayed) as the autopilots' own logs, so that it opens in their
tools (PX4 Flight Review, PlotJuggler, MAVExplorer) and goes through the same readers as a
real log.

* :func:`write_ulog`: a PX4 ULog (format of PX4 ``docs/en/dev_log/ulog_file_format.md``, version
  1: header, flag bits, formats, info, initial parameters, subscriptions, data, sync) with
  ``vehicle_angular_velocity``, ``vehicle_rates_setpoint``, ``vehicle_torque_setpoint``,
  ``vehicle_thrust_setpoint``, ``actuator_motors`` (when given), ``actuator_armed``,
  ``vehicle_land_detected`` and ``vehicle_status``;
* :func:`write_dataflash`: an ArduPilot DataFlash ``.bin`` (``FMT`` self-description, ``PARM``,
  ``RATE`` in deg/s as ArduCopter logs it, ``PIDR``/``PIDP``/``PIDY``, ``ARM``).

Both take a :class:`Flight`: the signals on one time grid, the parameters and the armed and
landed state. :func:`flight_of_autopilot_result` makes one of an autopilot case's run.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["Flight", "flight_of_autopilot_result", "write_dataflash", "write_ulog"]


@dataclass(frozen=True)
class Flight:
    """One flight on a uniform grid: ``t`` (n,) s from 0; ``rates`` (n, 3) rad/s FRD;
    ``torque_sp`` (n, 3) normalised; ``thrust`` (n,) 0..1; ``rates_sp`` (n, 3) rad/s;
    ``motors`` (n, m) 0..1 or None; ``armed``/``landed`` (n,) bool; ``params`` by name (PX4 or
    ArduPilot names, as the log is for); ``start_us`` the first timestamp."""

    t: np.ndarray
    rates: np.ndarray
    torque_sp: np.ndarray
    thrust: np.ndarray
    rates_sp: np.ndarray | None = None
    motors: np.ndarray | None = None
    armed: np.ndarray | None = None
    landed: np.ndarray | None = None
    params: dict = field(default_factory=dict)
    start_us: int = 1_000_000

    def __post_init__(self):
        t = np.asarray(self.t, float)
        n = t.size
        if n < 2 or not np.all(np.diff(t) > 0):
            raise ParameterError(describe("t", "at least 2 increasing times, s", t[:3]))
        for name, width in (("rates", 3), ("torque_sp", 3), ("rates_sp", 3)):
            v = getattr(self, name)
            if v is not None and np.shape(v) != (n, width):
                raise ParameterError(describe(name, f"shape ({n}, {width})", np.shape(v)))
        if np.shape(self.thrust) != (n,):
            raise ParameterError(describe("thrust", f"shape ({n},)", np.shape(self.thrust)))

    @property
    def timestamps_us(self) -> np.ndarray:
        return (self.start_us + np.round(np.asarray(self.t) * 1e6)).astype(np.uint64)

    def flag(self, name: str, default: bool) -> np.ndarray:
        """``armed`` or ``landed`` per sample (``default`` where the flight does not say)."""
        v = getattr(self, name)
        return np.full(len(self.t), default) if v is None else np.asarray(v, bool)


# -- ULog --------------------------------------------------------------------------------------

_ULOG_MAGIC = b"ULog\x01\x12\x35"
_SYNC = bytes([0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12])
_CTYPES = {"uint64_t": "Q", "float": "f", "bool": "B", "uint8_t": "B", "int32_t": "i"}


def _msg(kind: str, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _fields(spec: str) -> list[tuple[str, str, int]]:
    out = []
    for item in spec.split(";"):
        if not item:
            continue
        typ, name = item.split(" ")
        count = 1
        if "[" in typ:
            typ, count = typ[: typ.index("[")], int(typ[typ.index("[") + 1 : -1])
        out.append((typ, name, count))
    return out


def _topics(f: Flight) -> dict[str, tuple[str, list]]:
    """``name -> (format spec, rows)``: each row the field values in the spec's order."""
    ts = f.timestamps_us
    n = len(ts)
    armed, landed = f.flag("armed", True), f.flag("landed", False)
    sp = np.zeros((n, 3)) if f.rates_sp is None else np.asarray(f.rates_sp, float)
    out = {
        "vehicle_angular_velocity": (
            "uint64_t timestamp;uint64_t timestamp_sample;float[3] xyz;float[3] xyz_derivative",
            [(int(ts[k]), int(ts[k]), *f.rates[k], 0.0, 0.0, 0.0) for k in range(n)],
        ),
        "vehicle_rates_setpoint": (
            "uint64_t timestamp;float roll;float pitch;float yaw;float[3] thrust_body",
            [(int(ts[k]), *sp[k], 0.0, 0.0, -float(f.thrust[k])) for k in range(n)],
        ),
        "vehicle_torque_setpoint": (
            "uint64_t timestamp;uint64_t timestamp_sample;float[3] xyz",
            [(int(ts[k]), int(ts[k]), *f.torque_sp[k]) for k in range(n)],
        ),
        "vehicle_thrust_setpoint": (
            "uint64_t timestamp;uint64_t timestamp_sample;float[3] xyz",
            [(int(ts[k]), int(ts[k]), 0.0, 0.0, -float(f.thrust[k])) for k in range(n)],
        ),
    }
    change = [0] + [
        k for k in range(1, n) if armed[k] != armed[k - 1] or landed[k] != landed[k - 1]
    ]
    out["actuator_armed"] = (
        "uint64_t timestamp;bool armed;bool prearmed;bool ready_to_arm;bool lockdown;"
        "bool manual_lockdown;bool force_failsafe;bool in_esc_calibration_mode",
        [(int(ts[k]), int(armed[k]), int(armed[k]), 1, 0, 0, 0, 0) for k in change],
    )
    out["vehicle_land_detected"] = (
        "uint64_t timestamp;bool freefall;bool ground_contact;bool maybe_landed;bool landed",
        [(int(ts[k]), 0, int(landed[k]), int(landed[k]), int(landed[k])) for k in change],
    )
    out["vehicle_status"] = (
        "uint64_t timestamp;uint8_t arming_state;uint8_t nav_state;uint8_t vehicle_type",
        [(int(ts[k]), 2 if armed[k] else 1, 14, 1) for k in change],
    )
    if f.motors is not None:
        m = np.asarray(f.motors, float)
        width = m.shape[1]
        out["actuator_motors"] = (
            f"uint64_t timestamp;uint64_t timestamp_sample;float[{width}] control",
            [(int(ts[k]), int(ts[k]), *m[k]) for k in range(n)],
        )
    return out


def write_ulog(path: str | Path, flight: Flight, *, sys_name: str = "adaptflight") -> Path:
    """Write ``flight`` as a PX4 ULog at ``path`` (module docstring). Parameters are written as
    float, except the integer ones PX4 declares ``int32`` (``_INT_PARAMS``)."""
    p = Path(path)
    out = bytearray(_ULOG_MAGIC + b"\x01" + struct.pack("<Q", flight.start_us))
    out += _msg("B", bytes(16) + bytes(24))  # no compat / incompat flags, nothing appended
    topics = _topics(flight)
    for name, (spec, _) in topics.items():
        out += _msg("F", f"{name}:{spec};".encode())
    for key, value in (("char[%d] sys_name", sys_name), ("char[%d] ver_sw", "adaptflight")):
        v = value.encode()
        k = (key % len(v)).encode()
        out += _msg("I", bytes([len(k)]) + k + v)
    for name, value in sorted(flight.params.items()):
        if name in _INT_PARAMS:
            k, v = f"int32_t {name}".encode(), struct.pack("<i", int(value))
        else:
            k, v = f"float {name}".encode(), struct.pack("<f", float(value))
        out += _msg("P", bytes([len(k)]) + k + v)
    for msg_id, name in enumerate(topics):
        out += _msg("A", struct.pack("<BH", 0, msg_id) + name.encode())
    streams = []
    for msg_id, (spec, rows) in enumerate(topics.values()):
        fmt = "<" + "".join(_CTYPES[typ] * count for typ, _, count in _fields(spec))
        for row in rows:
            streams.append((row[0], msg_id, struct.pack(fmt, *row)))
    streams.sort(key=lambda s: (s[0], s[1]))  # time order, as the logger writes
    for i, (_, msg_id, data) in enumerate(streams):
        out += _msg("D", struct.pack("<H", msg_id) + data)
        if i % 2000 == 0:
            out += _msg("S", _SYNC)
    p.write_bytes(bytes(out))
    return p


#: PX4 parameters of type int32 (the rest of those written are float).
_INT_PARAMS = frozenset({"IMU_GYRO_RATEMAX", "MC_AIRMODE", "CA_ROTOR_COUNT", "CA_AIRFRAME",
                         "SYS_AUTOSTART", "SYS_HITL", "MC_BAT_SCALE_EN"})  # fmt: skip


# -- DataFlash ---------------------------------------------------------------------------------

_HEAD = b"\xa3\x95"
_DF_TYPES = {"Q": "Q", "f": "f", "B": "B", "I": "I", "N": "16s", "Z": "64s", "n": "4s"}
#: name -> (type id, format, columns): ArduCopter's own layouts (AP_Logger LogStructure.h).
_DF_MESSAGES = {
    "PARM": (64, "QNf", "TimeUS,Name,Value"),
    "RATE": (65, "Qffffffffffff", "TimeUS,RDes,R,ROut,PDes,P,POut,YDes,Y,YOut,ADes,A,AOut"),
    "ARM": (66, "QBIBB", "TimeUS,ArmState,ArmChecks,Forced,Method"),
    "PIDR": (67, "QffffffffB", "TimeUS,Tar,Act,Err,P,I,D,FF,Dmod,Flags"),
    "PIDP": (68, "QffffffffB", "TimeUS,Tar,Act,Err,P,I,D,FF,Dmod,Flags"),
    "PIDY": (69, "QffffffffB", "TimeUS,Tar,Act,Err,P,I,D,FF,Dmod,Flags"),
}


def _df_struct(fmt: str) -> str:
    return "<" + "".join(_DF_TYPES[c] for c in fmt)


def _df_fmt(type_id: int, name: str, fmt: str, cols: str) -> bytes:
    length = 3 + struct.calcsize(_df_struct(fmt))
    body = struct.pack("<BB4s16s64s", type_id, length, name.encode(), fmt.encode(), cols.encode())
    return _HEAD + bytes([128]) + body


def write_dataflash(path: str | Path, flight: Flight) -> Path:
    """Write ``flight`` as an ArduPilot DataFlash log at ``path`` (module docstring): ``RATE``
    in deg/s with the normalised outputs (``ROut`` = roll input + feed-forward) and the
    throttle (``AOut``), the rate PIDs' target/actual/error, ``ARM`` at every change."""
    p = Path(path)
    out = bytearray(_df_fmt(128, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns"))
    for name, (tid, fmt, cols) in _DF_MESSAGES.items():
        out += _df_fmt(tid, name, fmt, cols)
    ts = flight.timestamps_us
    packers = {name: struct.Struct(_df_struct(fmt)) for name, (_, fmt, _) in _DF_MESSAGES.items()}

    def put(name, *values):
        out.extend(_HEAD + bytes([_DF_MESSAGES[name][0]]) + packers[name].pack(*values))

    for name, value in sorted(flight.params.items()):
        put("PARM", int(ts[0]), name.encode()[:16], float(value))
    armed = flight.flag("armed", True)
    deg = 180.0 / math.pi
    sp = np.zeros_like(flight.rates) if flight.rates_sp is None else np.asarray(flight.rates_sp)
    for k in range(len(ts)):
        if k == 0 or armed[k] != armed[k - 1]:
            put("ARM", int(ts[k]), int(armed[k]), 0, 0, 0)
        w, u, s = flight.rates[k] * deg, flight.torque_sp[k], sp[k] * deg
        put("RATE", int(ts[k]), s[0], w[0], u[0], s[1], w[1], u[1], s[2], w[2], u[2], 0.0, 0.0,
            float(flight.thrust[k]))  # fmt: skip
        for ax, name in enumerate(("PIDR", "PIDP", "PIDY")):
            tar, act = float(sp[k, ax]), float(flight.rates[k, ax])
            put(name, int(ts[k]), tar, act, tar - act, 0.0, 0.0, 0.0, 0.0, 1.0, 0)
    p.write_bytes(bytes(out))
    return p


def flight_of_autopilot_result(result, rate: int, params: dict, run: int = 0) -> Flight:
    """The :class:`Flight` of run ``run`` of an autopilot case's result (``y``: body rates in
    columns 9..11; ``u_b`` or ``u``: ``[thrust, torque x 3]`` normalised; ``rate_sp`` when
    logged), every ``rate`` Hz of its grid."""
    sig = result.signals
    t = np.asarray(result.t, float)
    step = max(1, int(round(1.0 / (rate * float(np.median(np.diff(t)))))))
    cut = slice(0, None, step)
    u = np.asarray(sig["u_b"] if "u_b" in sig else sig["u"])[run][cut]
    y = np.asarray(sig["y"])[run][cut]
    sp = np.asarray(sig["rate_sp"])[run][cut] if "rate_sp" in sig else None
    return Flight(t=t[cut] - t[0], rates=y[:, 9:12], torque_sp=u[:, 1:4], thrust=u[:, 0],
                  rates_sp=sp, params=dict(params))  # fmt: skip
