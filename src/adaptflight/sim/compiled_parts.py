"""Compiled parts for the generic tick loop: the per-axis augmentation and the
autopilot stacks.

The 6-DOF loops the full-vehicle kernel does not cover (the PX4 and ArduPilot vehicles, wind
models, estimators) run on the engine's numpy tick loop, and their
:class:`~adaptflight.controllers.AxisWise` augmentation (three single-state blocks stepped with
some fifty numpy calls each) and autopilot stack (quaternions, filters, PIDs) were most of a
tick's cost. :class:`CompiledPX4Multicopter` and :class:`CompiledArduCopter` step the whole
position/attitude/rate stack of every run in one compiled call
(:mod:`adaptflight.controllers.baseline.autopilot_kernel`).
:func:`with_compiled_parts` puts a :class:`CompiledAxisWise` in place of every covered
``AxisWise`` of a controller: the same laws, state (packed as the kernel's rows) and extras,
all axes of all runs in one compiled call per tick
(:func:`adaptflight.controllers.augment.kernel.adaptive_tick`, the one compiled copy of each
scheme, which the other compiled loops inline too).

Covered: single-state parts of one kind that the compiled step implements with every option
they hold (:func:`adaptflight.controllers.augment.packing.compiled_coverage`, an allow-list),
without a gain grid. Anything else keeps the numpy step, and the reason is given;
``SimConfig(engine="numpy")`` keeps it everywhere.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from adaptflight._kernel_args import kernel_args, kernel_array
from adaptflight.errors import DimensionError, ParameterError, describe

__all__ = [
    "CompiledArduCopter",
    "CompiledAxisWise",
    "CompiledPX4Multicopter",
    "compiled_reason",
    "with_compiled_parts",
]


def compiled_reason(axiswise) -> str | None:
    """None if :class:`CompiledAxisWise` covers ``axiswise``, else the reason it does not."""
    got = _checked_plan(axiswise)
    return got if isinstance(got, str) else None


def _checked_plan(axiswise) -> dict | str:
    """The kernel parameters of ``axiswise`` (:func:`_plan`), or the reason it is not covered."""
    from adaptflight.sim.loop import numba_available

    if not numba_available():
        return "numba is not installed"
    kinds = {type(p) for p in axiswise.parts}
    if len(kinds) != 1:
        return "the parts are of different kinds"
    from adaptflight.controllers.augment.packing import compiled_coverage

    for p in axiswise.parts:  # this path packs no gain grid
        why = compiled_coverage(p, gain_grid=False)
        if why:
            return why
    try:
        return _plan(axiswise.parts)
    except ParameterError as exc:
        return str(exc)


def _plan(parts) -> dict:
    """The parts packed for the compiled step, one row per axis
    (:func:`~adaptflight.controllers.augment.packing.stack_blocks`)."""
    from adaptflight.controllers.augment.packing import kernel_block, stack_blocks

    blocks = [kernel_block(part) for part in parts]
    for b in blocks:
        if b.na != 1:
            raise ParameterError(describe("AxisWise part", "a single-state block", b.na))
    return stack_blocks(blocks)


@dataclass(frozen=True)
class CompiledAxisWise:
    """An :class:`~adaptflight.controllers.AxisWise` stepped by the compiled kernel: the same
    ``init``/``step`` protocol, laws and extras (tested against the numpy step to 1e-12), its
    explicit state packed as one row per axis and run, all axes of all runs in one call per
    tick.

    Parameters
    ----------
    source : AxisWise
        The per-axis design (see the module docstring for what is covered; anything else is a
        ParameterError naming the reason).
    """

    source: object

    def __post_init__(self):
        from adaptflight.controllers import AxisWise

        if not isinstance(self.source, AxisWise):
            raise ParameterError(describe("source", "an AxisWise", type(self.source).__name__))
        p = _checked_plan(self.source)
        if isinstance(p, str):
            raise ParameterError(describe("source", f"covered by the compiled step ({p})",
                                          type(self.source.parts[0]).__name__))  # fmt: skip
        object.__setattr__(self, "_p", p)

    @property
    def packed(self) -> dict:
        """The parts packed for the compiled step (:func:`_plan`: kind, sizes, rows)."""
        return self._p

    @property
    def parts(self) -> tuple:
        return self.source.parts

    def init(self, n_runs: int) -> dict:
        """``{"st": (n_runs, k, S), "started": (n_runs,)}``: each axis's state row
        (:func:`~adaptflight.controllers.augment.kernel.state_layout`: the prediction, the
        estimates, lambda, the filter, the PWC integral)."""
        st0 = self._p["st0"]
        return {
            "st": np.ascontiguousarray(np.broadcast_to(st0[None], (n_runs, *st0.shape))),
            "started": np.zeros(n_runs, dtype=np.bool_),
        }

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        """As :meth:`AxisWise.step`: ``u_b``, ``x`` ``(n_runs, k)``; returns the new state,
        ``u_a`` ``(n_runs, k)`` and the parts' extras stacked by column."""
        from adaptflight.controllers.augment.kernel import KIND_L1, KIND_MRAC, state_layout
        from adaptflight.sim._parts_kernel import axes_tick

        k = len(self.parts)
        if u_b.shape[1] != k or x.shape[1] != k:
            raise DimensionError(
                describe("u_b, x", f"with {k} columns (one per part)", (u_b.shape, x.shape))
            )
        p = self._p
        n_runs, N = x.shape[0], p["N"]
        # fresh copies are the new state (the engine keeps the old one to freeze failed runs)
        new = {name: kernel_array(v).copy() for name, v in state.items()}
        _, o_p, o_lam, _, _, _, _ = state_layout.py_func(1, N, p["nd"])
        est = state["st"][:, :, o_p : o_lam + 1]  # the estimates and lambda at the tick start
        ua = np.empty((n_runs, k))
        out = np.zeros((n_runs * k, 4))
        axes_tick(
            p["kind"], p["n_sub"], p["h"], N, p["nd"], kernel_array(x, np.float64),
            kernel_array(u_b, np.float64), new["started"], new["st"].reshape(n_runs * k, -1),
            p["prm"], p["gains"], ua, out,
        )  # fmt: skip
        out = out.reshape(n_runs, k, 4)
        extras = {"x_hat": out[:, :, 0], "e": out[:, :, 2]}
        if p["kind"] == KIND_L1:
            extras.update(omega=est[:, :, 0], **{"lambda": est[:, :, 1]}, theta=est[:, :, 2],
                          sigma=est[:, :, 3])  # fmt: skip
        elif p["kind"] == KIND_MRAC:
            extras.update(theta=est[:, :, :N].reshape(n_runs, -1), **{"lambda": est[:, :, N]})
        else:
            extras["zeta"] = out[:, :, 3]
        return new, ua, extras


