"""Command line: ``adaptflight reproduce`` (more commands as the project grows)."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.table import Table

from adaptflight import __version__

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
):
    """Reproduce the thesis's results so far and print them beside the thesis values."""
    from adaptflight.report import all_checks

    checks = all_checks(include_tables=tables)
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
    soft = f", {counts['soft']} soft (Monte Carlo cells)" if counts["soft"] else ""
    console.print(
        f"{counts['match']} match, {counts['differs']} differ (see "
        f"docs/reproduction.md), {counts['erratum']} thesis errata{soft}"
    )


if __name__ == "__main__":  # pragma: no cover
    app()
