"""Benchmarks of issue 15's first items, each a ratio against its peer in the same run:
vectorised ZOH vs scipy's per-matrix expm, the 10k-run campaign shape (time, peak memory), and
the CLI's start-up vs importing python-control alone."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import scipy.linalg as sla

from adaptflight.lti.discrete import expm_batched
from benchmarks.common import best_of


def bench_expm():
    A = np.random.default_rng(0).normal(size=(10_000, 3, 3)) * 0.05
    t_b, E = best_of(lambda: expm_batched(A), repeat=3)
    t_s, R = best_of(lambda: sla.expm(A), repeat=3)
    rel = np.max(np.linalg.norm(E - R, axis=(1, 2)) / np.linalg.norm(R, axis=(1, 2)))
    print(f"ZOH of 10,000 3x3 matrices: vectorised Pade(13) {t_b * 1e3:.1f} ms vs scipy expm "
          f"{t_s * 1e3:.1f} ms -> {t_s / t_b:.1f}x; max relative difference {rel:.1e}")  # fmt: skip


_SHAPE = (
    "import time, resource, numpy as np, dataclasses\n"
    "import adaptflight.scenarios.pitch as P\n"
    "from adaptflight.scenarios import get_scenario, run_pitch_batch, sample_vehicles\n"
    "from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller\n"
    "real = P.SimConfig\n"
    "P.SimConfig = lambda **kw: real(engine='{engine}', **kw)\n"
    "sc = get_scenario('S4')\n"
    "ctrl = pitch_controller(PitchDesign(scheme='mrac'))\n"
    "small = sample_vehicles(np.random.default_rng(1), 4, sc.vehicle)\n"
    "t = time.perf_counter(); run_pitch_batch(sc, ctrl, small); first = time.perf_counter() - t\n"
    "veh = sample_vehicles(np.random.default_rng(0), {n}, sc.vehicle)\n"
    "t = time.perf_counter(); met = run_pitch_batch(sc, ctrl, veh); dt = time.perf_counter() - t\n"
    "rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024\n"
    "ok = int((met['status'] == 'ok').sum())\n"
    "print(first, dt, rss, ok, float(np.nanmean(met['max_error_deg'])))\n"
)


def _shape(engine: str, n: int):
    out = subprocess.run([sys.executable, "-c", _SHAPE.format(engine=engine, n=n)],
                         capture_output=True, text=True, check=True).stdout.split()  # fmt: skip
    return float(out[0]), float(out[1]), float(out[2]), int(out[3]), float(out[4])


def bench_campaign_shape(n: int = 10_000):
    """The 10k campaign shape (S4 MRAC, twins, online metrics), compiled vs numpy, each in its
    own process (peak memory per process); the first small batch of each process is reported
    apart (it loads, or on a cold cache compiles, the kernel)."""
    c_first, c_dt, c_rss, c_ok, c_err = _shape("auto", n)
    p_first, p_dt, p_rss, p_ok, p_err = _shape("numpy", n)
    print(f"{n} uncertain 20 s MRAC runs (S4, twins + online metrics): compiled {c_dt:.2f} s "
          f"vs numpy {p_dt:.1f} s -> {p_dt / c_dt:.1f}x (target <= 1.5 s); peak RSS "
          f"{c_rss:.0f} MB / {p_rss:.0f} MB (target < 300 MB); first 4-run batch of the process "
          f"{c_first:.2f} s compiled (kernel load/compile) vs {p_first:.2f} s; ok {c_ok}/{p_ok}; "
          f"mean max error {c_err:.6f} / {p_err:.6f} deg")  # fmt: skip


def bench_single_run():
    """One 20 s S3-shape cascade run (no disturbance) against python-control's default
    input_output_response of the same interconnected loop, and one S4 MRAC run compiled vs
    numpy."""
    import dataclasses
    import math

    from adaptflight._lazy import control
    from adaptflight.scenarios import get_scenario, run_pitch
    from adaptflight.scenarios.cases import get_case, run_case
    from benchmarks.bench_engine import pitch_peer_interconnected

    T = np.linspace(0, 20, 2001)
    U = np.where(T % 10 < 5, math.radians(30), 0.0)
    t_peer, _ = best_of(lambda: control.input_output_response(pitch_peer_interconnected(), T, U),
                        repeat=3)  # fmt: skip
    sc = get_scenario("S3").with_(disturbance=None, t_end=20.0, u_sat=1.0)
    run_pitch(sc)  # warm
    t_one, _ = best_of(lambda: run_pitch(sc), repeat=5)
    import adaptflight.scenarios.pitch as P

    case = get_case("pitch-loss-mrac")
    run_case(case)
    t_c, _ = best_of(lambda: run_case(case), repeat=5)
    real = P.simulate
    P.simulate = lambda loop, cfg, **kw: real(loop, dataclasses.replace(cfg, engine="numpy"), **kw)
    try:
        t_n, _ = best_of(lambda: run_case(case), repeat=3)
    finally:
        P.simulate = real
    print(f"one 20 s pitch cascade run: {t_one * 1e3:.1f} ms vs python-control "
          f"input_output_response {t_peer * 1e3:.0f} ms -> {t_peer / t_one:.0f}x (target >= 10x); "
          f"S4 MRAC case (disturbed + twin run, metrics): compiled {t_c * 1e3:.1f} ms vs numpy "
          f"{t_n * 1e3:.0f} ms -> {t_n / t_c:.0f}x")  # fmt: skip


def _wall(cmd) -> float:
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        best = min(best, time.perf_counter() - t0)
    return best


def bench_startup():
    cli = [sys.executable, "-m", "adaptflight.cli"]
    t_help, t_list = _wall([*cli, "--help"]), _wall([*cli, "list"])
    t_peer = _wall([sys.executable, "-c", "import control"])
    print(f"start-up: adaptflight --help {t_help:.2f} s, list {t_list:.2f} s (target < 0.5 s); "
          f"peer 'import control' alone {t_peer:.2f} s -> list is {t_peer / t_list:.1f}x "
          "faster than that import")  # fmt: skip


def main():
    bench_expm()
    bench_single_run()
    bench_campaign_shape()
    bench_startup()


if __name__ == "__main__":
    main()
