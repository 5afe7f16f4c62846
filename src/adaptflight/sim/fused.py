"""The compiled path of the engine for the LTI family of loops (issue 15, first part).

:func:`fused_reason` says whether a loop can run compiled (``None``) or why not;
:func:`simulate_fused` runs it and returns the same :class:`SimResult` as the generic path (the
same signals, status and failure times; agreement to round-off is tested on every DC-8 case).

Covered: :class:`~adaptflight.plants.LTIPlant` with ``psi(x) = x``, a single input and no events;
a :class:`~adaptflight.controllers.LinearBaseline` alone or ``Augmented`` with an
:class:`~adaptflight.controllers.AugmentedL1` (corrected sign) or an
:class:`~adaptflight.controllers.AugmentedMRAC` (affine regressor; constant gains; interval or no
projection; no modification or dead zone), identity ``state_of``, no input model or channels;
a command delay (per run allowed) and saturation; no measurement delay or noise; no online
metrics. Anything else runs on the generic numpy path.
"""

from __future__ import annotations

from importlib.metadata import version

import numpy as np

from adaptflight.errors import ParameterError
from adaptflight.signals.events import event_ticks
from adaptflight.sim.result import STATUS_DIVERGED, STATUS_NONFINITE, STATUS_OK, SimResult

__all__ = ["fused_reason", "numba_available", "simulate_fused"]


def numba_available() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _parts(loop):
    from adaptflight.controllers import Augmented, AugmentedL1, AugmentedMRAC, LinearBaseline
    from adaptflight.controllers.augment._common import _identity
    from adaptflight.plants import LTIPlant

    plant, ctrl = loop.plant, loop.controller
    if not isinstance(plant, LTIPlant):
        return "the plant is not an LTIPlant"
    if plant.psi is not None or plant.n_inputs != 1:
        return "the LTIPlant has a nonlinear regressor or several inputs"
    if loop.events:
        return "the loop has events"
    m = loop.measurement
    if np.any(np.asarray(m.delay_samples) != 0) or np.any(np.asarray(m.noise_std) != 0):
        return "the measurement has a delay or noise"
    sat = loop.command.saturation
    if sat is not None and np.ndim(sat) != 0:
        return "the saturation is not a scalar"
    if isinstance(ctrl, LinearBaseline):
        return ctrl, None
    if not isinstance(ctrl, Augmented) or not isinstance(ctrl.baseline, LinearBaseline):
        return "the controller is not a LinearBaseline, alone or augmented"
    if ctrl.state_of is not _identity or ctrl.input_model is not None or ctrl.channels:
        return "the augmentation has a state map, an input model or channels"
    ad = ctrl.adaptive
    if isinstance(ad, AugmentedL1):
        if ad.sign != "corrected":
            return "AugmentedL1.sign is 'printed'"
        return ctrl.baseline, ad
    if isinstance(ad, AugmentedMRAC):
        return ctrl.baseline, ad
    return f"the adaptive part {type(ad).__name__} has no compiled step"


def fused_reason(loop, metrics=(), keep_state: bool = False) -> str | None:
    """``None`` if :func:`simulate_fused` covers the loop, else the reason it does not."""
    if not numba_available():
        return "numba is not installed"
    if metrics:
        return "online metrics are requested"
    if keep_state:
        return "keep_state is requested"
    got = _parts(loop)
    if isinstance(got, str):
        return got
    _, ad = got
    if ad is not None:
        try:
            _law_fields(ad)
        except ParameterError as exc:
            return str(exc)
    return None


def _law_fields(ad) -> dict:
    """The parameter fields of the adaptive part (the layout the C module is generated from)."""
    from adaptflight.codegen.blocks import block_of

    b = block_of(ad, for_export=False)
    f = {fd.name: np.asarray(fd.values, float) for fd in b.params}
    unsupported = [k for k in f if k.split("_", 1)[-1].startswith(("dz", "sig", "tm2"))]
    if any(k.endswith("_G") for k in f) or unsupported:
        raise ParameterError(
            "the law has a modification, a dead zone, a gain matrix or a ball projection"
        )
    return f


def _law_args(f: dict, pfx: str, N: int):
    g = f[f"{pfx}g"]
    g = np.full(N, g[0]) if g.size == 1 else g
    if f"{pfx}c" in f:
        return (g, f[f"{pfx}c"], f[f"{pfx}tm"], f[f"{pfx}lo"], f[f"{pfx}hi"], f[f"{pfx}inner"],
                f[f"{pfx}eps"], True)  # fmt: skip
    z = np.zeros(N)
    return g, z, z, z, z, z, np.ones(1), False


