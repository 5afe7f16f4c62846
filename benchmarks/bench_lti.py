"""Benchmarks of the LTI tools (issue 2): l1_norm vs a fixed-grid trapezoid, a 500-point K
sweep, vectorised margins vs python-control's stability_margins."""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg as sla

from adaptflight.lti import l1_norm, l1_norm_info, loop_margins_batch
from benchmarks.common import best_of, record


def ten_state_system(seed=0):
    np.random.seed(seed)  # noqa: NPY002 (control.rss draws from the global generator)
    while True:
        sys = control.rss(10, 1, 1, strictly_proper=True)
        if np.max(np.linalg.eigvals(sys.A).real) < -0.05:
            return sys


def trapezoid_l1(sys, t_end, n):
    """Fixed-grid reference: |C e^{At} B| sampled on n points of [0, t_end], trapezoid rule."""
    A, B, C = sys.A, sys.B[:, 0], sys.C[0]
    h = t_end / (n - 1)
    Phi = sla.expm(A * h)
    x = B.copy()
    g = np.empty(n)
    for k in range(n):
        g[k] = C @ x
        x = Phi @ x
    return h * (np.abs(g).sum() - 0.5 * (abs(g[0]) + abs(g[-1])))


def bench_lti():
    """L1 norms, the K sweep and vectorised margins (issue 2)."""
    sys = ten_state_system()
    t_l1, info = best_of(lambda: l1_norm_info(sys, rtol=1e-6))
    ref = l1_norm_info(sys, rtol=1e-12).value
    t_end = info.t_end
    # fixed-grid trapezoid with the step that reaches the same accuracy
    n = 1000
    while abs(trapezoid_l1(sys, t_end, n) - ref) > 1e-6 * ref and n < 5_000_000:
        n *= 2
    t_trap, _ = best_of(lambda: trapezoid_l1(sys, t_end, n), repeat=3)
    print(
        f"l1_norm, 10-state SISO, rtol 1e-6: {t_l1 * 1e3:.2f} ms (target < 20 ms); "
        f"error {abs(info.value - ref) / ref:.1e}; fixed-grid trapezoid at equal accuracy "
        f"({n} points): {t_trap * 1e3:.1f} ms, ratio {t_trap / t_l1:.1f}x"
    )
    record("l1_norm, 10 states, rtol 1e-6", t_l1, f"fixed-grid trapezoid, {n} points", t_trap,
           "<= 2 ms")  # fmt: skip

    # 500-point sweep of the L1 filter bandwidth of C(s) = K/(s + K) in a loop with a plant.
    K = np.linspace(1, 500, 500)
    plant = control.tf([1], [1, 1.4, 1])

    def sweep():
        return [l1_norm(control.feedback(plant * control.tf([k], [1, k]), 1)) for k in K]

    t_sweep, vals = best_of(sweep, repeat=1)
    print(
        f"500-point K sweep of ||.||_L1: {t_sweep:.2f} s (target < 10 s); "
        f"{np.isinf(vals).sum()} unstable points"
    )

    rng = np.random.default_rng(1)
    n_loops = 10_000
    poles = rng.uniform(0.5, 30, size=(n_loops, 2))
    k = rng.uniform(5, 100, n_loops)
    den = np.stack([np.polymul([1, 0], np.poly(-p)) for p in poles])
    num = np.zeros_like(den)
    num[:, -1] = k * poles.prod(axis=1)
    delays = rng.uniform(0, 0.03, n_loops)
    t_batch, batch = best_of(lambda: loop_margins_batch((num, den), delay=delays), repeat=1)
    m = 300
    loops = [control.tf(num[i], den[i]) for i in range(m)]
    t_pc, _ = best_of(lambda: [control.stability_margins(L) for L in loops], repeat=1)
    per_pc = t_pc / m
    print(
        f"loop_margins_batch, {n_loops} loops with delay: {t_batch:.2f} s (target < 10 s); "
        f"python-control stability_margins (no delay) {per_pc * 1e3:.2f} ms/loop -> "
        f"{per_pc * n_loops:.1f} s for {n_loops}, ratio {per_pc * n_loops / t_batch:.1f}x"
    )
    assert np.isfinite(batch.phase_margin_deg).all()
