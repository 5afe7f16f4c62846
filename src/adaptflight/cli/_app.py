"""The command line's Typer application, its start-up callback and the ``design`` group."""

from __future__ import annotations

import typer

from adaptflight import __version__
from adaptflight._cli_util import (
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


design_app = typer.Typer(help="Design analyses of a scenario's controller.", no_args_is_help=True)

app.add_typer(design_app, name="design")
