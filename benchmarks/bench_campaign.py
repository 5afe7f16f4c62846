"""Benchmark of campaigns (issue 7): a Dask local cluster vs the in-process batch."""

from __future__ import annotations

import time


def bench_campaign(n_runs=100_000, shard=2500):
    import tempfile

    from distributed import LocalCluster

    from adaptflight.campaigns import CampaignConfig, run_campaign

    cfg = CampaignConfig(
        name="bench", case="pitch-loss-mrac", runs=n_runs, shard_size=shard, seed=1
    )
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        local = run_campaign(cfg, f"{d}/local")
        t_local = time.perf_counter() - t0
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, silence_logs=50,
        ) as cluster:  # fmt: skip
            t0 = time.perf_counter()
            dask = run_campaign(cfg, f"{d}/dask", scheduler=cluster.scheduler_address)
            t_dask = time.perf_counter() - t0
        same = local.table().equals(dask.table())
    print(
        f"campaign, {n_runs} MRAC runs of 20 s (S4, Monte Carlo vehicles): in-process "
        f"{n_runs / t_local:.0f} runs/s ({t_local:.1f} s); 2-worker local Dask "
        f"{n_runs / t_dask:.0f} runs/s ({t_dask:.1f} s): {100 * t_local / t_dask:.0f} % of the "
        f"in-process throughput (target >= 80 %); identical tables: {same}"
    )
