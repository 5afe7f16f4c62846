"""The compiled path of the engine for the linear-plant family of loops.

:func:`fused_plan` prepares a loop for the kernel (or says why it cannot run compiled; the
reason alone: :func:`fused_reason`);
:func:`simulate_fused` runs it and returns the same :class:`SimResult` as the generic path (the
same signals, status and failure times; agreement to round-off is tested on every registered
DC-8 and pitch case).

Covered: an :class:`~adaptflight.plants.LTIPlant` (``psi(x) = x``, one input) or a
:class:`~adaptflight.plants.quadrotor.pitch.PitchAxisPlant`, with their events (disturbance
steps, parameter changes, motor losses: precomputed as segments of the exact discretisation);
a :class:`~adaptflight.controllers.LinearBaseline`, a
:class:`~adaptflight.controllers.baseline.CascadeAxisController` or a
:class:`~adaptflight.controllers.baseline.SingleAxis`
:class:`~adaptflight.controllers.baseline.BacksteppingAttitude`, alone or ``Augmented`` with an
adaptive block the compiled step implements with every option it holds
(:func:`~adaptflight.controllers.augment.packing.compiled_coverage`: an
:class:`~adaptflight.controllers.AugmentedL1`, an :class:`~adaptflight.controllers.AugmentedMRAC`
or a one-input :class:`~adaptflight.controllers.AugmentedL1PiecewiseConstant`), with constant
gains or one gain per run (a gain grid, ``AdaptiveLaw.run_gamma``), a linear ``state_of``, an
optional :class:`~adaptflight.controllers.ActuatorModel`, an engage window; a command delay (per run
allowed) and scalar saturation; no measurement delay or noise; the controller run every
``factor`` ticks by a :class:`~adaptflight.sim.multirate.HeldController` (the delay-margin
search's ``subdivide``); the online metrics of the
batches (:class:`~adaptflight.sim.metrics.OnlineDisturbanceMetrics` with the undisturbed twins or a
desired array, :class:`~adaptflight.sim.metrics.OnlineAbsMax` of ``e``,
:class:`~adaptflight.sim.metrics.OnlinePeak` of ``y``).
Anything else runs on the generic numpy path. After a run fails its logs are those of its
frozen state in both paths, except the software actuator model's delay line (the engine keeps
its tick counter running): compare failed runs up to ``failed_at``.
"""

from __future__ import annotations

import os
from typing import NamedTuple

import numpy as np

from adaptflight._kernel_args import kernel_args
from adaptflight._versions import sim_versions
from adaptflight.errors import ParameterError
from adaptflight.signals.events import event_ticks
from adaptflight.sim.loop import (
    apply_tick_events,
    check_memory,
    numba_available,
    reference_array,
    tick_groups,
)
from adaptflight.sim.paths import FunctionPath, NotCovered
from adaptflight.sim.result import STATUS_DIVERGED, STATUS_NONFINITE, STATUS_OK, SimResult

__all__ = [
    "LINEAR_PLANT",
    "LinearPlan",
    "augmentation_reason",
    "compiled_result",
    "fused_plan",
    "fused_reason",
    "linear_map",
    "numba_available",
    "simulate_fused",
]


def linear_map(fn, n_in: int):
    """``S`` with ``fn(y) = y @ S.T`` (None if ``fn`` is not linear)."""
    from adaptflight.controllers.augment.predictor import affine_coefficients

    try:
        mc = affine_coefficients(fn, n_in)
    except Exception:  # a user map that fails on probe inputs: not covered
        return None
    if mc is None or np.any(mc[1] != 0):
        return None
    return mc[0]


def _held(ctrl):
    """``(controller, hold)``: the controller a :class:`~adaptflight.sim.multirate.HeldController`
    wraps and its ticks per step, or ``(ctrl, 1)``."""
    from adaptflight.sim.multirate import HeldController

    if isinstance(ctrl, HeldController):
        return ctrl.controller, int(ctrl.factor)
    return ctrl, 1


