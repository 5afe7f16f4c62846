"""Failure boundary: the largest disturbance intensity a controller survives.

:func:`failure_boundary` brackets the boundary by batched bisection: every step evaluates
``per_step`` intensities inside the current bracket in one batch (``evaluate`` receives them all
at once) and keeps the sub-interval between the largest surviving and the smallest failing
candidate, so the bracket shrinks by ``per_step + 1`` per step. It assumes survival is monotone
in the intensity (a stronger disturbance is never easier); a non-monotone outcome on the grid is
reported (``monotone`` False) rather than hidden. With Monte Carlo, ``evaluate`` returns the
fraction of sampled vehicles that survive and an intensity counts as survived when that
fraction reaches ``quantile`` (e.g. 95 %).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["BoundaryResult", "failure_boundary"]


@dataclass(frozen=True)
class BoundaryResult:
    """``boundary``: the largest intensity found to survive (``lo`` if even ``lo`` fails: then
    ``fails_at_lo``); ``bracket``: ``(survived, failed)`` around the boundary (``failed`` is
    ``inf`` when ``hi`` survives: ``at_search_limit``); ``tried``: every intensity evaluated
    with its survival fraction."""

    boundary: float
    bracket: tuple[float, float]
    fails_at_lo: bool
    at_search_limit: bool
    monotone: bool
    tried: list = field(default_factory=list)

    def describe(self, unit: str = "") -> str:
        u = f" {unit}" if unit else ""
        if self.fails_at_lo:
            return f"fails already at {self.bracket[1]:.4g}{u} (the lowest intensity tried)"
        if self.at_search_limit:
            return f"> {self.boundary:.4g}{u} (survives the largest intensity tried)"
        return f"{self.boundary:.4g}{u} (fails at {self.bracket[1]:.4g}{u})"


def failure_boundary(
    evaluate: Callable[[np.ndarray], np.ndarray],
    lo: float,
    hi: float,
    *,
    steps: int = 3,
    per_step: int = 4,
    quantile: float = 1.0,
    integer: bool = False,
) -> BoundaryResult:
    """Batched bisection of the survival boundary in ``[lo, hi]``.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(intensities (k,)) -> survival fraction (k,)`` in [0, 1] (1/0 for a single
        run per intensity), all candidates in one batch.
    lo, hi : float
        Search interval (``lo < hi``).
    steps : int
        Refinement steps after the first grid (``lo``, ``hi`` and ``per_step`` points between).
    per_step : int
        Candidates per step.
    quantile : float
        Survival fraction that counts as surviving (1: every run; 0.95 for a Monte Carlo).
    integer : bool
        Intensities are integers (e.g. delay samples); the search stops at adjacent integers.
    """
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ParameterError(describe("lo, hi", "finite with lo < hi", (lo, hi)))
    # work bounds: 30 steps of 1 point already narrow the bracket 2^30-fold
    for name, v, lo_, hi_ in (("steps", steps, 0, 30), ("per_step", per_step, 1, 64)):
        if not (isinstance(v, int) and not isinstance(v, bool) and lo_ <= v <= hi_):
            raise ParameterError(describe(name, f"an integer in [{lo_}, {hi_}]", v))
    if not 0 < quantile <= 1:
        raise ParameterError(describe("quantile", "in (0, 1]", quantile))
    tried: dict[float, float] = {}

    def run(xs):
        xs = np.unique(np.round(xs) if integer else np.asarray(xs, float))
        xs = np.array([x for x in xs if x not in tried])
        if xs.size:
            frac = np.asarray(evaluate(xs), float)
            if frac.shape != xs.shape:
                raise ParameterError(
                    describe("evaluate", f"returning {xs.size} fractions", frac.shape)
                )
            tried.update(zip(xs.tolist(), frac.tolist(), strict=True))

    run(np.linspace(lo, hi, per_step + 2))
    for _ in range(steps + 1):
        xs = np.array(sorted(tried))
        ok = np.array([tried[x] >= quantile for x in xs])
        if not ok[0]:
            a, b = -np.inf, xs[0]
        elif ok.all():
            a, b = xs[-1], np.inf
        else:
            first_fail = int(np.argmin(ok))
            a, b = xs[first_fail - 1], xs[first_fail]
        if not (np.isfinite(a) and np.isfinite(b)) or (integer and b - a <= 1):
            break
        if _ == steps:
            break
        run(np.linspace(a, b, per_step + 2)[1:-1])
    xs = np.array(sorted(tried))
    ok = np.array([tried[x] >= quantile for x in xs])
    monotone = bool(np.all(np.diff(ok.astype(int)) <= 0))
    fails_lo = not ok[0]
    at_limit = bool(ok.all())
    if fails_lo:
        bnd, br = float(xs[0]), (-np.inf, float(xs[0]))
    elif at_limit:
        bnd, br = float(xs[-1]), (float(xs[-1]), np.inf)
    else:
        i = int(np.argmin(ok))
        bnd, br = float(xs[i - 1]), (float(xs[i - 1]), float(xs[i]))
    return BoundaryResult(bnd, br, fails_lo, at_limit, monotone,
                          [(float(x), float(tried[x])) for x in xs])  # fmt: skip
