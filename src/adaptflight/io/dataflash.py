"""ArduPilot DataFlash logs (``.bin``), read through pymavlink's ``DFReader``: the parameters
(``PARM``) as a :class:`~adaptflight.io.ParamFile` for :func:`~adaptflight.io.ardupilot_baseline`,
and the rate loop as a :class:`~adaptflight.io.ulog.RateLog` on a uniform grid, from ``RATE``
(ArduCopter's ``Write_Rate``: ``R``/``P``/``Y`` the gyro in deg/s, ``ROut``/``POut``/``YOut``
the normalised outputs with their feed-forward, ``AOut`` the throttle).

Checked as a ULog is: the file must start with a DataFlash message header (``0xA3 0x95``) and
its ``FMT`` self-description; samples whose time does not increase or that are not finite are
cut and noted; where the vehicle flew comes from ``ARM`` (``ArmState``) and a throttle above 0.1
(DataFlash has no land detector message), and says so.
"""

from __future__ import annotations

import contextlib
import io
import math
from pathlib import Path

import numpy as np

from adaptflight.io.files import ParamFile, ParamFileError
from adaptflight.io.ulog import RateLog, clean_samples

__all__ = ["read_dataflash_params", "read_dataflash_rate_log"]

_MAGIC = b"\xa3\x95"


def _open(path):
    p = Path(path)
    try:
        with open(p, "rb") as fh:  # the header only: a log is megabytes
            head = fh.read(3)
    except FileNotFoundError:
        raise ParamFileError(f"{p}: no such file") from None
    except OSError as exc:
        raise ParamFileError(f"{p}: cannot be read ({exc.strerror or exc})") from None
    if head[:2] != _MAGIC or head[2:3] != b"\x80":
        raise ParamFileError(f"{p}: not an ArduPilot DataFlash log (no FMT header)")
    from pymavlink import DFReader

    # built in two steps so that a damaged log's file and map are closed: DFReader_binary opens
    # them first and raises bare exceptions while indexing, leaving them to the collector
    reader = DFReader.DFReader_binary.__new__(DFReader.DFReader_binary)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            reader.__init__(str(p), zero_time_base=False)
    except Exception as exc:
        for attr in ("data_map", "filehandle"):
            handle = getattr(reader, attr, None)
            if handle is not None:
                with contextlib.suppress(BufferError, OSError):  # the map may be exported
                    handle.close()
        raise ParamFileError(
            f"{p}: not a readable DataFlash log ({type(exc).__name__}: {exc})"
        ) from None
    return p, reader


def _messages(p, reader, kinds):
    """Every message of ``kinds``, then the reader closed (pymavlink keeps the file mapped). A
    message pymavlink cannot decode (a damaged log) is a :class:`ParamFileError` naming the
    file; pymavlink's own "bad header" lines are kept off stdout."""
    out = {k: [] for k in kinds}
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            while True:
                m = reader.recv_match(type=list(kinds))
                if m is None:
                    return out
                out[m.get_type()].append(m)
    except Exception as exc:  # pymavlink raises bare exceptions on a damaged message
        raise ParamFileError(
            f"{p}: not a readable DataFlash log ({type(exc).__name__}: {exc})"[:300]
        ) from None
    finally:
        close = getattr(reader, "close", None)
        if close is not None:
            close()


def read_dataflash_params(path: str | Path) -> ParamFile:
    """The ``PARM`` messages of a DataFlash log (the last value of each name)."""
    p, reader = _open(path)
    values = {}
    for m in _messages(p, reader, ["PARM"])["PARM"]:
        name = m.Name if isinstance(m.Name, str) else m.Name.decode(errors="replace")
        v = float(m.Value)
        if math.isfinite(v):
            values[name.rstrip("\x00")] = v
    if not values:
        raise ParamFileError(f"{p}: the DataFlash log has no parameters (PARM)")
    return ParamFile(str(p), "ardupilot", values, {})


def read_dataflash_rate_log(path: str | Path, rate: int | None = None) -> RateLog:
    """The rate loop of a DataFlash log on a uniform grid at ``rate`` Hz (default: the ``RATE``
    messages' median rate), zero-order held."""
    p, reader = _open(path)
    msgs = _messages(p, reader, ["RATE", "ARM"])
    rows = msgs["RATE"]
    if len(rows) < 10:
        raise ParamFileError(f"{p}: fewer than 10 RATE messages (is the rate log on? LOG_BITMASK)")
    t = np.array([m.TimeUS for m in rows], float)
    deg = math.pi / 180.0
    w = np.array([[m.R, m.P, m.Y] for m in rows], float) * deg
    u = np.array([[m.ROut, m.POut, m.YOut] for m in rows], float)
    thr = np.array([m.AOut for m in rows], float)
    notes: list[str] = []
    tw, w = clean_samples(t, w, "RATE.R/P/Y", notes)
    tu, u = clean_samples(t, u, "RATE.ROut/POut/YOut", notes)
    tt, thr = clean_samples(t, thr, "RATE.AOut", notes)
    if min(len(tw), len(tu), len(tt)) < 10:
        raise ParamFileError(f"{p}: fewer than 10 usable RATE samples ({'; '.join(notes)})")
    if rate is None:
        rate = max(1, round(1e6 / float(np.median(np.diff(tu)))))
    start, stop = max(tw[0], tu[0], tt[0]), min(tw[-1], tu[-1], tt[-1])
    n = int((stop - start) * 1e-6 * rate)
    if n < 10:
        raise ParamFileError(f"{p}: the RATE messages span less than 10 samples at {rate} Hz")
    grid = start + np.arange(n) * 1e6 / rate

    def hold(ts, v):
        return v[np.clip(np.searchsorted(ts, grid, side="right") - 1, 0, len(ts) - 1)]

    thrust = hold(tt, thr)
    flying = thrust > 0.1
    source = "RATE.AOut > 0.1"
    if msgs["ARM"]:
        ta = np.array([m.TimeUS for m in msgs["ARM"]], float)
        st = np.array([m.ArmState for m in msgs["ARM"]]) > 0
        flying &= hold(ta, st) & (grid >= ta[0])
        source = "ARM.ArmState and RATE.AOut > 0.1 (no land detector in DataFlash)"
    topics = {"rates": "RATE.R/P/Y (deg/s)", "torque_sp": "RATE.ROut/POut/YOut",
              "thrust": "RATE.AOut"}  # fmt: skip
    return RateLog(path=str(p), rate=int(rate), t=(grid - start) * 1e-6, rates=hold(tw, w),
                   torque_sp=hold(tu, u), thrust=thrust, topics=topics, notes=tuple(notes),
                   flying=flying, flying_source=source)  # fmt: skip
