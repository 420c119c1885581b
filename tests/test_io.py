"""Run folders: all of one run or none, locked against a second writer, umask-respecting files,
finite numbers only; what an interrupted run leaves is cleaned up by the next."""

from __future__ import annotations

import dataclasses
import json
import os
import resource
import stat
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from uavcharge import Ledger, Scenario, simulate
from uavcharge.io import RUN_FILES, OutputError, ResultError, RunFolder, write_run

TINY = Scenario.preset("tiny")


def run_cli(*args: str, fsize_limit: int | None = None) -> subprocess.CompletedProcess[str]:
    """``uavcharge ...`` in a fresh process, optionally under ``ulimit -f`` (bytes)."""

    def limit() -> None:
        if fsize_limit is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize_limit, fsize_limit))

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    return subprocess.run(
        [sys.executable, "-m", "uavcharge", *args],
        capture_output=True,
        text=True,
        check=False,
        preexec_fn=limit,
        env=env,
    )


def seeds_in(folder: Path) -> set[int]:
    """The seed every file of a run folder says it belongs to (one value if consistent)."""
    summary = json.loads((folder / "summary.json").read_text())
    header = (folder / "scenario.toml").read_text().splitlines()[0]
    seeds = {summary["seed"], int(header.rsplit("=", 1)[1].split(";")[0])}
    # the time series, the events and the ledger are those of a rerun with that seed
    for seed in list(seeds):
        again = simulate(TINY, seed)
        ts = pd.read_parquet(folder / "timeseries.parquet")
        if not (ts["energy_j"].to_numpy() == again.timeseries()["energy_j"].to_numpy()).all():
            seeds.add(-1)
        if json.loads((folder / "ledger.json").read_text()) != again.ledger.to_dict():
            seeds.add(-2)
        if len(pd.read_csv(folder / "events.csv")) != len(again.events):
            seeds.add(-3)
    return seeds


def leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if ".partial-" in p.name or ".old-" in p.name)


def test_a_failed_write_leaves_the_previous_run_whole(tmp_path: Path) -> None:
    out = tmp_path / "r"
    assert run_cli("run", "-p", "tiny", "--seed", "1", "--out", str(out)).returncode == 0
    # a second run that cannot write its 8 kB time series (ulimit -f 4, in 512-byte blocks)
    res = run_cli(
        "run", "-p", "tiny", "--seed", "2", "--out", str(out), "--force", fsize_limit=2048
    )
    assert res.returncode == 1
    assert "results not written" in res.stderr and "Traceback" not in res.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(RUN_FILES)
    assert seeds_in(out) == {1}
    assert leftovers(tmp_path) == []


def test_a_failed_first_write_leaves_no_folder(tmp_path: Path) -> None:
    out = tmp_path / "r"
    res = run_cli("run", "-p", "tiny", "--out", str(out), fsize_limit=2048)
    assert res.returncode == 1
    assert not out.exists() and leftovers(tmp_path) == []


def test_two_concurrent_runs_into_one_folder_do_not_mix(tmp_path: Path) -> None:
    out = tmp_path / "r"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "uavcharge",
                "run",
                "-p",
                "tiny",
                "--seed",
                str(s),
                "--out",
                out,
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for s in (1, 2)
    ]
    codes = [p.wait(timeout=120) for p in procs]
    errors = [p.stderr.read() for p in procs if p.stderr is not None]
    # one wins; the other is refused: locked while the first runs, or a run is already there
    assert sorted(codes) == [0, 2], errors
    loser = errors[codes.index(2)]
    assert "being written by another run" in loser or "holds another run" in loser
    assert seeds_in(out) == {1 + codes.index(0)}


def test_a_locked_folder_is_refused_before_simulating(tmp_path: Path) -> None:
    out = tmp_path / "r"
    with RunFolder(out):
        res = run_cli("run", "-p", "tiny", "--out", str(out))
    assert res.returncode == 2
    assert "being written by another run" in res.stderr
    assert "unit times" not in res.stdout  # it never started simulating


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_run_files_have_the_sweep_s_mode(tmp_path: Path, umask: int) -> None:
    from uavcharge.sweep.store import atomic_write

    old = os.umask(umask)
    try:
        write_run(simulate(TINY, 0), tmp_path / "r")
        atomic_write(tmp_path / "sweep-file", lambda fh: fh.write(b"x"))
    finally:
        os.umask(old)
    modes = {stat.S_IMODE((tmp_path / "r" / n).stat().st_mode) for n in RUN_FILES}
    assert modes == {0o666 & ~umask}
    assert stat.S_IMODE((tmp_path / "sweep-file").stat().st_mode) == 0o666 & ~umask
    assert stat.S_IMODE((tmp_path / "r").stat().st_mode) == 0o777 & ~umask


def test_a_run_folder_is_not_overwritten_without_force(tmp_path: Path) -> None:
    out = tmp_path / "r"
    write_run(simulate(TINY, 1), out)
    with pytest.raises(OutputError, match="holds another run; give --force"):
        write_run(simulate(TINY, 2), out)
    assert seeds_in(out) == {1}
    write_run(simulate(TINY, 2), out, force=True)
    assert seeds_in(out) == {2} and leftovers(tmp_path) == []


