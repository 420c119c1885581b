"""Monte Carlo and parameter sweeps of the simulator, serially or on Dask.

``sweep(spec_or_file, out_dir)`` runs every (parameters, seed) task not yet done in ``out_dir``
and returns the results as a table; ``collect(out_dir)`` reads them back. See docs/sweeps.md.
"""

from uavcharge.sweep.api import FailedRunsError, sweep
from uavcharge.sweep.collect import collect
from uavcharge.sweep.runner import SweepInterrupted, SweepReport, run_sweep
from uavcharge.sweep.spec import SeedRange, SweepError, SweepSpec
from uavcharge.sweep.tasks import Task, expand, task_id

__all__ = [
    "FailedRunsError",
    "SeedRange",
    "SweepError",
    "SweepInterrupted",
    "SweepReport",
    "SweepSpec",
    "Task",
    "collect",
    "expand",
    "run_sweep",
    "sweep",
    "task_id",
]
