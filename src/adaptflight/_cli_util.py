"""Helpers of the command line: one error path, output checks, progress, JSON.

Exit codes (``adaptflight --help`` states them too):

* 0: success;
* 1: the command ran but a simulated run failed (status ``diverged`` or ``nonfinite``; its
  metrics are null);
* 2: invalid input or an unusable output path (nothing was run or written).
"""

from __future__ import annotations

import functools
import json
import os
import tempfile
from pathlib import Path

import typer

from adaptflight._json import jsonable
from adaptflight.errors import DimensionError, ParameterError

EXIT_OK, EXIT_RUN_FAILED, EXIT_USAGE = 0, 1, 2

PLOT_FORMATS = (".png", ".svg", ".pdf")


class UsageError(ParameterError):
    """A command-line input that is invalid (exit code 2)."""


def fail(message: str) -> None:
    """Print ``error: message`` on stderr and exit with code 2."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(EXIT_USAGE)


def user_errors(fn):
    """Turn every validation error of the library into one line on stderr and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except (ParameterError, DimensionError) as exc:
            fail(str(exc))
        except OSError as exc:  # the machine, not the code: a full disk, a vanished directory
            where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
            fail(f"cannot write{where} ({exc.strerror or exc}); nothing after it was written")

    return wrapper


def _probe_dir(d: Path, option: str) -> None:
    try:
        fd, tmp = tempfile.mkstemp(prefix=".adaptflight-probe-", dir=d)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise UsageError(f"{option}: cannot write in {str(d)!r} ({exc.strerror})") from None


def check_out_dir(path: str | None, option: str = "--out", create: bool = True) -> Path | None:
    """``path`` as a directory that exists (created, unless ``create`` is False: then only
    checked that it can be) and can be written, checked before any work; else UsageError
    naming the option. An empty path is refused (it would write into the working directory)."""
    if path is None:
        return None
    if not str(path).strip():
        raise UsageError(f"{option}: an empty path; give a directory (e.g. {option} out)")
    d = Path(path)
    if d.exists() and not d.is_dir():
        raise UsageError(f"{option}: {str(d)!r} exists and is not a directory")
    if not create and not d.exists():
        parent = next(p for p in d.absolute().parents if p.exists())
        if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
            raise UsageError(
                f"{option}: cannot create {str(d)!r} ({str(parent)!r} is not writable)"
            )
        return d
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option}: cannot create {str(d)!r} ({exc.strerror})") from None
    _probe_dir(d, option)
    return d


def check_plot_file(path: str | None, option: str = "--plot") -> Path | None:
    """``path`` as a new or overwritable figure file whose format matplotlib writes here
    (``.png``, ``.svg``, ``.pdf``), in a writable directory; checked before any work."""
    if path is None:
        return None
    p = Path(path)
    if p.suffix.lower() not in PLOT_FORMATS:
        raise UsageError(
            f"{option}: value {path!r} is invalid (a file ending in {', '.join(PLOT_FORMATS)})"
        )
    if p.is_dir():
        raise UsageError(f"{option}: {path!r} is a directory; give a file name such as x.png")
    check_out_dir(str(p.parent) if str(p.parent) else ".", f"{option} (its directory)")
    if p.exists() and not os.access(p, os.W_OK):
        raise UsageError(f"{option}: {path!r} exists and cannot be overwritten")
    return p


def dumps(doc) -> str:
    """Strict JSON (no NaN tokens): what ``--json`` prints."""
    return json.dumps(jsonable(doc), indent=2, allow_nan=False, default=str)


class Progress:
    """Progress on stderr fed by ``update(stage, done, total)`` callbacks: a rich bar on a
    terminal, one plain line per stage when ``ADAPTFLIGHT_PROGRESS=1`` (logs, ``make demo``
    piped), silent otherwise (so ``--json`` output stays clean when captured)."""

    def __init__(self, title: str, enabled: bool = True):
        from rich.console import Console

        self._console = Console(stderr=True)
        forced = os.environ.get("ADAPTFLIGHT_PROGRESS") == "1"
        self._bar_on = enabled and self._console.is_terminal
        self._lines = enabled and forced and not self._bar_on
        self._title = title
        self._bar = self._task = None
        self._last = None
        if self._bar_on:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(
                TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                console=self._console, transient=True,
            )  # fmt: skip
            self._task = self._bar.add_task(title, total=1)

    def __enter__(self):
        if self._bar is not None:
            self._bar.start()
        return self

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.stop()

    def update(self, stage: str, done: int, total: int) -> None:
        if self._bar is not None:
            self._bar.update(
                self._task, description=f"{self._title}: {stage}", completed=done, total=total
            )
        elif self._lines and stage != self._last:
            typer.echo(f"[{self._title} {done}/{total}] {stage}", err=True)
        self._last = stage
