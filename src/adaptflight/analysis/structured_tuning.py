"""Structured H-infinity tuning of the baseline cascade (thesis Sec. 12.2, ref. [24]).

The thesis's PID/PD gains (Tables 12.2, 12.3) were tuned "using the H-infinity technique" of its
ref. [24]; the requirements and weights are not given (spec part 4 Sec. 6.3). This module tunes
the same fixed structure -- per axis a rate PID ``K_P + K_I/s + K_D s/(T_f s + 1)`` and an angle
PD ``K_P + K_D s/(T_f s + 1)``, ``T_f = t_s`` -- for mixed-sensitivity weights the user states::

    gamma = max_w max( |W_S S|, |W_T T|, |W_U R S| )  ->  min over the gains,  S = 1/(1 + L),
    T = L/(1 + L)

on the loops of :func:`adaptflight.analysis.loops.axis_loops` (the exact loop delay, the motor
lag and the rate-axis model), the inner loop first, then the outer loop around the tuned inner
one. Internal stability is required: the closed loop with a 3rd-order Pade of the delay
(the thesis's, Sec. 12.3) must be stable, else the candidate is rejected. The minimisation is a
differential evolution over the log-gains (scipy; seeded, so the result is reproducible)
polished by Nelder-Mead: nonsmooth and nonconvex, as fixed-structure H-infinity is; it finds a
good local optimum, not a certified global one.

:func:`thesis_weights` gives weights inferred from the thesis's own loops (its integral action
and its gain crossovers, Tables 12.4 / 12.5); they are our inference [A], not the thesis's
weights. docs/reproduction.md compares the tuned gains with Tables 12.2 / 12.3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight._lazy import control
from adaptflight.analysis.loops import axis_loops
from adaptflight.controllers.baseline.gains import THESIS_INNER_GAINS, THESIS_OUTER_GAINS, PIDGains
from adaptflight.errors import ParameterError, describe
from adaptflight.lti import Margins, as_tf_siso, loop_margins
from adaptflight.plants.quadrotor.params import QuadrotorParams

__all__ = [
    "LoopWeights",
    "StructuredTuning",
    "performance_weight",
    "robustness_weight",
    "thesis_weights",
    "tune_axis",
]

_W = np.logspace(-2, 3.5, 160)  # rad/s: the frequency grid of the norms


def performance_weight(w_b: float, peak: float = 2.0, low: float = 1e-4):
    """``W_S(s) = (s/peak + w_b)/(s + w_b low)``: ``|S| < 1/|W_S|`` asks for ``|S| <= low`` at
    low frequency (integral action), a bandwidth ``w_b`` (rad/s) and ``|S| <= peak`` above."""
    return _tf([1.0 / peak, w_b], [1.0, w_b * low])


def robustness_weight(w_t: float, peak: float = 2.0, high: float = 1e-2):
    """``W_T(s) = (s + w_t/peak)/(high s + w_t)``: ``|T|`` below ``peak`` up to ``w_t`` (rad/s)
    and rolling off at 20 dB/decade above it, down to ``high``."""
    return _tf([1.0, w_t / peak], [high, w_t])


def _tf(num, den):
    for v in (*num, *den):
        if not (np.isfinite(v) and v >= 0):
            raise ParameterError(describe("weight coefficient", "a finite number >= 0", v))
    return control.tf(num, den)


@dataclass(frozen=True)
class LoopWeights:
    """Mixed-sensitivity weights of one loop: transfer functions ``W_S``, ``W_T`` and a constant
    (or transfer function) ``W_U`` on the controller's output ``R S``."""

    w_s: object
    w_t: object
    w_u: object = 0.0

    def gains(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        out = []
        for w in (self.w_s, self.w_t, self.w_u):
            if np.isscalar(w):
                out.append(np.full(s.shape, float(w)))
            else:
                num, den = as_tf_siso(w)
                out.append(np.abs(np.polyval(num, s) / np.polyval(den, s)))
        return tuple(out)


def thesis_weights(params: QuadrotorParams, axis: str) -> tuple[LoopWeights, LoopWeights]:
    """Weights inferred from the thesis's loops [A] (the thesis gives none).

    Performance: ``W_S`` of bandwidth ``w_i``, the integrator gain of the thesis's own loop
    (``lim w |L(jw)|`` as ``w -> 0``: 6.61 rad/s inner and 1.61 rad/s outer on x and y), so
    that ``|S| ~ s/w_i`` below crossover is what the thesis's integral action delivers, with a
    peak of 1.6 (4 dB). Robustness: ``W_T`` rolling ``T`` off from three times the thesis's gain
    crossover (Tables 12.4 / 12.5: 20.4 / 1.51 rad/s on x and y, 2.65 / 1.29 on z), peak 1.6.
    Control: ``W_U = 1e-3``.
    """
    loops = axis_loops(params, axis)
    w = 1e-5
    wi = float(w * abs(loops.inner(np.array([1j * w])))[0])
    wo = float(w * abs(loops.outer(np.array([1j * w])))[0])
    gi, go = {"x": (20.4, 1.51), "y": (20.4, 1.51), "z": (2.65, 1.29)}[axis]
    inner = LoopWeights(performance_weight(wi, 1.6), robustness_weight(3 * gi, 1.6), 1e-3)
    outer = LoopWeights(performance_weight(wo, 1.6), robustness_weight(3 * go, 1.6), 1e-3)
    return inner, outer


@dataclass(frozen=True)
class StructuredTuning:
    """Tuned gains of one axis with their achieved ``gamma`` and margins, beside the thesis's."""

    axis: str
    inner: PIDGains
    outer: PIDGains
    gamma_inner: float
    gamma_outer: float
    margins_inner: Margins
    margins_outer: Margins
    gamma_thesis: tuple[float, float]


def _pade_stable(L_rational, delay: float) -> bool:
    num, den = control.pade(delay, 3) if delay > 0 else ([1.0], [1.0])
    L = control.tf(L_rational) * control.tf(num, den)
    n, d = as_tf_siso(L)
    m = max(len(n), len(d))
    poly = np.pad(d, (m - len(d), 0)) + np.pad(n, (m - len(n), 0))
    return bool(np.all(np.roots(poly).real < 0))


def _gamma(Lw: np.ndarray, Rw: np.ndarray, weights: LoopWeights, s: np.ndarray) -> float:
    S = 1.0 / (1.0 + Lw)
    T = Lw * S
    ws, wt, wu = weights.gains(s)
    return float(np.max(np.maximum(np.maximum(ws * np.abs(S), wt * np.abs(T)),
                                   wu * np.abs(Rw * S))))  # fmt: skip


def _inner_cost(params, axis, weights, ts):
    s = 1j * _W

    def cost(logk):
        kp, ki, kd = 10.0**logk
        g = PIDGains(k_p=kp, k_i=ki, k_d=kd, t_f=ts)
        loops = axis_loops(params, axis, inner_gains=g)
        if not _pade_stable(loops.inner_rational, loops.loop_delay):
            return 1e6
        rn, rd = as_tf_siso(g.transfer_function())
        return _gamma(loops.inner(s), np.polyval(rn, s) / np.polyval(rd, s), weights, s)

    return cost


def _outer_cost(params, axis, inner: PIDGains, weights, ts):
    s = 1j * _W

    def cost(logk):
        kp, kd = 10.0**logk
        g = PIDGains(k_p=kp, k_i=0.0, k_d=kd, t_f=ts)
        loops = axis_loops(params, axis, inner_gains=inner, outer_gains=g)
        Lw = loops.outer(s)
        # the outer loop is stable if its Nyquist plot does not encircle -1: the open loop is
        # stable (stable inner loop, an integrator), so check the phase-crossing gain < 1
        m = loop_margins(loops.outer, omega_range=(1e-3, 1e4))
        if not (m.gain_margin > 1.0 and m.phase_margin_deg > 0):
            return 1e6
        rn, rd = as_tf_siso(g.transfer_function())
        return _gamma(Lw, np.polyval(rn, s) / np.polyval(rd, s), weights, s)

    return cost


def _minimise(cost, x0, span: float, seed: int):
    from scipy.optimize import differential_evolution, minimize

    bounds = [(v - span, v + span) for v in x0]
    de = differential_evolution(cost, bounds, seed=seed, tol=1e-8, maxiter=40, popsize=10,
                                polish=False, x0=np.asarray(x0))  # fmt: skip
    nm = minimize(cost, de.x, method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-9})
    return (nm.x, float(nm.fun)) if nm.fun <= de.fun else (de.x, float(de.fun))