def _checked_stack(src, kind, what: str):
    """``src`` if it is a ``kind`` and numba is there, else a ParameterError."""
    from adaptflight.sim.loop import numba_available

    if not isinstance(src, kind):
        raise ParameterError(describe("source", what, type(src).__name__))
    if not numba_available():
        raise ParameterError("source: the compiled step needs numba (not installed)")
    return src


def _position_consts(src) -> tuple:
    """The kernel arguments of an autopilot stack's position loops and its period."""

    pos = src.position
    vel = pos.velocity_pid.kernel_rows(3)
    return (np.asarray(pos.k_pos, float), vel, float(pos.mass), float(pos.g),
            float(pos.tilt_max), float(src.rate.ts))  # fmt: skip


@dataclass(frozen=True)
class CompiledPX4Multicopter:
    """A :class:`~adaptflight.controllers.baseline.px4.PX4Multicopter` stepped by the compiled
    kernel (:func:`adaptflight.controllers.baseline.autopilot_kernel.px4_tick`): the same outputs
    and extras (tested against the numpy step on every registered PX4 case), its explicit state
    as arrays, every run in one call per tick.

    Parameters
    ----------
    source : PX4Multicopter
    """

    source: object

    def __post_init__(self):
        from adaptflight.controllers.baseline.filters import alpha_lowpass
        from adaptflight.controllers.baseline.px4 import PX4Multicopter

        src = _checked_stack(self.source, PX4Multicopter, "a PX4Multicopter")
        rc, at = src.rate, src.attitude
        g = rc.gains
        consts = (
            *_position_consts(src), at.gains, float(at.yaw_weight),
            np.asarray(at.rate_max, float), int(src.attitude_divider), g["P"], g["I"], g["D"],
            g["FF"], np.asarray(rc.int_lim, float), np.asarray(rc.gyro_filter.coefficients),
            np.asarray([rc.dgyro_alpha], float),
            float(alpha_lowpass(rc.yaw_torque_cutoff, rc.ts)),
            float(src.hover_thrust),
        )  # fmt: skip
        object.__setattr__(self, "_consts", kernel_args(consts, None))

    n_outputs = 4

    @property
    def ts(self) -> float:
        return self.source.ts

    def init(self, n_runs: int) -> dict:
        z3 = np.zeros((n_runs, 3))
        src = self.source.init(n_runs)  # the land detector and thrust memory stay numpy
        return {
            "pv": np.zeros((n_runs, 3, 2)), "gyro": np.zeros((n_runs, 2, 3)),
            "dgyro": z3.copy(), "w_last": z3.copy(), "int": z3.copy(),
            "yaw_tq": np.zeros(n_runs), "rate_sp": z3.copy(), "k": 0,
            "reset": np.ones(n_runs, np.bool_), "thrust": src["thrust"],
            **({"land": src["land"]} if "land" in src else {}),
        }  # fmt: skip

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        """As :meth:`PX4Multicopter.step`: returns the new state, ``[thrust, tau]``
        ``(n_runs, 4)`` and the extras ``attitude_ref``, ``rate_sp``, ``rate_integral``."""
        from adaptflight.controllers.baseline.autopilot_kernel import px4_tick

        n_runs = y.shape[0]
        # fresh copies are the new state (the engine keeps the old one to freeze failed runs)
        new = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in state.items()}
        r = np.broadcast_to(r, (n_runs, 4))
        land, gate = self.source.land_step(state, r, y)  # numpy, one pass per 20 ms
        landed = np.zeros(n_runs, np.bool_) if gate is None else np.ascontiguousarray(gate)
        u = np.empty((n_runs, 4))
        att = np.empty((n_runs, 3))
        px4_tick(
            kernel_array(y, np.float64), kernel_array(r, np.float64),
            *self._consts[:6], new["pv"], *self._consts[6:], int(state["k"]),
            new["gyro"], new["dgyro"], new["w_last"], new["int"], new["yaw_tq"], new["rate_sp"],
            new["reset"], landed, u, att,
        )  # fmt: skip
        new["k"] = state["k"] + 1
        new["thrust"] = u[:, 0].copy()
        if land is not None:
            new["land"] = land
        extras = {"attitude_ref": att, "rate_sp": new["rate_sp"].copy(),
                  "rate_integral": new["int"].copy()}  # fmt: skip
        return new, u, extras


