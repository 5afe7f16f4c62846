"""``adaptflight version|reproduce|figures``: the thesis reproduction and its report."""

from __future__ import annotations

import contextlib
import os

import typer

from adaptflight import __version__
from adaptflight._cli_util import (
    Progress,
    check_out_dir,
    dumps,
    user_errors,
)
from adaptflight.cli._app import app
from adaptflight.cli._common import new_console, new_table, versions


@app.command()
def version() -> None:
    """Print the version."""
    typer.echo(__version__)


# figure groups this process draws after the checks (the Fig. 13.6 sweep is cached here by
# then); a second process draws the others meanwhile: about equal halves on two cores (measured
# per group: checks 7 s + these 3.6 s here, the Bode figures 3.6 s + the law examples 7 s there)
_FIGURES_AFTER_CHECKS = ("pitch", "improvements", "monte_carlo", "six_dof", "delay", "norms")

# of the others, those that simulate nothing (drawn while this process compiles its kernel)
_FIGURES_WITHOUT_SIMULATION = ("bode", "norms")

_LINEAR_READY = None  # the second process's event: this process's linear-plant kernel is cached


def _init_beside(ready) -> None:
    global _LINEAR_READY
    _LINEAR_READY = ready


def _draw_beside(out_dir: str, groups: list) -> dict:
    """The second process's figure groups. On a cold numba cache the two processes would each
    compile the linear-plant loop (a minute on two cores); instead this one compiles the full
    vehicle's loop (which the checks use later) and draws what simulates nothing, and waits
    for the other process's linear loop before the groups that simulate."""
    from adaptflight.report import figures as fg
    from adaptflight.warm import warm

    warm("full_vehicle")
    warm("l1_norm")  # the checks' norms load it from the cache then
    first = [g for g in groups if g in _FIGURES_WITHOUT_SIMULATION]
    parts = fg.figure_groups(out_dir, first)
    _LINEAR_READY.wait(timeout=900)
    parts.update(fg.figure_groups(out_dir, [g for g in groups if g not in first]))
    return parts


@contextlib.contextmanager
def _figures_beside(out: str | None, parallel: bool):
    """Part of the report's figures drawn in a spawned process while this one runs the checks
    (they share nothing but the output directory; each group is deterministic on its own).
    Yields the pending ``group -> figures`` (``.get()`` re-raises the worker's error), or None
    when not used; the worker is terminated if this process fails first."""
    if out is None or not parallel:
        yield None
        return
    import multiprocessing

    from adaptflight.report import figures as fg
    from adaptflight.warm import warm

    others = [g for g in fg.FIGURE_GROUPS if g not in _FIGURES_AFTER_CHECKS]
    ctx = multiprocessing.get_context("spawn")
    ready = ctx.Event()
    pool = ctx.Pool(1, initializer=_init_beside, initargs=(ready,))
    try:
        pending = pool.apply_async(_draw_beside, (f"{out}/figures", others))
        pool.close()
        warm("linear")  # this process's first kernel, then the other may load it from the cache
        ready.set()
        yield pending
    finally:
        ready.set()
        pool.terminate()
        pool.join()


