"""Shared machinery of linear plants: per-run exact discretisation and stepping."""

from __future__ import annotations

import numpy as np

from adaptflight.errors import DimensionError, describe
from adaptflight.lti.discrete import zoh_discretize

__all__ = ["per_run", "linear_state", "linear_advance"]


def per_run(name: str, value, n_runs: int, tail: tuple[int, ...] = ()) -> np.ndarray:
    """Broadcast a parameter to ``(n_runs, *tail)``; it may be given for all runs or per run."""
    a = np.asarray(value, dtype=float)
    for shape in (tail, (n_runs, *tail)):
        if a.shape == shape:
            return np.broadcast_to(a, (n_runs, *tail)).copy()
    if a.ndim == 0:
        return np.full((n_runs, *tail), float(a))
    raise DimensionError(describe(name, f"of shape {tail or '()'} or {(n_runs, *tail)}", a.shape))


def linear_state(Ac: np.ndarray, Bc: np.ndarray, ts: float, x0: np.ndarray) -> dict:
    """State of a batched linear plant: ``x``, and ``Phi``, ``Gam`` over one tick ``ts``.

    ``Ac`` ``(n_runs, n, n)``, ``Bc`` ``(n_runs, n, m)``; when every run has the same matrices only
    one copy is kept (``shared``), which makes single runs and homogeneous batches cheap.
    """
    shared = bool(np.all(Ac == Ac[:1]) and np.all(Bc == Bc[:1]))
    if shared:
        Phi, Gam = zoh_discretize(Ac[0], Bc[0], ts)
        return {"x": x0, "PhiT": Phi.T.copy(), "GamT": Gam.T.copy(), "shared": True}
    Phi, Gam = zoh_discretize(Ac, Bc, ts)
    return {
        "x": x0,
        "PhiT": np.swapaxes(Phi, 1, 2).copy(),
        "GamT": np.swapaxes(Gam, 1, 2).copy(),
        "shared": False,
    }


def linear_advance(state: dict, ud: np.ndarray) -> np.ndarray:
    """``x_{k+1} = Phi x_k + Gamma [u; d]_k`` (exact for inputs held over the tick)."""
    x = state["x"]
    if state["shared"]:
        return x @ state["PhiT"] + ud @ state["GamT"]
    return np.einsum("ri,rij->rj", x, state["PhiT"]) + np.einsum("ri,rij->rj", ud, state["GamT"])
