"""Compiled per-axis augmentation for the generic tick loop (issue 15).

The 6-DOF loops (the thesis vehicle of Sec. 13.4, the PX4 and ArduPilot stacks) run on the
engine's numpy tick loop, and their :class:`~adaptflight.controllers.AxisWise` augmentation,
three single-state blocks stepped with some fifty numpy calls each, was most of a tick's cost.
:func:`with_compiled_parts` puts a :class:`CompiledAxisWise` in place of every covered
``AxisWise`` of a controller: the same explicit state, laws and extras, all axes of all runs
in one compiled call per tick (:func:`adaptflight.controllers.augment._kernel.adaptive_tick`,
the one compiled copy of each scheme, which the linear-plant loop runs too).

Covered: parts of one kind, :class:`~adaptflight.controllers.AugmentedL1` (corrected sign),
:class:`~adaptflight.controllers.AugmentedMRAC` (affine regressor, constant gains, interval or
no projection) or :class:`~adaptflight.controllers.AugmentedL1PiecewiseConstant` (unbounded),
without hedging, memory terms, modifications, dead zones or gain grids, and with the layout of
the C export (so not MRAC with ``law_substeps > 1``, which the export refuses). Anything else keeps
the numpy step; ``SimConfig(engine="numpy")`` keeps it everywhere.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from adaptflight._kernel_args import kernel_args, kernel_array
from adaptflight.errors import DimensionError, ParameterError, describe

__all__ = ["CompiledAxisWise", "compiled_reason", "with_compiled_parts"]


def _part_reason(part) -> str | None:
    from adaptflight.controllers import AugmentedL1, AugmentedL1PiecewiseConstant, AugmentedMRAC

    if isinstance(part, AugmentedL1):
        if part.sign != "corrected":
            return "AugmentedL1.sign is 'printed'"
        if part._m["law"].run_gamma is not None:
            return "a gain grid (run_gamma)"
    elif isinstance(part, AugmentedMRAC):
        if any(law.run_gamma is not None for law in (part.theta_law, part.lambda_law)):
            return "a gain grid (run_gamma)"
    elif isinstance(part, AugmentedL1PiecewiseConstant):
        if part.bounded:
            return "AugmentedL1PiecewiseConstant with bounds (zeta, error or u_a)"
    else:
        return f"the part {type(part).__name__} has no compiled step"
    return None


def compiled_reason(axiswise) -> str | None:
    """None if :class:`CompiledAxisWise` covers ``axiswise``, else the reason it does not."""
    got = _checked_plan(axiswise)
    return got if isinstance(got, str) else None


def _checked_plan(axiswise) -> dict | str:
    """The kernel parameters of ``axiswise`` (:func:`_plan`), or the reason it is not covered."""
    from adaptflight.sim.fused import numba_available

    if not numba_available():
        return "numba is not installed"
    kinds = {type(p) for p in axiswise.parts}
    if len(kinds) != 1:
        return "the parts are of different kinds"
    for p in axiswise.parts:
        why = _part_reason(p)
        if why:
            return why
    try:  # the parts' layouts (e.g. AugmentedMRAC with law_substeps > 1 has none yet)
        return _plan(axiswise.parts)
    except ParameterError as exc:
        return str(exc)


def _stack(rows):
    return np.ascontiguousarray(np.stack([np.asarray(r) for r in rows]))


def _plan(parts) -> dict:
    """Kernel parameters of the parts, stacked with the axis first (from their layouts)."""
    from adaptflight.controllers import AugmentedL1, AugmentedL1PiecewiseConstant
    from adaptflight.sim import _lti_kernel as kern
    from adaptflight.sim.fused import _law_args, _law_fields

    nil2, nil = np.zeros((1, 1)), np.zeros(1)
    law_nil = (np.zeros(1), nil, nil, nil, nil, nil, np.ones(1), False)
    rows = []
    for part in parts:
        f = _law_fields(part)
        na = np.atleast_2d(f["Phi"]).shape[0]
        if na != 1:
            raise ParameterError(describe("AxisWise part", "a single-state block", na))
        r = dict(
            aPhi=np.atleast_2d(f["Phi"]), aGam=np.atleast_2d(f["Gam"]), aB=np.ravel(f["B"]),
            aL=np.atleast_2d(f["L"]), aPB=np.zeros(1), aM=nil2, ac=nil, sgn=1.0,
            l=law_nil, m=law_nil, K=0.0, a_c=0.0, mode_c=False, Dphi=nil2, Dgam=nil, Dc=nil,
            implicit=False, GB=nil, c1=0.0, Ge=nil2, Gh=nil2, n_sub=1, h=part.ts,
        )  # fmt: skip
        if isinstance(part, AugmentedL1PiecewiseConstant):
            r.update(kind=kern.KIND_PWC, p0=np.zeros(0), lam0=0.0, a_c=float(f["a"][0]),
                     Ge=np.atleast_2d(f["Ge"]), Gh=np.atleast_2d(f["Gh"]))  # fmt: skip
            r["l"] = (np.zeros(0),) * 6 + (np.ones(1), False)
        elif isinstance(part, AugmentedL1):
            GB = np.atleast_2d(f["Gam"]) @ np.ravel(f["B"])
            r.update(
                kind=kern.KIND_L1, p0=part._m["p0"].astype(float), lam0=0.0,
                aPB=np.ravel(f["PB"]), l=_law_args(f, "pl_", 4), K=float(part.K),
                a_c=float(f["a"][0]), mode_c=part.mode == "C", Dphi=np.atleast_2d(f["Dphi"]),
                Dgam=np.ravel(f["Dgam"]), Dc=np.ravel(f["Dc"]),
                implicit=part.law_integrator == "implicit", GB=GB,
                c1=float(np.ravel(f["PB"]) @ GB), n_sub=part.law_substeps, h=part.law_ts,
            )  # fmt: skip
        else:
            M = np.atleast_2d(f["M"])
            r.update(
                kind=kern.KIND_MRAC, p0=part._m["th0"][:, 0].astype(float),
                lam0=float(part.lambda0), aPB=np.ravel(f["PB"]), aM=M, ac=np.ravel(f["c"]),
                sgn=float(f["sgn"][0]), l=_law_args(f, "tl_", M.shape[0]),
                m=_law_args(f, "ll_", 1), n_sub=part.law_substeps, h=part.law_ts,
            )  # fmt: skip
        rows.append(r)
    shapes = {(r["p0"].size, r["Dphi"].shape[0], r["aM"].shape) for r in rows}
    if len(shapes) != 1:
        raise ParameterError(
            describe("AxisWise parts", "of one layout (estimates, filter order)", shapes)
        )
    out = {"kind": rows[0]["kind"], "N": rows[0]["p0"].size, "nd": rows[0]["Dphi"].shape[0]}
    for key in ("aPhi", "aGam", "aB", "aL", "aPB", "aM", "ac", "Dphi", "Dgam", "Dc", "GB",
                "Ge", "Gh", "p0"):  # fmt: skip
        out[key] = _stack([r[key] for r in rows])
    for key, dt in (("sgn", float), ("K", float), ("a_c", float), ("c1", float),
                    ("h", float), ("lam0", float), ("n_sub", np.int64), ("mode_c", np.bool_),
                    ("implicit", np.bool_)):  # fmt: skip
        out[key] = np.array([r[key] for r in rows], dtype=dt)
    for key in ("l", "m"):
        cols = list(zip(*[r[key] for r in rows], strict=True))
        out[key] = tuple(_stack(c) for c in cols[:7]) + (np.array(cols[7], dtype=np.bool_),)
    return out


@dataclass(frozen=True)
class CompiledAxisWise:
    """An :class:`~adaptflight.controllers.AxisWise` stepped by the compiled kernel: the same
    ``init``/``step`` protocol, laws, state values and extras (tested against the numpy step
    to 1e-12), all axes of all runs in one call per tick.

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
        # the parameters, made kernel arrays once (not every tick)
        consts = (p["aPhi"], p["aGam"], p["aB"], p["aL"], p["aPB"], p["aM"], p["ac"], p["sgn"],
                  *p["l"], *p["m"], p["K"], p["a_c"], p["mode_c"], p["Dphi"], p["Dgam"], p["Dc"],
                  p["implicit"], p["GB"], p["c1"], p["Ge"], p["Gh"])  # fmt: skip
        object.__setattr__(self, "_consts", kernel_args(consts))

    @property
    def parts(self) -> tuple:
        return self.source.parts

    def init(self, n_runs: int) -> dict:
        p = self._p
        k = len(self.parts)
        lam = np.broadcast_to(p["lam0"][None, :, None], (n_runs, k, 1))
        return {
            "x_hat": np.zeros((n_runs, k, 1)),
            "started": np.zeros(n_runs, dtype=np.bool_),
            "p": np.ascontiguousarray(np.broadcast_to(p["p0"][None], (n_runs, k, p["N"]))),
            "lambda": np.ascontiguousarray(lam),
            "u_a": np.zeros((n_runs, k, 1)),
            "x_D": np.zeros((n_runs, k, p["nd"])),
            "h": np.zeros((n_runs, k, 1)),
        }

    def step(self, state: dict, u_b: np.ndarray, x: np.ndarray):
        """As :meth:`AxisWise.step`: ``u_b``, ``x`` ``(n_runs, k)``; returns the new state,
        ``u_a`` ``(n_runs, k)`` and the parts' extras stacked by column."""
        from adaptflight.controllers.augment._kernel import KIND_L1, KIND_MRAC
        from adaptflight.sim._parts_kernel import axes_tick

        k = len(self.parts)
        if u_b.shape[1] != k or x.shape[1] != k:
            raise DimensionError(
                describe("u_b, x", f"with {k} columns (one per part)", (u_b.shape, x.shape))
            )
        p = self._p
        n_runs = x.shape[0]
        # fresh copies are the new state (the engine keeps the old one to freeze failed runs)
        new = {name: kernel_array(v).copy() for name, v in state.items()}
        p_start = state["p"]
        lam_start = state["lambda"]
        ua = np.empty((n_runs, k))
        xh0 = np.empty((n_runs, k))
        e = np.empty((n_runs, k))
        zeta = np.zeros((n_runs, k))
        axes_tick(
            p["kind"], p["n_sub"], p["h"], kernel_array(x, np.float64),
            kernel_array(u_b, np.float64), kernel_array(state["x_hat"]), new["x_hat"],
            new["started"], new["p"], new["lambda"], new["u_a"], new["x_D"], new["h"],
            *self._consts, ua, xh0, e, zeta,
        )  # fmt: skip
        if p["kind"] == KIND_L1:
            extras = {"x_hat": xh0, "e": e, "omega": p_start[:, :, 0],
                      "lambda": p_start[:, :, 1], "theta": p_start[:, :, 2],
                      "sigma": p_start[:, :, 3]}  # fmt: skip
        elif p["kind"] == KIND_MRAC:
            extras = {"x_hat": xh0, "e": e, "theta": p_start.reshape(n_runs, -1),
                      "lambda": lam_start[:, :, 0]}  # fmt: skip
        else:
            extras = {"x_hat": xh0, "e": e, "zeta": zeta}
        return new, ua, extras


def _is_controller(obj) -> bool:
    return callable(getattr(obj, "init", None)) and callable(getattr(obj, "step", None))


def with_compiled_parts(ctrl):
    """``(ctrl', n)``: ``ctrl`` with each covered ``AxisWise`` inside it (through the fields of
    its dataclass containers) replaced by a :class:`CompiledAxisWise`, and how many were."""
    from adaptflight.controllers import AxisWise

    if isinstance(ctrl, AxisWise):
        try:
            return CompiledAxisWise(ctrl), 1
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
