"""Strict-JSON form of results: one conversion for the records, the CLI and the report."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ["jsonable"]


def jsonable(v):
    """``v`` with numpy types as Python ones, dataclasses as dicts, NaN as None and inf as
    ``"inf"`` (JSON has no NaN token)."""
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple | np.ndarray):
        return [jsonable(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {f.name: jsonable(getattr(v, f.name)) for f in dataclasses.fields(v)}
    return v
