"""Benchmarks of the quadrotor adaptive augmentation (issue 6): time-delay margins in one
batch, the MRAC gain grid."""

from __future__ import annotations

import time

import numpy as np

from benchmarks.common import best_of


def bench_quadrotor_adaptive():
    import math

    from adaptflight.analysis.delay_margin import simulated_delay_margin
    from adaptflight.analysis.tuning import grid_search
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios import vehicle
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
    from adaptflight.scenarios.pitch_tuning import disturbance_evaluator, thesis_gain_axes
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, SimConfig

    ctrl = pitch_controller(PitchDesign(scheme="mrac"), prefilter=False)

    def loop(case):
        return Loop(
            plant=PitchAxisPlant(params=vehicle(case)),
            controller=ctrl,
            reference=Step(amplitude=math.radians(10)),
        )

    cfg = SimConfig(t_end=40.0)

    def both():
        return [
            simulated_delay_margin(loop(c), cfg, max_extra_samples=20, subdivide=2).margin
            for c in ("nominal", "worst")
        ]

    t_tdm, margins = best_of(both, repeat=3)

    def one_at_a_time():  # 21 candidates x 2 cases, each its own simulation
        from dataclasses import replace

        from adaptflight.sim import CommandPath, HeldController, simulate

        for c in ("nominal", "worst"):
            for n in range(21):
                lp = replace(
                    loop(c),
                    controller=HeldController(ctrl, 2),
                    command=CommandPath(delay_samples=2, extra_delay_samples=n),
                )
                simulate(lp, replace(cfg, controller_rate=200, log=("y",)))

    t_seq, _ = best_of(one_at_a_time, repeat=1)
    print(
        f"MRAC time-delay margin, nominal + worst, 21 delays (5 ms) x 40 s: {t_tdm:.2f} s "
        f"(target < 10 s), margins {margins}; one simulation per delay: {t_seq:.2f} s, ratio "
        f"{t_seq / t_tdm:.1f}x"
    )
    ev = disturbance_evaluator("S4")
    t0 = time.perf_counter()
    res = grid_search(ev, thesis_gain_axes("mrac"), "e_inf", progress=True)
    t_grid = time.perf_counter() - t0
    pts = {k: np.full(1, 1.0) for k in ("g1", "g2", "g3", "g4")}
    t_single, _ = best_of(lambda: [ev(pts) for _ in range(20)], repeat=1)
    est = t_single / 20 * res.points["g1"].size
    print(
        f"MRAC gain grid, 10^4 points, S4 worst case, 20 s: {t_grid:.1f} s (target < 600 s), "
        f"best {res.best} sup|e| {res.best_value:.4f} rad/s; single runs: {est:.0f} s "
        f"(extrapolated from 20), ratio {est / t_grid:.1f}x"
    )
