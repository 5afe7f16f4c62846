"""The rate-loop signals of a PX4 ULog, on one uniform time grid, for replay and identification.

Topics read (the first found of each; multi-instance 0):

* body rates: ``vehicle_angular_velocity.xyz`` (PX4 >= 1.11), else ``sensor_combined.gyro_rad``;
* torque setpoint ``u_b`` (normalised): ``vehicle_torque_setpoint.xyz`` (control allocation,
  PX4 >= 1.13), else ``actuator_controls_0.control[0..2]``;
* collective thrust (0..1): ``vehicle_thrust_setpoint.xyz[2]`` (negated), else
  ``actuator_controls_0.control[3]``.

The grid runs at ``rate`` Hz (default: the torque setpoint's median logging rate, rounded)
over the span all topics cover; each signal is held at its latest sample (zero-order hold, as
the controller sees it).

The contents are checked before anything is computed from them: the file's framing
(:func:`~adaptflight.io.ulog_integrity.ulog_integrity`: a truncated or corrupt log, the
logger's dropouts) and every sample -- one whose timestamp does not increase (a repeated or
decreasing time, as a damaged or concatenated log has) or whose value is not finite is cut out;
each finding is a line of :attr:`RateLog.notes`. A topic left with fewer than 10 samples, or a
span shorter than 10 grid steps, refuses the log with the reason.

Whether the vehicle flew, per grid sample (:attr:`RateLog.flying`): armed
(``actuator_armed.armed``, else ``vehicle_status.arming_state == 2``) and not landed
(``vehicle_land_detected.landed``); a log with neither topic falls back to a collective thrust
above 0.1, and says so in :attr:`RateLog.flying_source`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from adaptflight.io.files import ParamFileError, open_ulog

__all__ = ["RateLog", "clean_samples", "rate_log_of", "read_rate_log"]


@dataclass(frozen=True)
class RateLog:
    """``t`` (n,) s from the grid start; ``rates`` (n, 3) rad/s; ``torque_sp`` (n, 3)
    normalised; ``thrust`` (n,); ``rate`` Hz; ``topics`` used; ``path``; ``notes``: what was
    cut out of the log's samples, one line each (empty for a clean log)."""

    path: str
    rate: int
    t: np.ndarray
    rates: np.ndarray
    torque_sp: np.ndarray
    thrust: np.ndarray
    topics: dict
    notes: tuple = ()
    flying: np.ndarray | None = None
    flying_source: str = ""

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0

    def flying_segments(self) -> list[tuple[int, int]]:
        """``[(i0, i1), ...]``: the grid index ranges ``[i0, i1)`` where the vehicle flew."""
        f = np.ones(self.t.size, bool) if self.flying is None else np.asarray(self.flying, bool)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], f.astype(int), [0]])))
        return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]

    def segment(self, i0: int, i1: int) -> RateLog:
        """The samples ``[i0, i1)``, their time from the segment's start."""
        cut = slice(i0, i1)
        return replace(
            self, t=self.t[cut] - self.t[i0], rates=self.rates[cut], torque_sp=self.torque_sp[cut],
            thrust=self.thrust[cut], flying=None if self.flying is None else self.flying[cut],
        )  # fmt: skip


def _first(ulog, name):
    for d in ulog.data_list:
        if d.name == name and d.multi_id == 0:
            return d
    return None


def _hold(t_src, v_src, t):
    idx = np.searchsorted(t_src, t, side="right") - 1
    return v_src[np.clip(idx, 0, len(t_src) - 1)]


#: The longest span of a log read (us) and the most grid samples it is resampled to.
_MAX_SPAN_US = 24 * 3600 * 1e6
_MAX_SAMPLES = 20_000_000


def clean_samples(t, v, what: str, notes: list) -> tuple[np.ndarray, np.ndarray]:
    """``(t, v)`` of one topic with the samples cut whose timestamp (us, any integer type) does
    not exceed every earlier one or whose value (a row of ``v``) is not finite; each cut is a
    line in ``notes``. ``t`` comes back as float64 (an unsigned difference cannot wrap)."""
    t = np.asarray(t).astype(np.float64)
    v = np.asarray(v, dtype=float)
    prior = np.concatenate([[-np.inf], np.maximum.accumulate(t)[:-1]]) if t.size else t
    rising = t > prior
    finite = np.isfinite(v).all(axis=tuple(range(1, v.ndim))) & np.isfinite(t)
    keep = rising & finite
    if (~rising).any():
        notes.append(f"{what}: {int((~rising).sum())} samples with a repeated or decreasing "
                     "timestamp cut out")  # fmt: skip
    if (rising & ~finite).any():
        notes.append(f"{what}: {int((rising & ~finite).sum())} non-finite samples cut out")
    return t[keep], v[keep]


def read_rate_log(path: str | Path, rate: int | None = None) -> RateLog:
    """Read and resample a ULog's rate-loop signals (module docstring)."""
    from adaptflight.io.ulog_integrity import ulog_integrity

    p = Path(path)
    try:
        from pyulog import ULog

        with open_ulog(p) as fh:
            ulog = ULog(fh)
    except ParamFileError:
        raise
    except Exception as exc:  # pyulog raises bare exceptions on corrupt data
        why = "; ".join(ulog_integrity(p).notes())
        raise ParamFileError(
            f"{p}: not a readable ULog ({type(exc).__name__}: {exc}){'; ' + why if why else ''}"
        ) from None
    return rate_log_of(ulog, p, rate, tuple(ulog_integrity(p).notes()))