def _parts(loop):
    """``(baseline, adaptive, augmented)`` of a covered loop, or the reason it is not."""
    from adaptflight.controllers import (
        Augmented,
        AugmentedL1PiecewiseConstant,
        LinearBaseline,
    )
    from adaptflight.controllers.baseline import (
        BacksteppingAttitude,
        CascadeAxisController,
        SingleAxis,
    )
    from adaptflight.plants import LTIPlant
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant

    plant, ctrl = loop.plant, _held(loop.controller)[0]
    if isinstance(plant, LTIPlant):
        if plant.psi is not None or plant.n_inputs != 1:
            return "the LTIPlant has a nonlinear regressor or several inputs"
    elif not isinstance(plant, PitchAxisPlant):
        return "the plant is not an LTIPlant or a PitchAxisPlant"
    m = loop.measurement
    if np.any(np.asarray(m.delay_samples) != 0) or np.any(np.asarray(m.noise_std) != 0):
        return "the measurement has a delay or noise"
    sat = loop.command.saturation
    if sat is not None and np.ndim(sat) != 0:
        return "the saturation is not a scalar"
    bases = (LinearBaseline, CascadeAxisController, SingleAxis)
    base = ctrl.baseline if isinstance(ctrl, Augmented) else ctrl
    if isinstance(base, CascadeAxisController) and isinstance(base.outer, tuple):
        return "the cascade has per-channel gains"
    if isinstance(base, SingleAxis) and not isinstance(base.controller, BacksteppingAttitude):
        return "the SingleAxis controller is not a BacksteppingAttitude"
    if isinstance(ctrl, bases):
        return ctrl, None, None
    if not isinstance(ctrl, Augmented) or not isinstance(ctrl.baseline, bases):
        return "the controller is not a LinearBaseline, a CascadeAxisController or a " \
            "SingleAxis backstepping, alone or augmented"  # fmt: skip
    if ctrl.channels:
        return "the augmentation has channels"
    why = augmentation_reason(ctrl, width=1)
    if why:
        return why
    ad = ctrl.adaptive  # its options: compiled_coverage in fused_plan
    if isinstance(ad, AugmentedL1PiecewiseConstant) and ad._m["n"] != 1:
        return "AugmentedL1PiecewiseConstant with more than one input"
    return ctrl.baseline, ad, ctrl


def augmentation_reason(aug, width: int) -> str | None:
    """Why the compiled loops cannot run ``aug``'s composition (an allocator's deficiency, an
    input model other than a ``width``-channel ActuatorModel), or None."""
    from adaptflight.controllers import ActuatorModel

    if aug.deficiency_of is not None:
        return "the augmentation reads an allocator's deficiency"
    if aug.guard is not None:
        return "the augmentation's input guard (envelope, fault recovery) is not compiled"
    if getattr(aug, "assurance", None) is not None:
        return "the augmentation's runtime assurance (monitors, fallback) is not compiled"
    im = aug.input_model
    if im is not None and not (isinstance(im, ActuatorModel) and im.width == width):
        kind = {1: "one", 3: "three"}.get(width, str(width))
        return f"the augmentation's input model is not a {kind}-channel ActuatorModel"
    return None


class LinearPlan(NamedTuple):
    """What :func:`simulate_fused` needs of a covered loop: the baseline, the adaptive part and
    the augmentation (None without one), the state selection ``S`` and the adaptive part's
    :class:`~adaptflight.controllers.augment.packing.KernelBlock`."""

    baseline: object
    adaptive: object
    augmented: object
    S: np.ndarray | None
    block: object


def fused_plan(loop, metrics=(), keep_state: bool = False) -> LinearPlan | NotCovered:
    """The :class:`LinearPlan` of ``loop``, or :class:`~adaptflight.sim.paths.NotCovered`
    with the reason the compiled linear-plant loop does not run it. Computed once per
    simulation."""
    got = _plan(loop, metrics, keep_state)
    return NotCovered(got) if isinstance(got, str) else got


