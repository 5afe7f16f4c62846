"""Matplotlib plot of a :class:`~adaptflight.sim.SimResult` (imported lazily)."""

from __future__ import annotations

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = ["plot_result"]


def plot_result(result, signals=("y", "u"), runs=None, ax=None):
    """One axis per signal, every channel and selected run against time.

    Returns the list of matplotlib axes.
    """
    import matplotlib

    if ax is None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    missing = [s for s in signals if s not in result.signals]
    if missing:
        raise ParameterError(describe("signals", f"among {sorted(result.signals)}", missing))
    runs = range(result.n_runs) if runs is None else runs
    if ax is None:
        _, ax = plt.subplots(
            len(signals), 1, sharex=True, squeeze=False, figsize=(7, 2.2 * len(signals))
        )
        ax = list(np.ravel(ax))
    for a, name in zip(ax, signals, strict=True):
        data = result.signals[name]
        for i in runs:
            for c in range(data.shape[2]):
                a.plot(result.t, data[i, :, c], lw=1, label=f"run {i}, {name}[{c}]")
        if len(a.lines) <= 8:
            a.legend(fontsize="small", loc="best")
        a.set_ylabel(name)
        a.grid(True, alpha=0.3)
    ax[-1].set_xlabel("t [s]")
    return ax
