"""Fixtures of the sweep tests: sweep files, subprocess environment, a real Dask cluster."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest
import typer

import uavcharge
from uavcharge import Scenario, simulate
from uavcharge.sweep import SweepSpec, collect, run_sweep
from uavcharge.sweep.cli import register

SRC_DIR = Path(uavcharge.__file__).resolve().parents[1]
TARGET_TASK_S = 0.25  # long enough that a worker kill or a SIGINT lands mid-sweep
PROCESS_TIMEOUT_S = 60.0


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "cluster: runs on a Dask cluster (in-process or real processes; loopback only)"
    )


@pytest.fixture
def make_sweep(tmp_path: Path) -> Callable[[str], Path]:
    """``make_sweep(body)`` writes ``tmp_path/sweep.toml`` and returns its path."""

    def write(body: str) -> Path:
        path = tmp_path / "sweep.toml"
        path.write_text(body, encoding="utf-8")
        return path

    return write


@pytest.fixture
def cli_app() -> typer.Typer:
    """A typer app with the sweep commands, as the main ``uavcharge`` app registers them."""
    app = typer.Typer()
    register(app)
    return app


@pytest.fixture(scope="session")
def long_horizon_s() -> float:
    """A tiny-preset horizon whose run takes about ``TARGET_TASK_S`` on this machine.

    Calibrated, so the interrupt and worker-kill tests land mid-sweep whatever the engine's
    speed, without asserting any time.
    """
    base = Scenario.preset("tiny").with_overrides({"timing.horizon_s": 3600.0})
    simulate(Scenario.preset("tiny"), 0)  # warm: first-call costs are not per-hour costs
    start = time.perf_counter()
    simulate(base, 0)
    per_hour_s = max(time.perf_counter() - start, 1e-3)
    unit_s = base.unit_time_s
    horizon_s = 3600.0 * TARGET_TASK_S / per_hour_s
    return float(min(max(round(horizon_s / unit_s), 10), 600) * unit_s)


@dataclass(frozen=True)
class LongSweep:
    """A sweep of calibrated-length runs and its serial result, the reference of the others."""

    spec: SweepSpec
    serial: pd.DataFrame

    @property
    def total(self) -> int:
        return len(self.serial)


@pytest.fixture(scope="session")
def long_sweep(tmp_path_factory: pytest.TempPathFactory, long_horizon_s: float) -> LongSweep:
    """12 tiny-preset runs of about ``TARGET_TASK_S`` each, run once serially."""
    spec = SweepSpec.build(
        {
            "preset": "tiny",
            "seeds": {"start": 0, "count": 6},
            "grid": {"timing.horizon_s": [long_horizon_s], "fleet.n_mbs": [3, 4]},
            "metrics": ["coverage_time_s", "mbs_residual_mean_pct", "mean_backlog_bits"],
        }
    )
    out = tmp_path_factory.mktemp("long-serial")
    run_sweep(spec, out, workers=0, progress=False)
    return LongSweep(spec, collect(out))


@pytest.fixture(scope="session")
def subprocess_env() -> dict[str, str]:
    """The environment for child processes: this checkout's ``src`` first on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(SRC_DIR), env.get("PYTHONPATH")) if p)
    return env


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def stop(proc: subprocess.Popen) -> None:
    """Terminate a child, kill it if it does not go within 10 s."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


@dataclass
class DaskCluster:
    """A scheduler and workers running as separate processes on 127.0.0.1."""

    address: str
    scheduler: subprocess.Popen
    workers: list[subprocess.Popen]


@pytest.fixture
def dask_cluster(tmp_path: Path, subprocess_env: dict[str, str]) -> Iterator[DaskCluster]:
    """``dask scheduler`` and two ``dask worker`` (1 thread, no nanny) on loopback ports."""
    from distributed import Client

    dask_cli = str(Path(sys.executable).with_name("dask"))
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path / "dask-logs"
    logs.mkdir()
    procs: list[subprocess.Popen] = []

    def start(name: str, args: list[str]) -> subprocess.Popen:
        log = open(logs / f"{name}.log", "wb")  # noqa: SIM115 - the child owns it until stop
        proc = subprocess.Popen(
            [dask_cli, *args],
            env=subprocess_env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # a Ctrl-C of the test run does not reach them
        )
        log.close()
        procs.append(proc)
        return proc

    # Idle and death timeouts end the processes by themselves should cleanup be skipped.
    loopback = ["--host", "127.0.0.1", "--no-dashboard"]
    scheduler_args = ["scheduler", *loopback, "--port", str(port), "--idle-timeout", "300s"]
    worker_args = ["worker", address, *loopback, "--nthreads", "1", "--no-nanny"]
    worker_args += ["--death-timeout", "60s", "--memory-limit", "0"]
    try:
        scheduler = start("scheduler", scheduler_args)
        workers = [
            start(
                f"worker{i}",
                [
                    *worker_args,
                    "--name",
                    f"worker{i}",
                    "--local-directory",
                    str(tmp_path / f"worker{i}"),
                ],
            )
            for i in range(2)
        ]
        with Client(address, timeout=f"{PROCESS_TIMEOUT_S}s") as client:
            client.wait_for_workers(2, timeout=PROCESS_TIMEOUT_S)
        yield DaskCluster(address, scheduler, workers)
    finally:
        for proc in reversed(procs):
            stop(proc)
