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

__all__ = ["Dimension", "GridSearchResult", "OptimizeResult", "grid_search", "optimize"]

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
    def n_evaluations(self) -> int:
        """Points evaluated (simulated runs)."""
        return int(self.feasible.size)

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
    return _pick(points, metrics, objective, cons, maximize)


def _pick(points, metrics, objective, cons, maximize) -> GridSearchResult:
    """Feasible points (objective finite, constraints met) and the best of them."""
    obj = metrics.get(objective, np.full(next(iter(points.values())).size, np.nan))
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


# -- constrained optimisation -------------------------------------------------


@dataclass(frozen=True)
class Dimension:
    """One design field to tune: ``low``/``high`` bounds, log-uniform or linear, or integer."""

    name: str
    low: float
    high: float
    log: bool = False
    integer: bool = False

    def __post_init__(self):
        for k in ("low", "high"):
            v = getattr(self, k)
            if not (isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v)):
                raise ParameterError(describe(f"space.{self.name}.{k}", "a finite number", v))
        if not self.low < self.high:
            raise ParameterError(
                describe(f"space.{self.name}", "low < high", (self.low, self.high))
            )
        if self.log and self.low <= 0:
            raise ParameterError(describe(f"space.{self.name}.low", "> 0 for log", self.low))
        if self.log and self.integer:
            raise ParameterError(describe(f"space.{self.name}", "log or integer, not both", self))


#: The result of :func:`optimize` has the grid search's form (every evaluated point).
OptimizeResult = GridSearchResult


def _violations(metrics: dict, cons: dict, i: int) -> list[float]:
    """Optuna's convention: one value per constraint, feasible when <= 0."""
    out = []
    for k, (op, bound) in cons.items():
        v = float(metrics[k][i])
        if not np.isfinite(v):
            out.append(1e30)
        elif op[0] == "<":
            out.append(v - bound)
        else:
            out.append(bound - v)
    return out


def optimize(
    evaluate: Callable[[dict], Mapping[str, np.ndarray]],
    space: list[Dimension],
    objective: str,
    *,
    maximize: bool = False,
    constraints: Mapping[str, tuple[str, float]] | None = None,
    n_trials: int = 400,
    batch: int = 50,
    seed: int = 0,
    storage: str | None = None,
    study_name: str = "adaptflight",
    progress: bool = False,
) -> OptimizeResult:
    """Constrained optimisation of design fields with Optuna's TPE sampler, in batches.

    Optuna is chosen for its ask-and-tell interface (a batch of points is asked, simulated as
    *one* engine batch, then told), its feasibility-aware TPE (``Trial.set_constraint``: a point
    that breaks a hard constraint never becomes the incumbent) and its RDB storage, which makes a
    study resumable (``storage="sqlite:///tune.db"``: a rerun continues with the points already
    told). CMA-ES has no native constraints; scipy's differential evolution no resume.

    Parameters
    ----------
    evaluate : callable
        As for :func:`grid_search`: ``{name: (n,)} -> {metric: (n,)}``, one batch; a failed run
        or an invalid design gives ``nan``/``inf``.
    space : list of Dimension
    objective : str
    maximize : bool
    constraints : mapping of str -> (op, bound), optional
        Hard constraints on metrics the evaluator returns (``<=``, ``>=``, ``<``, ``>``).
    n_trials : int
        Total simulated points (the study's size, points already stored included).
    batch : int
        Points asked and simulated together.
    seed : int
        Sampler seed (the study is reproducible for a given seed and batch).
    storage : str, optional
        Optuna storage URL; with it the study is resumed if it exists.
    """
    import optuna

    cons = dict(constraints or {})
    for k, (op, _b) in cons.items():
        if op not in _OPS:
            raise ParameterError(describe(f"constraints[{k!r}]", f"an op in {sorted(_OPS)}", op))
    if not space:
        raise ParameterError(describe("space", "at least one dimension", space))
    for name, v in (("n_trials", n_trials), ("batch", batch)):
        if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
            raise ParameterError(describe(name, "an integer >= 1", v))
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(batch, 20))
    direction = "maximize" if maximize else "minimize"
    try:
        study = optuna.create_study(
            study_name=study_name, storage=storage, load_if_exists=storage is not None,
            direction=direction, sampler=sampler,
        )  # fmt: skip
    except Exception as exc:  # noqa: BLE001 - SQLAlchemy's and Optuna's errors, at the boundary
        raise ParameterError(
            f"storage: {storage!r} cannot hold an Optuna study ({type(exc).__name__}: "
            f"{str(exc).splitlines()[0][:200]}); give a new file name, or remove the file"
        ) from None
    _check_resumed(study, _study_key(space, objective, direction, cons), storage)
    bar = task = None
    done = len(study.get_trials(states=(optuna.trial.TrialState.COMPLETE,)))
    if progress:
        from rich.console import Console
        from rich.progress import Progress

        bar = Progress(transient=True, console=Console(stderr=True))
        task = bar.add_task("tune", total=n_trials, completed=done)
        bar.start()
    try:
        while done < n_trials:
            k = min(batch, n_trials - done)
            trials = [study.ask() for _ in range(k)]
            pts = {
                d.name: np.array([
                    t.suggest_int(d.name, int(d.low), int(d.high)) if d.integer
                    else t.suggest_float(d.name, d.low, d.high, log=d.log)
                    for t in trials
                ], float)
                for d in space
            }  # fmt: skip
            met = {m: np.asarray(v, float) for m, v in evaluate(pts).items()}
            if objective not in met:
                raise ParameterError(describe("objective", f"one of {sorted(met)}", objective))
            for i, t in enumerate(trials):
                val = float(met[objective][i])
                for name, v in zip(cons, _violations(met, cons, i), strict=True):
                    t.set_constraint(name, float(v))
                for m, v in met.items():
                    t.set_user_attr(f"m:{m}", float(v[i]))
                bad = not np.isfinite(val)
                study.tell(t, (-1e30 if maximize else 1e30) if bad else val)
            done += k
            if bar is not None:
                bar.update(task, completed=done)
    finally:
        if bar is not None:
            bar.stop()
    return _result(study, space, objective, maximize, cons)