@app.command()
@user_errors
def reproduce(
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
    tables: bool = typer.Option(False, "--tables", help="Also every cell of Tables 12.6-12.13."),
    quick: bool = typer.Option(
        False, "--quick", help="The judged checks only (no Monte Carlo cells): under 2 minutes."
    ),
    out: str = typer.Option(
        None, "--out", help="Write DIR/report.html, DIR/reproduction.json and DIR/figures/."
    ),
    check_rate: bool = typer.Option(
        False,
        "--check-rate",
        help="Also rerun every case at 2x and 4x its rates and flag metrics that move by more "
        "than 2 % (several minutes more; a section of the report).",
    ),
    boundary_: bool = typer.Option(
        False,
        "--boundary",
        help="Also the failure boundaries of the PX4/ArduPilot cases and the thesis vehicle "
        "(about 5 minutes; a section of the report).",
    ),
    jobs: int = typer.Option(
        None,
        "--jobs",
        min=1,
        help="Processes: with --out, the figures are drawn in a second process while the checks "
        "run (default: 2 if the machine has 2 cores or more; 1 runs everything in this one).",
    ),
):
    """Reproduce the thesis's results and print them beside the thesis values."""
    check_out_dir(out)  # before minutes of work
    from adaptflight.report import all_checks

    conv = None
    if jobs is None:
        jobs = 2 if (os.cpu_count() or 1) >= 2 else 1
    with Progress("reproduce") as bar, _figures_beside(out, jobs > 1) as pending:
        checks = all_checks(include_tables=tables or not quick, progress=bar.update)
        if check_rate:
            from adaptflight.report.convergence import convergence_checks

            conv = convergence_checks(progress=bar.update)
        bnd = None
        if boundary_:
            from adaptflight.report.boundary import boundary_studies

            bnd = boundary_studies(progress=bar.update)
        if out is not None:
            from adaptflight.report import figures as fg
            from adaptflight.report.html import write_report

            if pending is not None:
                mine = fg.figure_groups(
                    f"{out}/figures", _FIGURES_AFTER_CHECKS, progress=bar.update
                )
                bar.update("figures (the rest, drawn in a second process)", 0, 1)
                figs = fg.flatten_figures({**mine, **pending.get()})
            else:
                figs = fg.all_figures(f"{out}/figures", progress=bar.update)
            flags = (" --quick" if quick else "") + (" --check-rate" if check_rate else "")
            flags += " --boundary" if boundary_ else ""
            meta = {"command": f"adaptflight reproduce{flags}", "versions": versions()}
            h, j = write_report(checks, out, figs, meta, convergence=conv, boundary=bnd)
            typer.echo(f"wrote {h} and {j}", err=json_out)
    if json_out:
        if conv is None and bnd is None:
            typer.echo(dumps([c.as_dict() for c in checks]))
        else:
            from adaptflight.report.boundary import boundary_dict
            from adaptflight.report.convergence import convergence_dict

            doc = {"checks": [c.as_dict() for c in checks]}
            if conv is not None:
                doc["convergence"] = convergence_dict(conv)
            if bnd is not None:
                doc["boundary"] = boundary_dict(bnd)
            typer.echo(dumps(doc))
        return
    table = new_table(title="adaptflight: thesis values beside ours")
    for col in ("item", "source", "thesis", "ours", "ratio", "tolerance", "status"):
        table.add_column(col, justify="right" if col in ("thesis", "ours", "ratio") else "left")
    style = {"match": "green", "differs": "yellow", "erratum": "magenta", "soft": "cyan"}
    for c in checks:
        table.add_row(
            c.item,
            c.source,
            f"{c.thesis:.4g}",
            f"{c.ours:.4g}",
            f"{c.ratio:.3f}",
            c.tolerance,
            f"[{style[c.status]}]{c.status}[/]",
        )
    console = new_console(130)
    console.print(table)
    for c in checks:
        if c.erratum:
            console.print(f"[magenta]erratum[/] {c.item}: {c.erratum}")
    counts = {s: sum(c.status == s for c in checks) for s in style}
    soft = (
        f", {counts['soft']} soft (not judged: image-only or unstated sampling)"
        if counts["soft"]
        else ""
    )
    console.print(
        f"{counts['match']} match, {counts['differs']} differ (see "
        f"docs/reproduction.md), {counts['erratum']} thesis errata{soft}"
    )
    for st in bnd or []:
        console.print(
            f"failure boundary, {st['autopilot']} {st['family']} ({st['metric']} <= "
            f"{st['limit']:g}): "
            + ", ".join(f"{s} {r.describe(st['unit'])}" for s, r in st["results"].items())
        )
    if conv is not None:
        flagged = [rc for rc in conv if rc.flagged]
        console.print(
            f"convergence in the step: {len(flagged)} of {len(conv)} cases move by more than "
            "2 % at 2x/4x their rates"
            + "".join(f"\n  {rc.case_id}: {', '.join(rc.flagged)}" for rc in flagged)
        )


@app.command()
@user_errors
def figures(
    out: str = typer.Option("figures", help="Directory for the figure files (created)."),
    json_out: bool = typer.Option(False, "--json", help="Print caption -> file as JSON."),
):
    """Write every figure of the report, PNG and SVG: Bode margins, ||G_d G_1||_L1 vs K
    (Figs. 10.1/10.2, 13.6), the S3/S4 schemes, Fig. 13.25, delay-margin curves, Monte Carlo
    histograms and the 6-DOF trajectory."""
    check_out_dir(out)
    from adaptflight.report import figures as fg

    with Progress("figures") as bar:
        figs = fg.all_figures(out, svg=True, progress=bar.update)
    if json_out:
        typer.echo(dumps({k: str(v) for k, v in figs.items()}))
        return
    for caption, path in figs.items():
        typer.echo(f"wrote {path} (and .svg): {caption}")
