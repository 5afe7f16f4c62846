"""``adaptflight replay|boundary``: log replay and failure boundaries of the 6-DOF cases."""

from __future__ import annotations

import typer

from adaptflight._cli_util import (
    Progress,
    check_plot_file,
    dumps,
    user_errors,
)
from adaptflight.cli._app import app
from adaptflight.cli._common import SET_HELP


@app.command()
@user_errors
def replay(
    log: str = typer.Argument(..., help="A PX4 ULog (.ulg) or an ArduPilot DataFlash log (.bin)."),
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
        "log_notes": list(lg.notes), "flying_segment": out["segment"],
    }  # fmt: skip
    for note in lg.notes:  # what was cut out of the log, on stderr (stdout stays the output)
        typer.echo(f"warning: {lg.path}: {note}", err=True)
    if json_out:
        typer.echo(dumps(doc))
        return
    seg = out["segment"]
    typer.echo(f"{lg.path}: {lg.duration:.1f} s at {lg.rate} Hz ({', '.join(lg.topics.values())})")
    typer.echo(
        f"  replayed the longest flying segment: {seg['start_s']:.1f} s + {seg['duration_s']:.1f}"
        f" s of {seg['log_duration_s']:.1f} s (flying {100 * seg['flying_fraction']:.0f} %, "
        f"{seg['source']})"
    )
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
    set_: list[str] = typer.Option(None, "--set", help=SET_HELP),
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
    # the work, said before it starts: per scheme a first grid and `steps` refinements of a few
    # intensities, each a batch of max(1, mc) flights
    typer.echo(f"{case.id}: {len(names)} scheme(s) x {steps + 1} bisection batches of up to "
               f"{max(1, mc) * 6} flights", err=True)  # fmt: skip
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
