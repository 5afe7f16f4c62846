"""Command line: ``adaptflight list|run|tdm|design|dc8|campaign|reproduce|figures|version``.

Every command takes the same scenario namespace (the ids of ``list``, their thesis aliases S1-S4,
DC8-..., or a TOML case file, with ``--set``), validates all input and checks its output paths
before any work, and exits with 0 (success), 1 (a simulated run failed: diverged or non-finite,
its metrics null) or 2 (invalid input or output path; nothing run or written). Heavy imports
(python-control, matplotlib, the scenarios) happen inside the commands that need them.

One module per command group (``reproduce``, ``cases``, ``autopilot``, ``studies``,
``export``), each registering its commands on the one application of ``_app``.
"""

# isort: off
# the command groups register their commands in this order (the order of --help)
from adaptflight.cli import reproduce  # noqa: F401
from adaptflight.cli import cases  # noqa: F401
from adaptflight.cli import autopilot  # noqa: F401
from adaptflight.cli import studies  # noqa: F401
from adaptflight.cli import export  # noqa: F401
from adaptflight.cli._app import app

# isort: on

__all__ = ["app"]
