"""What every reader of the autopilots' files shares: the error of a file that cannot be read
or mapped, the parameters read from one file, and opening a ULog after checking its magic."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from adaptflight.errors import ParameterError

__all__ = ["ParamFile", "ParamFileError", "open_ulog"]


class ParamFileError(ParameterError):
    """A parameter file that cannot be read or mapped (names file, line, parameter, rule)."""


@dataclass(frozen=True)
class ParamFile:
    """Parameters read from one file: ``values`` by name, ``lines`` (1-based; 0 for a ULog)."""

    path: str
    kind: str
    values: dict[str, float]
    lines: dict[str, int] = field(default_factory=dict)
    #: defects of the file the values survived (a truncated or corrupt log), one line each
    notes: tuple = ()

    def where(self, name: str) -> str:
        line = self.lines.get(name, 0)
        return f"{self.path}:{line}" if line else f"{self.path}"

    def __contains__(self, name: str) -> bool:
        return name in self.values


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
