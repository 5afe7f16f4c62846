"""File schemas: each file kind's layout declared once as a pydantic model (types, ranges,
nesting, unknown keys), and one translation of pydantic's first error into the project's
message, "``file: field must be rule; got value``" (DESIGN.md), so a wrong section type or a
misspelt key is named with its file and field, never an attribute error.

The models are strict where TOML is exact: a boolean is not a number, a string is not a table;
an integer is accepted where a real is expected.
"""

from __future__ import annotations

from typing import Annotated

import pydantic
from pydantic import BaseModel, ConfigDict, Field, Strict

__all__ = ["FileModel", "Real", "Text", "first_error", "real", "validate_file"]

#: A finite real (an int is accepted; a bool or a string is not).
Real = Annotated[float, Strict(), Field(allow_inf_nan=False)]
#: A string.
Text = Annotated[str, Strict()]


def real(*, gt=None, ge=None, lt=None, le=None):
    """A finite real within the given bounds (the pydantic ``Field`` constraints)."""
    return Annotated[float, Strict(), Field(allow_inf_nan=False, gt=gt, ge=ge, lt=lt, le=le)]


class FileModel(BaseModel):
    """A section of a file: unknown keys are refused."""

    model_config = ConfigDict(extra="forbid", frozen=True)


_RULES = {
    "greater_than": lambda c: f"> {c['gt']:g}",
    "greater_than_equal": lambda c: f">= {c['ge']:g}",
    "less_than": lambda c: f"< {c['lt']:g}",
    "less_than_equal": lambda c: f"<= {c['le']:g}",
}


def _section_model(model: type[BaseModel], loc: tuple):
    """The model of the section at ``loc`` (None where it is not a section)."""
    cur = model
    for key in loc:
        if not (isinstance(key, str) and isinstance(cur, type) and issubclass(cur, BaseModel)):
            return None
        f = cur.model_fields.get(key)
        if f is None:
            return None
        ann = f.annotation
        args = getattr(ann, "__args__", ()) or ()
        subs = [a for a in (ann, *args) if isinstance(a, type) and issubclass(a, BaseModel)]
        cur = subs[0] if subs else None
    return cur


def _name(loc: tuple) -> str:
    out = ""
    for k in loc:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else str(k))
    return out


def first_error(exc: pydantic.ValidationError, model: type[BaseModel], origin: str = "") -> str:
    """The project's message for the first error of ``exc`` (validating ``model``); an unknown
    key is reported before the rest."""
    errors = exc.errors(include_url=False)
    # an unknown key first: a misspelt key is why its real one is missing
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc, kind, value = tuple(err["loc"]), err["type"], err.get("input")
    where = _name(loc)
    ctx = err.get("ctx") or {}
    if kind == "extra_forbidden":
        sec = _section_model(model, loc[:-1])
        known = ", ".join(sec.model_fields) if sec is not None else ""
        head = f"[{_name(loc[:-1])}] " if len(loc) > 1 else ""
        return f"{origin}{head}{loc[-1]} is not a known field (known: {known})"
    if kind == "missing":
        return f"{origin}{where} is required"
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return f"{origin}[{where}] must be a table; got {value!r}"
    if kind in ("string_type",):
        return f"{origin}{where} must be a string; got {value!r}"
    if kind in ("bool_type",):
        return f"{origin}{where} must be true or false; got {value!r}"
    if kind in ("int_type", "int_from_float"):
        return f"{origin}{where} must be an integer; got {value!r}"
    if kind in ("float_type", "float_parsing"):
        return f"{origin}{where} must be a number; got {value!r}"
    if kind == "finite_number":
        return f"{origin}{where} must be a finite number; got {value!r}"
    if kind in _RULES:
        return f"{origin}{where} must be a number {_RULES[kind](ctx)}; got {value!r}"
    if kind in ("too_short", "too_long"):
        n = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        if ctx.get("field_type") == "Dictionary":
            return f"{origin}{where} must have at least {n} entries; got {value!r}"
        if ctx.get("field_type") == "Tuple":
            return f"{origin}{where} must be a list of the right length; got {value!r}"
        return f"{origin}{where} must be a list of {n} values; got {value!r}"
    if kind in ("list_type", "tuple_type"):
        return f"{origin}{where} must be a list; got {value!r}"
    if kind == "literal_error":
        return f"{origin}{where} must be one of {ctx.get('expected')}; got {value!r}"
    return f"{origin}{where}: {err['msg']}; got {value!r}"


def validate_file(model: type[BaseModel], data, origin: str, error: type[Exception]):
    """``data`` (a parsed TOML table) as ``model``, or ``error`` with the first error's
    message (its file and field)."""
    if not isinstance(data, dict):
        raise error(f"{origin}the file must be a table; got {type(data).__name__}")
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        raise error(first_error(exc, model, origin)) from None
