"""Command line: the files a run writes, and bad input -> one line, exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest
from typer.testing import CliRunner

from uavcharge import Scenario, simulate
from uavcharge.cli import app
from uavcharge.io import RUN_FILES

runner = CliRunner()


def test_run_writes_every_file_and_can_be_repeated_exactly(tmp_path) -> None:
    out = tmp_path / "run"
    res = runner.invoke(app, ["run", "--preset", "tiny", "--seed", "7", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir()) == sorted(RUN_FILES)
    summary = json.loads((out / "summary.json").read_text())
    ledger = json.loads((out / "ledger.json").read_text())
    assert summary["seed"] == 7 and ledger["rel_error"] < 1e-9
    # the resolved scenario repeats the run exactly
    again = simulate(Scenario.from_toml(out / "scenario.toml"), 7)
    assert again.summary["coverage_time_s"] == summary["coverage_time_s"]
    assert again.summary["mbs_residual_mean_pct"] == summary["mbs_residual_mean_pct"]
    ts = pd.read_parquet(out / "timeseries.parquet")
    sc = Scenario.preset("tiny")
    assert len(ts) == (sc.n_units + 1) * (sc.fleet.n_mbs + sc.fleet.n_chargers)
    events = pd.read_csv(out / "events.csv")
    assert list(events.columns) == ["time_s", "slot", "unit", "phase", "kind", "index"]


def test_set_overrides_reach_the_run(tmp_path) -> None:
    out = tmp_path / "run"
    args = ["run", "-p", "tiny", "--set", "fleet.n_mbs=2", "--set", "policy.power=min-pa"]
    res = runner.invoke(app, [*args, "--out", str(out)])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_mbs"] == 2 and summary["policy_power"] == "min-pa"


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--set", "fleet.n_mbs=0"], "fleet.n_mbs=0"),
        (["--set", "fleet.n_chargers=-2"], "fleet.n_chargers=-2"),
        (["--set", "drone.charge_efficiency=1.01"], "less than or equal to 1"),
        (["--set", "drone.speed_mps=0"], "drone.speed_mps=0"),
        (["--set", "fleet.wings=2"], "unknown field 'wings'"),
        (["--set", "initial.mbs_soc_high=2"], "initial.mbs_soc_high=2"),
        (["--set", "novalue"], "expected KEY=VALUE"),
        (["--preset", "nope"], "preset='nope'"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, args: list[str], fragment: str) -> None:
    res = runner.invoke(app, ["run", "--out", str(tmp_path / "x"), *args])
    assert res.exit_code == 2
    assert fragment in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "x").exists()  # nothing half-written


def test_validate_malformed_and_good_files(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[fleet\n")
    res = runner.invoke(app, ["validate", str(bad)])
    assert res.exit_code == 2 and "not valid TOML" in res.output
    good = tmp_path / "good.toml"
    good.write_text(Scenario.preset("tiny").to_toml())
    res = runner.invoke(app, ["validate", str(good)])
    assert res.exit_code == 0 and "ok" in res.output


def test_presets_and_policies_list_everything() -> None:
    res = runner.invoke(app, ["presets"])
    assert res.exit_code == 0 and "paper" in res.output and "tiny" in res.output
    res = runner.invoke(app, ["policies"])
    assert res.exit_code == 0 and "dpp" in res.output and "random" in res.output


def test_console_script_bad_input_has_no_traceback(tmp_path) -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "uavcharge",
            "run",
            "--out",
            str(tmp_path),
            "--set",
            "fleet.n_mbs=0",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0  # one line
