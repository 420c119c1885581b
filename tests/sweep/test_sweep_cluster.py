"""A sweep on a real ``dask scheduler`` with two ``dask worker`` processes, one killed mid-sweep."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
from sweep_helpers import assert_same_results, run_ids, temporary_files
from typer.testing import CliRunner

from uavcharge.sweep import SweepError, collect
from uavcharge.sweep.runner import _check_scheduler

pytestmark = pytest.mark.cluster


def test_worker_killed_mid_sweep_every_run_completes_once(
    cli_app, dask_cluster, long_sweep, tmp_path: Path
) -> None:
    from distributed import Client

    path = tmp_path / "sweep.toml"
    path.write_text(long_sweep.spec.to_toml())
    out = tmp_path / "out"
    victim = dask_cluster.workers[0]
    killed: dict[str, int] = {}

    def kill_while_it_runs_a_task() -> None:
        with Client(dask_cluster.address, timeout="20s") as watcher:
            address = next(
                a for a, w in watcher.scheduler_info()["workers"].items() if w["name"] == "worker0"
            )
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                n = len(run_ids(out))
                running = watcher.processing().get(address, ())
                if n >= 2 and running:
                    victim.kill()  # SIGKILL: no goodbye to the scheduler, its task is lost
                    killed.update(done=n, running=len(running))
                    return
                time.sleep(0.01)

    with Client(dask_cluster.address, timeout="20s") as watcher:
        worker = next(iter(watcher.scheduler_info()["workers"]))
    with pytest.raises(SweepError, match="answered as Worker, not a scheduler"):
        _check_scheduler(worker, 10.0)  # a worker's address given for the scheduler's

    killer = threading.Thread(target=kill_while_it_runs_a_task, daemon=True)
    killer.start()
    args = ["sweep", str(path), "--out", str(out), "--scheduler", dask_cluster.address]
    args += ["--chunk", "2"]  # 6 chunks: the kill lands on one in flight
    result = CliRunner().invoke(cli_app, args)
    killer.join(10)
    assert result.exit_code == 0, result.output
    assert killed, "the worker was not killed"
    assert killed["done"] < long_sweep.total and killed["running"] >= 1  # it died holding a chunk
    assert victim.wait(10) is not None
    with Client(dask_cluster.address, timeout="20s") as client:
        assert len(client.nthreads()) == 1  # the sweep finished on the surviving worker

    frame = collect(out)
    assert len(frame) == long_sweep.total and frame["task_id"].is_unique
    assert sorted(run_ids(out)) == sorted(frame["task_id"])  # each run in one file, once
    assert len(list((out / "runs").iterdir())) == long_sweep.total // 2
    assert list((out / "failed").iterdir()) == [] and temporary_files(out) == []
    assert_same_results(frame, long_sweep.serial)