def _plan(loop, metrics, keep_state):
    if not numba_available():
        return "numba is not installed"
    why = _metrics_reason(metrics)
    if why:
        return why
    if keep_state:
        return "keep_state is requested"
    got = _parts(loop)
    if isinstance(got, str):
        return got
    base, ad, aug = got
    if ad is None:
        return LinearPlan(base, None, None, None, None)
    S = linear_map(aug.state_of, loop.plant.n_outputs)
    if S is None:
        return "the augmentation's state_of is not a linear map of y"
    from adaptflight.controllers.augment.packing import compiled_coverage, kernel_block

    why = compiled_coverage(ad, gain_grid=True)
    if why:
        return why
    return LinearPlan(base, ad, aug, np.ascontiguousarray(S), kernel_block(ad))


def fused_reason(loop, metrics=(), keep_state: bool = False) -> str | None:
    """``None`` if :func:`simulate_fused` covers the loop, else the reason it does not."""
    plan = fused_plan(loop, metrics, keep_state)
    return plan.reason if isinstance(plan, NotCovered) else None


def _metrics_reason(metrics) -> str | None:
    """The online metrics the kernel computes: one OnlineDisturbanceMetrics (any signal
    channel of ``y``), one OnlineAbsMax of ``e`` and one OnlinePeak of ``y``, each at most
    once."""
    from adaptflight.sim.metrics import OnlineAbsMax, OnlineDisturbanceMetrics, OnlinePeak

    kinds = [type(m) for m in metrics]
    if len(set(kinds)) != len(kinds):
        return "an online metric is requested twice"
    for m in metrics:
        if isinstance(m, OnlineDisturbanceMetrics):
            if m.signal not in ("y", "y_meas"):
                return f"OnlineDisturbanceMetrics of {m.signal!r} (only y)"
        elif isinstance(m, OnlineAbsMax):
            if m.signal != "e":
                return f"OnlineAbsMax of {m.signal!r} (only e)"
        elif isinstance(m, OnlinePeak):
            if m.signal not in ("y", "y_meas"):
                return f"OnlinePeak of {m.signal!r} (only y)"
        else:
            return f"the online metric {type(m).__name__} has no compiled form"
    return None


def _metric_args(metrics, n_runs: int, n_ticks: int, ts: float):
    """Kernel arguments of the online metrics: run order, rows, twin sources, desired array."""
    from adaptflight.sim.metrics import OnlineAbsMax, OnlineDisturbanceMetrics

    dist = next((m for m in metrics if isinstance(m, OnlineDisturbanceMetrics)), None)
    obs = next((m for m in metrics if isinstance(m, OnlineAbsMax)), None)
    n = max([m.n for m in (dist, obs) if m is not None], default=0)
    row = np.full(n_runs, -1, dtype=np.int64)
    row[:n] = np.arange(n)
    src = np.zeros(n_runs, dtype=np.bool_)
    order = np.arange(n_runs, dtype=np.int64)
    mode, desired, k0, k1, t0, scale, ch = 0, np.zeros((1, 1)), 0, 0, 0.0, 1.0, 0
    if dist is not None:
        t = np.arange(n_ticks) * ts
        t0 = float(dist.t0)
        k0 = int(np.argmax(t >= t0 - 1e-9)) if np.any(t >= t0 - 1e-9) else n_ticks
        end = t >= t0 + dist.window - 1e-9
        k1 = int(np.argmax(end)) if np.any(end) else n_ticks
        scale, ch = float(dist.scale), int(dist.channel)
        if dist.desired is None:  # twins: run n + i, simulated just before run i
            mode = 1
            src[n : 2 * n] = True
            order = np.concatenate([np.ravel(np.column_stack([np.arange(n, 2 * n),
                                                              np.arange(n)])),
                                    np.arange(2 * n, n_runs)]).astype(np.int64)  # fmt: skip
        else:
            mode, desired = 2, np.ascontiguousarray(np.asarray(dist.desired, float))
    if mode == 1:  # a twin and its partner in one group, the rest alone
        gstart = np.concatenate([np.arange(0, 2 * n + 1, 2), np.arange(2 * n + 1, n_runs + 1)])
    else:
        gstart = np.arange(n_runs + 1)
    gstart = gstart.astype(np.int64)
    return (order, gstart, row, src, mode, desired, k0, k1, t0, scale, ch), (dist, obs, n)