def _flying(ulog, t_us, thrust) -> tuple[np.ndarray, str]:
    """Armed and not landed on the grid ``t_us`` (module docstring), and from which topics."""
    armed, src = None, []
    aa, vs = _first(ulog, "actuator_armed"), _first(ulog, "vehicle_status")
    if aa is not None and "armed" in aa.data:
        armed = _hold(aa.data["timestamp"].astype(float), aa.data["armed"] > 0, t_us)
        src.append("actuator_armed.armed")
    elif vs is not None and "arming_state" in vs.data:
        armed = _hold(vs.data["timestamp"].astype(float), vs.data["arming_state"] == 2, t_us)
        src.append("vehicle_status.arming_state")
    ld = _first(ulog, "vehicle_land_detected")
    landed = None
    if ld is not None and "landed" in ld.data:
        landed = _hold(ld.data["timestamp"].astype(float), ld.data["landed"] > 0, t_us)
        src.append("vehicle_land_detected.landed")
    if armed is None and landed is None:
        return thrust > 0.1, "collective thrust > 0.1 (no armed or landed topic in the log)"
    f = np.ones(t_us.size, bool)
    if armed is not None:
        f &= armed
    if landed is not None:
        f &= ~landed
    return f, " and not ".join(src) if len(src) == 2 and landed is not None else ", ".join(src)


def rate_log_of(ulog, p: Path, rate: int | None = None, integrity: tuple = ()) -> RateLog:
    """:func:`read_rate_log` of a parsed log (``ulog.data_list`` of pyulog's ``Data``: ``name``,
    ``multi_id`` and the ``data`` dict of field arrays)."""
    topics = {}
    av = _first(ulog, "vehicle_angular_velocity")
    if av is not None:
        t_w, w = av.data["timestamp"], np.stack([av.data[f"xyz[{i}]"] for i in range(3)], 1)
        topics["rates"] = "vehicle_angular_velocity.xyz"
    else:
        sc = _first(ulog, "sensor_combined")
        if sc is None:
            raise ParamFileError(f"{p}: no body rates (vehicle_angular_velocity, sensor_combined)")
        t_w, w = sc.data["timestamp"], np.stack([sc.data[f"gyro_rad[{i}]"] for i in range(3)], 1)
        topics["rates"] = "sensor_combined.gyro_rad"
    ts = _first(ulog, "vehicle_torque_setpoint")
    ac = _first(ulog, "actuator_controls_0")
    if ts is not None:
        t_u, u = ts.data["timestamp"], np.stack([ts.data[f"xyz[{i}]"] for i in range(3)], 1)
        topics["torque_sp"] = "vehicle_torque_setpoint.xyz"
        th = _first(ulog, "vehicle_thrust_setpoint")
        t_th, thr = (th.data["timestamp"], -th.data["xyz[2]"]) if th is not None else (t_u, 0 * t_u)
        topics["thrust"] = "-vehicle_thrust_setpoint.xyz[2]" if th is not None else "none"
    elif ac is not None:
        t_u = ac.data["timestamp"]
        u = np.stack([ac.data[f"control[{i}]"] for i in range(3)], 1)
        t_th, thr = t_u, ac.data["control[3]"]
        topics["torque_sp"] = "actuator_controls_0.control[0:3]"
        topics["thrust"] = "actuator_controls_0.control[3]"
    else:
        raise ParamFileError(
            f"{p}: no torque setpoint (vehicle_torque_setpoint, actuator_controls_0)"
        )
    notes: list[str] = list(integrity)
    t_w, w = clean_samples(t_w, w, topics["rates"], notes)
    t_u, u = clean_samples(t_u, u, topics["torque_sp"], notes)
    t_th, thr = clean_samples(t_th, thr, topics["thrust"], notes)
    if len(t_u) < 10 or len(t_w) < 10 or len(t_th) < 10:
        why = f" ({'; '.join(notes)})" if notes else ""
        raise ParamFileError(
            f"{p}: fewer than 10 usable samples of the rates, the torque or the thrust setpoint"
            + why
        )
    if rate is None:
        rate = max(1, round(1e6 / float(np.median(np.diff(t_u)))))
    if not (isinstance(rate, int) and 1 <= rate <= 10_000):
        raise ParamFileError(f"rate must be an integer in [1, 10000] Hz; got {rate!r}")
    start = max(t_w[0], t_u[0], t_th[0])
    stop = min(t_w[-1], t_u[-1], t_th[-1])
    if stop - start > _MAX_SPAN_US:  # a timestamp jump of a damaged log: refuse, do not allocate
        raise ParamFileError(
            f"{p}: the topics' timestamps span {(stop - start) * 1e-6 / 3600:.3g} h (at most "
            f"{_MAX_SPAN_US * 1e-6 / 3600:g} h: a damaged log or one of concatenated flights)"
        )
    n = int((stop - start) * 1e-6 * rate)
    if n > _MAX_SAMPLES:
        raise ParamFileError(
            f"{p}: {n} grid samples at {rate} Hz (at most {_MAX_SAMPLES}); pass a lower --rate"
        )
    if n < 10:
        raise ParamFileError(f"{p}: the topics overlap for less than 10 samples at {rate} Hz")
    t_us = start + np.arange(n) * 1e6 / rate
    thrust = _hold(t_th, np.asarray(thr, float), t_us)
    flying, source = _flying(ulog, t_us, thrust)
    if any("truncated" in x or "corrupt" in x for x in notes):
        notes.append(f"usable span: {n / rate:.1f} s at {rate} Hz")
    return RateLog(
        path=str(p), rate=int(rate), t=(t_us - start) * 1e-6,
        rates=_hold(t_w, w.astype(float), t_us), torque_sp=_hold(t_u, u.astype(float), t_us),
        thrust=thrust, topics=topics, notes=tuple(notes), flying=flying, flying_source=source,
    )  # fmt: skip
