"""Command line: ``adaptflight reproduce`` (more commands as the project grows)."""

from __future__ import annotations

import json

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from adaptflight import __version__
from adaptflight._versions import package_versions

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Adaptive augmentation of flight controllers (MRAC, L1) and analysis.",
)


@app.callback()
def _main() -> None:
    """adaptflight command line."""


@app.command()
def version() -> None:
    """Print the version."""
    typer.echo(__version__)


@app.command()
def reproduce(
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
    tables: bool = typer.Option(False, "--tables", help="Also every cell of Tables 12.6-12.13."),
    quick: bool = typer.Option(
        False, "--quick", help="The judged checks only (no Monte Carlo cells): under 2 minutes."
    ),
    out: str = typer.Option(
        None, "--out", help="Write DIR/report.html, DIR/reproduction.json and DIR/figures/."
    ),
):
    """Reproduce the thesis's results and print them beside the thesis values."""
    from adaptflight.report import all_checks

    checks = all_checks(include_tables=tables or not quick)
    if out is not None:
        from adaptflight.report import figures as fg
        from adaptflight.report.html import write_report

        figs = fg.all_figures(f"{out}/figures")
        meta = {
            "command": f"adaptflight reproduce{' --quick' if quick else ''}",
            "versions": package_versions(),
        }
        h, j = write_report(checks, out, figs, meta)
        typer.echo(f"wrote {h} and {j}", err=json_out)
    if json_out:
        typer.echo(json.dumps([c.as_dict() for c in checks], indent=2))
        return
    table = Table(title="adaptflight: thesis values beside ours")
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
    console = Console(width=130)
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


