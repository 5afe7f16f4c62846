"""Simulation results: time, logged signals, per-run status, online metrics, metadata."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["STATUS_CRASHED", "STATUS_DIVERGED", "STATUS_NONFINITE", "STATUS_OK", "SimResult"]

STATUS_OK = "ok"
STATUS_DIVERGED = "diverged"
STATUS_NONFINITE = "nonfinite"
#: set by a scenario's physical envelope (the 6-DOF vehicle reached the ground)
STATUS_CRASHED = "crashed"


@dataclass(frozen=True)
class SimResult:
    """Output of :func:`adaptflight.sim.simulate`.

    Attributes
    ----------
    t : ndarray, shape (n_log,)
        Logged times, s (controller ticks, decimated by ``log_every``).
    signals : dict of str to ndarray
        Each of shape ``(n_runs, n_log, n_channels)`` (batch, time, channel).
    status : ndarray of str, shape (n_runs,)
        ``ok``, ``diverged`` or ``nonfinite``; a failed run is frozen at its last good state.
    failed_at : ndarray of float, shape (n_runs,)
        Time of failure, s (``nan`` for runs that stayed ``ok``).
    metrics : dict of str to ndarray
        Online metrics, each of shape ``(n_runs, ...)``.
    metadata : dict
        Configuration, seed, versions.
    """

    t: np.ndarray
    signals: dict
    status: np.ndarray
    failed_at: np.ndarray
    metrics: dict = field(default_factory=dict)
    metadata: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def n_runs(self) -> int:
        return self.status.shape[0]

    @property
    def ok(self) -> np.ndarray:
        """Boolean mask of the runs that stayed ``ok``."""
        return self.status == STATUS_OK

    def plot(self, signals: tuple[str, ...] = ("y", "u"), runs=None, ax=None):
        """Plot logged signals against time (see :func:`adaptflight.sim.plotting.plot_result`)."""
        from adaptflight.sim.plotting import plot_result

        return plot_result(self, signals=signals, runs=runs, ax=ax)
