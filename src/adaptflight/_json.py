"""Strict-JSON form of results: one conversion for the records, the CLI and the report."""

from __future__ import annotations

import dataclasses
import math
import sys

__all__ = ["jsonable"]


def jsonable(v):
    """``v`` with numpy types as Python ones, dataclasses as dicts, NaN as None and inf as
    ``"inf"`` (JSON has no NaN token)."""
    # numpy's types only if numpy is loaded (no value can be one otherwise): 'adaptflight
    # list --json' does not import it
    np = sys.modules.get("numpy")
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple) or (np is not None and isinstance(v, np.ndarray)):
        return [jsonable(x) for x in v]
    if np is not None and isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {f.name: jsonable(getattr(v, f.name)) for f in dataclasses.fields(v)}
    return v