@app.command("list")
def list_cmd(
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """List the registered scenarios with a one-line description each."""
    from adaptflight.scenarios.cases import list_cases

    rows = list_cases()
    if json_out:
        typer.echo(json.dumps([{"id": i, "description": d} for i, d in rows], indent=2))
        return
    table = Table(title="adaptflight scenarios")
    table.add_column("id", no_wrap=True)
    table.add_column("description")
    for i, d in rows:
        table.add_row(i, d)
    Console(width=130).print(table)


@app.command()
def run(
    scenario: str = typer.Argument(..., help="A scenario id (see 'list') or a TOML case file."),
    set_: list[str] = typer.Option(
        None, "--set", help="Change a field: scenario.FIELD=VALUE or design.FIELD=VALUE (TOML)."
    ),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
    plot: str = typer.Option(None, "--plot", help="Write a time-response plot to this file."),
    out: str = typer.Option(None, "--out", help="Directory for result.json (and the plot)."),
):
    """Run one scenario and print its metrics beside the thesis's values."""
    from pathlib import Path

    from adaptflight.errors import DimensionError, ParameterError
    from adaptflight.scenarios.cases import (
        get_case,
        load_case_file,
        parse_set,
        run_case,
        with_overrides,
    )

    try:
        is_file = scenario.endswith(".toml")
        case = load_case_file(scenario) if is_file else get_case(scenario)
        if set_:
            case = with_overrides(case, parse_set(set_))
    except (ParameterError, DimensionError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    res = run_case(case)
    doc = res.as_dict(package_versions())
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "result.json").write_text(json.dumps(doc, indent=2))
        if plot is None:
            plot = str(Path(out) / f"{case.id}.png")
    if plot is not None:
        from adaptflight.report.figures import plot_case

        plot_case(res, plot)
    if json_out:
        typer.echo(json.dumps(doc, indent=2))
        return
    console = Console(width=110)
    console.print(f"[bold]{case.id}[/]: {case.description}")
    table = Table()
    for col in ("metric", "ours", "thesis", "ratio"):
        table.add_column(col, justify="left" if col == "metric" else "right")
    for k, v in doc["metrics"].items():
        th = doc["thesis"].get(k)
        num = isinstance(v, int | float)
        ratio = f"{v / th:.3f}" if th and num else "-"
        ours = f"{v:.4g}" if num else str(v)
        table.add_row(k, ours, "-" if th is None else f"{th:g}", ratio)
    console.print(table)
    if case.source:
        console.print(f"thesis: {case.source}")
    console.print(f"status: {res.status}")


@app.command()
def tdm(
    scenario: str = typer.Argument(..., help="A pitch scenario id, e.g. pitch-load-mrac."),
    resolution: float = typer.Option(0.005, help="Candidate spacing, s: 0.01 or 0.005."),
    max_delay: float = typer.Option(0.1, help="Largest extra delay tried, s."),
    plot: str = typer.Option(None, "--plot", help="Write the delay-margin curves to this file."),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """Time-delay margin of a scenario's controller by simulation (Table 13.12), nominal and
    minimum-phase-margin vehicles, every candidate delay in one batch."""
    from adaptflight.errors import DimensionError, ParameterError
    from adaptflight.scenarios.case_analysis import case_delay_margin
    from adaptflight.scenarios.cases import get_case

    try:
        res = case_delay_margin(get_case(scenario), resolution=resolution, max_delay=max_delay)
    except (ParameterError, DimensionError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    if plot is not None:
        from adaptflight.report.figures import plot_delay_margin

        plot_delay_margin({f"{scenario}, {k}": v for k, v in res.items()}, plot)
    doc = {
        "scenario": scenario,
        "resolution_s": resolution,
        "margins_s": {k: v.margin for k, v in res.items()},
        "delays_s": {k: v.delays.tolist() for k, v in res.items()},
        "stable": {k: v.stable.tolist() for k, v in res.items()},
    }
    if json_out:
        typer.echo(json.dumps(doc, indent=2))
        return
    for k, v in res.items():
        typer.echo(f"{scenario}, {k} vehicle: time-delay margin {v.margin:.3f} s")


design_app = typer.Typer(help="Design analyses of a scenario's controller.", no_args_is_help=True)
app.add_typer(design_app, name="design")


@design_app.command("l1-filter")
def design_l1_filter(
    scenario: str = typer.Argument(..., help="An L1 scenario: pitch-*-l1 or aircraft-l1-*."),
    plot: str = typer.Option(None, "--plot", help="Write the ||G_d G_1||_L1-vs-K curve (pitch)."),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """The L1 filter design behind a scenario: ||G_d G_1||_L1 against K and the stability limits
    (Fig. 13.6), or the reference-system thresholds of Thm 10.4.2 (Figs. 10.1-10.2)."""
    from adaptflight.errors import DimensionError, ParameterError
    from adaptflight.scenarios.case_analysis import case_filter_design
    from adaptflight.scenarios.cases import get_case

    try:
        doc = case_filter_design(get_case(scenario))
    except (ParameterError, DimensionError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    if plot is not None and "curve" in doc:
        from adaptflight.report.figures import plot_l1_filter_design

        plot_l1_filter_design(plot)
    if json_out:
        typer.echo(json.dumps(doc, indent=2))
        return
    typer.echo(f"{scenario}: {doc['kind']}")
    for k, v in doc.items():
        if k not in ("kind", "curve"):
            typer.echo(f"  {k}: {v:.4g}" if isinstance(v, float) else f"  {k}: {v}")


@app.command()
def campaign(
    file: str = typer.Argument(..., help="Campaign file (TOML): case, kind, runs, seed, ..."),
    out: str = typer.Option(None, "--out", help="Output directory (default: the campaign name)."),
    scheduler: str = typer.Option(
        None, "--scheduler", help="Dask scheduler address (tcp://host:port); default in-process."
    ),
    resume: bool = typer.Option(False, "--resume", help="Continue an interrupted campaign."),
    max_shards: int = typer.Option(None, "--max-shards", help="Stop after this many shards."),
):
    """Run a Monte Carlo or sweep campaign into Parquet shards plus a manifest (resumable)."""
    from adaptflight.campaigns import load_campaign, run_campaign
    from adaptflight.errors import DimensionError, ParameterError

    try:
        cfg = load_campaign(file)
        res = run_campaign(
            cfg, out or cfg.name, resume=resume, scheduler=scheduler, progress=True,
            max_shards=max_shards,
        )  # fmt: skip
    except (ParameterError, DimensionError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    man = res.manifest
    done = [s for s in man["shards"] if s["state"] == "done"]
    rows = sum(s["rows"] for s in done)
    failed = sum(s["failed"] for s in done)
    state = "complete" if res.complete else f"{len(done)}/{len(man['shards'])} shards"
    typer.echo(f"{cfg.name}: {rows} runs ({failed} failed), {state}, in {res.out}")
    if done:
        import pyarrow.compute as pc

        tab = res.table()
        for col in tab.column_names:
            if (
                col.endswith(("_s", "_deg", "_rad_s", "_m"))
                and tab.schema.field(col).type != "string"
            ):
                c = tab.column(col)
                typer.echo(f"  {col}: mean {pc.mean(c).as_py():.4g}, max {pc.max(c).as_py():.4g}")


@app.command()
def dc8(
    design: str = typer.Option("l1", help="baseline, mrac or l1 (Sec. 9.5 / 10.6)."),
    reference: str = typer.Option("pulse", help="pulse (1 deg, 10 s) or sines."),
    k: float = typer.Option(300.0, "--k", help="L1 filter gain K."),
    mode: str = typer.Option("KD", help="L1 filter structure: KD or C."),
    sign: str = typer.Option("corrected", help="L1 law sign: corrected or printed."),
    t_end: float = typer.Option(20.0, help="Duration, s."),
    scenario: str = typer.Option(
        None, help="A registered DC-8 scenario (e.g. DC8-L1-K300); overrides the options above."
    ),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """Fly the DC-8 short-period augmentation example and compare alpha with the nominal loop."""
    from adaptflight.errors import DimensionError, ParameterError, describe
    from adaptflight.scenarios import DC8Scenario, get_scenario, run_dc8

    try:
        if scenario is not None:
            sc = get_scenario(scenario)
            if not isinstance(sc, DC8Scenario):
                raise ParameterError(describe("scenario", "a DC-8 scenario (DC8-...)", scenario))
            design, reference, t_end = sc.design, sc.reference, sc.t_end
        else:
            sc = DC8Scenario(
                design=design, reference=reference, K=k, mode=mode, sign=sign, t_end=t_end
            )
    except (ParameterError, DimensionError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    out = run_dc8(sc)
    edges = [float(t) for t in np.arange(0.0, t_end, 5.0)]
    windows = [(t0, min(t0 + 5.0, t_end), out.window_max(t0, t0 + 5.0)) for t0 in edges]
    est = {key: np.round(v, 4).tolist() for key, v in out.final_estimates().items()}
    status = out.result.status[0]
    if json_out:
        typer.echo(
            json.dumps(
                {
                    "scenario": vars(sc),
                    "status": status,
                    "failed_at": float(out.result.failed_at[0]),
                    "max_abs_alpha_error_deg": [
                        {"t0": a, "t1": b, "value": v if np.isfinite(v) else None}
                        for a, b, v in windows
                    ],
                    "final_estimates": est,
                },
                indent=2,
            )
        )
        return
    console = Console(width=100)
    console.print(f"DC-8 {design}, {reference}, {sc.hz} Hz, {t_end:g} s")
    table = Table()
    table.add_column("window, s")
    table.add_column("max |alpha - alpha_n|, deg", justify="right")
    for a, b, v in windows:
        table.add_row(f"[{a:g}, {b:g})", f"{v:.4g}")
    console.print(table)
    console.print(
        f"status: {status}" + (f" at t = {out.result.failed_at[0]:.3f} s" if status != "ok" else "")
    )
    for key, v in est.items():
        console.print(f"{key}_hat(t_end) = {v}")


@app.command()
def figures(
    out: str = typer.Option("figures", help="Directory for the figure files (created)."),
):
    """Write the report figures as PNG files: ||G_d G_1||_L1 vs K (Figs. 10.1/10.2, 13.6) and
    the S3/S4 pitch errors of every scheme."""
    from adaptflight.report import figures as fg

    paths = [
        fg.plot_reference_norms(f"{out}/l1_reference_norm_vs_K.png"),
        fg.plot_l1_filter_design(f"{out}/pitch_l1_filter_design.png"),
        fg.plot_pitch_comparison(f"{out}/pitch_S3_schemes.png", "S3"),
        fg.plot_pitch_comparison(f"{out}/pitch_S4_schemes.png", "S4"),
    ]
    for path in paths:
        typer.echo(f"wrote {path}")


if __name__ == "__main__":  # pragma: no cover
    app()
