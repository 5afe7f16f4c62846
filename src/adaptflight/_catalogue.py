"""The registered cases' ids and descriptions for ``adaptflight list``, kept on disk.

Building the registry (:data:`adaptflight.scenarios.cases.CASES`) imports every scenario,
controller and plant module and validates all 75 cases, parameter files included: most of
``adaptflight list``'s start-up. The list is a function of the package's sources only, so it is
stored beside their bytecode with a digest of every source file's modification time and size,
and rebuilt from the registry whenever any of them changed, or when the file is missing,
unreadable or not writable (then it is simply built each time).
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

__all__ = ["case_list"]

_ROOT = Path(__file__).parent
_FILE = _ROOT / "__pycache__" / "case-catalogue.json"


def _digest(root: Path) -> str:
    """Every ``.py`` file of the package by path, modification time and size (about 150 stats;
    a changed description can come from any module a case is built from)."""
    h = hashlib.sha1()
    for p in sorted(root.rglob("*.py")):
        st = p.stat()
        h.update(f"{p.relative_to(root)}:{st.st_mtime_ns}:{st.st_size};".encode())
    return h.hexdigest()


def case_list(path: Path = _FILE, root: Path = _ROOT) -> list[tuple[str, str]]:
    """``(id, description)`` of every registered case, sorted: what
    :func:`~adaptflight.scenarios.cases.list_cases` returns, from the stored copy when it is
    current."""
    digest = _digest(root)
    try:
        doc = json.loads(path.read_text())
        if doc["digest"] == digest:
            return [(str(i), str(d)) for i, d in doc["cases"]]
    except (OSError, ValueError, KeyError, TypeError):
        pass  # missing, unreadable or from another version: rebuild
    from adaptflight.scenarios.cases import list_cases

    rows = list_cases()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".case-catalogue-")
        with os.fdopen(fd, "w") as f:
            json.dump({"digest": digest, "cases": rows}, f)
        os.replace(tmp, path)  # atomic: a concurrent reader sees the old file or the new one
    except OSError:
        pass  # a read-only install: the list is built each time
    return rows
