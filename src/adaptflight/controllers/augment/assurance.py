"""Runtime assurance of an augmentation (simplex): monitors that decide when ``u_a`` must go, and
a policy that takes it out and brings it back without a step in the command.

The case for augmenting a baseline (thesis Part III) is that the baseline stays: ``u = u_b +
g u_a`` with the gain ``g`` in [0, 1]. Per run and per tick the monitors compare

* the predictor / observer error ``|e_i|`` (the adaptive part's ``e``) with ``error_max[i]``,
* ``|u_a[j]|`` with the authority ``ua_max[j]``,
* the rate of change of the estimates (``omega``, ``theta``, ``sigma``, ``lambda``, ``zeta``
  where the scheme has them) with ``estimate_rate_max``,
* the share of recent ticks with a command at the actuators' limit (an exponential average
  over ``saturation_window``) with ``saturation_max``,
* the input guard's verdict (:mod:`~adaptflight.controllers.augment.input_guard`): any fault,
* a stale measurement: a component of the state the adaptive part sees repeats its value
  exactly for ``stale_time`` while the baseline's command keeps changing (a gyro that stopped
  updating; a real sensor's noise never repeats, and a quiet simulation holds the command too),

and the policy acts on them:

1. a condition that holds for ``trip_time`` trips (a stale measurement or a guard fault at
   once): ``g`` ramps from its value to 0 over
   ``ramp_time`` (``EVENT_TRIP``; never a step in ``u``), then the run is disengaged
   (``EVENT_OFF``) and, with ``while_off = "reset"``, its adaptive state restarts from the
   design's initial estimates; with ``"freeze"`` it is held; with ``"run"`` it keeps adapting;
2. once every monitored quantity stays below ``clear_ratio`` times its threshold (hysteresis)
   for ``reengage_time`` (dwell), ``g`` ramps back to 1 (``EVENT_REENGAGE``, ``EVENT_ON``); a
   trip during the ramp-in ramps out again from where ``g`` is;
3. the ``max_trips``-th trip latches the run disengaged for the rest of the flight
   (``EVENT_LATCH``): an augmentation that keeps failing is not re-engaged, so it never chatters.

Every transition is reported with the reason bits of the conditions that tripped it. The times
are counted in ticks (:attr:`Assurance.ticks`: a time of ``T`` s takes ``ceil(T / ts)`` ticks, a
ramp ``round(ramp_time / ts)`` levels of ``g``), so the exported C module, in float as in double,
makes every transition on the same tick as this step. With
``while_off = "freeze"`` the error and estimate monitors are not evaluated while disengaged (the
predictor is held); re-engagement then rests on the guard, the authority and the dwell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.augment.input_guard import positive_bounds
from adaptflight.errors import ParameterError, describe
from adaptflight.validate import integer, number

__all__ = [
    "ESTIMATE_KEYS",
    "EVENT_LATCH",
    "EVENT_OFF",
    "EVENT_ON",
    "EVENT_REENGAGE",
    "EVENT_TRIP",
    "MODE_DISENGAGED",
    "MODE_ENGAGED",
    "MODE_LATCHED",
    "MODE_RAMP_IN",
    "MODE_RAMP_OUT",
    "REASON_AUTHORITY",
    "REASON_ERROR",
    "REASON_ESTIMATE_RATE",
    "REASON_GUARD",
    "REASON_SATURATION",
    "REASON_STALE",
    "Assurance",
    "reason_names",
]

#: Modes (the C module's ``<NAME>_MODE_*``).
MODE_ENGAGED, MODE_RAMP_OUT, MODE_DISENGAGED, MODE_RAMP_IN, MODE_LATCHED = 0, 1, 2, 3, 4
#: Reasons (bits).
REASON_ERROR, REASON_AUTHORITY, REASON_ESTIMATE_RATE, REASON_GUARD, REASON_SATURATION = (
    1, 2, 4, 8, 16,
)  # fmt: skip
REASON_STALE = 32
#: Transitions, one per tick at most (0: none).
EVENT_TRIP, EVENT_OFF, EVENT_REENGAGE, EVENT_ON, EVENT_LATCH = 1, 2, 3, 4, 5
#: The adaptive parts' estimate extras whose rate of change is monitored.
ESTIMATE_KEYS = ("omega", "theta", "sigma", "lambda", "zeta")
_REASONS = {
    REASON_ERROR: "prediction error",
    REASON_AUTHORITY: "u_a beyond authority",
    REASON_ESTIMATE_RATE: "estimate rate",
    REASON_GUARD: "input guard",
    REASON_SATURATION: "saturation",
    REASON_STALE: "stale measurement",
}
_WHILE_OFF = ("run", "freeze", "reset")


def reason_names(bits: int) -> str:
    """``"prediction error + saturation"`` for the reason bits (``"none"`` for 0)."""
    names = [v for k, v in _REASONS.items() if int(bits) & k]
    return " + ".join(names) if names else "none"


@dataclass(frozen=True, kw_only=True)
class Assurance:
    """Monitors and fallback policy of an augmentation (validated configuration); the state is
    per run: ``mode``, the ramp ``level`` (``g = level / ticks["ramp"]``), the trip, clear and
    stale tick counters, the trip count, the last estimates and the saturation average.

    Parameters
    ----------
    ts : float
        The controller period, s.
    error_max : float or array (n_e,)
        Bound of ``|e|`` per predictor-error component (the adaptive part's ``e`` extra, x's
        units); ``inf``: not monitored.
    ua_max : float or array (n_ch,)
        Authority: bound of ``|u_a|`` per augmented channel (u's units).
    estimate_rate_max : float
        Bound of the fastest estimate's ``|d/dt|`` (1/s in the estimates' units); inf: off.
    saturation_level : float or array (n_ch,)
        ``|u|`` per augmented channel at which the actuators are at their limit; inf: off.
    saturation_max : float
        Largest share of saturated ticks (exponential average over ``saturation_window``).
    saturation_window : float
        s.
    stale_time : float
        s a measured state may repeat exactly while the baseline's command changes (inf: off).
    trip_time, reengage_time, ramp_time : float
        Persistence before a trip, dwell before re-engaging, length of either ramp, s.
    clear_ratio : float
        In (0, 1]: a quantity is clear below ``clear_ratio`` times its threshold.
    while_off : str
        ``"run"``, ``"freeze"`` or ``"reset"``: the adaptive state while disengaged.
    max_trips : int
        The trip that latches the run disengaged (>= 1).
    origin : str
        Where the thresholds come from (a bound of the design, a calibration), for the reports
        and the export's README.
    """

    ts: float
    error_max: object = np.inf
    ua_max: object = np.inf
    estimate_rate_max: float = math.inf
    saturation_level: object = np.inf
    saturation_max: float = 1.0
    saturation_window: float = 0.5
    stale_time: float = math.inf
    trip_time: float = 0.02
    clear_ratio: float = 0.5
    reengage_time: float = 2.0
    ramp_time: float = 0.2
    while_off: str = "reset"
    max_trips: int = 3
    origin: str = "set by the user"

    def __post_init__(self):
        number("ts", self.ts, lo=0.0, lo_open=True, unit="s")
        for name in ("error_max", "ua_max", "saturation_level"):
            object.__setattr__(self, name, positive_bounds(name, getattr(self, name), "off"))
        if not (isinstance(self.estimate_rate_max, int | float) and self.estimate_rate_max > 0):
            raise ParameterError(
                describe("estimate_rate_max", "> 0 (inf: off)", self.estimate_rate_max)
            )
        number("saturation_max", self.saturation_max, lo=0.0, lo_open=True, hi=1.0)
        number("saturation_window", self.saturation_window, lo=self.ts, unit="s")
        if not (isinstance(self.stale_time, int | float) and self.stale_time > 0):
            raise ParameterError(describe("stale_time", "> 0 s (inf: off)", self.stale_time))
        number("trip_time", self.trip_time, lo=0.0, hi=60.0, unit="s")
        number("reengage_time", self.reengage_time, lo=0.0, hi=3600.0, unit="s")
        number("ramp_time", self.ramp_time, lo=self.ts, hi=60.0, unit="s")
        number("clear_ratio", self.clear_ratio, lo=0.0, lo_open=True, hi=1.0)
        if self.while_off not in _WHILE_OFF:
            raise ParameterError(describe("while_off", f"one of {_WHILE_OFF}", self.while_off))
        integer("max_trips", self.max_trips, lo=1, hi=10**6)
        if not isinstance(self.origin, str):
            raise ParameterError(describe("origin", "a string", self.origin))

    @classmethod
    def calibrated(cls, ts: float, peaks: dict, *, margin: float = 2.0, authority=np.inf,
                   origin: str = "", **policy) -> Assurance:  # fmt: skip
        """The monitors at ``margin`` times the ``peaks`` of calibration flights the design
        must fly (``{"e": (n_e,), "u_a": (n_ch,), "estimate_rate": float}``: the largest
        ``|e|``, ``|u_a|`` and estimate rate seen), ``u_a`` also within ``authority``; the
        policy's settings in ``policy``. ``origin`` says which flights."""
        number("margin", margin, lo=1.0)
        floor = 1e-9  # a quantity the calibration never moved still gets a positive bound
        e = np.maximum(margin * np.asarray(peaks["e"], float), floor)
        ua = np.minimum(np.maximum(margin * np.asarray(peaks["u_a"], float), floor),
                        np.asarray(authority, float))  # fmt: skip
        rate = max(margin * float(peaks.get("estimate_rate", np.inf)), floor)
        text = (
            f"{margin:g} x the peaks of {origin}" if origin else f"{margin:g} x calibration peaks"
        )
        return cls(ts=ts, error_max=e, ua_max=ua, estimate_rate_max=rate, origin=text, **policy)

    @staticmethod
    def _ticks(seconds: float, ts: float) -> int:
        """Ticks a time takes: the first whole tick count at or past ``seconds`` (a relative
        1e-9 of a tick absorbs the round-off of ``seconds / ts``)."""
        return max(0, math.ceil(seconds / ts - 1e-9))

    @property
    def ticks(self) -> dict:
        """The policy's times in ticks (what the step and the exported C count): ``trip``,
        ``reengage``, ``stale`` (None: off) and ``ramp`` (``round(ramp_time / ts)`` >= 1)."""
        return {
            "trip": self._ticks(self.trip_time, self.ts),
            "reengage": self._ticks(self.reengage_time, self.ts),
            "stale": (self._ticks(self.stale_time, self.ts) if math.isfinite(self.stale_time)
                      else None),
            "ramp": max(1, round(self.ramp_time / self.ts)),
        }  # fmt: skip

    def init(self, n_runs: int) -> dict:
        z = np.zeros(n_runs, np.int64)
        return {
            "mode": z.copy(), "level": np.full(n_runs, self.ticks["ramp"], np.int64),
            "n_trip": z.copy(), "n_clear": z.copy(), "trips": z.copy(),
            "sat": np.zeros(n_runs), "est": None, "reason": z.copy(),
            "fresh": np.zeros(n_runs, bool),  # restarted estimates: no rate on the next tick
            "x": None, "u_b": None, "n_stale": z.copy(), "live": np.zeros(n_runs, bool),
        }  # fmt: skip

    def gain_of(self, state: dict) -> np.ndarray:
        """The gain on ``u_a`` (n_runs,): the ramp level over its length."""
        return state["level"] / self.ticks["ramp"]

    def _estimates(self, extras: dict, n: int) -> np.ndarray | None:
        parts = [np.reshape(extras[k], (n, -1)) for k in ESTIMATE_KEYS
                 if isinstance(extras.get(k), np.ndarray)]  # fmt: skip
        return np.concatenate(parts, axis=1) if parts else None

    @staticmethod
    def _over(v: np.ndarray, bound: np.ndarray, scales: tuple, name: str) -> list:
        """Per scale, per run: some ``|v[j]|`` above ``scale * bound[j]`` (NaN is above)."""
        a = np.abs(np.reshape(v, (v.shape[0], -1)))
        if bound.size not in (1, a.shape[1]):
            raise ParameterError(
                describe(name, f"one bound or {a.shape[1]} (one per component)", bound)
            )
        return [np.any(~(a <= k * bound), axis=1) for k in scales]

    def conditions(self, state: dict, u_a, extras: dict, guard_code, u, x=None, u_b=None):
        """``(trip bits, clear bits, estimates, saturation average, (stale ticks, live))``: the
        reason bits whose condition holds at the threshold and at ``clear_ratio`` of it, this
        tick; ``live``: the measurement has been seen changing in every component."""
        n = u_a.shape[0]
        trip = np.zeros(n, np.int64)
        clear = np.zeros(n, np.int64)
        # a row the input guard refused carries no measurement: its estimates, state and
        # command are not compared with the last good ones (they are kept for the next tick)
        refused = np.zeros(n, bool) if guard_code is None else np.asarray(guard_code) != 0
        n_stale, live = state["n_stale"], state["live"]
        limit = self.ticks["stale"]
        if limit is not None and x is not None and state["x"] is not None:
            xr, xp = np.reshape(x, (n, -1)), np.reshape(state["x"], (n, -1))
            same = np.any(xr == xp, axis=1) & ~refused
            live = state["live"] | np.all(xr != xp, axis=1)  # the sensor has been seen moving
            moving = np.any(np.reshape(u_b, (n, -1)) != np.reshape(state["u_b"], (n, -1)), axis=1)
            n_stale = np.where(same & moving & live, n_stale + 1, np.where(same, n_stale, 0))
            stale = np.where(n_stale >= limit, REASON_STALE, 0)
            trip |= stale
            clear |= stale
        e = extras.get("e")
        if isinstance(e, np.ndarray) and np.isfinite(self.error_max).any():
            e = np.where(refused.reshape((-1,) + (1,) * (e.ndim - 1)), 0.0, e)
            at, near = self._over(e, self.error_max, (1.0, self.clear_ratio), "error_max")
            trip |= np.where(at, REASON_ERROR, 0)
            clear |= np.where(near, REASON_ERROR, 0)
        at, near = self._over(u_a, self.ua_max, (1.0, self.clear_ratio), "ua_max")
        trip |= np.where(at, REASON_AUTHORITY, 0)
        clear |= np.where(near, REASON_AUTHORITY, 0)
        est = self._estimates(extras, n)
        if est is not None and math.isfinite(self.estimate_rate_max):
            prev = est if state["est"] is None else np.where(state["fresh"][:, None], est,
                                                             state["est"])  # fmt: skip
            rate = np.max(np.abs(est - prev), axis=1) / self.ts
            rate = np.where(refused, 0.0, np.where(np.isfinite(rate), rate, np.inf))
            est = np.where(refused[:, None], prev, est)
            trip |= np.where(rate > self.estimate_rate_max, REASON_ESTIMATE_RATE, 0)
            clear |= np.where(rate > self.clear_ratio * self.estimate_rate_max,
                              REASON_ESTIMATE_RATE, 0)  # fmt: skip
        sat = state["sat"]
        if np.isfinite(self.saturation_level).any():
            (hit,) = self._over(u, self.saturation_level, (1.0 - 1e-9,), "saturation_level")
            sat = sat + (self.ts / self.saturation_window) * (hit - sat)
            trip |= np.where(sat > self.saturation_max, REASON_SATURATION, 0)
            clear |= np.where(sat > self.clear_ratio * self.saturation_max, REASON_SATURATION, 0)
        if guard_code is not None:
            g = np.where(np.asarray(guard_code) != 0, REASON_GUARD, 0)
            trip |= g
            clear |= g
        return trip, clear, est, sat, (n_stale, live)

    @staticmethod
    def _kept(now, last, guard_code):
        """``now`` for the stale monitor's memory, ``last`` on the rows the guard refused."""
        if now is None:
            return None
        now = np.array(now, float, copy=True)
        if guard_code is None or last is None:
            return now
        bad = (np.asarray(guard_code) != 0).reshape((-1,) + (1,) * (now.ndim - 1))
        return np.where(bad, last, now)

    def step(self, state: dict, u_a, extras: dict, guard_code=None, u=None, x=None, u_b=None):
        """One tick. ``u_a`` (n_runs, n_ch) the augmentation's command, ``extras`` the adaptive
        part's (``e`` and the estimates), ``guard_code`` (n_runs,) the input guard's fault code
        or None, ``u`` (n_runs, n_ch) the augmented channels' total command (for the saturation
        monitor; default ``u_a``), ``x`` and ``u_b`` the state and baseline command the
        adaptive part saw (for the stale monitor). Returns ``(state, gain (n_runs,), info)``:
        the gain applied to ``u_a`` this tick and, per run, ``mode``, ``event``, ``reason``
        (the bits of the trip or of the conditions now), ``reset``/``freeze`` (what to do with
        the adaptive state)."""
        n = u_a.shape[0]
        trip_bits, clear_bits, est, sat, (n_stale, live) = self.conditions(
            state, u_a, extras, guard_code, u_a if u is None else u, x, u_b
        )
        tk = self.ticks
        mode, level, trips = state["mode"], state["level"], state["trips"]
        n_trip, n_clear, reason = state["n_trip"], state["n_clear"], state["reason"]
        event = np.zeros(n, np.int64)
        if self.while_off == "freeze":  # the held predictor says nothing while off
            idle = (mode == MODE_DISENGAGED) | (mode == MODE_LATCHED)
            keep = ~(REASON_ERROR | REASON_ESTIMATE_RATE)
            clear_bits = np.where(idle, clear_bits & keep, clear_bits)
        watching = (mode == MODE_ENGAGED) | (mode == MODE_RAMP_IN)
        n_trip = np.where(watching & (trip_bits != 0), n_trip + 1, 0)
        # a stale measurement and a guard fault carry their own evidence: no extra persistence
        at_once = (trip_bits & (REASON_STALE | REASON_GUARD)) != 0
        tripped = watching & (trip_bits != 0) & ((n_trip >= tk["trip"]) | at_once)
        trips = np.where(tripped, trips + 1, trips)
        reason = np.where(tripped, trip_bits, reason)
        event = np.where(tripped, EVENT_TRIP, event)
        mode = np.where(tripped, MODE_RAMP_OUT, mode)
        # the ramps: one level per tick, from wherever the gain is
        out = mode == MODE_RAMP_OUT
        level = np.where(out, np.maximum(level - 1, 0), level)
        done_out = out & (level == 0) & ~tripped
        latch = done_out & (trips >= self.max_trips)
        mode = np.where(done_out, np.where(latch, MODE_LATCHED, MODE_DISENGAGED), mode)
        event = np.where(done_out, np.where(latch, EVENT_LATCH, EVENT_OFF), event)
        ramp_in = (mode == MODE_RAMP_IN) & ~tripped
        level = np.where(ramp_in, np.minimum(level + 1, tk["ramp"]), level)
        done_in = ramp_in & (level == tk["ramp"])
        mode = np.where(done_in, MODE_ENGAGED, mode)
        event = np.where(done_in, EVENT_ON, event)
        # the dwell before re-engaging
        off = (mode == MODE_DISENGAGED) & ~done_out
        n_clear = np.where(off & (clear_bits == 0), n_clear + 1, 0)
        back = off & (n_clear >= tk["reengage"])
        mode = np.where(back, MODE_RAMP_IN, mode)
        event = np.where(back, EVENT_REENGAGE, event)
        n_clear = np.where(back, 0, n_clear)
        reason = np.where((event == 0) & (mode == MODE_ENGAGED), trip_bits, reason)
        new = {"mode": mode, "level": level, "n_trip": n_trip, "n_clear": n_clear,
               "trips": trips, "sat": sat, "est": est, "reason": reason,
               "fresh": np.zeros(n, bool), "n_stale": n_stale, "live": live,
               "x": self._kept(x, state["x"], guard_code),
               "u_b": self._kept(u_b, state["u_b"], guard_code)}  # fmt: skip
        gain = self.gain_of(new)
        idle = (mode == MODE_DISENGAGED) | (mode == MODE_LATCHED)
        info = {
            "mode": mode, "event": event, "reason": reason,
            "reset": done_out & (self.while_off == "reset"),
            "freeze": idle & ~done_out & (self.while_off == "freeze"),
        }  # fmt: skip
        return new, gain, info
