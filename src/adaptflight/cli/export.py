"""``adaptflight export``: a design's flight code (C99, PX4 and ArduPilot templates)."""

from __future__ import annotations

import typer

from adaptflight._cli_util import (
    check_out_dir,
    dumps,
    user_errors,
)
from adaptflight.cli._app import app
from adaptflight.cli._common import SCENARIO_HELP, SET_HELP


@app.command()
@user_errors
def export(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    out: str = typer.Option(..., "--out", help="Directory for the C module and its files."),
    real: str = typer.Option("double", "--real", help="Default precision: double or float."),
    name: str = typer.Option(None, "--name", help="C prefix (default: the scenario id)."),
    set_: list[str] = typer.Option(None, "--set", help=SET_HELP),
    allow_unstable_law: bool = typer.Option(
        False, "--allow-unstable-law", help="Export even if a sampled law is unstable at its rate."
    ),
    envelope_factor: float = typer.Option(
        None,
        "--envelope-factor",
        help="Margin of the input envelope over the case's own flight (default 10).",
    ),
    json_out: bool = typer.Option(False, "--json", help="Machine-readable output."),
):
    """Export the scenario's augmentation as embeddable C99 (<name>.h/.c), with test vectors
    recorded from the Python controller, check_<name>.c, a README and PX4 / ArduPilot templates.

    Refused (exit 2) for a case without an augmentation, a component the export does not cover,
    or a design whose sampled adaptive law is unstable at its rate (unless
    --allow-unstable-law)."""
    from adaptflight.analysis.sampled import check_design
    from adaptflight.codegen.export import check_name
    from adaptflight.codegen.from_case import ENVELOPE_FACTOR, design_of, export_case
    from adaptflight.errors import ParameterError
    from adaptflight.scenarios.cases import case_controller, load_case

    if real not in ("double", "float"):
        raise ParameterError(f"--real: value {real!r} is invalid (double or float)")
    factor = ENVELOPE_FACTOR if envelope_factor is None else envelope_factor
    case = load_case(scenario, set_)
    cname = check_name(name or case.id.replace("-", "_").replace(".", "_").lower())
    out_dir = check_out_dir(out, create=False)  # created only when everything is written
    ctrl = design_of(case_controller(case))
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
    res, acc = export_case(case, out_dir, name=cname, real=real, envelope_factor=factor)
    doc = {
        "scenario": case.id,
        "name": res.name,
        "real": real,
        "design_sha256": res.digest,
        "rate_hz": 1.0 / res.augmentation.ts,
        "files": [str(p) for p in res.files],
        "sampled_law_check": {"passed": check.passed, "text": check.describe()},
        "envelope": {"origin": res.augmentation.guard.origin,
                     "reset_after_ticks": res.augmentation.guard.reset_after},
        "float_accuracy": None if acc is None else acc.as_dict(),
    }  # fmt: skip
    if json_out:
        typer.echo(dumps(doc))
        return
    typer.echo(f"{case.id}: exported {res.name} ({real}, {doc['rate_hz']:g} Hz), design sha256 "
               f"{res.digest[:16]}...")  # fmt: skip
    for p in res.files:
        typer.echo(f"  wrote {p}")
    typer.echo(check.describe())
    typer.echo(f"envelope: {res.augmentation.guard.origin}")
    if acc is not None:
        cl = "-" if acc.closed_loop is None else f"{acc.closed_loop:.2g}"
        typer.echo(f"float build: {acc.replay:.2g} on the test vectors, {cl} in closed loop")
        if acc.note:
            typer.echo(f"warning: {acc.note}", err=True)
    if not check.passed:
        typer.echo("warning: exported although a sampled law is unstable at its rate", err=True)
