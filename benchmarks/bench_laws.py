"""Benchmarks of the adaptive-law library (issue 4): one law step for 10,000 runs, one
controller step."""

from __future__ import annotations

import time

import numpy as np

from benchmarks.common import best_of


def _controller_step_time(ctrl, plant, ref, t_end=4.0, rate=1000):
    """Mean time of ``ctrl.step`` replayed on the (r, y) of a closed-loop run."""
    from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

    res = simulate(
        Loop(plant=plant, controller=ctrl, reference=ref, command=CommandPath(delay_samples=0)),
        SimConfig(t_end=t_end, controller_rate=rate, plant_rate=rate, log=("r", "y")),
    )
    r, y = res["r"][0], res["y"][0]
    st = ctrl.init(1)
    n = r.shape[0]
    t0 = time.perf_counter()
    for k in range(n):
        st, _, _ = ctrl.step(st, k / rate, r[k : k + 1], y[k : k + 1])
    return (time.perf_counter() - t0) / n


def bench_laws():
    from adaptflight.controllers import DirectMRAC, L1InputGain
    from adaptflight.laws import AdaptiveLaw, BallProjection, SigmaModification
    from adaptflight.plants import LTIPlant

    rng = np.random.default_rng(0)
    n, N = 10_000, 10
    for name, law in (
        ("plain", AdaptiveLaw(gamma=5.0)),
        (
            "projection + sigma-mod",
            AdaptiveLaw(
                gamma=5.0,
                projection=BallProjection(radius=2.0, eps=0.1),
                modifications=(SigmaModification(sigma=0.1),),
            ),
        ),
    ):
        st = law.init(n, np.zeros(N))
        psi = rng.normal(size=(n, N))
        ePB = rng.normal(size=(n, 1))
        t, _ = best_of(
            lambda law=law, st=st, psi=psi, ePB=ePB: law.step(st, 0.01, psi, ePB), repeat=20
        )
        print(f"adaptive-law step, {n} runs x N = {N} ({name}): {t * 1e3:.3f} ms (target < 1 ms)")
    An = np.array([[0.0, 1.0], [-4.0, -2.8]])
    B = np.array([[0.0], [1.0]])
    plant = LTIPlant(A=An, B=B, C=np.eye(2), Lambda=0.6, theta=[1.5, -0.7], x0=[1.0, 0.0])
    ref = lambda t: np.sin(t) + 0.5 * np.sin(3.1 * t)  # noqa: E731
    mrac = DirectMRAC(
        A_n=An,
        B=B,
        K_r=[[4.0]],
        theta_law=AdaptiveLaw(gamma=5.0),
        kr_law=AdaptiveLaw(gamma=5.0),
        ts=1e-3,
    )
    l1 = L1InputGain(
        A_n=An,
        B=B,
        C=[[1.0, 0.0]],
        gamma=1e3,
        K=60.0,
        omega_bounds=(0.05, 1.75),
        theta_radius=3.0,
        sigma_bound=2.0,
        ts=1e-3,
    )
    for name, c in (("direct MRAC", mrac), ("L1 (Sec. 7.2)", l1)):
        dt = min(_controller_step_time(c, plant, ref) for _ in range(3))
        print(f"{name} controller step, single run: {dt * 1e6:.1f} us (target < 50 us)")
