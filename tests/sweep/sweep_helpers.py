"""Plain helpers shared by the sweep tests."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq


def assert_same_results(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal tables but for ``elapsed_s``, the one column that is timed, not computed."""
    pd.testing.assert_frame_equal(
        a.drop(columns="elapsed_s").reset_index(drop=True),
        b.drop(columns="elapsed_s").reset_index(drop=True),
    )


def run_files(out_dir: Path) -> dict[str, int]:
    """Run file name -> modification time (ns): shows that a resume rewrote none."""
    return {p.name: p.stat().st_mtime_ns for p in (out_dir / "runs").iterdir()}


def run_ids(out_dir: Path) -> list[str]:
    """The task ids of the rows of every run file (a chunk's file holds several)."""
    runs = out_dir / "runs"
    files = sorted(runs.glob("*.parquet")) if runs.is_dir() else []
    return [
        tid for p in files for tid in pq.read_table(p, columns=["task_id"])["task_id"].to_pylist()
    ]


def temporary_files(out_dir: Path) -> list[Path]:
    """Leftovers of interrupted writes anywhere in a sweep folder."""
    return sorted(out_dir.rglob("*.tmp"))


class StandIn:
    """A fast stand-in for ``simulate``: a summary that depends on the scenario and seed only.

    Counts its calls, so a test can tell which runs a sweep computed.
    """

    def __init__(self) -> None:
        self.calls: list[tuple[int, int]] = []  # (n_mbs, seed) of every run

    def __call__(self, scenario, seed: int):
        self.calls.append((scenario.fleet.n_mbs, seed))
        value = 1000.0 * scenario.fleet.n_mbs + seed % 997 + scenario.timing.horizon_s / 7
        return _Summary(
            {"coverage_time_s": value, "mbs_residual_mean_pct": (seed * 7919) % 100 / 3.0}
        )


class _Summary:
    def __init__(self, summary: dict) -> None:
        self.summary = summary
