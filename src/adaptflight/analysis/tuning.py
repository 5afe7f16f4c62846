"""Batched grid search of design parameters (what thesis Sec. 13.2.4 did by hand).

The thesis chose the MRAC gains from "10 values from a logarithmic space [1e-4, 10] per gain,
worst case, minimise the L-infinity norm of e", then rounded them. :func:`grid_search` runs the
full Cartesian grid through a user evaluator in batches (one simulation batch per chunk), applies
constraints, and returns every point's metrics with the optimum. Any metric the evaluator returns
can be the objective (minimised or maximised) or a constraint, e.g. "maximise the delay margin
subject to a peak error".
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["GridSearchResult", "grid_search"]

_OPS = {"<=": np.less_equal, ">=": np.greater_equal, "<": np.less, ">": np.greater}


@dataclass(frozen=True)
class GridSearchResult:
    """Outcome of :func:`grid_search`.

    Attributes
    ----------
    points : dict of str -> ndarray (n,)
        Every grid point (row-major over the axes in the order given).
    metrics : dict of str -> ndarray (n,)
        Every metric of every point (``nan``/``inf`` where a run failed).
    feasible : ndarray of bool (n,)
        Constraints met and objective finite.
    best_index : int
        Index of the optimum (-1 if no point is feasible).
    objective : str
    """

    points: dict
    metrics: dict
    feasible: np.ndarray
    best_index: int
    objective: str

    @property
    def best(self) -> dict[str, float]:
        """Parameters of the optimum (empty if none is feasible)."""
        if self.best_index < 0:
            return {}
        return {k: float(v[self.best_index]) for k, v in self.points.items()}

    @property
    def best_value(self) -> float:
        if self.best_index < 0:
            return float("nan")
        return float(self.metrics[self.objective][self.best_index])

    def at(self, **params: float) -> dict[str, float]:
        """Metrics of the grid point nearest (in log distance) to ``params``."""
        d = np.zeros(self.feasible.size)
        for k, v in params.items():
            if k not in self.points:
                raise ParameterError(describe("parameter", f"one of {sorted(self.points)}", k))
            d += (np.log(self.points[k]) - np.log(v)) ** 2
        i = int(np.argmin(d))
        return {
            **{k: float(v[i]) for k, v in self.points.items()},
            **{k: float(v[i]) for k, v in self.metrics.items()},
        }


def grid_search(
    evaluate: Callable[[dict], Mapping[str, np.ndarray]],
    axes: Mapping[str, object],
    objective: str,
    *,
    maximize: bool = False,
    constraints: Mapping[str, tuple[str, float]] | None = None,
    chunk: int = 2500,
    progress: bool = False,
) -> GridSearchResult:
    """Evaluate the full grid of ``axes`` in batches and pick the best feasible point.

    Parameters
    ----------
    evaluate : callable
        ``evaluate({name: ndarray (n,)}) -> {metric: ndarray (n,)}``: one batch of points (e.g. a
        single batched simulation with per-run gains). Failed runs should give ``nan``/``inf``.
    axes : mapping of str -> array_like
        Values of each parameter; the grid is their Cartesian product.
    objective : str
        Metric to optimise.
    maximize : bool
        Maximise instead of minimise.
    constraints : mapping of str -> (op, bound), optional
        E.g. ``{"max_error_deg": ("<=", 2.0)}``; ``op`` in ``<=, >=, <, >``.
    chunk : int
        Points per batch (memory bound).
    progress : bool
        Show a progress bar (rich) on the terminal.
    """
    if not axes:
        raise ParameterError(describe("axes", "at least one parameter axis", axes))
    vals = {}
    for k, v in axes.items():
        a = np.atleast_1d(np.asarray(v, float))
        if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
            raise ParameterError(describe(f"axes[{k!r}]", "a non-empty 1-D finite array", v))
        vals[k] = a
    cons = dict(constraints or {})
    for k, (op, _bound) in cons.items():
        if op not in _OPS:
            raise ParameterError(describe(f"constraints[{k!r}]", f"an op in {sorted(_OPS)}", op))
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ParameterError(describe("chunk", "an integer >= 1", chunk))
    grid = np.array(list(itertools.product(*vals.values())))
    points = {k: grid[:, i] for i, k in enumerate(vals)}
    n = grid.shape[0]
    metrics: dict[str, np.ndarray] = {}
    bar = None
    if progress:
        from rich.progress import Progress

        bar = Progress(transient=True)
        task = bar.add_task("grid search", total=n)
        bar.start()
    try:
        for start in range(0, n, chunk):
            sl = slice(start, min(start + chunk, n))
            out = evaluate({k: v[sl] for k, v in points.items()})
            for k, v in out.items():
                metrics.setdefault(k, np.full(n, np.nan))[sl] = np.asarray(v, float)
            if bar is not None:
                bar.update(task, advance=sl.stop - sl.start)
    finally:
        if bar is not None:
            bar.stop()
    if objective not in metrics:
        raise ParameterError(describe("objective", f"one of {sorted(metrics)}", objective))
    for k in cons:
        if k not in metrics:
            raise ParameterError(describe("constraints", f"keys among {sorted(metrics)}", k))
    obj = metrics[objective]
    feasible = np.isfinite(obj)
    for k, (op, bound) in cons.items():
        feasible &= _OPS[op](
            np.nan_to_num(metrics[k], nan=np.inf if op[0] == "<" else -np.inf), bound
        )
    if feasible.any():
        score = np.where(feasible, -obj if maximize else obj, np.inf)
        best = int(np.argmin(score))
    else:
        best = -1
    return GridSearchResult(points, metrics, feasible, best, objective)