def tune_axis(
    params: QuadrotorParams,
    axis: str,
    weights: tuple[LoopWeights, LoopWeights] | None = None,
    *,
    span: float = 1.5,
    seed: int = 0,
) -> StructuredTuning:
    """Tune the rate PID and the angle PD of ``axis`` for ``weights`` (default
    :func:`thesis_weights`), the search within ``span`` decades of the thesis's gains.

    Returns the gains, the achieved ``gamma`` of each loop (<= 1: every weighted bound met), the
    margins, and the ``gamma`` of the thesis's own gains under the same weights.
    """
    if axis not in ("x", "y", "z"):
        raise ParameterError(describe("axis", "one of 'x', 'y', 'z'", axis))
    if not (np.isfinite(span) and 0 < span <= 4):
        raise ParameterError(describe("span", "in (0, 4] decades", span))
    w_in, w_out = thesis_weights(params, axis) if weights is None else weights
    ts = params.ts
    ti, to = THESIS_INNER_GAINS[axis], THESIS_OUTER_GAINS[axis]
    ci = _inner_cost(params, axis, w_in, ts)
    xi, gi = _minimise(ci, np.log10([ti.k_p, ti.k_i, ti.k_d]), span, seed)
    kp, ki, kd = (float(v) for v in 10.0**xi)
    inner = PIDGains(k_p=kp, k_i=ki, k_d=kd, t_f=ts)
    co = _outer_cost(params, axis, inner, w_out, ts)
    xo, go = _minimise(co, np.log10([to.k_p, max(to.k_d, 1e-4)]), span, seed)
    kp, kd = (float(v) for v in 10.0**xo)
    outer = PIDGains(k_p=kp, k_i=0.0, k_d=kd, t_f=ts)
    loops = axis_loops(params, axis, inner_gains=inner, outer_gains=outer)
    m_in = loop_margins(loops.inner_rational, delay=loops.loop_delay)
    m_out = loop_margins(loops.outer, omega_range=(1e-3, 1e4))
    thesis = (
        ci(np.log10([ti.k_p, ti.k_i, ti.k_d])),
        _outer_cost(params, axis, ti, w_out, ts)(np.log10([to.k_p, max(to.k_d, 1e-4)])),
    )
    return StructuredTuning(axis, inner, outer, gi, go, m_in, m_out, thesis)
