"""Timing helper shared by the benchmark modules."""

from __future__ import annotations

import time


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out
