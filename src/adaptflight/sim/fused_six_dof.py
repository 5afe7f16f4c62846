"""The compiled path of the engine for the thesis's full vehicle: one compiled tick
loop (:mod:`adaptflight.sim._six_dof_loop`) for the loops of Sec. 13.4.

:func:`six_dof_plan` prepares a loop for the kernel or says why it does not cover it;
:func:`simulate_six_dof` runs it and returns the same :class:`SimResult` as the generic path
(the same signals in the same order, status and failure times; agreement to round-off is tested,
``tests/test_fused_six_dof.py``).

Covered: a :class:`~adaptflight.plants.quadrotor.Quadrotor6DOF` with wrench commands (any rotor
geometry, drag coefficients, speed limits; no wind model, no thrust decay) and its events
(:class:`~adaptflight.signals.MotorLoss`, payload attach/release, parameter changes and
disturbance steps, precomputed as segments); a
:class:`~adaptflight.controllers.baseline.PositionController` around an
:class:`~adaptflight.controllers.baseline.AttitudeCascade3` (no prefilter, no deficiency
feedback), alone or ``Augmented`` on the three moments (``channels=(1, 2, 3)``) by an
``AxisWise`` the compiled step covers (:mod:`adaptflight.sim.compiled_parts`), with a linear
``state_of``, an optional three-channel :class:`~adaptflight.controllers.ActuatorModel` and an
engage window; a command delay (per run allowed) and scalar saturation; measurement noise (the
runs' own streams, drawn as the generic path draws them), no measurement delay; no online
metrics. Anything else runs on the generic path. After a run fails its logs are those of its
frozen state, except the delay lines (their tick counters keep running in the engine):
compare failed runs up to ``failed_at``.
"""

from __future__ import annotations

import numpy as np

from adaptflight._kernel_args import kernel_args
from adaptflight.errors import ParameterError, describe
from adaptflight.signals.events import event_ticks
from adaptflight.sim.fused import augmentation_reason, compiled_result, linear_map
from adaptflight.sim.loop import (
    NOISE_BLOCK,
    apply_tick_events,
    check_memory,
    numba_available,
    reference_array,
    tick_groups,
)
from adaptflight.sim.paths import FunctionPath, NotCovered

__all__ = ["SIX_DOF", "simulate_six_dof", "six_dof_plan"]


def _controller_parts(ctrl):
    """``(position controller, Augmented or None)`` of a covered controller, or the reason."""
    from adaptflight.controllers import Augmented, AxisWise
    from adaptflight.controllers.baseline import AttitudeCascade3, PositionController
    from adaptflight.sim.compiled_parts import CompiledAxisWise

    aug = None
    if isinstance(ctrl, Augmented):
        aug, ctrl = ctrl, ctrl.baseline
    if not isinstance(ctrl, PositionController):
        return "the controller is not a PositionController, alone or augmented"
    att = ctrl.attitude
    if not isinstance(att, AttitudeCascade3):
        return "the attitude controller is not an AttitudeCascade3"
    if att.prefilter_bandwidth is not None:
        return "the attitude cascade has a prefilter"
    if att.deficiency_index is not None:
        return "the attitude cascade reads an allocator's deficiency"
    if aug is None:
        return ctrl, None, None
    if not isinstance(aug.adaptive, AxisWise) or len(aug.adaptive.parts) != 3:
        return "the augmentation is not an AxisWise of three parts"
    if tuple(aug.channels or ()) != (1, 2, 3):
        return "the augmentation is not on the three moments (channels (1, 2, 3))"
    why = augmentation_reason(aug, width=3)
    if why:
        return why
    try:
        return ctrl, aug, CompiledAxisWise(aug.adaptive)
    except ParameterError as exc:  # names why the parts are not covered
        return str(exc)


def six_dof_plan(loop, metrics=(), keep_state: bool = False) -> dict | NotCovered:
    """What :func:`simulate_six_dof` needs of ``loop`` (a dict: ``position``, ``augmented``,
    ``parts`` and ``S``), or :class:`~adaptflight.sim.paths.NotCovered` with the reason the
    compiled 6-DOF loop does not run it."""
    got = _plan(loop, metrics, keep_state)
    return NotCovered(got) if isinstance(got, str) else got


def _plan(loop, metrics, keep_state):
    from adaptflight.plants.quadrotor import Quadrotor6DOF
    from adaptflight.signals.events import MotorStuck

    if not numba_available():
        return "numba is not installed"
    if metrics:
        return "online metrics are requested"
    if keep_state:
        return "keep_state is requested"
    plant = loop.plant
    if not isinstance(plant, Quadrotor6DOF):
        return "the plant is not a Quadrotor6DOF"
    if plant.command != "wrench":
        return "the plant takes per-motor commands"
    if plant.wind is not None:
        return "the plant has a wind model"
    if plant.thrust_decay:
        return "the plant's thrust decays"
    if any(isinstance(ev, MotorStuck) for ev in loop.events):
        return "a MotorStuck event (it reads the state at its time)"
    if np.any(np.asarray(loop.measurement.delay_samples) != 0):
        return "the measurement has a delay"
    if loop.command.saturation is not None and np.ndim(loop.command.saturation) != 0:
        return "the saturation is not a scalar"
    got = _controller_parts(loop.controller)
    if isinstance(got, str):
        return got
    pos, aug, parts = got
    plan = {"position": pos, "augmented": aug, "parts": parts}
    if aug is not None:
        S = linear_map(aug.state_of, plant.n_outputs)
        if S is None or S.shape != (3, plant.n_outputs):
            return "the augmentation's state_of is not a linear map of y to three states"
        plan["S"] = np.ascontiguousarray(S)
    return plan