@dataclass(frozen=True)
class CompiledArduCopter:
    """An :class:`~adaptflight.controllers.baseline.ardupilot.ArduCopter` stepped by the
    compiled kernel (:func:`adaptflight.controllers.baseline.autopilot_kernel.ardupilot_tick`):
    the same outputs and extras (tested against the numpy step on every registered ArduPilot
    case), its explicit state as arrays, every run in one call per tick.

    Parameters
    ----------
    source : ArduCopter
    """

    source: object

    def __post_init__(self):
        from adaptflight.controllers.baseline.ardupilot import ArduCopter

        src = _checked_stack(self.source, ArduCopter, "an ArduCopter")
        rc, at = src.rate, src.attitude
        consts = (
            *_position_consts(src), np.asarray(at.p, float), at.sqrt_accel,
            np.asarray(at.rate_max, float), float(at.heading_error_max(float(rc.p[2]))),
            *(np.asarray(getattr(rc, k), float) for k in ("p", "i", "d", "ff", "imax")),
            rc.filter_alphas("flt_t"), rc.filter_alphas("flt_e"), rc.filter_alphas("flt_d"),
            *(np.asarray(getattr(rc, k), float) for k in ("smax", "pdmax", "d_ff")),
            float(rc.slew_alpha), float(rc.slew_tau), float(src.throttle_hover),
            np.asarray(rc.gyro_lowpass.coefficients, float),
        )  # fmt: skip
        object.__setattr__(self, "_consts", kernel_args(consts, None))

    n_outputs = 4

    @property
    def ts(self) -> float:
        return self.source.ts

    def init(self, n_runs: int) -> dict:
        st = self.source.init(n_runs)
        rate = st["rate"]
        return {
            "pv": np.zeros((n_runs, 3, 2)),
            **{k: rate[k] for k in ("target", "error", "deriv", "integ", "pd_last", "slew",
                                    "gyro", "tick")},
            "reset": np.ones(n_runs, np.bool_),
            **{k: st[k] for k in ("rate_sp", "attitude_ref", "throttle", "ff_scale")},
        }  # fmt: skip

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        """As :meth:`ArduCopter.step`: returns the new state, ``[throttle, roll, pitch, yaw]``
        ``(n_runs, 4)`` and the extras ``attitude_ref``, ``rate_sp``."""
        from adaptflight.controllers.baseline.autopilot_kernel import ardupilot_tick

        n_runs = y.shape[0]
        new = {k: v.copy() for k, v in state.items()}  # the engine keeps the old state
        u = np.empty((n_runs, 4))
        att = np.empty((n_runs, 3))
        w = np.empty((n_runs, 3))
        ardupilot_tick(
            kernel_array(y, np.float64), kernel_array(np.broadcast_to(r, (n_runs, 4)), np.float64),
            *self._consts[:6], new["pv"], *self._consts[6:],
            new["target"], new["error"], new["deriv"], new["integ"], new["pd_last"],
            new["slew"], new["reset"], new["gyro"], new["tick"], new["rate_sp"],
            new["attitude_ref"], new["throttle"], new["ff_scale"], u, att, w,
        )  # fmt: skip
        return new, u, {"attitude_ref": att, "rate_sp": w}


