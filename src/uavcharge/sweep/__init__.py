"""Monte Carlo and parameter sweeps of the simulator, serially or on Dask.

``sweep(spec_or_file, out_dir)`` runs every (parameters, seed) task not yet done in ``out_dir``
and returns the results as a table; ``collect(out_dir)`` reads them back. See docs/sweeps.md.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from uavcharge.sweep.spec import SeedRange, SweepError, SweepSpec
from uavcharge.sweep.tasks import Task, expand, task_id

if TYPE_CHECKING:
    from uavcharge.sweep.api import FailedRunsError, sweep
    from uavcharge.sweep.compare import paired_table
    from uavcharge.sweep.runner import (
        SweepInterrupted,
        SweepPreview,
        SweepReport,
        preview_sweep,
        run_sweep,
    )
    from uavcharge.sweep.store import SweepLocked, SweepWriteError
    from uavcharge.sweep.table import collect

__all__ = [
    "FailedRunsError",
    "SeedRange",
    "SweepError",
    "SweepInterrupted",
    "SweepLocked",
    "SweepPreview",
    "SweepReport",
    "SweepSpec",
    "SweepWriteError",
    "Task",
    "collect",
    "expand",
    "paired_table",
    "preview_sweep",
    "run_sweep",
    "sweep",
    "task_id",
]

# Imported on first use: the store and the tables bring pandas and pyarrow, which a Dask
# worker unpickling a chunk (uavcharge.sweep.tasks) never needs.
_LAZY = {
    "FailedRunsError": "uavcharge.sweep.api",
    "sweep": "uavcharge.sweep.api",
    "collect": "uavcharge.sweep.table",  # not a module named collect: see tests/test_package.py
    "paired_table": "uavcharge.sweep.compare",
    "SweepInterrupted": "uavcharge.sweep.runner",
    "SweepPreview": "uavcharge.sweep.runner",
    "SweepReport": "uavcharge.sweep.runner",
    "preview_sweep": "uavcharge.sweep.runner",
    "run_sweep": "uavcharge.sweep.runner",
    "SweepLocked": "uavcharge.sweep.store",
    "SweepWriteError": "uavcharge.sweep.store",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'uavcharge.sweep' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
