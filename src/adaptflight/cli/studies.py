"""``adaptflight campaign|tune|safety``: Monte Carlo campaigns, sweeps, tuning studies and the
safety table of runtime assurance."""

from __future__ import annotations

import os

import typer

from adaptflight._cli_util import (
    UsageError,
    dumps,
    user_errors,
)
from adaptflight.cli._app import app
from adaptflight.cli._common import warn_sampled


@app.command()
@user_errors
def campaign(
    file: str = typer.Argument(..., help="Campaign file (TOML): case, kind, runs, seed, ..."),
    out: str = typer.Option(None, "--out", help="Output directory (default: the campaign name)."),
    scheduler: str = typer.Option(
        None, "--scheduler", help="Dask scheduler address (tcp://host:port); default in-process."
    ),
    resume: bool = typer.Option(False, "--resume", help="Continue an interrupted campaign."),
    max_shards: int = typer.Option(
        None, "--max-shards", min=1, help="Stop after this many shards (>= 1)."
    ),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
):
    """Run a Monte Carlo or sweep campaign into Parquet shards plus a manifest (resumable).

    The summary's means and maxima are over the runs whose status is ok; failed runs are
    counted, never averaged."""
    from adaptflight.campaigns import load_campaign, run_campaign
    from adaptflight.campaigns.runner import check_scheduler_address

    cfg = load_campaign(file)
    if scheduler is not None:
        check_scheduler_address(scheduler)
    warn_sampled(cfg.base_case())
    # the work, said before it starts (stderr: --json keeps stdout for the result)
    typer.echo(f"{cfg.name}: {cfg.n_runs} runs of {cfg.case} in {cfg.n_shards} shard(s) of "
               f"{cfg.shard_size} (resumable: --resume)", err=True)  # fmt: skip
    res = run_campaign(
        cfg, out or cfg.name, resume=resume, scheduler=scheduler, progress=not json_out,
        max_shards=max_shards,
    )  # fmt: skip
    man = res.manifest
    done = [s for s in man["shards"] if s["state"] == "done"]
    state = "complete" if res.complete else f"{len(done)}/{len(man['shards'])} shards"
    summary = res.summary() if done else {"runs": 0, "ok": 0, "failed": 0, "metrics": {}}
    for note in getattr(res, "repaired", []):
        typer.echo(f"repaired: {note}", err=True)
    if json_out:
        typer.echo(dumps({"name": cfg.name, "out": str(res.out), "state": state, **summary}))
        return
    typer.echo(
        f"{cfg.name}: {summary['runs']} runs ({summary['failed']} failed), {state}, in {res.out}"
    )
    for col, m in summary["metrics"].items():
        if m["n"]:
            typer.echo(f"  {col}: mean {m['mean']:.4g}, max {m['max']:.4g} (over {m['n']} ok runs)")
        else:
            typer.echo(f"  {col}: no ok run")


@app.command()
@user_errors
def tune(
    file: str = typer.Argument(..., help="Tuning file (TOML): case, space, objective, ..."),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """Tune design fields (gains, L, K, ...) of a pitch case with a constrained optimiser
    (Optuna TPE, batched simulations); the sampled law's stability is always a constraint, and a
    study with `storage` resumes where it stopped."""
    from pathlib import Path

    from adaptflight.scenarios.pitch_tuning import load_tune_file, run_tune

    cfg = load_tune_file(file)
    typer.echo(f"{cfg.case}: {cfg.trials} trials in batches of {cfg.batch} (each a batched run "
               f"of the case)", err=True)  # fmt: skip
    res = run_tune(cfg, progress=not json_out, base_dir=Path(file).parent)
    doc = {
        "case": cfg.case,
        "objective": cfg.objective,
        "evaluations": res.n_evaluations,
        "feasible": int(res.feasible.sum()),
        "best": res.best,
        "best_value": res.best_value if res.best_index >= 0 else None,
        "best_metrics": {k: float(v[res.best_index]) for k, v in res.metrics.items()}
        if res.best_index >= 0 else {},
    }  # fmt: skip
    if json_out:
        typer.echo(dumps(doc))
        return
    if res.best_index < 0:
        typer.echo(f"{cfg.case}: no feasible point in {res.n_evaluations} evaluations")
        return
    typer.echo(f"{cfg.case}: best {cfg.objective} = {res.best_value:.4g} after "
               f"{res.n_evaluations} evaluations ({doc['feasible']} feasible)")  # fmt: skip
    for k, v in res.best.items():
        typer.echo(f"  {k} = {v:.6g}")


@app.command()
@user_errors
def safety(
    autopilot: str = typer.Option("px4", "--autopilot", help="px4 or ardupilot."),
    families: str = typer.Option(None, "--families", help="Comma-separated (default all)."),
    schemes: str = typer.Option("l1,l1pwc,mrac", "--schemes", help="Comma-separated."),
    runs: int = typer.Option(100, "--runs", min=1, help="Runs per family (>= 1)."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the vehicles and fault sizes."),
    json_path: str = typer.Option(None, "--json", help="Also write the rows to this JSON file."),
    nominal: bool = typer.Option(False, "--nominal", help="Every run on the nominal vehicle."),
):
    """The safety table of runtime assurance: per fault family and scheme, the baseline alone,
    the augmentation and the monitored augmentation on the same sampled vehicles and faults
    (failure rates, peak tilt, worse-than-baseline share, benefit kept, time to disengage,
    trips per simulated hour)."""
    from pathlib import Path

    from adaptflight.scenarios.safety import safety_campaign, safety_markdown, safety_rows

    if json_path is not None:  # checked before an hour of flights, not after
        p = Path(json_path)
        if p.is_dir():
            raise UsageError(f"--json: {json_path!r} is a directory; give a file name")
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
            raise UsageError(f"--json: cannot write in {str(parent)!r} (no such writable "
                             "directory)")  # fmt: skip
        if p.exists() and not os.access(p, os.W_OK):
            raise UsageError(f"--json: {json_path!r} exists and cannot be overwritten")
    fams = None if families is None else [f.strip() for f in families.split(",") if f.strip()]
    sch = tuple(s.strip() for s in schemes.split(",") if s.strip())
    camp = safety_campaign(autopilot, families=fams, schemes=sch, n_runs=runs, seed=seed,
                           progress=lambda m: typer.echo(m, err=True),
                           sample_vehicles=not nominal)  # fmt: skip
    rows = safety_rows(camp)
    if json_path is not None:
        Path(json_path).write_text(dumps({"autopilot": autopilot, "runs": runs, "seed": seed,
                                          "nominal_vehicle": nominal, "rows": rows}))  # fmt: skip
    typer.echo(safety_markdown(rows, autopilot))
