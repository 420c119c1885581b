"""Chunks: several runs per Dask task and per run file, with the resume, deduplication,
quarantine and growth of one run per file."""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sweep_helpers import StandIn, assert_same_results, run_files, run_ids, temporary_files
from typer.testing import CliRunner

from uavcharge import Scenario, simulate
from uavcharge.sweep import SweepError, SweepInterrupted, SweepSpec, collect, expand, run_sweep
from uavcharge.sweep.chunks import TARGET_CHUNK_S, chunks_of, run_cost_s
from uavcharge.sweep.store import ROW_DIGEST_KEY, SweepDir
from uavcharge.sweep.tasks import chunk_id

BODY = {"preset": "tiny", "seeds": {"start": 0, "count": 5}, "grid": {"fleet.n_mbs": [3, 4]}}
SPEC = SweepSpec.build(BODY)  # 10 tasks, 5 seeds of each point in turn


@pytest.fixture(scope="module")
def one_per_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The sweep with the real engine, serially, one run per file: the reference."""
    out = tmp_path_factory.mktemp("one-per-file")
    run_sweep(SPEC, out, workers=0, progress=False)
    return out


def chunk_files(out: Path) -> dict[str, list[str]]:
    """Run file stem -> the task ids of its rows, in row order."""
    return {
        p.stem: pq.read_table(p, columns=["task_id"])["task_id"].to_pylist()
        for p in sorted((out / "runs").iterdir())
    }


def test_a_chunked_serial_sweep_equals_one_run_per_file(one_per_file: Path, tmp_path: Path):
    report = run_sweep(SPEC, tmp_path, workers=0, progress=False, chunk=4)
    assert (report.done, report.failed) == (10, [])
    files = chunk_files(tmp_path)
    assert sorted(len(ids) for ids in files.values()) == [2, 4, 4]  # 10 runs in chunks of 4
    ids = [t.id for t in expand(SPEC)]
    assert sorted(files.values()) == sorted([ids[0:4], ids[4:8], ids[8:10]])  # task order
    assert all(stem == chunk_id(rows) for stem, rows in files.items())  # named by their runs
    assert len(chunk_files(one_per_file)) == 10
    assert_same_results(collect(tmp_path), collect(one_per_file))


@pytest.mark.cluster
def test_a_chunked_sweep_on_dask_equals_a_serial_one_run_for_run(
    one_per_file: Path, tmp_path: Path
) -> None:
    from distributed import Client

    with Client(processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None) as c:
        fixed = run_sweep(SPEC, tmp_path / "fixed", client=c, progress=False, chunk=3)
        default = run_sweep(SPEC, tmp_path / "default", client=c, progress=False)
    assert fixed.done == default.done == 10
    assert sorted(map(len, chunk_files(tmp_path / "fixed").values())) == [1, 3, 3, 3]
    # by default: about TARGET_CHUNK_S of estimated work, at most a half for each of 2 threads
    assert sorted(map(len, chunk_files(tmp_path / "default").values())) == [5, 5]
    for out in ("fixed", "default"):
        frame = collect(tmp_path / out)
        assert_same_results(frame, collect(one_per_file))
        # elapsed_s is each run's own time on its worker, not its chunk's copied to every row
        assert (frame["elapsed_s"] > 0).all()
        for path in (tmp_path / out / "runs").iterdir():
            times = pq.read_table(path, columns=["elapsed_s"])["elapsed_s"].to_pylist()
            assert len(times) == 1 or len(set(times)) > 1
        assert list((tmp_path / out / "failed").iterdir()) == []


class InterruptAt:
    """The real engine, with Ctrl-C in the middle of run ``k`` (counted from 1)."""

    def __init__(self, k: int) -> None:
        self.k, self.calls = k, 0

    def __call__(self, scenario: Scenario, seed: int):
        self.calls += 1
        if self.calls == self.k:
            raise KeyboardInterrupt
        return simulate(scenario, seed)


def test_a_chunk_interrupted_mid_way_keeps_its_finished_runs_and_resumes(
    one_per_file: Path, tmp_path: Path
) -> None:
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(SPEC, tmp_path, workers=0, progress=False, chunk=4, simulate_fn=InterruptAt(7))
    assert (info.value.done, info.value.total) == (6, 10)
    files = chunk_files(tmp_path)
    assert sorted(map(len, files.values())) == [2, 4]  # a whole chunk, and 2 of the next
    assert temporary_files(tmp_path) == []
    kept = run_files(tmp_path)

    counted = StandIn()
    report = run_sweep(SPEC, tmp_path, workers=0, progress=False, chunk=3, simulate_fn=counted)
    assert (report.skipped, report.done) == (6, 4) and len(counted.calls) == 4
    assert {k: v for k, v in run_files(tmp_path).items() if k in kept} == kept  # none rewritten
    assert sorted(run_ids(tmp_path)) == sorted(t.id for t in expand(SPEC))  # each run once


def test_a_file_that_repeats_another_files_run_is_quarantined(
    one_per_file: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    run_sweep(SPEC, out, workers=0, progress=False, chunk=5)
    stem, ids = next(iter(chunk_files(out).items()))
    # A one-run file of one of the chunk's runs, from the reference folder: well named and
    # intact, but a second copy of that run. The file later in name order goes.
    single = one_per_file / "runs" / f"{ids[1]}.parquet"
    shutil.copy(single, out / "runs" / single.name)
    earlier, later = sorted([stem, ids[1]])
    # the runs of the later file that no other file holds: they run again
    lost = set(ids) - {ids[1]} if later == stem else set()
    # and the chunk's file under another name: its name is not that of its runs
    shutil.copy(out / "runs" / f"{stem}.parquet", out / "runs" / "copy.parquet")
    check = SweepDir(out).check_runs(SweepDir(out).manifest())
    assert check.problems == {
        f"{later}.parquet": f"repeats the run {ids[1]} of {earlier}.parquet",
        "copy.parquet": "its name is not that of the 5 runs it holds",
    }
    assert check.done == {t.id for t in expand(SPEC)} - lost

    with pytest.raises(SweepError, match=r"2 files in .* are not runs of this sweep"):
        collect(out)
    report = run_sweep(SPEC, out, workers=0, progress=False)
    assert set(report.quarantined) == {f"{later}.parquet", "copy.parquet"}
    assert (report.skipped, report.done) == (10 - len(lost), len(lost))
    assert sorted(run_ids(out)) == sorted(t.id for t in expand(SPEC))  # each run once
    assert_same_results(collect(out), collect(one_per_file))


def test_a_damaged_row_quarantines_its_whole_chunk_and_reruns_it(
    one_per_file: Path, tmp_path: Path, cli_app
) -> None:
    out = tmp_path / "out"
    run_sweep(SPEC, out, workers=0, progress=False, chunk=5)
    stem = next(iter(chunk_files(out)))
    path = out / "runs" / f"{stem}.parquet"
    table = pq.read_table(path)
    values = table.column("coverage_time_s").to_pylist()
    values[3] += 1.0  # one value of one row changed, the checksums kept
    edited = table.set_column(
        table.schema.get_field_index("coverage_time_s"), "coverage_time_s", pa.array(values)
    )
    pq.write_table(edited.replace_schema_metadata(table.schema.metadata), path)
    assert pq.read_table(path).schema.metadata[ROW_DIGEST_KEY].count(b",") == 4  # 5 digests

    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text(SPEC.to_toml())
    args = ["sweep", str(sweep_file), "--out", str(out), "--workers", "0", "--chunk", "2"]
    result = CliRunner().invoke(cli_app, args)
    assert result.exit_code == 0, result.output
    assert f"{stem}.parquet: its content does not match its checksum" in result.output
    assert "5 runs done, 5 already done" in result.output
    assert sorted(map(len, chunk_files(out).values())) == [1, 2, 2, 5]
    assert_same_results(collect(out), collect(one_per_file))


def test_a_sweep_grows_with_chunks_as_a_fresh_one(tmp_path: Path) -> None:
    small = SweepSpec.build(BODY | {"seeds": [0, 1, 2]})
    out = tmp_path / "out"
    run_sweep(small, out, workers=0, progress=False, chunk=4, simulate_fn=StandIn())
    before = run_files(out)
    grown = SweepSpec.build(BODY | {"grid": {"fleet.n_mbs": [3, 4, 5]}, "chunk": 3})
    counted = StandIn()
    report = run_sweep(grown, out, workers=0, progress=False, simulate_fn=counted)
    assert (report.total, report.skipped, report.done) == (15, 6, 9)
    assert sorted(counted.calls) == sorted(
        [(3, 3), (3, 4), (4, 3), (4, 4)] + [(5, s) for s in range(5)]
    )
    assert {k: v for k, v in run_files(out).items() if k in before} == before
    assert sorted(map(len, chunk_files(out).values())) == [2, 3, 3, 3, 4]  # 4 + 2, then 3 × 3
    fresh = run_sweep(grown, tmp_path / "fresh", workers=0, progress=False, simulate_fn=StandIn())
    assert fresh.done == 15
    assert_same_results(collect(out), collect(tmp_path / "fresh"))
    assert SweepSpec.from_toml(out / "sweep.toml").chunk == 3


@pytest.mark.parametrize(
    "how, message",
    [
        ({"chunk": 0}, "chunk=0: must be 1 to 10000 runs per task"),
        ({"chunk": 10_001}, "chunk=10001: must be 1 to 10000 runs per task"),
    ],
)
def test_a_bad_chunk_is_one_line_before_any_run(
    tmp_path: Path, cli_app, how: dict, message: str
) -> None:
    counted = StandIn()
    with pytest.raises(SweepError, match=message):
        run_sweep(SPEC, tmp_path / "a", workers=0, simulate_fn=counted, progress=False, **how)
    assert counted.calls == [] and not (tmp_path / "a").exists()
    path = tmp_path / "sweep.toml"
    path.write_text(SPEC.to_toml())
    args = ["sweep", str(path), "--out", str(tmp_path / "b"), "--workers", "0"]
    result = CliRunner().invoke(cli_app, [*args, "--chunk", str(how["chunk"])])
    assert result.exit_code == 2 and message in result.output
    assert len(result.output.strip().splitlines()) == 1 and "Traceback" not in result.output
    assert not (tmp_path / "b").exists()
    with pytest.raises(SweepError, match=f"chunk={how['chunk']}: Input should be"):
        SweepSpec.build(BODY | how)


TASKS = expand(SweepSpec.build({"preset": "tiny", "seeds": {"start": 0, "count": 40}}))
LONG = expand(SweepSpec.build({"preset": "paper", "seeds": {"start": 0, "count": 40}}))


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 40),
    size=st.none() | st.integers(1, 12),
    threads=st.integers(0, 8),
    long=st.booleans(),
)
def test_chunks_cover_the_tasks_in_order_and_are_sized_as_documented(
    n: int, size: int | None, threads: int, long: bool
) -> None:
    tasks = (LONG if long else TASKS)[:n]
    chunks = chunks_of(tasks, size, threads)
    assert [t for c in chunks for t in c] == tasks and all(chunks)
    if size is not None:
        assert all(len(c) == size for c in chunks[:-1]) and len(chunks[-1]) <= size
        return
    share = math.ceil(n / max(threads, 1))
    cost_s = run_cost_s(tasks[0].scenario)
    for c in chunks[:-1]:  # full: the share, or the first count that reaches the target
        assert len(c) == min(share, math.ceil(TARGET_CHUNK_S / cost_s - 1e-9))
    assert len(chunks[-1]) <= len(chunks[0])


def test_the_estimate_grows_with_the_horizon_and_the_fleet() -> None:
    tiny = Scenario.preset("tiny")
    longer = tiny.with_overrides({"timing.horizon_s": 2 * tiny.timing.horizon_s})
    larger = tiny.with_overrides({"fleet.n_mbs": 10 * tiny.fleet.n_mbs})
    assert run_cost_s(longer) == pytest.approx(2 * run_cost_s(tiny))
    assert run_cost_s(larger) > run_cost_s(tiny) > 0


@settings(max_examples=20, deadline=None)
@given(chunk=st.integers(1, 7), interrupt=st.integers(1, 11), resume=st.none() | st.integers(1, 7))
def test_any_chunking_interrupted_anywhere_resumes_to_every_run_once(
    chunk: int, interrupt: int, resume: int | None
) -> None:
    class Stop(StandIn):
        def __call__(self, scenario, seed: int):
            if len(self.calls) + 1 == interrupt:
                raise KeyboardInterrupt
            return super().__call__(scenario, seed)

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        if interrupt <= 10:
            with pytest.raises(SweepInterrupted):
                run_sweep(SPEC, out, workers=0, progress=False, chunk=chunk, simulate_fn=Stop())
        else:  # no interrupt: the sweep ends
            run_sweep(SPEC, out, workers=0, progress=False, chunk=chunk, simulate_fn=Stop())
        assert len(run_ids(out)) == min(interrupt - 1, 10)
        counted = StandIn()
        run_sweep(SPEC, out, workers=0, progress=False, chunk=resume, simulate_fn=counted)
        assert len(counted.calls) == 10 - min(interrupt - 1, 10)
        assert sorted(run_ids(out)) == sorted(t.id for t in expand(SPEC))
        assert len(collect(out)) == 10