def _is_controller(obj) -> bool:
    return callable(getattr(obj, "init", None)) and callable(getattr(obj, "step", None))


def with_compiled_parts(ctrl):
    """``(ctrl', n)``: ``ctrl`` with each covered ``AxisWise``, ``PX4Multicopter`` and
    ``ArduCopter`` inside it (through the fields of its dataclass containers) replaced by its
    compiled part, and how many were."""
    from adaptflight.controllers import AxisWise
    from adaptflight.controllers.baseline.ardupilot import ArduCopter
    from adaptflight.controllers.baseline.px4 import PX4Multicopter

    for kind, compiled in ((AxisWise, CompiledAxisWise), (PX4Multicopter, CompiledPX4Multicopter),
                           (ArduCopter, CompiledArduCopter)):  # fmt: skip
        if isinstance(ctrl, kind):
            try:
                return compiled(ctrl), 1
            except ParameterError:  # not covered: the numpy step keeps it
                return ctrl, 0
    if not (dataclasses.is_dataclass(ctrl) and not isinstance(ctrl, type)):
        return ctrl, 0
    changes, count = {}, 0
    for fd in dataclasses.fields(ctrl):
        if not fd.init:
            continue
        value = getattr(ctrl, fd.name)
        if _is_controller(value):
            new, c = with_compiled_parts(value)
            if c:
                changes[fd.name] = new
                count += c
    return (dataclasses.replace(ctrl, **changes), count) if changes else (ctrl, 0)
