"""Frozen-estimate analysis of the sampled adaptive loop.

At any instant of a run, freeze the adaptive estimates: what remains (plant, command and
measurement delays, the baseline's and the augmentation's other states) is a discrete-time LTI
closed loop. :func:`frozen_loop` builds it by linearising the engine's own tick map (the same
plant, controller and delay lines, one run) around the run's state, with the estimates held, and
reports its poles and the margins of the loop broken at the plant input: gain, phase and delay
margins (``lti.loop_margins``, exact for the sampled loop: ``L(e^{j w ts})``) and disk margins
(python-control's ``disk_margins``).

Delay lines are ring buffers; they enter the linear state in canonical order (the last ``n``
inputs, newest first), which makes the tick map time-invariant.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe
from adaptflight.lti.discrete import DelayLine, saturate
from adaptflight.lti.margins import Margins, loop_margins

__all__ = ["FrozenLoop", "frozen_at", "frozen_loop"]


@dataclass(frozen=True)
class FrozenLoop:
    """The discrete LTI loop with frozen estimates, opened at the plant input: ``z+ = A z + B w``,
    ``v = C z`` (``w`` the plant input, ``v`` what the controller path delivers there); closing it
    is ``w = v``; ``L = -C (zI - A)^-1 B``.

    Attributes
    ----------
    A, B, C : ndarray
    ts : float
        Tick, s.
    margins : Margins
        Of ``L(e^{j w ts})`` (gain, phase, delay margin in s, crossovers in rad/s).
    disk_margin : float
        Symmetric disk margin ``alpha`` (python-control ``disk_margins``, ``skew = 0``).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    ts: float
    margins: Margins
    disk_margin: float

    @property
    def poles(self) -> np.ndarray:
        """Closed-loop poles (z-plane): ``eig(A + B C)`` (the loop closed, ``w = v``)."""
        return np.linalg.eigvals(self.A + self.B @ self.C)

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.poles), initial=0.0) < 1.0)

    def loop_gain(self, w: np.ndarray) -> np.ndarray:
        """``L(e^{j w ts})`` at the frequencies ``w`` (rad/s)."""
        return _loop_at(self.A, self.B, self.C, np.exp(1j * np.asarray(w, float) * self.ts))


def _loop_at(A, B, C, z) -> np.ndarray:
    """``L(z) = -C (zI - A)^-1 B`` at the points ``z`` (any shape), one batched solve."""
    z = np.asarray(z, complex)
    M = z.reshape(-1, 1, 1) * np.eye(A.shape[0]) - A
    return -(C @ np.linalg.solve(M, np.broadcast_to(B, (M.shape[0], *B.shape))))[:, 0, 0].reshape(
        z.shape
    )


def _is_delay(node) -> bool:
    return isinstance(node, dict) and set(node) == {"buf", "k"}


def _is_law(node) -> bool:
    return (
        isinstance(node, dict)
        and isinstance(node.get("theta"), np.ndarray)
        and (node["theta"].ndim == 3)
    )


def _leaves(node, path=(), freeze: bool = True):
    """Dynamic leaves of a controller state: float arrays, delay lines (not frozen laws)."""
    if _is_delay(node):
        yield path, "delay", node
    elif _is_law(node) and freeze:
        return
    elif isinstance(node, dict):
        for k in sorted(node):
            yield from _leaves(node[k], (*path, k), freeze)
    elif isinstance(node, np.ndarray) and np.issubdtype(node.dtype, np.floating):
        yield path, "array", node


def _get(root, path):
    for k in path:
        root = root[k]
    return root


def _set(root, path, value):
    for k in path[:-1]:
        root = root[k]
    root[path[-1]] = value


def _delay_vec(node) -> np.ndarray:
    buf, k = node["buf"], int(node["k"])
    size = buf.shape[1]
    n = size - 1
    return np.concatenate([buf[0, (k - 1 - j) % size] for j in range(n)]) if n else np.zeros(0)


def _delay_from(node, vec) -> dict:
    buf = np.zeros_like(node["buf"])
    size, w = buf.shape[1], buf.shape[2]
    for j in range(size - 1):
        buf[0, (-1 - j) % size] = vec[j * w : (j + 1) * w]
    return {"buf": buf, "k": 0}


class _Layout:
    """Flat vector <-> the nested states of one run (plant ``x``, controller, delay lines)."""

    def __init__(self, state: dict, freeze: bool = True):
        self.template = state
        self.items = [(("plant", "x"), "array", state["plant"]["x"])]
        for key in ("command", "measurement"):
            self.items.append(((key,), "delay", state[key]))
        for path, kind, node in _leaves(state["controller"], ("controller",), freeze):
            self.items.append((path, kind, node))
        self.sizes = [
            _delay_vec(node).size if kind == "delay" else node.size for _, kind, node in self.items
        ]

    def flatten(self, state) -> np.ndarray:
        parts = []
        for path, kind, _ in self.items:
            node = _get(state, path)
            parts.append(_delay_vec(node) if kind == "delay" else np.ravel(node))
        return np.concatenate(parts) if parts else np.zeros(0)

    def unflatten(self, z: np.ndarray) -> dict:
        st = copy.deepcopy(self.template)
        i = 0
        for (path, kind, node), size in zip(self.items, self.sizes, strict=True):
            v = z[i : i + size]
            i += size
            _set(st, path, _delay_from(node, v) if kind == "delay" else v.reshape(node.shape))
        return st


