"""Benchmarks of issue 15's first items, each a ratio against its peer in the same run:
vectorised ZOH vs scipy's per-matrix expm, the 10k-run campaign shape (time, peak memory), and
the CLI's start-up vs importing python-control alone."""

from __future__ import annotations

import resource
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


def bench_campaign_shape(n: int = 10_000):
    from adaptflight.scenarios import get_scenario, run_pitch_batch, sample_vehicles
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    sc = get_scenario("S4")
    veh = sample_vehicles(np.random.default_rng(0), n, sc.vehicle)
    ctrl = pitch_controller(PitchDesign(scheme="mrac"))
    t0 = time.perf_counter()
    met = run_pitch_batch(sc, ctrl, veh)
    dt = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{n} uncertain 20 s MRAC runs (S4, twins + online metrics): {dt:.1f} s (target "
          f"<= 1.5 s), peak RSS of the process {rss:.0f} MB (target < 300 MB), "
          f"{int((met['status'] == 'ok').sum())} ok")  # fmt: skip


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
    bench_campaign_shape()
    bench_startup()


if __name__ == "__main__":
    main()
