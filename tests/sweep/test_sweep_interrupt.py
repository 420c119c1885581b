"""Ctrl-C keeps every finished run, exits 130, and a rerun resumes without loss or duplicates."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sweep_helpers import assert_same_results, run_files, run_ids, temporary_files
from typer.testing import CliRunner

import uavcharge.engine
from uavcharge import Scenario, simulate
from uavcharge.sweep import SweepInterrupted, SweepSpec, collect, run_sweep

SWEEP = {"preset": "tiny", "seeds": {"start": 0, "count": 4}, "grid": {"fleet.n_mbs": [3, 4]}}


class InterruptAfter:
    """The real engine for ``k`` runs, then Ctrl-C in the middle of the next one."""

    def __init__(self, k: int):
        self.k, self.calls = k, 0

    def __call__(self, scenario: Scenario, seed: int):
        self.calls += 1
        if self.calls > self.k:
            raise KeyboardInterrupt
        return simulate(scenario, seed)


def test_interrupted_sweep_resumes_to_the_full_result(tmp_path: Path) -> None:
    spec = SweepSpec.build(SWEEP)
    reference = collect(run_sweep(spec, tmp_path / "ref", workers=0, progress=False).out_dir)
    out = tmp_path / "out"
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(spec, out, workers=0, simulate_fn=InterruptAfter(3), progress=False)
    assert (info.value.done, info.value.total) == (3, 8)
    assert isinstance(info.value, KeyboardInterrupt)
    kept = run_files(out)
    assert len(kept) == 3 and temporary_files(out) == []

    report = run_sweep(spec, out, workers=0, progress=False)
    assert (report.done, report.skipped) == (5, 3)
    assert {k: v for k, v in run_files(out).items() if k in kept} == kept  # none rewritten
    assert_same_results(collect(out), reference)


def test_cli_interrupt_exits_130_saying_how_to_resume(
    cli_app, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(uavcharge.engine, "simulate", InterruptAfter(2))
    path = tmp_path / "sweep.toml"
    path.write_text(SweepSpec.build(SWEEP).to_toml())
    args = ["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "0"]
    result = CliRunner().invoke(cli_app, args)
    assert result.exit_code == 130
    assert "2 of 8 runs are done" in result.output
    assert "again to resume" in result.output


@pytest.mark.cluster
def test_sigint_to_a_local_cluster_sweep_then_resume(
    tmp_path: Path, subprocess_env: dict[str, str], long_sweep
) -> None:
    spec = long_sweep.spec
    path = tmp_path / "sweep.toml"
    path.write_text(spec.to_toml())
    out = tmp_path / "out"
    command = [
        sys.executable,
        "-m",
        "uavcharge",
        "sweep",
        str(path),
        "--out",
        str(out),
        "--workers",
        "2",
    ]
    proc = subprocess.Popen(
        command, env=subprocess_env, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        deadline = time.monotonic() + 60
        while len(run_ids(out)) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, f"the sweep ended before the interrupt: {proc.stderr.read()}"
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, stderr
    assert "again to resume" in stderr and "Traceback" not in stderr
    kept, n_kept = run_files(out), len(run_ids(out))
    assert 2 <= n_kept < long_sweep.total and temporary_files(out) == []

    rerun = subprocess.run(command, env=subprocess_env, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{n_kept} already done" in rerun.stderr
    assert {k: v for k, v in run_files(out).items() if k in kept} == kept
    assert_same_results(collect(out), long_sweep.serial)
