"""Conformance checkers for plants and controllers (in the spirit of Gymnasium's ``check_env``).

They verify the component protocol the engine relies on: shapes with the batch axis first,
explicit state (stepping the same state twice gives the same result, the input state is not
modified), batch equals a loop of single runs, finite outputs, and immutability of the
configuration. A failure raises :class:`ConformanceError` with a message saying what broke.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np

__all__ = ["ConformanceError", "check_controller", "check_law", "check_plant"]


class ConformanceError(AssertionError):
    """A component does not follow the engine's protocol."""


def _fail(cond: bool, msg: str) -> None:
    if not cond:
        raise ConformanceError(msg)


def _arrays(tree):
    if isinstance(tree, dict):
        for v in tree.values():
            yield from _arrays(v)
    elif isinstance(tree, np.ndarray):
        yield tree


def _same(a, b) -> bool:
    la, lb = list(_arrays(a)), list(_arrays(b))
    return len(la) == len(lb) and all(
        x.shape == y.shape and np.array_equal(x, y, equal_nan=x.dtype.kind in "fc")
        for x, y in zip(la, lb, strict=True)
    )


def _frozen(obj, what: str) -> None:
    _fail(dataclasses.is_dataclass(obj), f"{what} must be a dataclass (validated configuration)")
    f = dataclasses.fields(obj)
    if f:
        try:
            setattr(obj, f[0].name, getattr(obj, f[0].name))
        except dataclasses.FrozenInstanceError:
            return
        raise ConformanceError(f"{what} must be a frozen dataclass (immutable configuration)")


def check_plant(
    plant, *, ts: float = 0.01, substeps: int = 5, n_runs: int = 3, seed: int = 0
) -> None:
    """Check a plant: ``init``, ``output``, ``advance`` shapes, purity and batching.

    Raises
    ------
    ConformanceError
    """
    _frozen(plant, type(plant).__name__)
    rng = np.random.default_rng(seed)
    st = plant.init(n_runs, ts, substeps)
    _fail(isinstance(st, dict) and "x" in st, "init must return a dict with the state 'x'")
    x = st["x"]
    _fail(x.ndim == 2 and x.shape[0] == n_runs, f"state x must be (n_runs, n); got {x.shape}")
    y = plant.output(st)
    _fail(
        y.shape == (n_runs, plant.n_outputs), f"output must be (n_runs, n_outputs); got {y.shape}"
    )
    u = 1e-3 * rng.standard_normal((n_runs, plant.n_inputs))
    d = 1e-3 * rng.standard_normal((n_runs, plant.n_disturbances))
    before = copy.deepcopy(st)
    a = plant.advance(st, u, d)
    _fail(_same(st, before), "advance must not modify its input state")
    b = plant.advance(st, u, d)
    _fail(_same(a, b), "advance must be a function of (state, u, d) only")
    _fail(np.all(np.isfinite(a["x"])), "advance produced non-finite states for small inputs")
    _fail(a["x"].shape == x.shape, "advance must keep the state shape")
    for i in range(n_runs):
        s1 = plant.init(1, ts, substeps)
        s1 = {**s1, "x": x[i : i + 1].copy()}
        one = plant.advance(s1, u[i : i + 1], d[i : i + 1])
        _fail(
            np.allclose(one["x"][0], a["x"][i], rtol=1e-12, atol=1e-14),
            f"batched advance differs from a single run (run {i})",
        )


def check_controller(
    controller,
    n_measurements: int,
    *,
    n_reference: int = 1,
    n_runs: int = 3,
    seed: int = 0,
    steps: int = 5,
) -> None:
    """Check a controller: ``init``, ``step`` shapes, explicit state and batching.

    Raises
    ------
    ConformanceError
    """
    _frozen(controller, type(controller).__name__)
    rng = np.random.default_rng(seed)
    st = controller.init(n_runs)
    y = 1e-2 * rng.standard_normal((steps, n_runs, n_measurements))
    r = 1e-2 * rng.standard_normal((steps, n_runs, n_reference))
    sb = st
    outs = []
    for k in range(steps):
        before = copy.deepcopy(sb)
        new, u, extras = controller.step(sb, k * 0.01, r[k], y[k])
        _fail(_same(sb, before), "step must not modify its input state")
        new2, u2, _ = controller.step(sb, k * 0.01, r[k], y[k])
        _fail(
            np.array_equal(u, u2) and _same(new, new2),
            "step must be a function of (state, t, r, y) only (no hidden state)",
        )
        _fail(
            u.shape == (n_runs, controller.n_outputs),
            f"output must be (n_runs, n_outputs); got {u.shape}",
        )
        _fail(np.all(np.isfinite(u)), "step produced non-finite outputs")
        _fail(
            isinstance(extras, dict) and all(v.shape[0] == n_runs for v in extras.values()),
            "extras must be a dict of (n_runs, ...) arrays",
        )
        outs.append(u)
        sb = new
    for i in range(n_runs):
        s1 = controller.init(1)
        for k in range(steps):
            s1, u1, _ = controller.step(s1, k * 0.01, r[k, i : i + 1], y[k, i : i + 1])
            _fail(
                np.allclose(u1[0], outs[k][i], rtol=1e-12, atol=1e-15),
                f"batched step differs from a single run (run {i}, step {k})",
            )


def check_law(
    law, theta0, *, n_runs: int = 3, steps: int = 5, ts: float = 0.01, seed: int = 0, ctx=None
) -> None:
    """Check an adaptive law: ``init(n_runs, theta0)``, ``step(state, ts, psi, ePB, e, ctx)``;
    explicit state, shapes kept, batch equals single runs.

    Raises
    ------
    ConformanceError
    """
    _frozen(law, type(law).__name__)
    rng = np.random.default_rng(seed)
    st = law.init(n_runs, theta0)
    th = st["theta"]
    _fail(th.ndim == 3 and th.shape[0] == n_runs, f"theta must be (n_runs, N, m); got {th.shape}")
    N, m = th.shape[1:]
    psi = rng.standard_normal((steps, n_runs, N))
    ePB = 0.1 * rng.standard_normal((steps, n_runs, m))
    e = 0.1 * rng.standard_normal((steps, n_runs, 2))
    states = []
    s = st
    for k in range(steps):
        before = copy.deepcopy(s)
        a = law.step(s, ts, psi[k], ePB[k], e[k], ctx)
        _fail(_same(s, before), "step must not modify its input state")
        b = law.step(s, ts, psi[k], ePB[k], e[k], ctx)
        _fail(_same(a, b), "step must be a function of its arguments only")
        _fail(
            a["theta"].shape == th.shape and np.all(np.isfinite(a["theta"])),
            "step must keep theta's shape and stay finite",
        )
        states.append(a["theta"])
        s = a
    for i in range(n_runs):
        s1 = law.init(1, theta0)
        for k in range(steps):
            s1 = law.step(
                s1,
                ts,
                psi[k, i : i + 1],
                ePB[k, i : i + 1],
                e[k, i : i + 1],
                None if ctx is None else {key: v[i : i + 1] for key, v in ctx.items()},
            )
            _fail(
                np.allclose(s1["theta"][0], states[k][i], rtol=1e-12, atol=1e-15),
                f"batched law step differs from a single run (run {i}, step {k})",
            )
