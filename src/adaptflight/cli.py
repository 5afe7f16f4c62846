"""Command line: ``adaptflight list|run|tdm|design|dc8|campaign|reproduce|figures|version``.

Every command takes the same scenario namespace (the ids of ``list``, their thesis aliases S1-S4,
DC8-..., or a TOML case file, with ``--set``), validates all input and checks its output paths
before any work, and exits with 0 (success), 1 (a simulated run failed: diverged or non-finite,
its metrics null) or 2 (invalid input or output path; nothing run or written). Heavy imports
(python-control, matplotlib, the scenarios) happen inside the commands that need them.
"""

from __future__ import annotations

import contextlib
import os

import typer

from adaptflight import __version__
from adaptflight._cli_util import (
    EXIT_RUN_FAILED,
    Progress,
    check_out_dir,
    check_plot_file,
    dumps,
    user_errors,
)

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Adaptive augmentation of flight controllers (MRAC, L1) and analysis. "
    "Exit codes: 0 success, 1 a simulated run failed (diverged/non-finite), 2 invalid input.",
)


def _show_version(value: bool) -> None:
    if value:
        typer.echo(__version__)
        raise typer.Exit()


@app.callback()
@user_errors
def _main(
    version: bool = typer.Option(
        False, "--version", callback=_show_version, is_eager=True, help="Print the version."
    ),
) -> None:
    """adaptflight command line."""
    from adaptflight._env import check_environment
    from adaptflight._threads import blas_threads

    check_environment()  # every variable, before any work (exit 2 naming it)
    if blas_threads():  # one process, many small matrices: BLAS threads only add contention
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=blas_threads(), user_api="blas")


def _console(width: int = 110):
    from rich.console import Console

    return Console(width=width)


def _table(**kw):
    from rich.table import Table

    return Table(**kw)


def _warn_sampled(case, result=None) -> None:
    """Warn on stderr when a sampled adaptive law of the case is unstable at its rate (with a
    run's ``result``, also the signal-dependent channels at the run's largest regressors)."""
    from adaptflight.analysis.sampled import check_design, regressor_peaks
    from adaptflight.scenarios.cases import case_controller

    ctrl = case_controller(case)
    peaks = regressor_peaks(ctrl, result) if result is not None else None
    chk = check_design(ctrl, peaks)
    if not chk.passed:
        bad = [c for c in chk.laws if not c.stable]
        where = (
            "at the run's largest regressor values (at least transiently: the estimates chatter "
            "there)" if peaks else "(the estimate cannot settle; results are those of a "
            "switching law)"
        )  # fmt: skip
        typer.echo(
            f"warning: {case.id}: a sampled adaptive law is unstable at its rate {where}:\n  "
            + "\n  ".join(
                f"{c.part} {c.channel}: spectral radius per tick {c.spectral_radius:.3g}, "
                f"largest stable gain {c.max_stable_gain:.4g}"
                for c in bad
            ),
            err=True,
        )


def _versions() -> dict:
    from adaptflight._versions import package_versions

    return package_versions()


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
            meta = {"command": f"adaptflight reproduce{flags}", "versions": _versions()}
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
    table = _table(title="adaptflight: thesis values beside ours")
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
    console = _console(130)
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
    table = _table(title="adaptflight scenarios")
    table.add_column("id", no_wrap=True)
    table.add_column("description")
    for i, d in rows:
        table.add_row(i, d)
    _console(130).print(table)


_SET_HELP = "Change a field: scenario.FIELD=VALUE or design.FIELD=VALUE (TOML syntax)."
_SCENARIO_HELP = "A scenario id (see 'list'), an alias (S1-S4, DC8-...) or a TOML case file."


