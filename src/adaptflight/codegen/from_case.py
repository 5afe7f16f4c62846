"""Export a registered case's design: its input envelope from the case's own flight, the module
and its files, and the float build's accuracy measured in the case's closed loop.

:func:`~adaptflight.codegen.export_c` exports a built controller as it is; :func:`export_case`
is what ``adaptflight export`` runs for a case: it gives the augmentation the
:class:`~adaptflight.controllers.InputGuard` of :func:`case_envelope` (so the Python controller
and the C module refuse the same inputs), exports it, and, where a C compiler is installed,
compiles the float build, flies it in the case's loop against the Python controller and writes
the deviation it measured into the README and into the float check program's tolerance.
"""

from __future__ import annotations

import dataclasses
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adaptflight.codegen.blocks import ExportError
from adaptflight.codegen.c_module import augmentation_of as unit_of
from adaptflight.codegen.export import ExportResult, export_c, replay_inputs
from adaptflight.controllers import InputGuard, augmentation_of, replace_augmentation
from adaptflight.errors import ParameterError, describe

__all__ = [
    "FloatAccuracy",
    "case_envelope",
    "design_of",
    "export_case",
    "exportable_cases",
    "float_accuracy",
]

#: The envelope's margin over the case's own flight, and each component's floor as a fraction
#: of the largest component (a channel the flight never excites still gets a usable range).
ENVELOPE_FACTOR = 10.0
ENVELOPE_FLOOR = 0.1
#: Above this relative deviation of the float build in closed loop the export says why.
FLOAT_NOTE_ABOVE = 1e-4


def _peaks(a: np.ndarray) -> np.ndarray:
    """Largest finite ``|a|`` per last-axis component."""
    a = np.abs(np.asarray(a, float).reshape(-1, a.shape[-1]))
    a = np.where(np.isfinite(a), a, 0.0)
    return a.max(axis=0)


def _bounds(peaks: np.ndarray, factor: float) -> np.ndarray:
    top = float(peaks.max()) if peaks.size else 0.0
    if top == 0.0:  # never excited: no finite range to scale
        return np.full(peaks.shape, np.inf)
    return factor * np.maximum(peaks, ENVELOPE_FLOOR * top)


def case_envelope(
    case, factor: float = ENVELOPE_FACTOR, reset_after_s: float = 0.1, flight=None
) -> InputGuard:
    """The input envelope of ``case``'s augmentation: ``factor`` times the largest ``|u_b|`` and
    ``|x|`` of the case's own flight (all its runs, its disturbance included), per component and
    at least ``ENVELOPE_FLOOR`` of the largest component; recovery after ``reset_after_s`` of
    state faults in a row.

    Parameters
    ----------
    case : Case
        A registered or user case with an augmentation.
    factor : float
        Margin over the flown range (> 1).
    reset_after_s : float
        Time of consecutive state faults before the adaptive state is re-initialised, s.
    flight : SimResult, optional
        The case's own run, if already made (default: run it).
    """
    from adaptflight.scenarios.cases import case_controller, run_case

    if not (isinstance(factor, int | float) and 1.0 < factor < 1e6):
        raise ParameterError(describe("envelope factor", "a number in (1, 1e6)", factor))
    aug = augmentation_of(case_controller(case))
    if aug is None:
        raise ParameterError(f"case {case.id!r} flies no augmentation: it has no input envelope")
    sig = (run_case(case).result if flight is None else flight).signals
    if "u_b" not in sig or "y_meas" not in sig:
        raise ExportError(f"case {case.id!r}: its run logs no u_b / y_meas to size an envelope")
    y = sig["y_meas"]
    x = np.asarray(aug.state_of(y.reshape(-1, y.shape[-1])))
    ub_max = _bounds(_peaks(sig["u_b"]), factor)
    x_max = _bounds(_peaks(x), factor)
    ts = unit_of(aug).ts
    n_runs, n_t = y.shape[0], y.shape[1]
    origin = (
        f"{factor:g} x max(peak, {ENVELOPE_FLOOR:g} x the largest peak) per component, the peaks "
        f"|value| of case {case.id}'s own flight ({n_runs} run(s), {n_t} ticks); reset after "
        f"{reset_after_s:g} s of state faults"
    )
    return InputGuard(u_b_max=ub_max, x_max=x_max,
                      reset_after=max(1, int(round(reset_after_s / ts))), origin=origin)  # fmt: skip


@dataclass(frozen=True)
class FloatAccuracy:
    """The float build against the Python controller (double), relative normwise deviations:
    ``replay`` on the recorded test vectors (what the check program sees), ``closed_loop`` of
    the augmentation ``u_a`` (the part the module computes) in the case's loop, ``worst_estimate`` the estimate that deviates most in
    the replay and ``note`` why, where ``closed_loop`` exceeds :data:`FLOAT_NOTE_ABOVE`."""

    replay: float
    closed_loop: float | None
    worst_estimate: str
    note: str

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


