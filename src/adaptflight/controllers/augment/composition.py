"""Composition of a black-box baseline and an adaptive augmentation: ``u = u_b + u_a``
(Ch. 8, Fig. 9.1), per axis (:class:`AxisWise`), with the software actuator model and a linear
baseline ``u_b = R(s) (r - C x)``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adaptflight.controllers.augment.assurance import EVENT_TRIP, MODE_RAMP_OUT, Assurance
from adaptflight.controllers.augment.input_guard import (
    FAULT_RESET,
    FAULT_STATE,
    InputGuard,
    all_finite_rows,
    select_rows,
)
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.features import identity
from adaptflight.laws.validation import positive
from adaptflight.lti.discrete import DelayLine, DiscreteLTI
from adaptflight.validate import number

__all__ = ["ActuatorModel", "Augmented", "AxisWise", "LinearBaseline", "engaged"]


def engaged(window: tuple[float, float] | None, t: float) -> float:
    """1.0 while ``t`` is in the engage window ``[t_on, t_off)`` (ticks snapped), else 0.0."""
    if window is None:
        return 1.0
    return float(window[0] - 1e-9 <= t < window[1] - 1e-9)


@dataclass(frozen=True, kw_only=True)
class ActuatorModel:
    """Software copy of the nominal actuator: ``g_b = e^{-n ts s}/(tau s + 1) u_b`` (Eq. (12.64),
    (13.6)), the signal the quadrotor observers and laws use in place of ``u_b``.

    Exact ZOH of the lag driven by ``u_b`` delayed ``n`` ticks, as the command path applies it.
    The output at tick ``k`` is the model's state at ``k``. Parameters: ``tau`` (s),
    ``delay_samples`` ``n`` (int >= 0), ``ts`` (s); ``width`` the number of channels.
    """

    tau: float
    delay_samples: int = 1
    ts: float = 0.01
    width: int = 1

    def __post_init__(self):
        positive("tau", self.tau)
        positive("ts", self.ts)
        object.__setattr__(self, "_line", DelayLine(self.delay_samples, self.width))
        object.__setattr__(self, "_a", float(np.exp(-self.ts / self.tau)))

    @property
    def lag_factor(self) -> float:
        """``exp(-ts / tau)``: the exact ZOH of the first-order lag over one period."""
        return self._a

    def init(self, n_runs: int) -> dict:
        return {"line": self._line.init(n_runs), "m": np.zeros((n_runs, self.width))}

    def step(self, state: dict, u: np.ndarray) -> tuple[dict, np.ndarray]:
        line, ud = self._line.step(state["line"], u)
        m = state["m"]
        return {"line": line, "m": self._a * m + (1.0 - self._a) * ud}, m


@dataclass(frozen=True, kw_only=True)
class LinearBaseline:
    """``u_b = R(s) (r - C x)`` with a proper SISO ``R(s)``, discretised exactly (ZOH of the error).

    ``y`` is the measured state; ``C`` selects the regulated output.
    """

    R: object
    C: object
    ts: float = 0.001

    def __post_init__(self):
        positive("ts", self.ts)
        object.__setattr__(self, "_f", DiscreteLTI(self.R, self.ts))
        object.__setattr__(self, "_C", np.atleast_2d(np.asarray(self.C, float)))

    n_outputs = 1

    @property
    def filter(self):
        """The baseline ``R(s)`` at ``ts`` (a :class:`~adaptflight.lti.discrete.DiscreteLTI`)."""
        return self._f

    @property
    def output_map(self) -> np.ndarray:
        """``C`` as a ``(1, n)`` matrix: the tracked output ``C y``."""
        return self._C

    def init(self, n_runs: int):
        return {"x": self._f.init(n_runs)}

    def step(self, state, t, r, y):
        err = r - y @ self._C.T
        x, u = self._f.step(state["x"], err)
        return {"x": x}, u, {}


@dataclass(frozen=True, kw_only=True)
class Augmented:
    """``u = u_b + enabled(t) u_a``: a baseline controller and an adaptive augmentation in parallel.

    Parameters
    ----------
    baseline : controller
        Any controller of the engine protocol (``step(state, t, r, y)``); treated as a black box.
    adaptive : AugmentedMRAC-like
        ``step(state, u_b, x) -> (state, u_a, extras)``.
    state_of : callable, optional
        Map from the measurement ``y`` to the state the adaptive part uses (default ``y``).
    engage : (float, float), optional
        Augmentation active on ``[t_on, t_off)`` (default always). The adaptive part keeps running
        while disengaged, so switching only adds or removes ``u_a``: bumpless in the baseline.
    input_model : block, optional
        ``init(n_runs)``/``step(state, u_b) -> (state, g_b)``, e.g. :class:`ActuatorModel`: the
        adaptive part then receives ``g_b`` in place of ``u_b`` (the quadrotor designs of Ch. 13
        use the nominal actuator's output, Eq. (13.6)).
    channels : tuple of int, optional
        Baseline outputs the adaptive part sees and augments (default all), e.g. ``(1, 2, 3)``:
        the three moments of ``[T, L, M, N]`` (the thrust is not adapted, Sec. 13.4).
    deficiency_of : callable, optional
        Map from ``y`` to the part of the augmented channels' command the actuators did not
        deliver (an allocator's report, e.g. :class:`~adaptflight.controllers.allocation.
        WrenchAllocator` through :class:`~adaptflight.controllers.Allocated`). The adaptive
        part then sees ``u_b - Delta``, the delivered baseline share: hedging with the measured
        deficiency (Sec. 6.4), so motor saturation is not learnt as uncertainty.
    guard : InputGuard, optional
        The flight code's input guard (:mod:`~adaptflight.controllers.augment.input_guard`): a run
        whose ``u_b`` or ``x`` is not finite or outside the envelope, or whose new adaptive state
        would not be finite, gets ``u = u_b`` and ``u_a = 0`` with its adaptive state untouched,
        and a ``fault`` code (extras); the state is re-initialised after ``reset_after``
        consecutive state faults. The exported C module does exactly the same. Default: none.
    assurance : Assurance, optional
        Runtime assurance (:mod:`~adaptflight.controllers.augment.assurance`): its monitors
        and fallback policy scale ``u_a`` by a gain in [0, 1] per run, ramping it out on a trip
        and back after a dwell, and reset or freeze the adaptive state while disengaged; the
        extras ``ra_gain``, ``ra_mode``, ``ra_event``, ``ra_reason`` log every transition and
        ``ra_u_a`` what was added (ramping out, the trip tick's ``u_a`` scaled down). Default:
        none.
    """

    baseline: object
    adaptive: object
    state_of: Callable = identity
    engage: tuple[float, float] | None = None
    input_model: object = None
    channels: tuple[int, ...] | None = None
    deficiency_of: Callable | None = None
    guard: InputGuard | None = None
    assurance: Assurance | None = None

    def __post_init__(self):
        if self.guard is not None and not isinstance(self.guard, InputGuard):
            raise ParameterError(describe("guard", "an InputGuard or None", self.guard))
        if self.assurance is not None and not isinstance(self.assurance, Assurance):
            raise ParameterError(describe("assurance", "an Assurance or None", self.assurance))
        for name in ("baseline", "adaptive"):
            part = getattr(self, name)
            if not (
                callable(getattr(part, "init", None)) and callable(getattr(part, "step", None))
            ):
                raise ParameterError(
                    describe(name, "a controller with init(n_runs) and step(...)", part)
                )
        if self.engage is not None:
            if not (isinstance(self.engage, tuple | list) and len(self.engage) == 2):
                raise ParameterError(describe("engage", "a pair (t_on, t_off) in s", self.engage))
            t_on = number("engage[0] (t_on)", self.engage[0], lo=0.0, unit="s")
            t_off = self.engage[1]
            if not (isinstance(t_off, int | float) and t_off > t_on and t_off == t_off):
                raise ParameterError(
                    describe(
                        "engage",
                        "(t_on, t_off) with 0 <= t_on < t_off (inf: never off)",
                        self.engage,
                    )  # fmt: skip
                )
        if self.channels is not None and not (
            isinstance(self.channels, tuple | list)
            and self.channels
            and all(
                isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in self.channels
            )  # fmt: skip
        ):
            raise ParameterError(
                describe("channels", "a non-empty tuple of input indices >= 0", self.channels)
            )

    @property
    def n_outputs(self) -> int:
        return getattr(self.baseline, "n_outputs", 1)

    def init(self, n_runs: int) -> dict:
        st = {"baseline": self.baseline.init(n_runs), "adaptive": self.adaptive.init(n_runs)}
        if self.input_model is not None:
            st["input"] = self.input_model.init(n_runs)
        if self.guard is not None:
            st["faults_in_a_row"] = np.zeros(n_runs, np.int64)
        if self.assurance is not None:
            st["assurance"] = self.assurance.init(n_runs)
            st["ua_hold"] = np.zeros((n_runs, len(self.channels or ()) or self.n_outputs))
        return st

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        sb, u_b, eb = self.baseline.step(state["baseline"], t, r, y)
        x = self.state_of(y)
        code, u_b_in = None, u_b
        if self.guard is not None:  # refused rows run on zeros, then keep their old state
            code = self.guard.input_fault(u_b, x)
            bad = code != 0
            if bad.any():
                u_b_in = np.where(bad[:, None], 0.0, u_b)
                x = np.where(bad.reshape((-1,) + (1,) * (x.ndim - 1)), 0.0, x)
        new = {"baseline": sb}
        ch = None if self.channels is None else list(self.channels)
        g_b = u_b_in if ch is None else u_b_in[:, ch]
        if self.deficiency_of is not None:
            g_b = g_b - self.deficiency_of(y)
        if self.input_model is not None:
            new["input"], g_b = self.input_model.step(state["input"], g_b)
        new["adaptive"], u_a, ea = self.adaptive.step(state["adaptive"], g_b, x)
        if code is not None:
            new, u_a, ea, code = self._guarded(state, new, u_a, ea, code)
        on = engaged(self.engage, t)
        ra, applied = None, u_a
        if self.assurance is not None:
            new, on, ra, applied = self._assured(state, new, u_a, ea, code, u_b, ch, on, x)
        if ch is None:
            u = u_b + on * applied
        else:
            u = u_b.copy()
            u[:, ch] += on * applied
        extras = {**eb, **ea, "u_b": u_b, "u_a": u_a}
        if ra is not None:
            extras.update(ra)
            extras["ra_u_a"] = on * applied  # what the augmentation added
        if code is not None:
            u = np.where(np.isfinite(u), u, 0.0)  # a non-finite u_b entry is passed on as 0
            extras["fault"] = code[:, None].astype(float)
        return new, u, extras

    def _assured(self, old: dict, new: dict, u_a, ea: dict, code, u_b, ch, on, x):
        """``(state, gain (n_runs, 1) times on, extras, the u_a to scale)`` of the assurance
        policy; the adaptive state of runs it disengages is re-initialised (``while_off =
        "reset"``) or held (``"freeze"``)."""
        asr = self.assurance
        sa = old["assurance"]
        ub_ch = u_b if ch is None else u_b[:, ch]
        u_ch = ub_ch + asr.gain_of(sa)[:, None] * u_a  # what is sent
        ra, gain, info = asr.step(sa, u_a, ea, code, u_ch, x=x, u_b=ub_ch)
        out = dict(new)
        out["assurance"] = ra
        n = u_a.shape[0]
        if info["freeze"].any():
            out["adaptive"] = select_rows(~info["freeze"], new["adaptive"], old["adaptive"])
        if info["reset"].any():
            out["adaptive"] = select_rows(info["reset"], self.adaptive.init(n), out["adaptive"])
            ra["fresh"] = info["reset"]
        extras = {f"ra_{k}": info[k][:, None].astype(float) for k in ("mode", "event", "reason")}
        extras["ra_gain"] = gain[:, None]
        # ramping out, the u_a of the trip tick is held and scaled down: the estimates that
        # tripped the monitors no longer steer the command on the way out
        hold = np.where((info["event"] == EVENT_TRIP)[:, None], u_a, old["ua_hold"])
        out["ua_hold"] = hold
        ramping = (info["mode"] == MODE_RAMP_OUT)[:, None]
        return out, on * gain[:, None], extras, np.where(ramping, hold, u_a)

    def _guarded(self, old: dict, new: dict, u_a, ea: dict, code):
        """The guard's decision per run (see :mod:`~adaptflight.controllers.augment.input_guard`):
        refused runs keep their adaptive state and get ``u_a = 0``; a state fault counts, and the
        ``reset_after``-th in a row re-initialises the adaptive state."""
        n = u_a.shape[0]
        parts = ("adaptive", "input") if self.input_model is not None else ("adaptive",)
        cand = {k: new[k] for k in parts}
        finite = all_finite_rows(cand, n) & np.isfinite(u_a).all(axis=1)
        code = np.where((code == 0) & ~finite, FAULT_STATE, code)
        count = np.where(code == FAULT_STATE, old["faults_in_a_row"] + 1, 0)
        count = np.where((code != 0) & (code != FAULT_STATE), old["faults_in_a_row"], count)
        reset = count >= self.guard.reset_after
        ok = code == 0
        out = dict(new)
        for k in parts:
            out[k] = select_rows(ok, new[k], old[k])
        if reset.any():
            fresh = {"adaptive": self.adaptive.init(n)}
            if self.input_model is not None:
                fresh["input"] = self.input_model.init(n)
            for k in parts:
                out[k] = select_rows(reset, fresh[k], out[k])
            code = np.where(reset, FAULT_STATE | FAULT_RESET, code)
            count = np.where(reset, 0, count)
        out["faults_in_a_row"] = count
        u_a = np.where(ok[:, None], u_a, 0.0)
        ea = {
            k: (np.where(ok.reshape((-1,) + (1,) * (v.ndim - 1)), v, 0.0)
                if isinstance(v, np.ndarray) and v.ndim >= 1 and v.shape[0] == n else v)
            for k, v in ea.items()
        }  # fmt: skip
        return out, u_a, ea, code


@dataclass(frozen=True)
class AxisWise:
    """Independent single-input adaptive parts, one per channel (Sec. 13.4: one decoupled L1 per
    axis). Part ``i`` gets column ``i`` of ``u_b`` and of the state; extras are stacked by
    column in axis order.
    """

    parts: tuple

    def __post_init__(self):
        if len(self.parts) == 0:
            raise ParameterError(describe("parts", "at least one adaptive part", self.parts))

    def init(self, n_runs: int) -> dict:
        return {str(i): p.init(n_runs) for i, p in enumerate(self.parts)}

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        k = len(self.parts)
        if u_b.shape[1] != k or x.shape[1] != k:
            raise DimensionError(
                describe("u_b, x", f"with {k} columns (one per part)", (u_b.shape, x.shape))
            )
        new, ua, extras = {}, [], {}
        for i, p in enumerate(self.parts):
            new[str(i)], u_i, ex = p.step(state[str(i)], u_b[:, i : i + 1], x[:, i : i + 1])
            ua.append(u_i)
            for name, v in ex.items():
                extras.setdefault(name, []).append(v)
        stacked = {name: np.concatenate(v, axis=1) for name, v in extras.items()}
        return new, np.concatenate(ua, axis=1), stacked
