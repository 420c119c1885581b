"""All finished runs of a sweep folder as one table."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from uavcharge.sweep.store import RESERVED_COLUMNS, SweepDir

__all__ = ["collect"]


def collect(out_dir: str | Path) -> pd.DataFrame:
    """One row per finished run, in the sweep's task order.

    Columns: ``task_id``, ``seed``, the varied parameters (dotted keys), the metrics, then
    ``status`` and ``elapsed_s``. Failed and unfinished runs have no row.
    """
    store = SweepDir(Path(out_dir))
    manifest = store.manifest()
    params = list(manifest["parameters"])
    table = store.read_runs()
    if table is None:
        return pd.DataFrame(columns=["task_id", "seed", *params, "status", "elapsed_s"])
    frame = table.to_pandas()
    order = {task["id"]: i for i, task in enumerate(manifest["tasks"])}
    frame = frame.sort_values("task_id", key=lambda ids: ids.map(order)).reset_index(drop=True)
    head, tail = (
        ["task_id", "seed", *params],
        [c for c in RESERVED_COLUMNS if c not in ("task_id", "seed")],
    )
    metrics = [c for c in frame.columns if c not in head and c not in tail]
    return frame[[*head, *metrics, *tail]]
