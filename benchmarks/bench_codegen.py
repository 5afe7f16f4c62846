"""Benchmark of the exported flight code (issue 11): the C step against the Python step of the
same controller (one run, ratio measured in the same process), ns per step, and the bytes of
parameters + state of each exported module."""

from __future__ import annotations

import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from adaptflight.codegen import export_c, python_replay
from adaptflight.codegen.export import _signals
from adaptflight.codegen.native import find_cc, load_export

_HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "NAME.h"
int main(void)
{
  NAME_state s; NAME_inputs in; NAME_outputs out;
  struct timespec t0, t1;
  long k, n = NSTEPS;
  int i;
  double acc = 0.0;
  NAME_init(&s);
  clock_gettime(CLOCK_MONOTONIC, &t0);
  for (k = 0; k < n; ++k) {
    for (i = 0; i < NUB; ++i) in.u_b[i] = (NAME_real)(0.001 * (double)(k % 200) - 0.1);
    for (i = 0; i < NX; ++i) in.x[i] = (NAME_real)(0.002 * (double)(k % 150) - 0.15);
    in.dt = (NAME_real)TS;
    in.engage = 1;
    NAME_step(&s, &in, &out);
    acc += (double)out.u_a[0];
  }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  printf("%.3f %g\n", ((double)(t1.tv_sec - t0.tv_sec) * 1e9
                       + (double)(t1.tv_nsec - t0.tv_nsec)) / (double)n, acc);
  return 0;
}
"""


def _c_ns_per_step(res, real: str, n: int = 2_000_000) -> float:
    d = res.files[0].parent
    aug = res.augmentation
    src = (
        _HARNESS.replace("NAME", res.name)
        .replace("NSTEPS", str(n))
        .replace("NUB", str(aug.n_ub))
        .replace("NX", str(aug.n_x))
        .replace("TS", repr(aug.ts))
    )
    (d / "bench.c").write_text(src)
    exe = d / f"bench_{real}"
    flag = "-DADAPTFLIGHT_FLOAT" if real == "float" else "-DADAPTFLIGHT_DOUBLE"
    subprocess.run([find_cc(), "-std=c99", "-O2", flag, str(d / "bench.c"),
                    str(d / f"{res.name}.c"), "-lm", "-o", str(exe)], check=True)  # fmt: skip
    best = min(float(subprocess.run([str(exe)], capture_output=True, text=True,
                                    check=True).stdout.split()[0]) for _ in range(3))  # fmt: skip
    return best


def _python_s_per_step(res, n: int = 2000) -> float:
    aug = res.augmentation
    ub, x = _signals(aug, n)
    engage = np.ones(n, int)
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        python_replay(aug, ub, x, engage)
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def _bytes(res, real: str) -> tuple[int, int]:
    comp = load_export(res, real)
    size = 4 if real == "float" else 8
    params = sum(max(f.size, 1) * (4 if f.integer else size) for f in res.augmentation._params())
    return params, comp.state_size


def bench_codegen():
    from adaptflight.scenarios.cases import case_controller, get_case

    with tempfile.TemporaryDirectory() as tmp:
        for cid in ("pitch-loss-l1pwc", "pitch-loss-l1", "pitch-loss-mrac", "quad-thrustloss-l1"):
            name = cid.replace("-", "_")
            res = export_c(case_controller(get_case(cid)), Path(tmp) / name, name=name)
            py = _python_s_per_step(res)
            for real in ("double", "float"):
                ns = _c_ns_per_step(res, real)
                p, s = _bytes(res, real)
                print(
                    f"C export {cid} ({real}): {ns:.0f} ns/step; Python step of the same "
                    f"controller {py * 1e6:.1f} us -> ratio {py * 1e9 / ns:.0f}x (target >= 100x); "
                    f"params {p} B + state {s} B = {p + s} B"
                )


if __name__ == "__main__":
    bench_codegen()
