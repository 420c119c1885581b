"""Chunks: the runs that one Dask task runs and one run file holds.

A Dask task costs about 18 ms of scheduling and a run file 4–12 ms to write, whatever the run;
a run of the tiny preset over one unit time takes 2 ms. So a sweep sends runs in chunks of
about ``TARGET_CHUNK_S`` of work (by a cheap estimate of each run), or of a fixed count
(``chunk`` in the sweep file, ``--chunk``), and writes each chunk as one file.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from uavcharge.scenario import Scenario
from uavcharge.sweep.spec import MAX_CHUNK
from uavcharge.sweep.tasks import Task

__all__ = ["TARGET_CHUNK_S", "chunks_of", "run_cost_s"]

TARGET_CHUNK_S = 0.5  # estimated work per chunk of the default size
# Per unit time: a fixed part and a part per drone or tower, from runs of the tiny and paper
# presets (1.8–3.5 ms per unit for 11 drones, 1.3–2.4 ms for 76, 9 ms for 301); stage-1 and
# stage-2 solves of the exact policies (milp) can take longer.
UNIT_BASE_S = 1e-3
UNIT_PER_DRONE_S = 3e-5


def run_cost_s(scenario: Scenario) -> float:
    """A cheap estimate of one run's wall time [s]: only to size chunks, never reported."""
    fleet = scenario.fleet
    n = fleet.n_mbs + fleet.n_chargers + fleet.n_towers
    return scenario.n_units * (UNIT_BASE_S + UNIT_PER_DRONE_S * n)


def chunks_of(tasks: Sequence[Task], size: int | None, threads: int) -> list[list[Task]]:
    """``tasks`` in order, cut into chunks of ``size`` runs, or by default of about
    ``TARGET_CHUNK_S`` of estimated work and at most an equal share of ``threads``
    (so that every worker thread has a chunk)."""
    if size is not None:
        return [list(tasks[i : i + size]) for i in range(0, len(tasks), size)]
    share = max(math.ceil(len(tasks) / max(threads, 1)), 1)
    cap = min(share, MAX_CHUNK)
    chunks: list[list[Task]] = []
    current: list[Task] = []
    work_s = 0.0
    for task in tasks:
        current.append(task)
        work_s += run_cost_s(task.scenario)
        if len(current) >= cap or work_s >= TARGET_CHUNK_S:
            chunks.append(current)
            current, work_s = [], 0.0
    if current:
        chunks.append(current)
    return chunks