def _peak_args(metrics, n_runs: int, t: np.ndarray):
    """Kernel arguments of an :class:`~adaptflight.sim.metrics.OnlinePeak` (channel, offset, the
    ticks of its window, the output ``(n_runs, 2)``; channel -1: none) and the metric."""
    from adaptflight.sim.metrics import OnlinePeak, in_window

    pk = next((m for m in metrics if isinstance(m, OnlinePeak)), None)
    if pk is None:
        return (-1, 0.0, np.zeros(t.size, dtype=np.bool_), np.zeros((1, 2))), None
    win = np.array([in_window(tk, pk.t_from, pk.t_to) for tk in t], dtype=np.bool_)
    out = np.zeros((n_runs, 2))
    return (int(pk.channel), float(pk.offset), win, out), pk


def _segments(loop, ps: dict, events, n_runs: int):
    """The plant's exact discretisation per event segment: ticks ``(S,)``, ``PhiT``/``GamT``
    ``(S, R or 1, ., n)``, the disturbance input with the plant's offset and the logged one
    ``(S, R, q)``."""
    q = loop.plant.n_disturbances
    d = np.zeros((n_runs, q))
    ticks, phis, gams, dins, dlogs = [], [], [], [], []

    def push(k, st):
        PhiT, GamT = st["PhiT"], st["GamT"]
        if st["shared"]:
            PhiT, GamT = (
                np.broadcast_to(PhiT, (1, *PhiT.shape)),
                np.broadcast_to(GamT, (1, *GamT.shape)),
            )
        off = st.get("d_offset")
        ticks.append(k)
        phis.append(PhiT)
        gams.append(GamT)
        dins.append(d + (0.0 if off is None else off))
        dlogs.append(d.copy())

    push(0, ps)
    for k, evs in tick_groups(events):
        ps, d = apply_tick_events(loop.plant, ps, d, evs)
        if ticks[-1] == k:  # events at tick 0 replace the initial segment
            ticks.pop(), phis.pop(), gams.pop(), dins.pop(), dlogs.pop()
        push(k, ps)
    R = max(p.shape[0] for p in phis)

    def stack(arrs):
        return np.ascontiguousarray(np.stack([np.broadcast_to(a, (R, *a.shape[1:])) for a in arrs]))

    ticks = np.array(ticks, dtype=np.int64)
    return ticks, stack(phis), stack(gams), np.stack(dins), np.stack(dlogs)


def _baseline_args(base):
    from adaptflight.controllers import LinearBaseline
    from adaptflight.controllers.baseline import SingleAxis
    from adaptflight.sim import _lti_kernel as kern

    nil2 = np.zeros((1, 1))
    z0 = np.zeros((0, 0))
    bs_nil = (0, np.zeros(5), np.ones((3, 3)))
    if isinstance(base, LinearBaseline):
        bPhi, bGam, bC, bD = base.filter.matrices
        pid = np.zeros((2, 7))
        return (kern.BASE_LINEAR, bPhi, bGam, np.atleast_2d(bC), np.atleast_2d(bD), base.output_map,
                False, z0, np.zeros((0, 1)), np.zeros((1, 0)), nil2, pid, *bs_nil)  # fmt: skip
    lin = (z0, np.zeros((0, 1)), np.zeros((1, 0)), nil2, np.zeros((1, 1)))
    pf_nil = (False, z0, np.zeros((0, 1)), np.zeros((1, 0)), nil2)
    if isinstance(base, SingleAxis):  # the backstepping on one axis (its own prefilter)
        bs = base.controller
        m = bs.model
        wb = -1.0 if bs.prefilter_bandwidth is None else float(bs.prefilter_bandwidth)
        sat = -1.0 if bs.u_sat is None else float(bs.u_sat)
        bs_args = (base.index, np.array([bs.a_m1, bs.a_m2, wb, sat, bs.ts], float),
                   np.stack([m.k_n, m.a_n, m.gyro]).astype(float))  # fmt: skip
        return (kern.BASE_BACKSTEPPING, *lin, *pf_nil, np.zeros((2, 7)), *bs_args)
    outer, inner, pf = base.blocks
    pid = np.concatenate([outer.kernel_rows(1), inner.kernel_rows(1)])
    if pf is None:
        pfa = pf_nil
    else:
        P, G, C, D = pf.matrices
        pfa = (True, P, G, np.atleast_2d(C), np.atleast_2d(D))
    return (kern.BASE_CASCADE, *lin, *pfa, pid, *bs_nil)


