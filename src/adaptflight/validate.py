"""Validation rules shared by every layer (``"{name} must be {rule}; got {value!r}"``).

The dataclasses of every layer call these in ``__post_init__``, so the Python API, the TOML files
and the CLI (which builds the same dataclasses) share one validation path.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from adaptflight._env import memory_limit_gb
from adaptflight.errors import DimensionError, ParameterError, describe

__all__ = [
    "MEMORY_LIMIT_ENV",
    "integer",
    "is_default",
    "memory_limit_bytes",
    "number",
    "on_grid",
    "one_of",
    "positive",
    "unimplemented_options",
]

#: Environment variable overriding the memory a single simulation may allocate, GiB.
MEMORY_LIMIT_ENV = "ADAPTFLIGHT_MEMORY_LIMIT_GB"
_DEFAULT_MEMORY_GB = 4.0


def _is_real(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def number(
    name: str,
    v,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """``v`` as a finite float inside ``[lo, hi]`` (open ends by flag); else ParameterError."""
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {hi:g}")
    rule = "a finite number" + (" " + " and ".join(parts) if parts else "")
    rule += f" ({unit})" if unit else ""
    ok = _is_real(v) and math.isfinite(float(v))
    if ok and lo is not None:
        ok = v > lo if lo_open else v >= lo
    if ok and hi is not None:
        ok = v < hi if hi_open else v <= hi
    if not ok:
        raise ParameterError(describe(name, rule, v))
    return float(v)


def positive(name: str, v, *, allow_zero: bool = False) -> float:
    """A finite number > 0 (``>= 0`` with ``allow_zero``)."""
    return number(name, v, lo=0.0, lo_open=not allow_zero)


def integer(name: str, v, *, lo: int | None = None, hi: int | None = None) -> int:
    """``v`` as an int (not a bool) inside ``[lo, hi]``."""
    ok = isinstance(v, numbers.Integral) and not isinstance(v, bool)
    ok = ok and (lo is None or v >= lo) and (hi is None or v <= hi)
    if not ok:
        rng = " and ".join(
            s
            for s in (f">= {lo}" if lo is not None else "", f"<= {hi}" if hi is not None else "")
            if s
        )
        raise ParameterError(describe(name, "an integer" + (f" {rng}" if rng else ""), v))
    return int(v)


def one_of(name: str, v, options) -> object:
    """``v`` if it equals one of ``options`` (compared by value and type)."""
    opts = tuple(options)
    if not any(type(v) is type(o) and v == o for o in opts):
        shown = ", ".join(repr(o) for o in opts)
        raise ParameterError(describe(name, f"one of {shown}", v))
    return v


def on_grid(name: str, v, period: float, *, unit: str = "s") -> float:
    """``v`` (already a finite number) is a whole number of ``period``."""
    k = v / period
    if abs(k - round(k)) > 1e-6:
        raise ParameterError(describe(name, f"a multiple of the {period:g} {unit} period", v))
    return v


def memory_limit_bytes() -> float:
    """The memory a simulation may allocate for its logs and reference (bytes).

    Default 4 GiB; ``ADAPTFLIGHT_MEMORY_LIMIT_GB`` overrides it.
    """
    return memory_limit_gb(MEMORY_LIMIT_ENV, _DEFAULT_MEMORY_GB) * 2**30


def finite_array(name: str, v) -> np.ndarray:
    """``v`` as a float array with only finite entries."""
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(describe(name, "numeric", v)) from None
    if not np.all(np.isfinite(a)):
        raise ParameterError(describe(name, "finite (no NaN or inf)", v))
    return a


_TOML_MAX_BYTES = 1 << 20


def read_toml_file(path, error=ParameterError) -> dict:
    """The table of a TOML file; any unreadable file is an ``error`` naming the file and why.

    A directory, a missing or unreadable file, a binary or non-UTF-8 file (TOML is UTF-8), a file
    over 1 MiB and invalid TOML are all refused with one line each, never a traceback.
    """
    import tomllib
    from pathlib import Path

    p = Path(path)
    try:
        if p.is_dir():
            raise error(f"{p}: is a directory, not a TOML file")
        size = p.stat().st_size
        if size > _TOML_MAX_BYTES:
            raise error(f"{p}: {size} bytes, larger than the 1 MiB a case or campaign file may be")
        raw = p.read_bytes()
    except FileNotFoundError:
        raise error(f"{p}: no such file") from None
    except PermissionError:
        raise error(f"{p}: cannot be read (permission denied)") from None
    except OSError as exc:
        raise error(f"{p}: cannot be read ({exc.strerror or exc})") from None
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise error(f"{p}: UTF-16 text; TOML files are UTF-8 (save it as UTF-8)")
    if b"\x00" in raw:
        raise error(f"{p}: a binary file (NUL bytes), not TOML text")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(
            f"{p}: not UTF-8 text (byte {exc.start}); TOML files are UTF-8 (save it as UTF-8)"
        ) from None
    try:
        return tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{p}: not valid TOML ({exc})") from None


def as_matrix(name: str, v, *, rows: int | None = None, cols: int | None = None) -> np.ndarray:
    """``v`` as a finite 2-D float array, with ``rows`` x ``cols`` when given.

    A scalar is a 1 x 1 matrix and a 1-D array a column (``rows`` given) or a row; nothing is
    broadcast, so a scalar where an n x n matrix is needed is an error, not n^2 copies.
    """
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(describe(name, "a numeric matrix", v)) from None
    if a.ndim == 0:
        a = a.reshape(1, 1)
    elif a.ndim == 1:
        a = a[:, None] if rows is not None and a.size == rows and cols in (None, 1) else a[None]
    if a.ndim != 2:
        raise DimensionError(describe(name, "a matrix (2-D)", a.shape))
    want = (rows if rows is not None else a.shape[0], cols if cols is not None else a.shape[1])
    if a.shape != want:
        shown = tuple("n" if w is None else w for w in (rows, cols))
        raise DimensionError(describe(name, f"of shape ({shown[0]}, {shown[1]})", a.shape))
    if not np.all(np.isfinite(a)):
        raise ParameterError(describe(name, "finite (no NaN or inf entries)", a.tolist()))
    return a


def is_default(f, value) -> bool:
    """Whether ``value`` is the default of the dataclass field ``f`` (a required field has none)."""
    import dataclasses

    if f.default is not dataclasses.MISSING:
        default = f.default
    elif f.default_factory is not dataclasses.MISSING:
        default = f.default_factory()
    else:
        return False
    if value is default:
        return True
    try:
        return bool(np.array_equal(np.asarray(value, dtype=object), np.asarray(default, object)))
    except Exception:  # noqa: BLE001 - values that do not compare are not the default
        return False


def unimplemented_options(obj, spec: dict, name: str, what: str) -> list[str]:
    """What an implementation (``what``, e.g. "the compiled step") does not implement of the
    dataclass ``obj``, by allow-list: one message per field outside ``spec`` that is not at its
    default, and per field whose ``spec`` entry refuses its value.

    ``spec`` maps a field name to ``None`` (every valid value is implemented), to a function of
    the value returning the reason it is not implemented (or None), or to ``{type: sub-spec}``:
    the value (or each element of a tuple value) must be exactly one of those types (None stays
    allowed where it is the field's default), and its own fields are checked against the
    sub-spec (``None``: all of them implemented). A new field, a new option type or a subclass
    is therefore refused, never ignored.
    """
    import dataclasses

    out = []
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        where = f"{name}.{f.name}"
        if f.name not in spec:
            if not is_default(f, v):
                out.append(f"{where} = {v!r} is not implemented by {what}")
            continue
        rule = spec[f.name]
        if rule is None:
            continue
        if isinstance(rule, dict):
            if v is None and is_default(f, v):
                continue
            items = v if isinstance(v, tuple) else (v,)
            for item in items:
                if type(item) not in rule:
                    kinds = ", ".join(t.__name__ for t in rule)
                    out.append(f"{where}: {type(item).__name__} is not implemented by {what} "
                               f"({kinds})")  # fmt: skip
                elif rule[type(item)] is not None and dataclasses.is_dataclass(item):
                    out += unimplemented_options(item, rule[type(item)], where, what)
            continue
        why = rule(v)
        if why:
            out.append(f"{where}: {why}")
    return out
