"""``python -m uavcharge``: the command line."""

from uavcharge.cli import app

app()
