"""Command line: the files a run writes, and bad input -> one line, exit code 2."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pandas as pd
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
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


def test_presets_and_policies_list_everything() -> None:
    res = runner.invoke(app, ["presets"])
    assert res.exit_code == 0 and "paper" in res.output and "tiny" in res.output
    res = runner.invoke(app, ["policies"])
    assert res.exit_code == 0 and "dpp" in res.output and "random" in res.output


@pytest.mark.parametrize("columns", [60, 80, 200])
def test_presets_fit_the_terminal_and_cut_nothing(monkeypatch, columns: int) -> None:
    from rich.cells import cell_len
    from rich.console import Console

    from uavcharge import cli
    from uavcharge.scenario import PRESETS

    monkeypatch.setenv("COLUMNS", str(columns))
    monkeypatch.setattr(cli, "out", Console(emoji=False))  # reads COLUMNS as at start-up
    res = runner.invoke(app, ["presets"])
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    assert max(map(cell_len, lines)) <= columns
    assert "…" not in res.output
    words = set(re.split(r"[\s/,:]+", res.output))
    for name in PRESETS:
        sc = Scenario.preset(name)
        p = sc.policy
        assert {name, p.stage1, p.stage2, p.power} <= words, name
        # the preset's own line (or row) starts with its name and gives its fleet
        line = next(
            line
            for line in lines
            if line.strip().startswith(f"{name} ") or line.strip().startswith(f"{name}:")
        )
        assert str(sc.fleet.n_chargers) in line
    if columns == 200:  # wide: one row per preset, its three policies on it
        for name in PRESETS:
            p = Scenario.preset(name).policy
            assert any(
                line.split()[0] == name and f"{p.stage1} / {p.stage2} / {p.power}" in line
                for line in lines
                if line.strip()
            )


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


def _no_simulation(*args, **kwargs):
    raise AssertionError("simulate() ran although --out was bad")


@pytest.mark.parametrize(
    ("make", "out", "fragment"),
    [
        (lambda p: (p / "f").write_text("x"), "f", "is a file, not a folder"),
        (lambda p: (p / "f").write_text("x"), "f/sub", "is a file"),
        (lambda p: None, "", "must name a folder"),
        (lambda p: (p / "mine").mkdir() or (p / "mine" / "a.txt").write_text("x"), "mine", "not a"),
    ],
    ids=["file", "under-a-file", "empty", "foreign-folder"],
)
def test_a_bad_out_fails_before_simulating(tmp_path, monkeypatch, make, out, fragment) -> None:
    import uavcharge.engine

    make(tmp_path)
    monkeypatch.setattr(uavcharge.engine, "simulate", _no_simulation)
    target = str(tmp_path / out) if out else ""
    res = runner.invoke(app, ["run", "-p", "paper", "--out", target])
    assert res.exit_code == 2, res.output
    assert fragment in res.output and "Traceback" not in res.output


def test_force_replaces_a_run(tmp_path) -> None:
    out = str(tmp_path / "r")
    assert runner.invoke(app, ["run", "-p", "tiny", "--seed", "1", "--out", out]).exit_code == 0
    res = runner.invoke(app, ["run", "-p", "tiny", "--seed", "2", "--out", out])
    assert res.exit_code == 2 and "--force" in res.output
    assert (
        runner.invoke(app, ["run", "-p", "tiny", "--seed", "2", "--out", out, "--force"]).exit_code
        == 0
    )
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["seed"] == 2


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(name=st.text(alphabet="[]/ab=:\\ #", min_size=1, max_size=12))
@example(name=":a:")  # rich's emoji code for the letter a
def test_names_are_printed_literally(tmp_path, name: str) -> None:
    """Rich markup in a value ('[/]', '[bold]', '\\[') is text, never markup."""
    out = tmp_path / "runs" / str(abs(hash(name)))
    res = runner.invoke(
        app,
        [
            *("run", "-p", "tiny", "--set", "timing.horizon_s=120", "--set", f'name="{name}"'),
            *("--out", str(out), "--force"),
        ],
    )
    if '"' in name or "\\" in name:  # not one TOML string: read as text, or refused
        assert res.exit_code in (0, 2), res.output
        return
    assert res.exit_code == 0, res.output
    assert json.loads((out / "summary.json").read_text())["scenario"] == name
    assert f"{name}, seed 0" in res.output.replace("\n", "")


def test_markup_in_a_set_value(tmp_path) -> None:
    res = runner.invoke(
        app, ["run", "-p", "tiny", "--set", "name=[/]", "--out", str(tmp_path / "r")]
    )
    assert res.exit_code == 0, res.output
    assert "[/], seed 0" in res.output


def test_deeply_nested_set_value_is_one_line(tmp_path) -> None:
    deep = "[" * 1000 + "]" * 1000
    res = runner.invoke(app, ["run", "-p", "tiny", "--set", f"name={deep}", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert "--set name: the value nests arrays or tables too deeply" in res.output
    assert res.output.strip().count("\n") == 0


def test_seed_above_int64_is_refused(tmp_path) -> None:
    res = runner.invoke(
        app, ["run", "-p", "tiny", "--seed", str(2**63), "--out", str(tmp_path / "r")]
    )
    assert res.exit_code == 2 and not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    ("make", "code", "fragment"),
    [
        (lambda p: p.write_text("[fleet\n"), 2, "not valid TOML"),
        (
            lambda p: p.write_text(
                'preset = "paper"\n[fleet]\nn_mbs = 100000\nn_chargers = 100000\n'
            ),
            2,
            "above the limit of 16 GiB",
        ),
        (os.mkfifo, 2, "is not a regular file"),  # must not hang
        (lambda p: p.write_text('preset = "paper"\n'), 0, "ok"),
        (lambda p: p.write_text(Scenario.preset("tiny").to_toml()), 0, "5 unit times of 120 s"),
    ],
    ids=["malformed", "too-big", "fifo", "preset", "resolved"],
)
def test_validate(tmp_path, make, code: int, fragment: str) -> None:
    path = tmp_path / "s.toml"
    make(path)
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == code and fragment in res.output, res.output
    if code == 0:
        assert "slots, about" in res.output and "MiB of memory" in res.output


def _new_field_cases() -> list[tuple[str, str]]:
    """One bad value for every field issue 10 added: above the top of each range, and a
    wrong kind of value for the others."""
    from uavcharge.scenario import field_ranges

    cases = [
        (
            f"{name}={'[' if name.startswith('layout.') else ''}{hi * 10 + 1:g}"
            f"{']' if name.startswith('layout.') else ''}",
            name,
        )
        for name, (_, _, hi, _) in field_ranges().items()
        if name.startswith(("mbs_drone.", "charger_drone.", "layout."))
    ]
    return [
        *cases,
        ("mbs_drone.propulsion.model=jet", "mbs_drone.propulsion.model"),
        ("charger_drone.wings=2", "unknown field 'wings'"),
        ("layout.file=5", "layout.file=5"),
        ("layout.towers=[[1, 2, 3, 4]]", "layout.towers.0"),
        ("layout.mbs=[[1, 1e9]]", "layout.mbs.0"),
        ("layout.chargers=[['a', 1]]", "layout.chargers.0.0"),
    ]


@pytest.mark.parametrize(("setting", "fragment"), _new_field_cases())
def test_every_new_field_refuses_bad_input_in_one_line(tmp_path, setting, fragment) -> None:
    res = runner.invoke(app, ["run", "-p", "tiny", "--set", setting, "--out", str(tmp_path / "x")])
    assert res.exit_code == 2, res.output
    assert fragment in res.output
    assert res.output.strip().count("\n") == 0 and "Traceback" not in res.output
    assert not (tmp_path / "x").exists()
