"""Reproduce Sec. IV of the paper in one command: figures, tables, REPORT.md and results.json.

``reproduce(out_dir)`` runs every experiment of :func:`experiments.plan` over the seeds, builds
the tables (:mod:`.tables`), draws the figures (:mod:`.figures`) and writes the report
(:mod:`.report`). ``register(app)`` adds ``uavcharge reproduce`` to a typer app. See
docs/reproduce.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import lazy_loader

if TYPE_CHECKING:
    from uavcharge.reproduce.api import ReproduceError, RunFailed, reproduce
    from uavcharge.reproduce.cli import register

__all__ = ["ReproduceError", "RunFailed", "register", "reproduce"]

# Imported on first use: the experiments bring the engine, scipy and pandas, which
# `uavcharge --help` does not need.
__getattr__, __dir__, _ = lazy_loader.attach(
    __name__,
    submod_attrs={"api": ["ReproduceError", "RunFailed", "reproduce"], "cli": ["register"]},
)
