"""A flight log of either autopilot, by its extension: the one entry point of ``replay``."""

from __future__ import annotations

from pathlib import Path

from adaptflight.io.dataflash import read_dataflash_rate_log
from adaptflight.io.files import ParamFileError
from adaptflight.io.ulog import RateLog, read_rate_log

__all__ = ["read_flight_log"]


def read_flight_log(path: str | Path, rate: int | None = None) -> tuple[RateLog, str]:
    """``(RateLog, autopilot)`` of a PX4 ULog (``.ulg``) or an ArduPilot DataFlash log
    (``.bin``), by extension. ``rate`` (Hz, None: the torque setpoint's) is checked before the
    file is read."""
    if rate is not None and not (isinstance(rate, int) and not isinstance(rate, bool)
                                 and 1 <= rate <= 10_000):  # fmt: skip
        raise ParamFileError(f"rate must be an integer in [1, 10000] Hz; got {rate!r}")
    suffix = Path(path).suffix.lower()
    if suffix == ".bin":
        return read_dataflash_rate_log(path, rate), "ardupilot"
    if suffix != ".ulg":
        raise ParamFileError(f"{path}: a flight log is a .ulg (PX4) or .bin (ArduPilot); got "
                             f"{suffix!r}")  # fmt: skip
    return read_rate_log(path, rate), "px4"