@app.command()
@user_errors
def run(
    scenario: str = typer.Argument(..., help=_SCENARIO_HELP),
    set_: list[str] = typer.Option(None, "--set", help=_SET_HELP),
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
        _warn_sampled(case, res.result)
    doc = res.as_dict(_versions())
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
    console = _console()
    if rc.reason:
        console.print(f"check-rate: {rc.reason}")
        return doc
    table = _table()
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
    console = _console()
    console.print(f"[bold]{case.id}[/]: {case.description}")
    table = _table()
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
    set_: list[str] = typer.Option(None, "--set", help=_SET_HELP),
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
    _warn_sampled(case)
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


@app.command()
@user_errors
def replay(
    log: str = typer.Argument(..., help="A PX4 ULog (.ulg)."),
    design: str = typer.Option(..., "--design", help="Replay design file (TOML)."),
    rate: int = typer.Option(None, help="Replay rate, Hz (default: the torque setpoint's)."),
    plot: str = typer.Option(None, "--plot", help="Write the replay figure to this file."),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """Shadow-mode replay: run an augmentation's observer/predictor and laws over a log's body
    rates and torque setpoints without closing the loop (what it would have commanded and
    estimated), and identify each rate axis (gain, pole, delay, 95 % intervals; says when the
    log is too weakly excited to trust)."""
    from adaptflight.scenarios.autopilot import load_replay_design, replay_log

    check_plot_file(plot)
    spec = load_replay_design(design)
    with Progress("replay") as bar:
        bar.update("replaying the log", 0, 1)
        out = replay_log(log, spec, rate)
    if plot is not None:
        from adaptflight.report.figures import plot_replay

        plot_replay(out, plot)
    lg, rep = out["log"], out["replay"]
    doc = {
        "log": lg.path, "rate_hz": lg.rate, "duration_s": lg.duration, "topics": lg.topics,
        "scheme": spec["scheme"], "shadow": rep.summary(),
        "identification": [f.as_dict() for f in out["fits"]],
        "design_gain_rad_s2_per_unit": out["design_gain"],
        "law_substeps": out["law_substeps"], "stable_as_sampled": out["sampled_check"].passed,
        "log_notes": list(lg.notes),
    }  # fmt: skip
    for note in lg.notes:  # what was cut out of the log, on stderr (stdout stays the output)
        typer.echo(f"warning: {lg.path}: {note}", err=True)
    if json_out:
        typer.echo(dumps(doc))
        return
    typer.echo(f"{lg.path}: {lg.duration:.1f} s at {lg.rate} Hz ({', '.join(lg.topics.values())})")
    chk = out["sampled_check"]
    typer.echo(
        f"  {spec['scheme']} design at {lg.rate} Hz x {out['law_substeps']} law sub-steps: "
        + ("stable as sampled" if chk.passed else "UNSTABLE as sampled (the replay diverges)")
    )
    sm = rep.summary()
    for k, ax in enumerate(("roll", "pitch", "yaw")):
        f = out["fits"][k]
        typer.echo(
            f"  {ax}: shadow {spec['scheme']} u_a rms {sm['u_a_rms'][k]:.3g}, peak "
            f"{sm['u_a_peak'][k]:.3g}; prediction error peak {sm['e_peak_rad_s'][k]:.3g} rad/s"
        )
        typer.echo(
            f"    identified: gain {f.gain:.4g} +- {f.gain_ci:.2g} rad/s^2 per unit (design "
            f"{out['design_gain'][k]:.4g}), pole {f.pole:.3g} +- {f.pole_ci:.2g} 1/s, delay "
            f"{f.delay * 1e3:.0f} ms; {'trusted' if f.trustworthy else 'NOT trusted'}: {f.reason}"
        )


@app.command()
@user_errors
def boundary(
    scenario: str = typer.Argument(
        ..., help="An autopilot case (px4-*, ardupilot-*) or a thesis-vehicle 6-DOF case (quad-*)."
    ),
    family: str = typer.Option(
        ..., "--family", help="wind, gust, turbulence, loss, payload, delay, noise."
    ),
    metric: str = typer.Option("horizontal_drift_m", "--metric", help="Metric of the envelope."),
    limit: float = typer.Option(..., "--limit", help="The envelope: metric <= limit."),
    lo: float = typer.Option(0.0, "--lo", help="Smallest intensity tried."),
    hi: float = typer.Option(None, "--hi", help="Largest intensity tried (default per family)."),
    schemes: str = typer.Option("baseline,l1,l1pwc,mrac", "--schemes", help="Comma-separated."),
    mc: int = typer.Option(0, "--mc", help="Sampled vehicles per intensity (0: nominal only)."),
    steps: int = typer.Option(3, "--steps", help="Bisection steps."),
    set_: list[str] = typer.Option(None, "--set", help=_SET_HELP),
    plot: str = typer.Option(None, "--plot", help="Write survival vs intensity to this file."),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """Failure boundary: per controller, the largest disturbance intensity at which the run stays
    ok with METRIC <= LIMIT (batched bisection, all candidates of a step in one batch); with
    --mc N, the intensity 95 % of N sampled vehicles survive."""
    from adaptflight.errors import ParameterError
    from adaptflight.scenarios.cases import load_case
    from adaptflight.scenarios.envelope import FAMILIES

    case = load_case(scenario, set_)
    sc = case.scenario
    if not hasattr(sc, "boundary"):  # the scenario kinds with a failure boundary
        raise ParameterError(
            f"scenario: value {case.id!r} is invalid (an autopilot case: px4-*, ardupilot-*, or "
            "a thesis-vehicle 6-DOF case: quad-*)"
        )
    if mc and not sc.boundary_monte_carlo:
        raise ParameterError(f"--mc: value {mc!r} is invalid (0 for the quad-* cases)")
    if family not in FAMILIES:
        raise ParameterError(f"--family: value {family!r} is invalid (one of {sorted(FAMILIES)})")
    check_plot_file(plot)
    names = [x.strip() for x in schemes.split(",") if x.strip()]
    bad = [x for x in names if x not in ("baseline", "l1", "l1pwc", "mrac")]
    if bad or not names:
        raise ParameterError(f"--schemes: value {schemes!r} is invalid (baseline, l1, l1pwc, mrac)")
    rate = sc.loop_rate
    default_hi = {"wind": 20.0, "gust": 25.0, "turbulence": 5.0, "loss": 1.0, "payload": 2.0,
                  "noise": 50.0, "delay": 0.1 * rate}  # fmt: skip
    top = default_hi[family] if hi is None else hi
    unit = FAMILIES[family][0]
    results = {}
    with Progress("boundary") as bar:
        for i, sname in enumerate(names):
            bar.update(f"{sname}: bisecting", i, len(names))
            results[sname] = sc.boundary(sname, family, metric, limit, lo, top, n_mc=mc,
                                         steps=steps)  # fmt: skip
    if plot is not None:
        from adaptflight.report.figures import plot_boundary

        plot_boundary(results, plot, family=family, unit=unit, metric=metric, limit=limit)
    doc = {
        "scenario": case.id, "family": family, "unit": unit, "metric": metric, "limit": limit,
        "mc": mc,
        "boundary": {k: {"value": r.boundary, "bracket": list(r.bracket), "text": r.describe(unit),
                         "monotone": r.monotone, "tried": r.tried} for k, r in results.items()},
    }  # fmt: skip
    if json_out:
        typer.echo(dumps(doc))
        return
    typer.echo(f"{case.id}: {family} ({FAMILIES[family][1]}), envelope {metric} <= {limit:g}")
    for k, r in results.items():
        note = "" if r.monotone else " (not monotone on the grid: see --json)"
        typer.echo(f"  {k:9s} {r.describe(unit)}{note}")


design_app = typer.Typer(help="Design analyses of a scenario's controller.", no_args_is_help=True)
app.add_typer(design_app, name="design")


@design_app.command("l1-filter")
@user_errors
def design_l1_filter(
    scenario: str = typer.Argument(
        ..., help="An L1 scenario: pitch-*-l1 or aircraft-l1-*, an alias or a TOML case file."
    ),  # fmt: skip
    set_: list[str] = typer.Option(None, "--set", help=_SET_HELP),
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
    _warn_sampled(cfg.base_case())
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
        console = _console(100)
        console.print(f"DC-8 {design}, {reference}, {sc.hz} Hz, {t_end:g} s")
        table = _table()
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
def export(
    scenario: str = typer.Argument(..., help=_SCENARIO_HELP),
    out: str = typer.Option(..., "--out", help="Directory for the C module and its files."),
    real: str = typer.Option("double", "--real", help="Default precision: double or float."),
    name: str = typer.Option(None, "--name", help="C prefix (default: the scenario id)."),
    set_: list[str] = typer.Option(None, "--set", help=_SET_HELP),
    allow_unstable_law: bool = typer.Option(
        False, "--allow-unstable-law", help="Export even if a sampled law is unstable at its rate."
    ),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """Export the scenario's augmentation as embeddable C99 (<name>.h/.c), with test vectors
    recorded from the Python controller, check_<name>.c, a README and PX4 / ArduPilot templates.

    Refused (exit 2) for a case without an augmentation, a component the export does not cover,
    or a design whose sampled adaptive law is unstable at its rate (unless
    --allow-unstable-law)."""
    from adaptflight.analysis.sampled import check_design
    from adaptflight.codegen import export_c
    from adaptflight.controllers import augmentation_of
    from adaptflight.errors import ParameterError
    from adaptflight.scenarios.cases import case_controller, load_case

    if real not in ("double", "float"):
        raise ParameterError(f"--real: value {real!r} is invalid (double or float)")
    case = load_case(scenario, set_)
    out_dir = check_out_dir(out)
    ctrl = augmentation_of(case_controller(case))
    if ctrl is None:
        raise ParameterError(
            f"scenario: case {case.id!r} runs the baseline alone; there is no augmentation to "
            "export (pick an adaptive case, e.g. pitch-loss-l1pwc)"
        )
    check = check_design(ctrl)
    if not check.passed and not allow_unstable_law:
        raise ParameterError(
            "the design's sampled adaptive law is unstable at its rate (nothing was written):\n"
            + check.describe()
            + "\nlower the gain, raise the rate, or pass --allow-unstable-law"
        )
    cname = name or case.id.replace("-", "_").lower()
    res = export_c(ctrl, out_dir, name=cname, real=real)
    doc = {
        "scenario": case.id,
        "name": res.name,
        "real": real,
        "design_sha256": res.digest,
        "rate_hz": 1.0 / res.augmentation.ts,
        "files": [str(p) for p in res.files],
        "sampled_law_check": {"passed": check.passed, "text": check.describe()},
    }
    if json_out:
        typer.echo(dumps(doc))
        return
    typer.echo(f"{case.id}: exported {res.name} ({real}, {doc['rate_hz']:g} Hz), design sha256 "
               f"{res.digest[:16]}...")  # fmt: skip
    for p in res.files:
        typer.echo(f"  wrote {p}")
    typer.echo(check.describe())
    if not check.passed:
        typer.echo("warning: exported although a sampled law is unstable at its rate", err=True)


if __name__ == "__main__":  # pragma: no cover
    app()
