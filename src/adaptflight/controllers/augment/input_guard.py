"""The input guard of an augmentation: what the flight code does with an input it must not
trust, defined once for the Python controller and the exported C module.

An augmentation adds ``u_a`` to a baseline that stays in charge; the guard decides, per tick and
per run, when ``u_a`` must be dropped. It refuses, with ``u = u_b``, ``u_a = 0`` and the adaptive
state untouched:

* an input that is not finite (``FAULT_INPUT``), or finite but outside the design's envelope
  ``|u_b[i]| <= u_b_max[i]``, ``|x[j]| <= x_max[j]`` (``FAULT_ENVELOPE``): the range the design
  was verified in, with a margin;
* a step whose new adaptive state or ``u_a`` would not be finite (``FAULT_STATE``). Such a fault
  does not latch: after ``reset_after`` consecutive state faults the adaptive state is
  re-initialised (reported as ``FAULT_STATE | FAULT_RESET`` on that tick) and the next tick
  adapts again from the design's initial estimates.

The C module also reports ``FAULT_RATE`` (``dt`` off the design rate), which has no Python
counterpart: the engine's tick is the design rate by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.validate import integer

__all__ = [
    "FAULT_ENVELOPE",
    "FAULT_INPUT",
    "FAULT_RATE",
    "FAULT_RESET",
    "FAULT_STATE",
    "InputGuard",
    "all_finite_rows",
    "positive_bounds",
    "select_rows",
]

#: Fault codes (bits), the same in Python and in the exported C (``<NAME>_FAULT_*``).
FAULT_INPUT, FAULT_RATE, FAULT_STATE, FAULT_ENVELOPE, FAULT_RESET = 1, 2, 4, 8, 16


def positive_bounds(name: str, v, inf_means: str = "none") -> np.ndarray:
    """``v`` as a 1-D array of positive bounds (``inf`` allowed: it means ``inf_means``); else
    a ParameterError naming ``name``."""
    try:
        a = np.atleast_1d(np.asarray(v, dtype=float))
    except (TypeError, ValueError):
        a = np.array([np.nan])  # not numbers: refused below, naming the value
    if a.ndim != 1 or a.size == 0 or np.isnan(a).any() or (a <= 0).any():
        raise ParameterError(
            describe(name, f"a positive bound or a 1-D array of them (inf: {inf_means})", v)
        )
    return a


@dataclass(frozen=True, kw_only=True)
class InputGuard:
    """The envelope of an augmentation's inputs and its rule of recovery from a state fault.

    Parameters
    ----------
    u_b_max : float or array (n_ub,)
        Largest accepted ``|u_b|`` per baseline output, in the baseline's units (all of ``u_b``,
        before the channel selection); ``inf``: only finiteness is checked.
    x_max : float or array (n_x,)
        Largest accepted ``|x|`` per component of the state the adaptive part sees.
    reset_after : int
        Consecutive state faults after which the adaptive state is re-initialised (>= 1).
    origin : str
        Where the bounds come from (written into the export's README), e.g. "10 x the largest
        value of the nominal flight".
    """

    u_b_max: object = np.inf
    x_max: object = np.inf
    reset_after: int = 10
    origin: str = "set by the user"

    def __post_init__(self):
        object.__setattr__(self, "u_b_max", positive_bounds("u_b_max", self.u_b_max))
        object.__setattr__(self, "x_max", positive_bounds("x_max", self.x_max))
        integer("reset_after", self.reset_after, lo=1, hi=10**9)
        if not isinstance(self.origin, str):
            raise ParameterError(describe("origin", "a string", self.origin))

    def bound(self, which: str, n: int) -> np.ndarray:
        """``u_b_max`` or ``x_max`` broadcast to ``n`` components (a scalar applies to all)."""
        b = self.u_b_max if which == "u_b" else self.x_max
        if b.size == 1:
            return np.full(n, b[0])
        if b.size != n:
            raise ParameterError(
                f"{which}_max: {b.size} bounds for {n} components (give one, or one per component)"
            )
        return b

    def input_fault(self, u_b: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Per-run fault code of the inputs ``(n_runs, n_ub)`` and ``(n_runs, n_x)``: 0,
        ``FAULT_INPUT`` or ``FAULT_ENVELOPE`` (int array ``(n_runs,)``)."""
        finite = np.isfinite(u_b).all(axis=1) & np.isfinite(x).all(axis=1)
        with np.errstate(invalid="ignore"):
            outside = (np.abs(u_b) > self.bound("u_b", u_b.shape[1])).any(axis=1) | (
                np.abs(x) > self.bound("x", x.shape[1])
            ).any(axis=1)
        return np.where(~finite, FAULT_INPUT, np.where(outside, FAULT_ENVELOPE, 0))


def all_finite_rows(tree, n_runs: int) -> np.ndarray:
    """True per run where every floating-point array of the state ``tree`` (nested dicts,
    arrays with the runs first) is finite."""
    ok = np.ones(n_runs, bool)
    if isinstance(tree, dict):
        for v in tree.values():
            ok &= all_finite_rows(v, n_runs)
    elif isinstance(tree, np.ndarray) and tree.dtype.kind == "f" and tree.ndim >= 1:
        if tree.shape[0] == n_runs:
            ok &= np.isfinite(tree.reshape(n_runs, -1)).all(axis=1)
    return ok


def select_rows(mask: np.ndarray, a, b):
    """Run by run, ``a`` where ``mask`` else ``b``, through nested dicts of arrays with the runs
    first. A leaf that is not per run (e.g. ``None``: a predictor not started yet) is taken from
    ``a`` if any run is selected, else from ``b`` (exact for one run, as in the flight code; in
    a batch, a run refused on the very first tick then starts with the others)."""
    if isinstance(b, dict) and isinstance(a, dict):
        return {k: select_rows(mask, a[k], b[k]) if k in b else a[k] for k in a}
    if (
        isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape
        and a.ndim >= 1 and b.shape[0] == mask.shape[0]
    ):  # fmt: skip
        m = mask.reshape((-1,) + (1,) * (b.ndim - 1))
        return np.where(m, a, b)
    return a if mask.any() else b
