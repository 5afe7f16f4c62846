"""Timing helper and the table of issue 15's targets, shared by the benchmark modules."""

from __future__ import annotations

import contextlib
import dataclasses
import time

# rows of the targets table: filled by the benchmarks that measure them, printed last by run.py
ROWS: list[dict] = []


def own_peak_rss_mb() -> float:
    """This process's own peak resident memory, MB: ``VmHWM`` of /proc (Linux). Not
    ``ru_maxrss``: Linux carries the parent's peak over into a child across exec, so a
    benchmark subprocess would report its parent's memory."""
    import re

    with open("/proc/self/status") as f:
        return int(re.search(r"VmHWM:\s+(\d+)", f.read())[1]) / 1024


@contextlib.contextmanager
def pitch_engine(engine: str, module: str = "adaptflight.scenarios.pitch"):
    """The scenarios of ``module`` (default the pitch family) simulated on ``engine``
    ("numpy", "compiled", "auto") inside the block: the peer of a compiled row."""
    import importlib

    P = importlib.import_module(module)

    real = P.simulate
    P.simulate = lambda loop, cfg, **kw: real(loop, dataclasses.replace(cfg, engine=engine), **kw)
    try:
        yield
    finally:
        P.simulate = real


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def record(work: str, ours: float, peer: str, peer_s: float | None, target: str) -> None:
    """One row of the targets table: our time (s), the peer's time in the same run (s, None if
    the peer is not available here) and the issue's target."""
    ROWS.append({"work": work, "ours": ours, "peer": peer, "peer_s": peer_s, "target": target})


def _fmt(s: float | None) -> str:
    if s is None or s != s:  # not measured (None or NaN)
        return "-"
    return f"{s * 1e3:.2f} ms" if s < 1 else f"{s:.2f} s"


def print_targets() -> None:
    """The table of issue 15: each row with its peer and the ratio, all from this run."""
    if not ROWS:
        return
    print("\nIssue 15 targets (this run; ratio = peer time / our time):")
    w = max(len(r["work"]) for r in ROWS)
    for r in ROWS:
        measured = r["peer_s"] is not None and r["ours"] == r["ours"]
        ratio = f"{r['peer_s'] / r['ours']:.1f}x" if measured else "-"
        print(f"  {r['work']:<{w}}  {_fmt(r['ours']):>10}  peer {_fmt(r['peer_s']):>10} "
              f"({r['peer']})  ratio {ratio:>8}  target {r['target']}")  # fmt: skip