def simulate_fused(loop, config, n_runs: int = 1, run_ids=None, metrics=(), plan=None) -> SimResult:
    """Run ``loop`` with the compiled kernel (see the module docstring for what is covered);
    ``plan`` is :func:`fused_plan` of the loop when the caller already has it."""
    from adaptflight.controllers import AugmentedL1, AugmentedL1PiecewiseConstant, LinearBaseline
    from adaptflight.controllers.augment.composition import engaged
    from adaptflight.sim import _lti_kernel as kern

    plan = fused_plan(loop, metrics) if plan is None else plan
    if isinstance(plan, NotCovered):
        raise ParameterError(f"loop: not covered by the compiled path ({plan.reason})")
    base, ad, aug, S, blk = plan
    run_ids = list(range(n_runs)) if run_ids is None else list(run_ids)
    ts, n_ticks = config.ts, config.n_ticks
    t = np.arange(n_ticks) * ts
    r_all = reference_array(loop, t, n_runs)
    events = event_ticks(loop.events, config.controller_rate, n_ticks)
    ps = loop.plant.init(n_runs, ts, config.substeps)
    seg = _segments(loop, ps, events, n_runs)
    n = ps["x"].shape[1]
    q = loop.plant.n_disturbances
    Cy = np.asarray(loop.plant.output({"x": np.eye(n)}), float).T.copy()
    n_y = Cy.shape[0]
    delays = np.broadcast_to(
        np.asarray(loop.command.delay_samples)
        + np.asarray(loop.command.extra_delay_samples, dtype=np.int64),
        (n_runs,),
    ).astype(np.int64)
    sat = -1.0 if loop.command.saturation is None else float(loop.command.saturation)
    on = np.ones(n_ticks)
    if aug is not None and aug.engage is not None:
        on = np.array([engaged(aug.engage, tk) for tk in t])
    names = [("y", n_y), ("y_meas", n_y), ("r", r_all.shape[2]), ("u", 1), ("u_applied", 1),
             ("x", n), ("d", q)]  # fmt: skip
    if not isinstance(base, LinearBaseline):
        names += [("r_f", 1), ("omega_ref", 1)]
    am_n, am_a, am_on = 0, 0.0, False
    if ad is None:
        S = np.zeros((0, n_y))
        ad_args = (kern.KIND_BASELINE, 1, ts, 0, 0, np.zeros((1, 1)), np.zeros((1, 1)),
                   np.zeros(0))  # fmt: skip
    else:
        na = S.shape[0]
        if aug.input_model is not None:
            am_n, am_a, am_on = int(aug.input_model.delay_samples), aug.input_model.lag_factor, True
        ad_args = (blk.kind, blk.n_sub, blk.h, blk.N, blk.nd, blk.prm[None, :],
                   blk.gain_rows(n_runs), blk.st0)  # fmt: skip
        names += [("x_hat", na), ("e", na)]
        if isinstance(ad, AugmentedL1PiecewiseConstant):
            names += [("zeta", na)]
        elif isinstance(ad, AugmentedL1):
            names += [("omega", 1), ("lambda", 1), ("theta", na), ("sigma", 1)]
        else:
            names += [("theta", blk.N), ("lambda", 1)]
        names += [("u_b", 1), ("u_a", 1)]
    keep = None if config.log is None else set(config.log)
    W = sum(w for _, w in names)
    n_log = (n_ticks + config.log_every - 1) // config.log_every
    if keep is not None and not keep & {name for name, _ in names}:
        n_log = 0  # nothing to log (online metrics only): no log array at all
    check_memory(n_runs * n_log * W * 8, f"the logs ({W} channels)")
    log = np.zeros((n_runs, n_log, W))
    margs, (dist, obs, n_m) = _metric_args(metrics, n_runs, n_ticks, ts)
    pargs, peak = _peak_args(metrics, n_runs, t)
    dist_out = np.full((max(n_m, 1), 3), np.nan)
    obs_out = np.full(max(n_m, 1), np.nan)
    status = np.zeros(n_runs, dtype=np.int64)
    failed_at = np.full(n_runs, np.nan)
    args = (
        *seg, ps["x"], Cy, r_all, on, delays, sat,
        int(config.log_every), float(config.divergence_limit), float(ts), _held(loop.controller)[1],
        *_baseline_args(base), S, am_n, float(am_a), am_on, *ad_args,
        log, status, failed_at, *margs, dist_out, obs_out, *pargs,
    )  # fmt: skip
    args = kernel_args(args)
    _kernel_for(kern, args, n_runs * n_ticks)(*args)  # outputs filled in place
    signals, col = {}, 0
    for name, w in names:
        if n_log and (keep is None or name in keep):
            signals[name] = log[:, :, col : col + w]
        col += w
    results = {}
    if dist is not None:
        results[dist.name] = dist_out[:n_m]
    if obs is not None:
        results[obs.name] = obs_out[:n_m]
    if peak is not None:
        results[peak.name] = pargs[3]
    return compiled_result(config, t, signals, status, failed_at, results, None, run_ids)


