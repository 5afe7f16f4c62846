"""``python -m adaptflight.cli``."""

from adaptflight.cli import app

app()
