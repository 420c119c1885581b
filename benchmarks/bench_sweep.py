"""Sweep throughput: speed-up of 2 Dask workers over 1, and the per-task overhead of Dask.

Run from the repository root::

    .venv/bin/python -m benchmarks.bench_sweep [--seeds 8] [--horizon-s 3600] [--tiny-tasks 200]

Both measurements run side by side in one process. Cluster start-up is timed apart and not
counted in the sweep times; every timing includes writing the Parquet run files.
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from distributed import Client, LocalCluster
from rich.console import Console
from rich.table import Table

from uavcharge.sweep import SweepSpec, run_sweep


def timed_sweep(spec: SweepSpec, repeats: int, **where) -> float:
    """Best wall time of ``repeats`` fresh runs of ``spec`` (a new output folder each)."""
    best_s = float("inf")
    for _ in range(repeats):
        with tempfile.TemporaryDirectory(prefix="bench-sweep-") as out:
            start_s = time.perf_counter()
            report = run_sweep(spec, Path(out), progress=False, **where)
            best_s = min(best_s, time.perf_counter() - start_s)
            assert report.done == report.total and not report.failed
    return best_s


def on_cluster(n_workers: int, measure: Callable[[Client], float]) -> tuple[float, float]:
    """(start-up time, ``measure(client)``) on a fresh local cluster of ``n_workers``."""
    start_s = time.perf_counter()
    with (
        LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        startup_s = time.perf_counter() - start_s
        client.run(lambda: __import__("uavcharge.engine"))  # warm imports off the clock
        return startup_s, measure(client)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=8, help="paper-preset runs (default 8)")
    parser.add_argument("--horizon-s", type=float, default=3600.0, help="their horizon [s]")
    parser.add_argument("--tiny-tasks", type=int, default=200, help="one-unit tiny runs")
    parser.add_argument("--repeats", type=int, default=2, help="best of this many runs")
    args = parser.parse_args()

    paper = SweepSpec.build(
        {
            "preset": "paper",
            "seeds": {"start": 0, "count": args.seeds},
            "grid": {"timing.horizon_s": [args.horizon_s]},
        }
    )
    tiny = SweepSpec.build(
        {
            "preset": "tiny",
            "seeds": {"start": 0, "count": args.tiny_tasks},
            "grid": {"timing.horizon_s": [120.0]},  # one unit time: the run is near-free
        }
    )
    console = Console()
    # Other work on the machine takes CPUs from the workers: the load says how much.
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    console.print(
        f"[bold]bench_sweep[/] on {os.cpu_count()} CPUs (load average {load} before); "
        f"best of {args.repeats}"
    )

    serial_s = timed_sweep(paper, args.repeats, workers=0)
    startup1_s, one_s = on_cluster(1, lambda c: timed_sweep(paper, args.repeats, client=c))
    startup2_s, two_s = on_cluster(2, lambda c: timed_sweep(paper, args.repeats, client=c))
    tiny_serial_s = timed_sweep(tiny, args.repeats, workers=0)
    _, tiny_dask_s = on_cluster(1, lambda c: timed_sweep(tiny, args.repeats, client=c))

    speed = Table(title=f"paper preset, {args.seeds} seeds, horizon {args.horizon_s:g} s")
    for column in ("how", "sweep [s]", "per run [s]", "speed-up vs 1 worker", "start-up [s]"):
        speed.add_column(column, justify="right")
    for how, wall_s, startup_s in (
        ("serial (no Dask)", serial_s, None),
        ("1 worker", one_s, startup1_s),
        ("2 workers", two_s, startup2_s),
    ):
        speed.add_row(
            how,
            f"{wall_s:.3f}",
            f"{wall_s / args.seeds:.4f}",
            f"{one_s / wall_s:.2f}",
            "" if startup_s is None else f"{startup_s:.2f}",
        )
    console.print(speed)

    n = args.tiny_tasks
    overhead = Table(title=f"per-task overhead, {n} tiny runs of one unit time")
    for column in ("how", "sweep [s]", "per task [ms]"):
        overhead.add_column(column, justify="right")
    overhead.add_row("serial (no Dask)", f"{tiny_serial_s:.3f}", f"{1e3 * tiny_serial_s / n:.2f}")
    overhead.add_row("1 Dask worker", f"{tiny_dask_s:.3f}", f"{1e3 * tiny_dask_s / n:.2f}")
    overhead.add_row(
        "[bold]Dask overhead",
        f"{tiny_dask_s - tiny_serial_s:.3f}",
        f"[bold]{1e3 * (tiny_dask_s - tiny_serial_s) / n:.2f}",
    )
    console.print(overhead)


if __name__ == "__main__":
    main()
