"""Discrete PID with derivative filter and back-calculation anti-windup (Eq. (12.55)-(12.57)).

Discretisation (forward Euler at the controller period ``t_s``, the thesis's 100 Hz)::

    D_k   = k_d (e_k - f_k) / t_f,          f_{k+1} = f_k + (t_s/t_f)(e_k - f_k)
    v_k   = k_p e_k + I_k + D_k,            u_k = sat(v_k)
    I_{k+1} = I_k + t_s (k_i e_k + k_aw (u_k - v_k))

With ``t_f = t_s`` the derivative is the backward difference ``k_d (e_k - e_{k-1}) / t_s`` (the
derivative "kick" of Sec. 12.4 on a step). The thesis's back-calculation gain equals ``T_f``
(Eq. (12.56)), i.e. ``k_aw = 0.01`` 1/s, which is weak; it is configurable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.baseline.gains import PIDGains
from adaptflight.errors import ParameterError, describe

__all__ = ["DiscretePID"]


@dataclass(frozen=True, kw_only=True)
class DiscretePID:
    """Batched discrete PID (a PD when ``gains.k_i == 0``).

    Parameters
    ----------
    gains : PIDGains or tuple of PIDGains
        One set for every channel, or one per channel (e.g. the three attitude axes).
    ts : float
        Controller period, s.
    u_sat : float, optional
        Output saturation (``None``: none), units of the output.
    k_aw : float
        Back-calculation anti-windup gain, 1/s (thesis: ``T_f`` = 0.01).
    """

    gains: PIDGains | tuple[PIDGains, ...]
    ts: float = 0.01
    u_sat: float | None = None
    k_aw: float = 0.01

    def __post_init__(self):
        if not (isinstance(self.ts, int | float) and math.isfinite(self.ts) and self.ts > 0):
            raise ParameterError(describe("ts", "a finite number > 0 (s)", self.ts))
        if self.u_sat is not None and not (math.isfinite(self.u_sat) and self.u_sat > 0):
            raise ParameterError(describe("u_sat", "None or a finite number > 0", self.u_sat))
        if not (math.isfinite(self.k_aw) and self.k_aw >= 0):
            raise ParameterError(describe("k_aw", "a finite number >= 0 (1/s)", self.k_aw))
        gs = self.gains if isinstance(self.gains, tuple) else (self.gains,)
        if not all(isinstance(g, PIDGains) for g in gs):
            raise ParameterError(describe("gains", "PIDGains or a tuple of PIDGains", self.gains))
        k = {f: np.array([getattr(g, f) for g in gs]) for f in ("k_p", "k_i", "k_d", "t_f")}
        if np.any(k["t_f"] < self.ts):
            raise ParameterError(
                describe("gains.t_f", f">= ts = {self.ts} (forward Euler)", k["t_f"].tolist())
            )
        if len(gs) == 1:  # plain floats: cheaper than broadcasting 1-element arrays
            k = {f: float(v[0]) for f, v in k.items()}
        object.__setattr__(self, "_k", k)

    @property
    def width(self) -> int:
        """Number of channels with their own gains (1 if shared)."""
        return int(np.size(self._k["k_p"]))

    def kernel_rows(self, width: int | None = None) -> np.ndarray:
        """The compiled loops' row per channel, ``(width, 7)``: ``[k_p, k_i, k_d, t_f, u_sat
        (-1: none), k_aw, ts]`` (``ts`` its own period, which the step integrates with, not the
        engine's tick); ``width`` defaults to :attr:`width`."""
        w = self.width if width is None else int(width)
        k = {f: np.broadcast_to(np.asarray(v, float), (w,)) for f, v in self._k.items()}
        sat = -1.0 if self.u_sat is None else float(self.u_sat)
        return np.array([[k["k_p"][i], k["k_i"][i], k["k_d"][i], k["t_f"][i], sat,
                          float(self.k_aw), float(self.ts)] for i in range(w)])  # fmt: skip

    def init(self, n_runs: int, width: int | None = None) -> dict:
        z = np.zeros((n_runs, self.width if width is None else width))
        return {"i": z, "f": z.copy()}

    def step(
        self, state: dict, e: np.ndarray, deficiency: np.ndarray | None = None
    ) -> tuple[dict, np.ndarray, np.ndarray]:
        """Returns the new state, the saturated output ``u`` and the unsaturated ``v``.

        ``deficiency``: the part of the output the actuators did not deliver, when the loop
        measures it (e.g. the allocator's report); the back-calculation then acts on the
        delivered output, ``I += t_s k_aw (u - deficiency - v)``, so saturation downstream
        reaches the integrator."""
        g = self._k
        f = state["f"]
        diff = e - f
        v = g["k_p"] * e + state["i"] + (g["k_d"] / g["t_f"]) * diff
        u = v if self.u_sat is None else np.clip(v, -self.u_sat, self.u_sat)
        new = {
            "i": state["i"]
            + self.ts
            * (g["k_i"] * e + self.k_aw * ((u if deficiency is None else u - deficiency) - v)),
            "f": f + (self.ts / g["t_f"]) * diff,
        }
        return new, u, v
