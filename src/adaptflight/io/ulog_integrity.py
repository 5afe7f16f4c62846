"""Is a ULog whole? The framing of every message checked against the file, before its contents
are trusted.

A ULog (PX4 ``docs/en/dev_log/ulog_file_format.md``) is a 16-byte header (``ULog`` magic,
version, start time) and then messages, each a 3-byte header (``uint16`` payload size,
``uint8`` type) and its payload. Nothing declares the file's length, so a cut log parses "fine"
up to where it was cut; what gives it away is the framing:

* **truncated**: the last message declares more bytes than the file has left;
* **corrupt**: a message type that does not exist (or an impossible size), where the reader has
  to skip to the next sync message (``S``, an 8-byte magic) or to the end;
* **dropouts**: the logger's own ``O`` messages (data lost, with their duration in ms).

pyulog reads such files without an error (it skips what it cannot parse and sets
``file_corruption``); :func:`ulog_integrity` says what was lost and where.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

__all__ = ["LogIntegrity", "ulog_integrity"]

_HEADER = 16
_TYPES = frozenset(b"BFIMPQARDLCSO")
_SYNC = bytes([0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12])


@dataclass(frozen=True)
class LogIntegrity:
    """What the framing scan found: ``size`` bytes, ``messages`` whole ones, the byte offset
    ``parsed_to`` where the last whole one ends; ``truncated`` with the last message's
    ``declared`` payload and the bytes ``left``; ``unreadable`` bytes skipped in ``gaps``
    (offset, length); ``dropouts`` and their total ``dropout_ms``."""

    size: int
    messages: int
    parsed_to: int
    truncated: bool = False
    declared: int = 0
    left: int = 0
    unreadable: int = 0
    gaps: tuple = ()
    dropouts: int = 0
    dropout_ms: int = 0

    @property
    def whole(self) -> bool:
        return not (self.truncated or self.unreadable)

    def notes(self) -> list[str]:
        """One line per defect (empty for a whole log)."""
        out = []
        if self.truncated:
            out.append(
                f"the log is truncated: its last message declares {self.declared} bytes and the "
                f"file has {self.left} left (it ends at byte {self.size}; whole messages up to "
                f"{self.parsed_to})"
            )
        if self.unreadable:
            where = ", ".join(f"{o}+{n}" for o, n in self.gaps[:5])
            out.append(
                f"the log is corrupt: {self.unreadable} bytes in {len(self.gaps)} place(s) are "
                f"not ULog messages (offset+length: {where}); what they held is lost"
            )
        if self.dropouts:
            out.append(
                f"the logger dropped data {self.dropouts} time(s), {self.dropout_ms} ms in all"
            )
        return out


def ulog_integrity(path: str | Path) -> LogIntegrity:
    """Scan the message framing of the ULog at ``path`` (module docstring)."""
    data = Path(path).read_bytes()
    size = len(data)
    off, n, gaps, drops, drop_ms = _HEADER, 0, [], 0, 0
    while off < size:
        if off + 3 > size:
            return LogIntegrity(size, n, off, True, 3, size - off, _sum(gaps), tuple(gaps),
                                drops, drop_ms)  # fmt: skip
        length, kind = struct.unpack_from("<HB", data, off)
        if kind not in _TYPES or (kind == ord("S") and data[off + 3 : off + 11] != _SYNC):
            nxt = data.find(_SYNC, off + 1)
            start = nxt - 3 if nxt >= 3 else -1  # the sync message's own header
            stop = size if start <= off else start
            gaps.append((off, stop - off))
            off = stop
            continue
        end = off + 3 + length
        if end > size:
            return LogIntegrity(size, n, off, True, length, size - off - 3, _sum(gaps),
                                tuple(gaps), drops, drop_ms)  # fmt: skip
        if kind == ord("O") and length >= 2:
            drops += 1
            drop_ms += struct.unpack_from("<H", data, off + 3)[0]
        n += 1
        off = end
    return LogIntegrity(size, n, off, False, 0, 0, _sum(gaps), tuple(gaps), drops, drop_ms)


def _sum(gaps) -> int:
    return sum(n for _, n in gaps)