def float_accuracy(
    res: ExportResult, case=None, workdir: str | Path | None = None, reference=None
) -> FloatAccuracy:
    """Measure the float build of ``res`` (compiled here): on the test vectors, and in ``case``'s
    closed loop when given (the kind must accept a controller in ``case_run``), against
    ``reference``, the case's own (Python) run if already made (default: run it)."""
    from adaptflight.codegen.native import compiled_controller, load_export

    aug = res.augmentation
    comp = load_export(res, "float", workdir)
    ub, x, engage, ref = replay_inputs(aug, 400)
    st = comp.init_states(1)
    got_u, got_est = [], []
    for k in range(ub.shape[0]):
        out = comp.step(st, ub[k][None, :], x[k][None, :], aug.ts, int(engage[k]))
        got_u.append(out["u_a" if aug.standalone else "u"][0])
        got_est.append(out["estimates"][0])
    got_u, got_est = np.asarray(got_u, float), np.asarray(got_est, float)
    replay = max(_rel(got_u, ref["u"]), _rel(got_est, ref["estimates"]))
    per = [_rel(got_est[:, i], ref["estimates"][:, i]) if np.any(ref["estimates"][:, i]) else 0.0
           for i in range(got_est.shape[1])]  # fmt: skip
    worst = aug.est_names[int(np.argmax(per))] if per else "-"
    closed = None
    if case is not None and not aug.standalone:
        from adaptflight.scenarios.cases import case_controller

        sc = case.scenario
        ctrl = replace_augmentation(case_controller(case), compiled_controller(res, "float"))
        try:
            cf = sc.case_run(case.design, controller=ctrl)
        except ParameterError:  # a kind that flies its own controller (the rig): no closed loop
            cf = None
        if cf is not None:
            py = (sc.case_run(case.design).result if reference is None else reference).signals
            key = "u_a" if "u_a" in py and "u_a" in cf.result.signals else "u"
            closed = _rel(cf.result.signals[key], py[key])
    note = ""
    if closed is not None and closed > FLOAT_NOTE_ABOVE:
        note = (
            f"the float build's u_a deviates {closed:.2g} (relative) from the double "
            f"controller in closed loop, while the module alone, on the test vectors, is within "
            f"{replay:.2g} (its most sensitive estimate: {worst}): the loop, not one state of the "
            "module, amplifies the single-precision rounding it feeds back (a fast, high-gain "
            "design). Fly the double build where the FPU has double precision (e.g. Cortex-M7 "
            "with fpv5-d16)."
        )
    return FloatAccuracy(replay, closed, worst, note)


def export_case(
    case,
    out_dir: str | Path,
    *,
    name: str,
    real: str = "double",
    envelope_factor: float = ENVELOPE_FACTOR,
    measure_float: bool = True,
) -> tuple[ExportResult, FloatAccuracy | None]:
    """Export ``case``'s augmentation with its envelope (:func:`case_envelope`) and, when
    ``measure_float`` and a compiler is installed, the measured float accuracy (README and the
    float check program's tolerance). A standalone design (no baseline) is exported as it is.

    Returns
    -------
    (ExportResult, FloatAccuracy or None)
    """
    from adaptflight.codegen.native import find_cc
    from adaptflight.scenarios.cases import case_controller, run_case

    ctrl = case_controller(case)
    aug = augmentation_of(ctrl)
    flight = None
    if aug is not None:  # one run of the case sizes the envelope and is the float reference
        flight = run_case(case).result
        ctrl = dataclasses.replace(aug, guard=case_envelope(case, envelope_factor, flight=flight))
    acc = None
    if measure_float and find_cc() is not None:
        with tempfile.TemporaryDirectory(prefix="adaptflight-float-") as tmp:
            probe = export_c(ctrl, tmp, name=name, real="float", templates=False)
            acc = float_accuracy(probe, case if aug is not None else None, reference=flight)
    ask = getattr(case.scenario, "export_signals", None)
    res = export_c(ctrl, out_dir, name=name, real=real, accuracy=acc,
                   signals=ask() if ask is not None else None)  # fmt: skip
    return res, acc


def design_of(flown):
    """What ``adaptflight export`` writes of a case's flown controller: the augmentation it flies,
    or the flown controller itself when it is a standalone adaptive one the export covers;
    None for a baseline alone."""
    aug = augmentation_of(flown)
    if aug is not None:
        return aug
    try:
        return flown if unit_of(flown).standalone else None
    except ExportError:
        return None


def exportable_cases() -> list[str]:
    """The registered cases whose design ``adaptflight export`` writes: an augmentation, or a
    standalone adaptive controller, that the C export covers and whose sampled law is stable at
    its rate (sorted ids)."""
    from adaptflight.analysis.sampled import check_design
    from adaptflight.scenarios.cases import CASES, case_controller, get_case

    out = []
    for cid in sorted(CASES):
        ctrl = design_of(case_controller(get_case(cid)))
        if ctrl is None:
            continue
        try:
            unit_of(ctrl)
        except ExportError:
            continue
        if not check_design(ctrl).passed:
            continue
        out.append(cid)
    return out
