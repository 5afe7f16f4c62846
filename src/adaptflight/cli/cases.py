"""``adaptflight list|run|tdm|design|dc8``: the registered cases and their analyses."""

from __future__ import annotations

import typer

from adaptflight._cli_util import (
    EXIT_RUN_FAILED,
    Progress,
    check_out_dir,
    check_plot_file,
    dumps,
    user_errors,
)
from adaptflight.cli._app import app, design_app
from adaptflight.cli._common import (
    SCENARIO_HELP,
    SET_HELP,
    new_console,
    new_table,
    versions,
    warn_sampled,
)


@app.command("list")
@user_errors
def list_cmd(
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """List the registered scenarios with a one-line description each."""
    from adaptflight._catalogue import case_list  # the registry's list, stored while current

    rows = case_list()
    if json_out:
        typer.echo(dumps([{"id": i, "description": d} for i, d in rows]))
        return
    table = new_table(title="adaptflight scenarios")
    table.add_column("id", no_wrap=True)
    table.add_column("description")
    for i, d in rows:
        table.add_row(i, d)
    new_console(130).print(table)


@app.command()
@user_errors
def run(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: list[str] = typer.Option(None, "--set", help=SET_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
    plot: str = typer.Option(None, "--plot", help="Write a time-response plot (.png/.svg/.pdf)."),
    out: str = typer.Option(None, "--out", help="Directory for result.json (and the plot)."),
    check_rate: bool = typer.Option(
        False,
        "--check-rate",
        help="Also rerun at 2x and 4x the rates (loop rate, law sub-steps, plant rate) and report "
        "the change of every metric; more than 2 % is flagged as not converged.",
    ),
):
    """Run one scenario and print its metrics beside the thesis's values.

    Exits 1 when the run is not ok (diverged or non-finite; its metrics are then null)."""

    from adaptflight.scenarios.cases import load_case, run_case

    case = load_case(scenario, set_)
    out_dir = check_out_dir(out)
    check_plot_file(plot)
    res = run_case(case)
    rate_doc = _check_rate(case, res, json_out) if check_rate else None
    if res.status == "ok":
        warn_sampled(case, res.result)
    doc = res.as_dict(versions())
    ask = getattr(case.scenario, "parameter_report", None)  # a kind mapped from a user's file
    if ask is not None:
        rep = ask()
        doc["parameters"] = rep.as_dict()
        for w in [] if json_out else rep.warnings:  # --json: in the document
            typer.echo(f"warning: parameters: {w}", err=True)
    if rate_doc is not None:
        doc["check_rate"] = rate_doc
    if out_dir is not None:
        (out_dir / "result.json").write_text(dumps(doc))
        if plot is None:
            plot = str(out_dir / f"{case.id}.png")
    if plot is not None:
        from adaptflight.report.figures import plot_case

        plot_case(res, plot)
    if json_out:
        typer.echo(dumps(doc))
    else:
        _print_run(case, doc, res.status)
    if res.status != "ok":
        typer.echo(
            f"error: the run failed ({res.status}); its metrics are undefined (null)", err=True
        )
        raise typer.Exit(EXIT_RUN_FAILED)


def _check_rate(case, res, quiet: bool) -> dict:
    """``run --check-rate``: the table of the metrics at 1x, 2x, 4x and the flag;
    ``res`` the run just made (not run again)."""
    from adaptflight.scenarios.case_analysis import RATE_TOLERANCE, check_rate

    rc = check_rate(case, base=res)
    doc = {
        "tolerance": RATE_TOLERANCE,
        "reason": rc.reason or None,
        "runs": {str(f): {"overrides": ov, "metrics": m} for f, (ov, m) in rc.runs.items()},
        "relative_change": rc.change,
        "flagged": rc.flagged,
        "converged": rc.converged,
    }
    if quiet:
        return doc
    console = new_console()
    if rc.reason:
        console.print(f"check-rate: {rc.reason}")
        return doc
    table = new_table()
    for col in ("metric", *(f"x{f}" for f in rc.runs), "max change"):
        table.add_column(col, justify="left" if col == "metric" else "right")

    def fmt(v):
        if isinstance(v, list):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return f"{v:.4g}" if isinstance(v, int | float) else "n/a"

    for k, ch in rc.change.items():
        mark = " [red]> 2 %[/]" if k in rc.flagged else ""
        cells = [fmt(m.get(k)) for _, m in rc.runs.values()]
        table.add_row(k, *cells, f"{100 * ch:.3g} %{mark}")
    console.print(table)
    for f, (ov, _) in rc.runs.items():
        if ov:
            console.print(f"x{f}: " + ", ".join(f"{k} = {v}" for k, v in ov.items()))
    if rc.flagged:
        typer.echo(
            f"warning: not converged in the step: {', '.join(rc.flagged)} move by more than "
            f"{100 * RATE_TOLERANCE:g} % at the finer rates",
            err=True,
        )
    return doc


def _print_run(case, doc: dict, status: str) -> None:
    console = new_console()
    console.print(f"[bold]{case.id}[/]: {case.description}")
    table = new_table()
    for col in ("metric", "ours", "thesis", "ratio"):
        table.add_column(col, justify="left" if col == "metric" else "right")
    for k, v in doc["metrics"].items():
        th = doc["thesis"].get(k)
        num = isinstance(v, int | float)
        ratio = f"{v / th:.3f}" if th and num else "-"
        ours = f"{v:.4g}" if num else ("n/a (run failed)" if v is None else str(v))
        table.add_row(k, ours, "-" if th is None else f"{th:g}", ratio)
    console.print(table)
    if case.source:
        console.print(f"{'thesis' if case.thesis else 'source'}: {case.source}")
    console.print(f"status: {status}")


@app.command()
@user_errors
def tdm(
    scenario: str = typer.Argument(..., help="A pitch scenario: id, alias or TOML case file."),
    set_: list[str] = typer.Option(None, "--set", help=SET_HELP),
    resolution: float = typer.Option(0.005, help="Candidate spacing, s: 0.01 or 0.005."),
    max_delay: float = typer.Option(0.1, help="Largest extra delay tried, s (in (0, 1])."),
    plot: str = typer.Option(None, "--plot", help="Write the delay-margin curves to this file."),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """Time-delay margin of a scenario's controller by simulation (Table 13.12), nominal and
    minimum-phase-margin vehicles, every candidate delay in one batch.

    A loop still stable at the largest candidate is reported as "> max_delay (search limit)",
    one unstable without added delay as such (never as a margin)."""
    from adaptflight.scenarios.case_analysis import case_delay_margin
    from adaptflight.scenarios.cases import load_case

    case = load_case(scenario, set_)
    check_plot_file(plot)
    warn_sampled(case)
    with Progress("tdm") as bar:
        bar.update("simulating the candidate delays", 0, 1)
        res = case_delay_margin(case, resolution=resolution, max_delay=max_delay)
    if plot is not None:
        from adaptflight.report.figures import plot_delay_margin

        plot_delay_margin({f"{case.id}, {k}": v for k, v in res.items()}, plot)
    doc = {
        "scenario": case.id,
        "resolution_s": resolution,
        "margins_s": {
            k: (v.margin if v.stable_without_delay and not v.at_search_limit else None)
            for k, v in res.items()
        },
        "margin_text": {k: v.describe() for k, v in res.items()},
        "at_search_limit": {k: v.at_search_limit for k, v in res.items()},
        "stable_without_delay": {k: v.stable_without_delay for k, v in res.items()},
        "delays_s": {k: v.delays.tolist() for k, v in res.items()},
        "stable": {k: v.stable.tolist() for k, v in res.items()},
    }
    lin = None
    if type(case.scenario).__name__ == "AutopilotScenario":
        from adaptflight.scenarios.case_analysis import case_rate_loop_margins

        lin = case_rate_loop_margins(case)
        doc["rate_loop_margins"] = {
            ax: {"gain_margin_db": m.gain_margin_db, "phase_margin_deg": m.phase_margin_deg,
                 "w_gc_rad_s": m.w_gc, "delay_margin_s": m.delay_margin}
            for ax, m in lin.items()
        }  # fmt: skip
    if json_out:
        typer.echo(dumps(doc))
        return
    for k, v in res.items():
        typer.echo(f"{case.id}, {k} vehicle: time-delay margin {v.describe()}")
    for ax, m in (lin or {}).items():
        typer.echo(
            f"  {ax} rate loop (linearised, baseline, delays exact): gain margin "
            f"{m.gain_margin_db:.1f} dB, phase margin {m.phase_margin_deg:.1f} deg at "
            f"{m.w_gc:.1f} rad/s, delay margin {m.delay_margin * 1e3:.1f} ms"
        )


@design_app.command("l1-filter")
@user_errors
def design_l1_filter(
    scenario: str = typer.Argument(
        ..., help="An L1 scenario: pitch-*-l1 or aircraft-l1-*, an alias or a TOML case file."
    ),  # fmt: skip
    set_: list[str] = typer.Option(None, "--set", help=SET_HELP),
    plot: str = typer.Option(None, "--plot", help="Write the ||G_d G_1||_L1-vs-K curve (pitch)."),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """The L1 filter design behind a scenario: ||G_d G_1||_L1 against K and the stability limits
    (Fig. 13.6), or the reference-system thresholds of Thm 10.4.2 (Figs. 10.1-10.2)."""
    from adaptflight.scenarios.case_analysis import case_filter_design
    from adaptflight.scenarios.cases import load_case

    case = load_case(scenario, set_)
    check_plot_file(plot)
    with Progress("design") as bar:
        bar.update("sweeping the filter gain", 0, 1)
        doc = case_filter_design(case)
    if plot is not None and "curve" in doc:
        from adaptflight.report.figures import plot_l1_filter_design

        plot_l1_filter_design(plot)
    if json_out:
        typer.echo(dumps(doc))
        return
    typer.echo(f"{case.id}: {doc['kind']}")
    for k, v in doc.items():
        if k not in ("kind", "curve"):
            typer.echo(f"  {k}: {v:.4g}" if isinstance(v, float) else f"  {k}: {v}")


@app.command()
@user_errors
def dc8(
    design: str = typer.Option("l1", help="baseline, mrac or l1 (Sec. 9.5 / 10.6)."),
    reference: str = typer.Option("pulse", help="pulse (1 deg, 10 s) or sines."),
    k: float = typer.Option(300.0, "--k", help="L1 filter gain K."),
    mode: str = typer.Option("KD", help="L1 filter structure: KD or C."),
    sign: str = typer.Option("corrected", help="L1 law sign: corrected or printed."),
    t_end: float = typer.Option(20.0, help="Duration, s."),
    scenario: str = typer.Option(
        None,
        help="A registered DC-8 scenario (aircraft-..., or an alias DC8-...); overrides "
        "the options above.",
    ),  # fmt: skip
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """Fly the DC-8 short-period augmentation example and compare alpha with the nominal loop.

    Exits 1 when the run is not ok (its windows are then null)."""
    import numpy as np

    from adaptflight.errors import ParameterError, describe
    from adaptflight.scenarios import DC8Scenario, run_dc8
    from adaptflight.scenarios.cases import load_case

    if scenario is not None:
        sc = load_case(scenario).scenario
        if not isinstance(sc, DC8Scenario):
            raise ParameterError(describe("--scenario", "a DC-8 scenario (aircraft-...)", scenario))
        design, reference, t_end = sc.design, sc.reference, sc.t_end
    else:
        sc = DC8Scenario(design=design, reference=reference, K=k, mode=mode, sign=sign, t_end=t_end)
    out = run_dc8(sc)
    edges = [float(t) for t in np.arange(0.0, t_end, 5.0)]
    windows = [(t0, min(t0 + 5.0, t_end), out.window_max(t0, t0 + 5.0)) for t0 in edges]
    est = {key: np.round(v, 4).tolist() for key, v in out.final_estimates().items()}
    status = str(out.result.status[0])
    if json_out:
        typer.echo(
            dumps(
                {
                    "scenario": vars(sc),
                    "status": status,
                    "failed_at": float(out.result.failed_at[0]),
                    "max_abs_alpha_error_deg": [
                        {"t0": a, "t1": b, "value": v} for a, b, v in windows
                    ],
                    "final_estimates": est,
                }
            )
        )
    else:
        console = new_console(100)
        console.print(f"DC-8 {design}, {reference}, {sc.hz} Hz, {t_end:g} s")
        table = new_table()
        table.add_column("window, s")
        table.add_column("max |alpha - alpha_n|, deg", justify="right")
        for a, b, v in windows:
            table.add_row(f"[{a:g}, {b:g})", "n/a (run failed)" if v != v else f"{v:.4g}")
        console.print(table)
        console.print(
            f"status: {status}"
            + (f" at t = {out.result.failed_at[0]:.3f} s" if status != "ok" else "")
        )
        for key, v in est.items():
            console.print(f"{key}_hat(t_end) = {v}")
    if status != "ok":
        raise typer.Exit(EXIT_RUN_FAILED)