def _segments(loop, ps: dict, events, n_runs: int):
    """The plant's parameters per event segment: ticks ``(S,)`` and the kernel's per-run arrays
    stacked ``(S, R, ...)`` (as the plant's own advance receives them)."""
    plant = loop.plant
    d = np.zeros((n_runs, plant.n_disturbances))
    ticks, rows = [], []

    def push(k, st):
        a = plant.kernel_args(st["values"])
        # mass, inertia, damping, kt, kq, tau, xy, spin, eff, g, aero, wind, pay
        rows.append(dict(mass=a[0], inertia=a[1], damping=a[2], kt=a[3], kq=a[4], tau=a[5],
                         xy=a[6], eff=a[8], aero=a[10], pay=a[12], chi_inv=st["chi_inv"],
                         stuck=st["values"]["stuck"], d=d.copy()))  # fmt: skip
        ticks.append(k)
        return a[7], a[9]

    spin, g = push(0, ps)
    for k, evs in tick_groups(events):
        ps, d = apply_tick_events(plant, ps, d, evs)
        if ticks[-1] == k:  # events at tick 0 replace the initial segment
            ticks.pop(), rows.pop()
        push(k, ps)
    seg = {
        name: np.ascontiguousarray(
            np.stack([np.broadcast_to(r[name], np.shape(rows[0][name])) for r in rows]), float
        )
        for name in rows[0]
    }
    return np.array(ticks, dtype=np.int64), seg, spin, float(g)


def _signal_layout(aug, kind_names) -> list[tuple[str, int, int]]:
    """``(name, signal id, width)`` in the engine's order (plant signals, then the extras)."""
    from adaptflight.sim import _six_dof_loop as kern

    names = [("y", kern.SIG_Y, 12), ("y_meas", kern.SIG_YM, 12), ("r", kern.SIG_R, 4),
             ("u", kern.SIG_U, 4), ("u_applied", kern.SIG_UAPP, 4), ("x", kern.SIG_X, -1),
             ("d", kern.SIG_D, 6), ("r_f", kern.SIG_RF, 3), ("omega_ref", kern.SIG_WREF, 3),
             ("attitude_ref", kern.SIG_ATT, 3)]  # fmt: skip
    if aug is not None:
        names += [("x_hat", kern.SIG_XHAT, 3), ("e", kern.SIG_E, 3)]
        names += [(nm, kern.SIG_EST1 + j, w) for j, (nm, w) in enumerate(kind_names)]
        names += [("u_b", kern.SIG_UB, 4), ("u_a", kern.SIG_UA, 3)]
    return names


