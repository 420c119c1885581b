"""Pieces of the reproduction on their own: the plan, the runner, the statistics, the CLI."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import typer
from typer.testing import CliRunner

from uavcharge.engine import simulate
from uavcharge.reproduce import ReproduceError, register, reproduce
from uavcharge.reproduce.experiments import (
    GREEDY_STAGE1,
    GREEDY_STAGE2,
    lookahead_run,
    plan,
    required_policies,
    tasks,
)
from uavcharge.reproduce.runner import run_tasks
from uavcharge.reproduce.tables import backlog_growth, ci_half, stable_after
from uavcharge.scenario import Scenario


def test_plan_expands_every_policy_variant_and_seed() -> None:
    todo = tasks(plan(3, quick=True))
    fig4 = [t for t in todo if t.experiment == "fig4"]
    assert len(fig4) == 4 * 2 * 3  # policies x variants x seeds
    fig6 = {t.param for t in todo if t.experiment == "fig6"}
    assert fig6 == {1.0, 5.0, 25.0, 50.0}
    assert all(dict(t.overrides)["timing.horizon_s"] == 2400.0 for t in todo)
    # the sensitivity's default rows are the main experiments' runs, run once
    assert len({t.run_key for t in todo}) < len(todo)


def test_readings_share_the_main_runs_and_add_only_the_new_readings() -> None:
    todo = tasks(plan(20, quick=False))
    main = {t.run_key for t in todo if not t.experiment.startswith("readings-")}
    extra = {t.run_key: t for t in todo if t.experiment.startswith("readings-")}
    new = [t for k, t in extra.items() if k not in main]
    assert {t.policy for t in new} == set(GREEDY_STAGE1 + GREEDY_STAGE2) - {
        "greedy-best",
        "greedy-worst",
    }
    # stage 1: 4 readings x 2 fleets, stage 2: 6 x 2 fleets, Fig. 6: 6 x 4 |M|; 10 seeds each
    assert len(new) == (4 * 2 + 6 * 2 + 6 * 4) * 10


def test_a_lookahead_run_stops_at_its_first_drop_with_the_full_runs_coverage() -> None:
    """The bound section runs lookahead only until the first MBS drop: the coverage-time is
    that of the whole run, and one time is kept per lookahead decision."""
    sc = Scenario.preset("tiny").with_overrides(
        {"timing.horizon_s": 1800.0, "policy.stage2": "lookahead"}
    )
    rec = lookahead_run(sc, 1)
    full = simulate(sc, 1)
    assert not full.coverage_censored
    assert rec["coverage_units"] * sc.unit_time_s == full.coverage_time_s
    assert rec["decisions"] == rec["decision_s"].size < sc.n_units  # stage 2 only, cut short
    assert rec["fallbacks"] == 0


def test_plan_needs_the_paper_policies() -> None:
    need = required_policies(plan(1, quick=True))
    assert {"proposed", "random", "greedy-worst"} <= need["stage1"]
    assert {"paper", "greedy-best", "greedy-worst", "max-energy", "max-lifetime"} <= need["stage2"]
    assert need["power"] == {"dpp", "max-pa", "min-pa"}


def test_parallel_runs_equal_serial_runs() -> None:
    todo = [t for t in tasks(plan(2, quick=True)) if t.experiment == "fig7"][:3]
    serial = run_tasks(todo, workers=1, progress=False)
    parallel = run_tasks(todo, workers=2, progress=False)
    for a, b in zip(serial, parallel, strict=True):
        assert a["coverage_units"] == b["coverage_units"]
        np.testing.assert_array_equal(a["backlog_mean_bits"], b["backlog_mean_bits"])


def test_ci_half_is_the_student_t_interval() -> None:
    x = np.array([-1.5, -0.5, 0.5, 1.5])
    # n = 4: t_{0.975, 3} = 3.182446, and the standard error is sd / sqrt(4)
    assert ci_half(x) == pytest.approx(3.182446 * x.std(ddof=1) / 2, rel=1e-6)
    assert math.isnan(ci_half(np.array([1.0])))


def test_growth_ratio_and_stability_on_synthetic_queues() -> None:
    t = np.arange(2000.0)
    linear = 5.0 * t
    plateau = 100.0 * (1 - np.exp(-t / 50.0))
    assert backlog_growth(linear) == pytest.approx(7 / 3, rel=0.01)
    assert backlog_growth(plateau) == pytest.approx(1.0, abs=1e-3)
    # within 10 % of 100 once exp(-t/50) < 0.1, i.e. after 50 ln 10 = 115.1 slots
    assert stable_after(plateau) == pytest.approx(116, abs=1)
    # a queue whose drones have all dropped (NaN) is judged on the slots before
    assert backlog_growth(np.r_[plateau, np.full(500, np.nan)]) == pytest.approx(1.0, abs=1e-3)


def test_missing_policy_is_a_clear_error(tmp_path) -> None:
    with pytest.raises(ReproduceError, match=r"policy.stage2='no-such-rule' is not registered"):
        reproduce(
            tmp_path / "out",
            quick=True,
            workers=1,
            progress=False,
            extra_policies={"stage2": ["no-such-rule"]},
        )
    assert not (tmp_path / "out").exists()


def _app() -> typer.Typer:
    app = typer.Typer(pretty_exceptions_enable=False)

    @app.callback()
    def main() -> None:  # a group, so that "reproduce" is a subcommand as in uavcharge's CLI
        """Test app."""

    register(app)
    return app


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--seeds", "0"], "seeds=0"),
        (["--workers", "0"], "workers=0"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(tmp_path, args, needle) -> None:
    res = CliRunner().invoke(_app(), ["reproduce", "--out", str(tmp_path / "o"), *args])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in res.output


def test_out_that_is_a_file_is_exit_code_2(tmp_path) -> None:
    target = tmp_path / "file"
    target.write_text("x")
    res = CliRunner().invoke(_app(), ["reproduce", "--out", str(target)])
    assert res.exit_code == 2 and "not a folder" in res.output


def test_a_plugin_policy_joins_the_figures(tmp_path) -> None:
    """``--plugin FILE --stage2 NAME``: the user's policy is compared in Figs. 5-6, and the
    worker processes load the plug-in themselves."""
    from pathlib import Path

    nearest = Path(__file__).resolve().parents[2] / "examples" / "nearest_charger.py"
    out = tmp_path / "o"
    args = ["--quick", "--seeds", "1", "--workers", "2", "--plugin", str(nearest)]
    res = CliRunner().invoke(
        _app(), ["reproduce", "--out", str(out), *args, "--stage2", "nearest-charger"]
    )
    assert res.exit_code == 0, res.output
    fig6 = pd.read_csv(out / "tables" / "fig6.csv")
    assert "nearest-charger" in set(fig6["policy"])
    runs = pd.read_csv(out / "runs.csv")
    mine = runs[runs["policy"] == "nearest-charger"]
    assert set(mine["experiment"]) == {"fig5", "fig6"}