def test_a_folder_with_other_files_is_never_touched(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    for force in (False, True):
        with pytest.raises(OutputError, match=r"not a run's \(notes.txt\)"):
            write_run(simulate(TINY, 0), out, force=force)
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


def test_an_empty_folder_takes_a_run(tmp_path: Path) -> None:
    out = tmp_path / "empty"
    out.mkdir()
    write_run(simulate(TINY, 3), out)
    assert seeds_in(out) == {3}


@pytest.mark.parametrize("kind", ["file", "empty", "root", "under a file"])
def test_bad_output_paths(tmp_path: Path, kind: str) -> None:
    (tmp_path / "f").write_text("x")
    path, fragment = {
        "file": (tmp_path / "f", "is a file, not a folder"),
        "empty": ("", "must name a folder"),
        "root": ("/", "file-system root"),
        "under a file": (tmp_path / "f" / "sub", "is a file"),
    }[kind]
    with pytest.raises(OutputError, match=fragment), RunFolder(path):
        pass
    assert (tmp_path / "f").read_text() == "x"


def test_non_finite_results_are_not_written(tmp_path: Path) -> None:
    result = simulate(TINY, 0)
    bad = dataclasses.replace(result, ledger=Ledger(tower_output_j=float("nan")))
    with pytest.raises(ResultError, match="tower_output_j is nan"):
        write_run(bad, tmp_path / "r")
    assert not (tmp_path / "r").exists() and leftovers(tmp_path) == []
    energy = result.mbs_energy_j.copy()
    energy[1, 0] = float("inf")
    with pytest.raises(ResultError, match="mbs_energy_j holds non-finite"):
        write_run(dataclasses.replace(result, mbs_energy_j=energy), tmp_path / "r")


def test_what_an_interrupted_run_left_is_cleaned_up(tmp_path: Path) -> None:
    out = tmp_path / "r"
    write_run(simulate(TINY, 1), out)
    # killed while writing: a partial sibling stays; killed mid-replacement: the old run aside
    partial = tmp_path / ".r.partial-dead"
    partial.mkdir()
    (partial / "summary.json").write_text("{")
    with RunFolder(out, force=True) as folder:
        assert folder.notes == ["removed .r.partial-dead, left by an interrupted run"]
    assert not partial.exists() and seeds_in(out) == {1}
    out.rename(tmp_path / ".r.old-dead")  # out is missing: the run set aside is put back
    with RunFolder(out, force=True) as folder:
        assert folder.notes == ["put back the run .r.old-dead that an interrupted run moved"]
    assert seeds_in(out) == {1} and leftovers(tmp_path) == []


def test_cli_reports_the_cleanup(tmp_path: Path) -> None:
    (tmp_path / ".r.partial-dead").mkdir()
    res = run_cli("run", "-p", "tiny", "--out", str(tmp_path / "r"))
    assert res.returncode == 0
    assert "note: removed .r.partial-dead" in res.stderr
    assert leftovers(tmp_path) == []


# --------------------------------------------------------------------------- reading back
def test_load_run_reads_every_file_back_typed(tmp_path) -> None:
    import numpy as np

    from uavcharge import load_run
    from uavcharge.io import RunFileError

    sc = Scenario.preset("paper").with_overrides({"timing.horizon_s": 1800.0})
    result = simulate(sc, 2)
    write_run(result, tmp_path / "run", slots=True)
    run = load_run(tmp_path / "run")
    assert run.scenario == sc and run.seed == 2
    assert run.events == result.events and len(run.events) > 0  # exact instants, through CSV
    assert run.ledger == result.ledger
    assert run.summary == result.summary == json.loads(json.dumps(result.summary.to_dict()))
    np.testing.assert_array_equal(run.per_boundary("mbs"), result.mbs_energy_j)
    np.testing.assert_array_equal(
        run.per_boundary("charger", "tower")[:-1], result.stage1_assignment
    )
    np.testing.assert_array_equal(run.per_boundary("charger", "tower")[-1], -1)
    # nullable columns: no -1 and no NaN in the file, <NA> where a column does not apply
    ts = run.timeseries
    assert str(ts["tower"].dtype) == "Int32" and str(ts["backlog_bits"].dtype) == "Float64"
    assert (ts["tower"].dropna() >= 0).all() and (ts["serves_mbs"].dropna() >= 0).all()
    mbs = ts[ts["kind"] == "mbs"]
    assert mbs["tower"].isna().all() and mbs["sent_j"].isna().all()
    assert ts[ts["kind"] == "charger"]["backlog_bits"].isna().all()
    assert not mbs["backlog_bits"].isna().any()
    # slots.parquet: every slot of every MBS drone
    n_slots = sc.n_units * sum(sc.slots_per_phase)
    assert len(run.slots) == n_slots * sc.fleet.n_mbs
    tx = run.slots.sort_values(["slot", "index"])["tx_power_w"].to_numpy().reshape(n_slots, -1)
    np.testing.assert_array_equal(tx, result.tx_power_w)
    q = run.slots.sort_values(["slot", "index"])["backlog_bits"].to_numpy().reshape(n_slots, -1)
    np.testing.assert_array_equal(q, result.backlog_bits[1:])
    with pytest.raises(RunFileError, match=r"lacks summary\.json"):
        (tmp_path / "run" / "summary.json").unlink()
        load_run(tmp_path / "run")


def test_slots_file_only_on_request(tmp_path) -> None:
    write_run(simulate(TINY, 0), tmp_path / "a")
    assert not (tmp_path / "a" / "slots.parquet").exists()
    res = run_cli("run", "-p", "tiny", "--slots", "--out", str(tmp_path / "b"))
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "b" / "slots.parquet").is_file()
    # a folder with slots.parquet is a run's: --force replaces it, with or without --slots
    res = run_cli("run", "-p", "tiny", "--force", "--out", str(tmp_path / "b"))
    assert res.returncode == 0, res.stderr
    assert not (tmp_path / "b" / "slots.parquet").exists()