def simulate_six_dof(loop, config, n_runs: int = 1, run_ids=None, seed=None, plan=None):
    """Run ``loop`` with the compiled 6-DOF kernel (see the module docstring for what is
    covered); ``plan`` is :func:`six_dof_plan` of the loop when the caller already has it."""
    from adaptflight._random import run_streams
    from adaptflight.controllers.augment.composition import engaged
    from adaptflight.controllers.augment.kernel import KIND_BASELINE, KIND_L1, KIND_MRAC
    from adaptflight.sim import _six_dof_loop as kern

    plan = six_dof_plan(loop) if plan is None else plan
    if isinstance(plan, NotCovered):
        raise ParameterError(f"loop: not covered by the compiled 6-DOF path ({plan.reason})")
    pos, aug = plan["position"], plan["augmented"]
    run_ids = list(range(n_runs)) if run_ids is None else list(run_ids)
    ts, n_ticks = config.ts, config.n_ticks
    t = np.arange(n_ticks) * ts
    r_all = reference_array(loop, t, n_runs)
    if r_all.shape[2] != 4:
        raise ParameterError(describe("reference(t)", "four channels [N, E, D, psi]",
                                      r_all.shape[2]))  # fmt: skip
    events = event_ticks(loop.events, config.controller_rate, n_ticks)
    plant = loop.plant
    ps = plant.init(n_runs, ts, config.substeps)
    seg_tick, seg, spin, g = _segments(loop, ps, events, n_runs)
    X = np.ascontiguousarray(ps["x"], float).copy()
    nx, m = X.shape[1], spin.size
    om_lim = np.array([float(plant.omega_min),
                       -1.0 if plant.omega_max is None else float(plant.omega_max)])  # fmt: skip
    # measurement noise: each run's stream drawn in the engine's blocks
    std = np.broadcast_to(np.asarray(loop.measurement.noise_std, float), (12,))
    noisy = bool(np.any(std > 0))
    noise = np.zeros((1, 1, 12))
    if noisy:
        if seed is None:
            seed = int(np.random.SeedSequence().entropy % (2**63))
        check_memory(n_runs * n_ticks * 12 * 8, "the measurement noise")
        gens = run_streams(seed, run_ids)
        noise = np.empty((n_runs, n_ticks, 12))
        for k0 in range(0, n_ticks, NOISE_BLOCK):
            mb = min(NOISE_BLOCK, n_ticks - k0)
            noise[:, k0 : k0 + mb] = np.stack([gg.standard_normal((mb, 12)) for gg in gens]) * std
    delays = np.broadcast_to(
        np.asarray(loop.command.delay_samples)
        + np.asarray(loop.command.extra_delay_samples, dtype=np.int64),
        (n_runs,),
    ).astype(np.int64)
    sat = -1.0 if loop.command.saturation is None else float(loop.command.saturation)
    loops = pos.loops
    att = pos.attitude
    outer, inner, _ = att.blocks
    ctrl_args = (
        np.asarray(loops.k_pos, float), loops.velocity_pid.kernel_rows(3), float(loops.mass),
        float(loops.g), float(loops.tilt_max), outer.kernel_rows(3), inner.kernel_rows(3),
        np.asarray(att.angle_index, np.int64), np.asarray(att.rate_index, np.int64),
    )  # fmt: skip
    on = np.ones(n_ticks)
    am_n, am_a, am_on = 0, 0.0, False
    if aug is None:
        kind, kind_names = KIND_BASELINE, []
        S = np.zeros((3, 12))
        ad_args = (np.ones(3, np.int64), np.full(3, ts), 0, 0, np.zeros((3, 1)),
                   np.zeros((3, 1)), np.zeros((3, 0)))  # fmt: skip
    else:
        cp = plan["parts"]  # the CompiledAxisWise of the augmentation
        p = cp.packed
        kind = p["kind"]
        S = plan["S"]
        if aug.engage is not None:
            on = np.array([engaged(aug.engage, tk) for tk in t])
        if aug.input_model is not None:
            am_n, am_a, am_on = int(aug.input_model.delay_samples), aug.input_model.lag_factor, True
        ad_args = (p["n_sub"], p["h"], p["N"], p["nd"], p["prm"], p["gains"], p["st0"])
        if kind == KIND_L1:
            kind_names = [("omega", 3), ("lambda", 3), ("theta", 3), ("sigma", 3)]
        elif kind == KIND_MRAC:
            kind_names = [("theta", 3 * p["N"]), ("lambda", 3)]
        else:
            kind_names = [("zeta", 3)]
    layout = _signal_layout(aug, kind_names)
    keep = None if config.log is None else set(config.log)
    col = np.full(kern.N_SIG, -1, dtype=np.int64)
    W, kept = 0, []
    for name, sid, w in layout:
        w = nx if w < 0 else w
        if keep is None or name in keep:
            col[sid] = W
            kept.append((name, W, w))
            W += w
    n_log = (n_ticks + config.log_every - 1) // config.log_every if kept else 0
    check_memory(n_runs * n_log * W * 8, f"the logs ({W} channels)")
    log = np.zeros((n_runs, n_log, max(W, 1)))
    status = np.zeros(n_runs, dtype=np.int64)
    failed_at = np.full(n_runs, np.nan)
    args = (
        seg_tick, seg["mass"], seg["inertia"], seg["damping"], seg["kt"], seg["kq"], seg["tau"],
        seg["xy"], np.asarray(spin, float), seg["eff"], g, seg["aero"], seg["pay"],
        seg["chi_inv"], seg["stuck"], seg["d"], om_lim, float(ps["h"]), int(ps["substeps"]),
        X, np.zeros_like(X), np.zeros((n_runs, m)), np.zeros((n_runs, 3)),
        r_all, noise, noisy, delays, int(delays.max(initial=0)), sat, int(config.log_every),
        float(config.divergence_limit), float(ts), *ctrl_args,
        kind, S, am_n, float(am_a), am_on, on, *ad_args, col, log, status, failed_at,
    )  # fmt: skip
    kern.six_dof_loop(*kernel_args(args))  # one compiled signature; outputs filled in place
    signals = {name: log[:, :, c : c + w] for name, c, w in kept}
    return compiled_result(config, t, signals, status, failed_at, {}, seed, run_ids,
                           compiled_parts=0)  # fmt: skip


def _run(loop, config, plan, *, n_runs, run_ids, seed, metrics):
    return simulate_six_dof(loop, config, n_runs=n_runs, run_ids=run_ids, seed=seed, plan=plan)


#: The compiled full-vehicle loop as the execution path the engine asks after the linear one.
SIX_DOF = FunctionPath("six-dof", six_dof_plan, _run)
