"""The environment variables adaptflight reads, each checked by one rule before it is used.

A bad value is a :class:`~adaptflight.errors.ParameterError` naming the variable, its value and
the rule, raised before any work starts (the command line checks them all at start-up, a
campaign before its first shard), never a third-party traceback or a silent default.
"""

from __future__ import annotations

import math
import os

from adaptflight.errors import ParameterError, describe

__all__ = ["RULES", "check_environment", "int_variable"]

_MAX_THREADS = 1024


def int_variable(name: str, default: int, lo: int, hi: int, note: str = "") -> int:
    """The integer value of the environment variable ``name`` (``default`` when unset), which
    must be written as a plain integer in ``[lo, hi]``."""
    raw = os.environ.get(name)
    if raw is None or raw.strip() == "":
        return default
    text = raw.strip()
    if not (text.lstrip("+-").isdigit() and text.isascii()) or len(text) > 12:
        raise ParameterError(describe(name, f"an integer in [{lo}, {hi}]{note}", raw))
    value = int(text)
    if not lo <= value <= hi:
        raise ParameterError(describe(name, f"an integer in [{lo}, {hi}]{note}", raw))
    return value


def memory_limit_gb(name: str = "ADAPTFLIGHT_MEMORY_LIMIT_GB", default: float = 4.0) -> float:
    """The memory limit in GiB (``name``, default ``default``): a finite number > 0 (``_``
    digit separators are not numbers here)."""
    raw = os.environ.get(name)
    if raw is None:
        return default
    try:
        gb = float(raw) if "_" not in raw else math.nan
    except ValueError:
        gb = math.nan
    if not (math.isfinite(gb) and gb > 0):
        raise ParameterError(describe(name, "a number of GiB > 0", raw))
    return gb


def _one_of(name: str, values: tuple[str, ...]):
    def check():
        raw = os.environ.get(name)
        if raw is not None and raw not in values:
            raise ParameterError(describe(name, f"one of {', '.join(values)}", raw))

    return check


#: Each variable and the check of its rule.
RULES = {
    "ADAPTFLIGHT_BLAS_THREADS": lambda: int_variable(
        "ADAPTFLIGHT_BLAS_THREADS", 1, 0, _MAX_THREADS, " (0: leave BLAS alone)"
    ),
    "NUMBA_NUM_THREADS": lambda: int_variable(
        "NUMBA_NUM_THREADS", 1, 1, _MAX_THREADS, " (numba's threads; unset: every core)"
    ),
    "ADAPTFLIGHT_SPECIALISE": _one_of("ADAPTFLIGHT_SPECIALISE", ("auto", "always", "never")),
    "ADAPTFLIGHT_PROGRESS": _one_of("ADAPTFLIGHT_PROGRESS", ("0", "1")),
    "ADAPTFLIGHT_MEMORY_LIMIT_GB": memory_limit_gb,
}


def check_environment() -> None:
    """Check every variable of :data:`RULES` that is set (ParameterError on the first bad one)."""
    for check in RULES.values():
        check()
