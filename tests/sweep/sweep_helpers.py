"""Plain helpers shared by the sweep tests."""

from __future__ import annotations

from pathlib import Path

import pandas as pd


def assert_same_results(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal tables but for ``elapsed_s``, the one column that is timed, not computed."""
    pd.testing.assert_frame_equal(
        a.drop(columns="elapsed_s").reset_index(drop=True),
        b.drop(columns="elapsed_s").reset_index(drop=True),
    )


def run_files(out_dir: Path) -> dict[str, int]:
    """Run file name -> modification time (ns): shows that a resume rewrote none."""
    return {p.name: p.stat().st_mtime_ns for p in (out_dir / "runs").iterdir()}


def temporary_files(out_dir: Path) -> list[Path]:
    """Leftovers of interrupted writes anywhere in a sweep folder."""
    return sorted(out_dir.rglob("*.tmp"))