def simulate_fused(loop, config, n_runs: int = 1, run_ids=None) -> SimResult:
    """Run ``loop`` with the compiled kernel (see the module docstring for what is covered)."""
    from adaptflight.controllers import AugmentedL1
    from adaptflight.sim import _lti_kernel as kern
    from adaptflight.sim.engine import _reference, check_memory

    got = _parts(loop)
    if isinstance(got, str):
        raise ParameterError(f"loop: not covered by the compiled path ({got})")
    base, ad = got
    run_ids = list(range(n_runs)) if run_ids is None else list(run_ids)
    ts, n_ticks = config.ts, config.n_ticks
    t = np.arange(n_ticks) * ts
    r_all = _reference(loop, t, n_runs)
    event_ticks(loop.events, config.controller_rate, n_ticks)
    ps = loop.plant.init(n_runs, ts, config.substeps)
    PhiT, GamT = ps["PhiT"], ps["GamT"]
    if ps["shared"]:
        PhiT, GamT = PhiT[None], GamT[None]
    Cy = loop.plant._mats[2]
    n, q = PhiT.shape[1], GamT.shape[1] - 1
    bPhi, bGam, bC, bD = base._f._mats
    delays = np.broadcast_to(
        np.asarray(loop.command.delay_samples)
        + np.asarray(loop.command.extra_delay_samples, dtype=np.int64),
        (n_runs,),
    ).astype(np.int64)
    sat = -1.0 if loop.command.saturation is None else float(loop.command.saturation)
    from adaptflight.controllers.augment.composition import engaged

    on = (
        np.array([float(engaged(loop.controller.engage, tk)) for tk in t])
        if ad
        else np.ones(n_ticks)
    )
    nil, nil2 = np.zeros(1), np.zeros((1, 1))
    law_nil = (np.zeros(1),) * 6 + (np.ones(1), False)
    names = [("y", Cy.shape[0]), ("y_meas", Cy.shape[0]), ("r", r_all.shape[2]), ("u", 1),
             ("u_applied", 1), ("x", n), ("d", q)]  # fmt: skip
    implicit, GB, c1 = False, np.zeros(n), 0.0
    if ad is None:
        kind, n_sub, h, N = kern.KIND_BASELINE, 1, ts, 0
        pred = (nil2, nil2, nil, nil2, nil, nil2, nil, 1.0)
        l_args, m_args = law_nil, law_nil
        p0, lam0, K, a_c, mode_c, Dphi, Dgam, Dc = nil, 0.0, 0.0, 0.0, False, nil2, nil, nil
    else:
        f = _law_fields(ad)
        pred_f = (f["Phi"], f["Gam"], f["B"], f["L"], f["PB"])
        if isinstance(ad, AugmentedL1):
            N = n + 3
            kind, n_sub, h = kern.KIND_L1, ad.law_substeps, ad.law_ts
            pred = (*pred_f, nil2, nil, 1.0)
            l_args, m_args = _law_args(f, "pl_", N), law_nil
            p0, lam0 = ad._m["p0"].astype(float), 0.0
            K, a_c, mode_c = float(ad.K), float(f["a"][0]), ad.mode == "C"
            Dphi, Dgam, Dc = f["Dphi"], f["Dgam"], f["Dc"]
            implicit = ad.law_integrator == "implicit"
            GB = f["Gam"] @ f["B"]
            c1 = float(f["PB"] @ GB)
            names += [("x_hat", n), ("e", n), ("omega", 1), ("lambda", 1), ("theta", n),
                      ("sigma", 1)]  # fmt: skip
        else:
            M, c = f["M"], f["c"]
            N = M.shape[0]
            kind, n_sub, h = kern.KIND_MRAC, ad.law_substeps, ad.law_ts
            pred = (*pred_f, M, c, float(f["sgn"][0]))
            l_args, m_args = _law_args(f, "tl_", N), _law_args(f, "ll_", 1)
            p0, lam0 = ad._m["th0"][:, 0].astype(float), float(ad.lambda0)
            K, a_c, mode_c, Dphi, Dgam, Dc = 0.0, 0.0, False, nil2, nil, nil
            names += [("x_hat", n), ("e", n), ("theta", N), ("lambda", 1)]
        names += [("u_b", 1), ("u_a", 1)]
    if config.log is not None:
        keep = set(config.log)
    else:
        keep = None
    W = sum(w for _, w in names)
    n_log = (n_ticks + config.log_every - 1) // config.log_every
    check_memory(n_runs * n_log * W * 8, f"the logs ({W} channels)")
    log = np.zeros((n_runs, n_log, W))
    status = np.zeros(n_runs, dtype=np.int64)
    failed_at = np.full(n_runs, np.nan)
    kern.lti_loop(
        np.ascontiguousarray(PhiT), np.ascontiguousarray(GamT), np.ascontiguousarray(ps["x"]),
        np.ascontiguousarray(Cy), np.ascontiguousarray(r_all), on, delays, sat,
        int(config.log_every), float(config.divergence_limit),
        bPhi, bGam, np.atleast_2d(bC), np.atleast_2d(bD), base._C,
        kind, int(n_sub), float(h), *pred, *l_args, *m_args,
        p0, lam0, K, a_c, mode_c, np.atleast_2d(Dphi), np.ravel(Dgam), np.ravel(Dc),
        implicit, GB, c1, log, status, failed_at, float(ts),
    )  # fmt: skip
    signals, c = {}, 0
    for name, w in names:
        if keep is None or name in keep:
            signals[name] = log[:, :, c : c + w]
        c += w
    codes = np.array([STATUS_OK, STATUS_DIVERGED, STATUS_NONFINITE])
    meta = {
        "config": config,
        "seed": None,
        "run_ids": run_ids,
        "n_runs": n_runs,
        "engine": "compiled",
        "versions": {"adaptflight": version("adaptflight"), "numpy": np.__version__},
    }
    return SimResult(
        t=t[:: config.log_every],
        signals=signals,
        status=codes[status].astype(str),
        failed_at=failed_at,
        metrics={},
        metadata=meta,
    )
