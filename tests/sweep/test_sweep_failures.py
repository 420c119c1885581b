"""A run that raises is recorded under failed/, the others finish, and the exit is non-zero."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

import uavcharge.engine
from uavcharge import Scenario, simulate
from uavcharge.sweep import FailedRunsError, SweepSpec, collect, run_sweep, sweep

SWEEP = {"preset": "tiny", "seeds": [0, 1], "grid": {"fleet.n_mbs": [3, 5, 4]}}


def simulate_failing_at_5(scenario: Scenario, seed: int):
    """The real engine, except that five MBS drones raise at run time."""
    if scenario.fleet.n_mbs == 5:
        raise RuntimeError(f"stand-in failure, seed {seed}")
    return simulate(scenario, seed)


def test_failed_runs_are_recorded_and_the_rest_finish(tmp_path: Path) -> None:
    spec = SweepSpec.build(SWEEP)
    out = tmp_path / "out"
    report = run_sweep(spec, out, workers=0, simulate_fn=simulate_failing_at_5, progress=False)
    assert report.done == 4 and len(report.failed) == 2
    frame = collect(out)
    assert sorted(frame["fleet.n_mbs"]) == [3, 3, 4, 4]
    for tid in report.failed:
        assert not (out / "runs" / f"{tid}.parquet").exists()
        record = json.loads((out / "failed" / f"{tid}.json").read_text())
        assert record["params"] == {"fleet.n_mbs": 5}
        assert record["error"].startswith("RuntimeError: stand-in failure")
        assert "simulate_failing_at_5" in record["traceback"]

    # A rerun retries only the failed runs; once they pass, their failure records go.
    again = run_sweep(spec, out, workers=0, progress=False)
    assert (again.done, again.skipped, again.failed) == (2, 4, [])
    assert list((out / "failed").iterdir()) == []
    assert len(collect(out)) == 6


def test_api_raises_with_the_finished_results(tmp_path: Path) -> None:
    with pytest.raises(FailedRunsError) as info:
        sweep(SweepSpec.build(SWEEP), tmp_path, workers=0, simulate_fn=simulate_failing_at_5)
    assert len(info.value.failed_ids) == 2
    assert len(info.value.results) == 4


@pytest.mark.cluster
def test_failures_on_dask_are_recorded_alike(tmp_path: Path) -> None:
    from distributed import Client

    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as c:
        report = run_sweep(
            SweepSpec.build(SWEEP),
            tmp_path,
            client=c,
            simulate_fn=simulate_failing_at_5,
            progress=False,
        )
    assert report.done == 4 and len(report.failed) == 2
    assert {p.stem for p in (tmp_path / "failed").iterdir()} == set(report.failed)


def test_cli_lists_failed_ids_and_exits_1(
    cli_app, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The task function imports uavcharge.engine.simulate when it runs, so this reaches it.
    monkeypatch.setattr(uavcharge.engine, "simulate", simulate_failing_at_5)
    path = tmp_path / "sweep.toml"
    path.write_text(SweepSpec.build(SWEEP).to_toml())
    result = CliRunner().invoke(
        cli_app, ["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "0"]
    )
    assert result.exit_code == 1, result.output
    failed = sorted(p.stem for p in (tmp_path / "o" / "failed").iterdir())
    assert len(failed) == 2
    assert all(tid in result.output for tid in failed)
    assert "4 runs done" in result.output
