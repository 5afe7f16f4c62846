"""Benchmarks (``make bench``): each figure is measured in the same run as its baseline.

Targets of issue 3 (engine), peer: python-control's ``input_output_response`` on the same pitch
cascade as a continuous system (default solver):
* one 20 s pitch-axis scenario at least 10x faster than the peer;
* 10,000 uncertain pitch-axis runs of 20 s in one batch under 15 s, peak memory under 2 GB;
* 1,000 6-DOF runs of 15 s (plant 1 kHz, controller 100 Hz) under 60 s.

Targets of issue 4 (adaptive library):
* one adaptive-law step for 10,000 runs with N = 10 regressors under 1 ms;
* one controller step for a single run under 50 us for MRAC and L1 (plain Python objects).

Targets of issue 6 (quadrotor adaptive augmentation):
* the time-delay margin of one scheme in both cases (delays 0 to 0.1 s in 5 ms steps, 40 s
  runs) under 10 s; baseline: the candidates simulated one at a time;
* the full MRAC gain grid (10 values per gain, 10^4 points, worst case, 20 s) under 10 min with
  a progress bar; baseline: the same points as single runs (extrapolated from 20).

Target of issue 7 (campaigns):
* a 100,000-run Monte Carlo campaign on a 2-worker local Dask cluster reaches at least 80 % of
  the in-process batched throughput (same campaign, same machine, measured in the same run).

Issue 15 (speed): the table printed last, each row against its peer in the same run (see
``benchmarks.bench_speed``).

Issue 16 (the world): the cost of each effect on FS1, against the plain FS1 in the same run.

Targets of issue 2:
* ``l1_norm`` of a 10-state SISO system to rtol 1e-6 in under 20 ms;
* a 500-point parameter sweep of ``l1_norm`` (Fig. 10.1 / 13.6 kind) in under 10 s;
* vectorised margins of 10,000 loops in under 10 s.
Baselines: the ratio against python-control's ``stability_margins`` called in a loop, and against
a fixed-grid trapezoid L1 norm (the "integrate to a fixed time" method, at the step needed for
the same accuracy).
"""

from __future__ import annotations

from benchmarks.bench_campaign import bench_campaign
from benchmarks.bench_codegen import bench_codegen
from benchmarks.bench_engine import bench_engine
from benchmarks.bench_laws import bench_laws
from benchmarks.bench_lti import bench_lti
from benchmarks.bench_quadrotor import bench_quadrotor_adaptive
from benchmarks.bench_speed import main as bench_speed
from benchmarks.bench_world import bench_world
from benchmarks.common import print_targets


def main():
    print("adaptflight benchmarks (best of 5, wall clock, this machine)")
    bench_campaign()
    bench_quadrotor_adaptive()
    bench_laws()
    bench_engine()
    bench_lti()
    bench_codegen()
    bench_speed()
    bench_world()
    print_targets()


if __name__ == "__main__":
    main()
