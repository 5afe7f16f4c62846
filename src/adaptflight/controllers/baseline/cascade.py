"""Cascaded attitude controller of one axis (thesis Sec. 12.2, Fig. 12.1): angle PD -> rate PID.

Inputs at each tick: the angle reference ``r`` (rad) and the measurement ``y = [angle, rate]``.
Optionally the reference passes through the prefilter ``G(s) = w/(s + w)`` (Eq. (12.65)),
discretised exactly at the controller period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.baseline.gains import THESIS_INNER_GAINS, THESIS_OUTER_GAINS, PIDGains
from adaptflight.controllers.baseline.pid import DiscretePID
from adaptflight.lti.discrete import DiscreteLTI
from adaptflight.signals.references import prefilter_ss

__all__ = ["CascadeAxisController"]


@dataclass(frozen=True, kw_only=True)
class CascadeAxisController:
    """Angle PD (Table 12.3) feeding a rate PID with anti-windup (Table 12.2).

    Parameters
    ----------
    outer, inner : PIDGains
        Default: the thesis's pitch-axis gains.
    ts : float
        Controller period, s (0.01).
    u_sat : float
        Moment saturation of the inner PID, N m ([A] 1.0, spec part 4 Sec. 2.2).
    k_aw : float
        Anti-windup gain, 1/s.
    prefilter_bandwidth : float, optional
        ``w`` of the reference prefilter, rad/s; ``None`` for an unfiltered reference.
    """

    outer: PIDGains = THESIS_OUTER_GAINS["y"]
    inner: PIDGains = THESIS_INNER_GAINS["y"]
    ts: float = 0.01
    u_sat: float | None = 1.0
    k_aw: float = 0.01
    prefilter_bandwidth: float | None = None

    n_outputs = 1

    @property
    def _outer_pid(self) -> DiscretePID:
        return DiscretePID(gains=self.outer, ts=self.ts)

    @property
    def _inner_pid(self) -> DiscretePID:
        return DiscretePID(gains=self.inner, ts=self.ts, u_sat=self.u_sat, k_aw=self.k_aw)

    @property
    def _prefilter(self) -> DiscreteLTI | None:
        if self.prefilter_bandwidth is None:
            return None
        return DiscreteLTI(prefilter_ss(self.prefilter_bandwidth), self.ts)

    def __post_init__(self):
        # build once so invalid settings fail at construction
        object.__setattr__(self, "_blocks", (self._outer_pid, self._inner_pid, self._prefilter))

    @property
    def blocks(self) -> tuple:
        """``(outer PID, inner PID, prefilter DiscreteLTI or None)``, as the step runs them."""
        return self._blocks

    def init(self, n_runs: int) -> dict:
        outer, inner, pf = self._blocks
        st = {"outer": outer.init(n_runs), "inner": inner.init(n_runs)}
        if pf is not None:
            st["prefilter"] = pf.init(n_runs)
        return st

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        """One tick. Returns ``(state, u (n_runs, 1), extras)``; extras: ``r_f``, ``omega_ref``."""
        outer, inner, pf = self._blocks
        new = {}
        if pf is not None:
            new["prefilter"], r_f = pf.step(state["prefilter"], r)
        else:
            r_f = r
        new["outer"], w_ref, _ = outer.step(state["outer"], r_f - y[:, :1])
        new["inner"], u, v = inner.step(state["inner"], w_ref - y[:, 1:2])
        return new, u, {"r_f": r_f, "omega_ref": w_ref}
