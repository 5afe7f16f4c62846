"""Time-delay margin of a sampled-data loop by simulation (thesis Sec. 13.2.6, 13.7.1).

All candidate delays run as one batch: run ``i`` gets ``i`` extra samples in the command path
(``CommandPath.extra_delay_samples``); nothing inside the controller changes. A run is stable if it
stays ``ok`` and its output is within ``band`` of the target over the last ``window`` seconds.
The margin is the largest extra delay such that it and every smaller candidate are stable, so it
is a multiple of the controller period, like every value the thesis reports.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.sim import HeldController, Loop, SimConfig, simulate
from adaptflight.sim.metrics import OnlinePeak

__all__ = ["DelayMarginResult", "simulated_delay_margin", "simulated_delay_margins"]


@dataclass(frozen=True)
class DelayMarginResult:
    """Outcome of :func:`simulated_delay_margin`.

    Attributes
    ----------
    margin : float
        Largest stable extra delay, s (0 if even the nominal loop fails the test).
    delays : ndarray, shape (n,)
        Candidate extra delays, s.
    stable : ndarray of bool, shape (n,)
    tail_error : ndarray, shape (n,)
        Max ``|y - target|`` over the last window (``inf`` for diverged runs).
    """

    margin: float
    delays: np.ndarray
    stable: np.ndarray
    tail_error: np.ndarray

    @property
    def stable_without_delay(self) -> bool:
        """False when the loop fails the test with no added delay (the margin is then no
        margin: the loop is unstable, or not settled, as it is)."""
        return bool(self.stable[0])

    @property
    def at_search_limit(self) -> bool:
        """True when every candidate was stable: the margin is at least the largest candidate,
        not equal to it."""
        return bool(self.stable.all())

    def describe(self) -> str:
        """The margin in words, honest at both ends of the search."""
        if not self.stable_without_delay:
            return "unstable with no added delay (no margin)"
        if self.at_search_limit:
            return f"> {self.delays[-1]:.3f} s (stable at the search limit; raise max_delay)"
        return f"{self.margin:.3f} s"


def simulated_delay_margin(
    loop: Loop,
    config: SimConfig,
    *,
    max_extra_samples: int = 30,
    channel: int = 0,
    band: float = 0.05,
    window: float = 5.0,
    target: float | None = None,
    subdivide: int = 1,
    tolerance: float | None = None,
) -> DelayMarginResult:
    """Find the time-delay margin of ``loop`` by simulating every candidate delay in one batch.

    Parameters
    ----------
    loop : Loop
        The loop; its plant parameters must be common to all runs (the batch axis is the delay).
    config : SimConfig
        Horizon (the thesis used long runs; 40 s is the default of the scenarios).
    max_extra_samples : int
        Candidates are ``0, 1, ..., max_extra_samples`` extra controller periods.
    channel : int
        Plant output judged (0: the angle).
    band : float
        Relative band around ``target`` (5 %).
    window : float
        Final window judged, s.
    target : float, optional
        Final value; default the reference at the last tick.
    subdivide : int
        Candidate spacing ``ts / subdivide``: the loop is simulated ``subdivide`` times faster
        with the controller held over its own period (:class:`~adaptflight.sim.HeldController`,
        the same sampled-data loop) and the command and measurement delays scaled, so the extra
        delay can be a fraction of the controller period (``subdivide=2``: 5 ms at 100 Hz).
        Candidates are ``0 .. max_extra_samples`` fine ticks.
    tolerance : float, optional
        Absolute band around ``target`` (units of the output), in place of ``band |target|``
        (needed when the target is 0, e.g. an attitude held level).
    """
    margin, delays, stable, err = simulated_delay_margins(
        loop,
        config,
        1,
        max_extra_samples=max_extra_samples,
        channel=channel,
        band=band,
        window=window,
        target=target,
        subdivide=subdivide,
        tolerance=tolerance,
    )
    return DelayMarginResult(
        margin=float(margin[0]), delays=delays, stable=stable[0], tail_error=err[0]
    )


def simulated_delay_margins(
    loop: Loop,
    config: SimConfig,
    n_groups: int,
    *,
    max_extra_samples: int = 30,
    channel: int = 0,
    band: float = 0.05,
    window: float = 5.0,
    target: float | None = None,
    subdivide: int = 1,
    tolerance: float | None = None,
):
    """The margins of ``n_groups`` loops at once (e.g. the points of a gain grid).

    ``loop`` holds ``n_groups * (max_extra_samples + 1)`` runs, group-major: run ``g * m + j``
    is group ``g`` with ``j`` extra delay samples (its per-run parameters repeated accordingly).
    Same test and arguments as :func:`simulated_delay_margin`; the final error is an online
    peak, so memory stays bounded for large grids.

    Returns
    -------
    margin : ndarray (n_groups,)
        s.
    delays : ndarray (m,)
        Candidate extra delays, s.
    stable : ndarray of bool (n_groups, m)
    tail_error : ndarray (n_groups, m)
        Max ``|y - target|`` over the final window (``inf`` for failed runs).
    """
    if not (isinstance(max_extra_samples, int) and max_extra_samples >= 1):
        raise ParameterError(describe("max_extra_samples", "an integer >= 1", max_extra_samples))
    if not 0 < window < config.t_end:
        raise ParameterError(describe("window", f"in (0, t_end = {config.t_end})", window))
    if not (isinstance(subdivide, int) and subdivide >= 1):
        raise ParameterError(describe("subdivide", "an integer >= 1", subdivide))
    if not (isinstance(n_groups, int) and n_groups >= 1):
        raise ParameterError(describe("n_groups", "an integer >= 1", n_groups))
    extra = np.arange(max_extra_samples + 1)
    cmd = replace(
        loop.command,
        delay_samples=loop.command.delay_samples * subdivide,
        extra_delay_samples=np.tile(extra, n_groups),
    )
    batch = replace(loop, command=cmd)
    cfg = replace(config, log=(), log_every=1)
    if subdivide > 1:
        batch = replace(
            batch,
            controller=HeldController(loop.controller, subdivide),
            measurement=replace(
                loop.measurement, delay_samples=loop.measurement.delay_samples * subdivide
            ),
        )
        cfg = replace(cfg, controller_rate=config.controller_rate * subdivide)
    if target is None:
        target = float(np.ravel(loop.reference(np.array([config.t_end - config.ts])))[0])
    peak = OnlinePeak("tail", "y", channel=channel, t_from=config.t_end - window, offset=target)
    res = simulate(batch, cfg, n_runs=n_groups * extra.size, metrics=[peak])
    err = np.where(res.ok, res.metrics["tail"][:, 0], np.inf).reshape(n_groups, extra.size)
    if tolerance is not None and not (isinstance(tolerance, int | float) and tolerance > 0):
        raise ParameterError(describe("tolerance", "None or > 0", tolerance))
    stable = err <= (band * max(abs(target), 1e-12) if tolerance is None else tolerance)
    first_bad = np.where(stable.all(axis=1), extra.size, np.argmin(stable, axis=1))
    margin = np.maximum(first_bad - 1, 0) * cfg.ts
    return margin, extra * cfg.ts, stable, err