#: run-ticks from which a batch runs the kernel specialised to its shape (see
#: :func:`_kernel_for`): 1,250 runs x 20 s at 100 Hz (the 10,000-run campaign with its twins: 4e7;
#: ``reproduce --quick``'s biggest batch: 2e6)
SPECIALISE_RUN_TICKS = 5e6


def _kernel_for(kern, args, run_ticks: int):
    """The generic kernel (one signature for every loop), or for a batch of at least
    :data:`SPECIALISE_RUN_TICKS` run-ticks the one specialised to its sizes and modes
    (:func:`adaptflight.sim._lti_kernel.specialised`: about 2x less time per run-tick, a compile
    of its own on first use of a shape, then cached). ``ADAPTFLIGHT_SPECIALISE`` = ``always`` /
    ``never`` overrides the size rule."""
    mode = os.environ.get("ADAPTFLIGHT_SPECIALISE", "auto")
    if mode not in ("auto", "always", "never"):
        raise ParameterError(
            f"ADAPTFLIGHT_SPECIALISE must be one of auto, always, never; got {mode!r}"
        )
    if mode == "always" or (mode == "auto" and run_ticks >= SPECIALISE_RUN_TICKS):
        return kern.specialised(kern.spec_of(args))
    return kern.lti_loop


def compiled_result(config, t, signals, status, failed_at, metrics, seed, run_ids, **meta):
    """The :class:`SimResult` of a compiled loop: kernel ``status`` codes (0 ok, 1 diverged,
    2 non-finite) as the engine's status strings, the engine's metadata with ``engine`` =
    "compiled" (and ``meta``)."""
    codes = np.array([STATUS_OK, STATUS_DIVERGED, STATUS_NONFINITE])
    n_runs = status.shape[0]
    return SimResult(
        t=t[:: config.log_every],
        signals=signals,
        status=codes[status].astype(str),
        failed_at=failed_at,
        metrics=metrics,
        metadata={
            "config": config,
            "seed": seed,
            "run_ids": run_ids,
            "n_runs": n_runs,
            "engine": "compiled",
            **meta,
            "versions": sim_versions(),
        },
    )


def _run(loop, config, plan, *, n_runs, run_ids, seed, metrics):
    return simulate_fused(loop, config, n_runs=n_runs, run_ids=run_ids, metrics=metrics, plan=plan)


#: The compiled linear-plant loop as the execution path the engine asks first.
LINEAR_PLANT = FunctionPath("linear-plant", fused_plan, _run)