def _study_key(space, objective: str, direction: str, cons: dict) -> dict:
    """What a stored study must have been started with to be resumed by this call."""
    return {
        "space": [
            [d.name, float(d.low), float(d.high), bool(d.log), bool(d.integer)] for d in space
        ],  # fmt: skip
        "objective": objective,
        "direction": direction,
        "constraints": sorted([k, op, float(b)] for k, (op, b) in cons.items()),
    }


def _check_resumed(study, key: dict, storage) -> None:
    """Refuse, before any trial is asked, to resume a stored study started with another search
    space, objective, direction or constraints (naming the difference); a new study records its
    key. Optuna would otherwise continue a minimising study when asked to maximise, or fail with
    a KeyError after storing trials of the new space."""
    stored = study.user_attrs.get("adaptflight_study")
    if stored is None:
        if study.get_trials():  # a study another program (or an older adaptflight) wrote
            raise ParameterError(
                f"storage: {storage!r} holds a study {study.study_name!r} without its "
                "configuration; resume it only with the program that wrote it, or use a new file"
            )
        study.set_user_attr("adaptflight_study", key)
        return
    for field_name in ("space", "objective", "direction", "constraints"):
        if stored.get(field_name) != key[field_name]:
            raise ParameterError(
                f"storage: {storage!r} holds study {study.study_name!r} started with another "
                f"{field_name} ({stored.get(field_name)!r}, now {key[field_name]!r}); nothing "
                "was run: use a new storage file for the new study"
            )


def _result(study, space, objective, maximize, cons) -> GridSearchResult:
    import optuna

    ts = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    points = {d.name: np.array([t.params[d.name] for t in ts], float) for d in space}
    names = sorted({k[2:] for t in ts for k in t.user_attrs if k.startswith("m:")})
    metrics = {m: np.array([t.user_attrs.get(f"m:{m}", np.nan) for t in ts]) for m in names}
    return _pick(points, metrics, objective, cons, maximize)