def frozen_loop(
    loop, config, state: dict, *, rel_step: float = 1e-6, freeze_estimates: bool = True
) -> FrozenLoop:
    """Linearise one tick of ``loop`` (one run) about ``state`` (``SimResult.metadata
    ["final_state"]`` of a ``simulate(..., keep_state=True)``) with the estimates frozen.

    With ``freeze_estimates=False`` the estimates stay states of the linearisation (the adaptive
    loop linearised about the operating point: the laws act as extra dynamics, e.g. the sigma
    law as an integral action on the prediction error).

    The engine's tick, exactly: measure (measurement delay), controller step, saturation,
    command delay, plant advance; central differences of relative step ``rel_step`` (the map is
    affine once the estimates are frozen and no saturation is active, so they are exact to
    round-off).
    """
    plant, ctrl = loop.plant, loop.controller
    if getattr(plant, "n_inputs", 1) != 1:
        raise ParameterError(describe("loop.plant", "single-input (the loop is broken there)",
                                      plant))  # fmt: skip
    cmd = DelayLine(loop.command.delay_samples + int(np.max(loop.command.extra_delay_samples)),
                    plant.n_inputs)  # fmt: skip
    meas = DelayLine(loop.measurement.delay_samples, plant.n_outputs)
    lay = _Layout(state, freeze_estimates)
    t = state["k"] * config.ts
    r = np.atleast_1d(np.asarray(state["r"], float)).reshape(1, -1)
    d = state["d"][:1]

    u_op = [None]  # the plant input at the operating point: the loop is opened there

    def tick(z, w):
        st = lay.unflatten(z)
        ps = st["plant"]
        y = plant.output(ps)
        meas_state, y_m = meas.step(st["measurement"], y)
        cs, u, _ = ctrl.step(st["controller"], t, r, y_m)
        u_sat = saturate(u, loop.command.saturation)
        cmd_state, u_app = cmd.step(st["command"], u_sat)
        if u_op[0] is None:
            u_op[0] = u_app.copy()
        # open loop: the plant gets the operating-point input plus w, not the controller's
        new = dict(st, plant=plant.advance(ps, u_op[0] + w, d), controller=cs,
                   command=cmd_state, measurement=meas_state)  # fmt: skip
        if freeze_estimates:  # the frozen estimates stay as they were
            for path, _kind, _node in _frozen_paths(st["controller"], ("controller",)):
                _set(new, path, _get(st, path))
        return lay.flatten(new), u_app[0, 0]

    z0 = lay.flatten(state)
    tick(z0, 0.0)  # fixes the operating-point input
    n = z0.size
    A = np.zeros((n, n))
    C = np.zeros((1, n))
    for i in range(n):
        h = rel_step * max(1.0, abs(z0[i]))
        zp, zm = z0.copy(), z0.copy()
        zp[i] += h
        zm[i] -= h
        fp, vp = tick(zp, 0.0)
        fm, vm = tick(zm, 0.0)
        A[:, i] = (fp - fm) / (2 * h)
        C[0, i] = (vp - vm) / (2 * h)
    fp, _ = tick(z0, rel_step)
    fm, _ = tick(z0, -rel_step)
    B = ((fp - fm) / (2 * rel_step))[:, None]
    A, B, C = _drop_constants(A, B, C)
    ts = config.ts

    margins = loop_margins(
        lambda s: _loop_at(A, B, C, np.exp(np.asarray(s) * ts)),
        omega_range=(1e-2, 0.999 * math.pi / ts),
    )
    return FrozenLoop(A, B, C, ts, margins, _disk_margin(A, B, C, ts))


def _drop_constants(A, B, C):
    """Remove states that never move (``z_i+ = z_i`` with no input: a PID's unused integrator, a
    started flag): they are constant offsets of the affine map, not modes of the loop (their
    eigenvalue 1 is not an instability)."""
    n = A.shape[0]
    keep = []
    for i in range(n):
        e = np.zeros(n)
        e[i] = 1.0
        if not (np.array_equal(A[i], e) and B[i, 0] == 0):
            keep.append(i)
    k = np.array(keep, int)
    return A[np.ix_(k, k)], B[k], C[:, k]


def _frozen_paths(node, path):
    if _is_law(node):
        yield path, "law", node
    elif isinstance(node, dict) and not _is_delay(node):
        for k in sorted(node):
            yield from _frozen_paths(node[k], (*path, k))


def _disk_margin(A, B, C, ts) -> float:
    """Symmetric disk margin of ``L = -C (zI - A)^-1 B`` (python-control ``disk_margins``)."""
    from adaptflight._lazy import control

    L = -control.ss(A, B, C, np.zeros((1, 1)), ts)
    w = np.logspace(-2, math.log10(0.999 * math.pi / ts), 2000)
    try:
        dm = control.disk_margins(L, w, skew=0.0)
    except Exception:  # noqa: BLE001 - an unusable loop has no disk margin
        return float("nan")
    return float(np.min(np.atleast_1d(dm[0])))


def frozen_at(loop, config, *, seed: int | None = None, freeze_estimates: bool = True):
    """Simulate ``loop`` (one run) over ``config`` and freeze its estimates at the end (or, with
    ``freeze_estimates=False``, linearise the adaptive loop there)."""
    from adaptflight.sim import simulate

    res = simulate(loop, config, n_runs=1, seed=seed, keep_state=True)
    if res.status[0] != "ok":
        raise ParameterError(describe("run", "ok at the freezing time", res.status[0]))
    return frozen_loop(loop, config, res.metadata["final_state"], freeze_estimates=freeze_estimates)
