"""Helpers shared by the command groups: consoles, tables, the sampled-law warning, versions."""

from __future__ import annotations

import typer


def new_console(width: int = 110):
    from rich.console import Console

    return Console(width=width)


def new_table(**kw):
    from rich.table import Table

    return Table(**kw)


def warn_sampled(case, result=None) -> None:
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


def versions() -> dict:
    from adaptflight._versions import package_versions

    return package_versions()


SET_HELP = "Change a field: scenario.FIELD=VALUE or design.FIELD=VALUE (TOML syntax)."

SCENARIO_HELP = "A scenario id (see 'list'), an alias (S1-S4, DC8-...) or a TOML case file."
