"""Whole simulations: the paper preset (120 min) with every policy, and the large scenario.

``sim``: the paper preset with the paper's policies (proposed / paper / dpp) and with each
other registered policy in place of one of them, several seeds each, in this process; one
paper run in a fresh process for its peak memory; a pyinstrument profile of paper runs.
``large``: 1000 MBS drones, 2000 charging drones, 20 towers, 120 min with the paper's
policies, each run in a fresh spawned process (wall time, peak RSS), and one profiled run.
Run alone: ``python -m benchmarks.run --only sim`` or ``--only large``.
"""

from __future__ import annotations

import time
import tracemalloc
from pathlib import Path
from typing import Any

from benchmarks.run import (
    RESULTS,
    Goal,
    Section,
    Settings,
    child_result,
    fmt_s,
    median,
    peak_rss_bytes,
    profile_to_file,
)
from uavcharge import Scenario, simulate
from uavcharge.policies import POWER, STAGE1, STAGE2

PAPER = {"policy.stage1": "proposed", "policy.stage2": "paper", "policy.power": "dpp"}
LARGE = {"fleet.n_mbs": 1000, "fleet.n_chargers": 2000, "fleet.n_towers": 20}
LARGE_QUICK = {"fleet.n_mbs": 250, "fleet.n_chargers": 500, "fleet.n_towers": 20}
CHILD_TIMEOUT_S = 900.0
MiB = 2**20


def scenario(overrides: dict[str, Any]) -> Scenario:
    """The paper preset (Table I, 120 min) with the paper's policies and ``overrides``."""
    return Scenario.preset("paper").with_overrides({**PAPER, **overrides})


def policy_variants() -> list[tuple[str, dict[str, str]]]:
    """The paper's policies, then each other registered policy in place of one of them."""
    variants = [("paper's policies", {})]
    for stage, registry in (("stage1", STAGE1), ("stage2", STAGE2), ("power", POWER)):
        key = f"policy.{stage}"
        variants += [(f"{stage} = {name}", {key: name}) for name in registry if name != PAPER[key]]
    return variants


# --------------------------------------------------------------------------- child tasks
def simulate_task(overrides: dict[str, Any], seed: int, trace: bool = False) -> dict[str, Any]:
    """In a fresh process: a warm-up run, then one timed run; its wall time and peak memory.

    ``rss_*`` are this process's peak RSS (VmHWM) before and after the timed run; with
    ``trace`` a second, traced run gives tracemalloc's peak of simulate.
    """
    simulate(Scenario.preset("tiny").with_overrides(PAPER), 0)
    sc = scenario(overrides)
    rss_before = peak_rss_bytes()
    t0 = time.perf_counter()
    res = simulate(sc, seed)
    wall_s = time.perf_counter() - t0
    out = {
        "seed": seed,
        "wall_s": wall_s,
        "solver_s": res.solver_time_s,
        "rss_before_bytes": rss_before,
        "rss_peak_bytes": peak_rss_bytes(),
    }
    if trace:
        tracemalloc.start()
        simulate(sc, seed)
        out["tracemalloc_peak_bytes"] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return out


def profile_task(overrides: dict[str, Any], seeds: list[int], path: str, interval_s: float) -> dict:
    """In a fresh process: profile runs of the scenario with pyinstrument (after a warm-up)."""
    simulate(Scenario.preset("tiny").with_overrides(PAPER), 0)
    sc = scenario(overrides)

    def runs() -> None:
        for seed in seeds:
            simulate(sc, seed)

    return profile_to_file(runs, Path(path), interval_s)


# --------------------------------------------------------------------------- sim section
def run(settings: Settings) -> Section:
    """Paper preset, 120 min: every policy variant over seeds, memory, profile."""
    seeds = range(2 if settings.quick else 5)
    section = Section(
        "sim",
        "Paper preset (25 MBS, 50 chargers, 1 tower), 120 min: wall time per run",
        ["policies", "runs", "median", "max", "in solvers", "per unit time"],
    )
    simulate(Scenario.preset("tiny").with_overrides(PAPER), 0)  # warm-up
    for label, overrides in policy_variants():
        sc = scenario(overrides)
        for seed in seeds:
            t0 = time.perf_counter()
            res = simulate(sc, seed)
            wall_s = time.perf_counter() - t0
            row = {"policies": label, "seed": seed, "wall_s": wall_s}
            section.rows.append(row | {"solver_s": res.solver_time_s, "n_units": sc.n_units})
    section.table = [_sim_line(label, section.rows) for label, _ in policy_variants()]
    memory = _child(simulate_task, {}, 0, True)
    profile = _child(profile_task, {}, list(seeds), str(RESULTS / "profile_paper.txt"), 5e-4)
    section.rows.append({"memory": memory, "profile": profile})
    section.notes = [*_memory_notes("paper run", memory), *_profile_notes(profile)]
    section.goals = [_sim_goal(section.rows)]
    return section


def _child(fn, *args) -> dict[str, Any]:
    kind, value, elapsed = child_result(fn, *args, timeout_s=CHILD_TIMEOUT_S)
    return value if kind == "ok" else {"error": f"{kind}: {value}", "elapsed_s": elapsed}


def _sim_line(label: str, rows: list[dict[str, Any]]) -> list[str]:
    mine = [r for r in rows if r.get("policies") == label]
    walls = [r["wall_s"] for r in mine]
    share = sum(r["solver_s"] for r in mine) / sum(walls)
    per_unit = median(walls) / mine[0]["n_units"]
    return [label, str(len(mine)), fmt_s(median(walls)), fmt_s(max(walls)), f"{share:.0%}",
            fmt_s(per_unit)]  # fmt: skip


def _sim_goal(rows: list[dict[str, Any]]) -> Goal:
    name, target = "paper preset, 120 min, every policy", "< 1 s per run"
    runs = [r for r in rows if "wall_s" in r]
    paper = [r["wall_s"] for r in runs if r["policies"] == "paper's policies"]
    slowest = max(runs, key=lambda r: r["wall_s"])
    text = (
        f"paper's policies: median {fmt_s(median(paper))}, max {fmt_s(max(paper))}; slowest "
        f"run {fmt_s(slowest['wall_s'])} ({slowest['policies']})"
    )
    return Goal(name, target, text, slowest["wall_s"] < 1.0)


def _memory_notes(what: str, memory: dict[str, Any]) -> list[str]:
    if "error" in memory:
        return [f"{what}, peak memory: {memory['error']}"]
    text = (
        f"{what}, peak memory (fresh process, VmHWM): "
        f"{memory['rss_peak_bytes'] / MiB:.0f} MiB, of which {memory['rss_before_bytes'] / MiB:.0f}"
        " MiB before the run (interpreter, libraries, a warm-up run)"
    )
    if "tracemalloc_peak_bytes" in memory:
        text += f"; tracemalloc peak of simulate: {memory['tracemalloc_peak_bytes'] / MiB:.1f} MiB"
    return [text]


def _profile_notes(profile: dict[str, Any]) -> list[str]:
    if "error" in profile:
        return [f"profile: {profile['error']}"]
    top = ", ".join(f"{t['frame']} {t['share']:.0%}" for t in profile["top_self"][:4])
    app = ", ".join(f"{t['frame']} {t['share']:.0%}" for t in profile["top_uavcharge_total"][:5])
    return [f"profile, self time: {top}", f"profile, inclusive (uavcharge): {app}"]


# --------------------------------------------------------------------------- large section
def run_large(settings: Settings) -> Section:
    """The large scenario, each run in a fresh process; then one profiled run."""
    overrides = LARGE_QUICK if settings.quick else LARGE
    seeds = range(1 if settings.quick else 3)
    sizes = f"{overrides['fleet.n_mbs']} MBS, {overrides['fleet.n_chargers']} chargers"
    section = Section(
        "large",
        f"Large scenario ({sizes}, 20 towers, 120 min, paper's policies), one process per run",
        ["seed", "wall", "in solvers", "peak RSS", "RSS before the run"],
    )
    for seed in seeds:
        out = _child(simulate_task, overrides, seed, False) | {"seed": seed}
        section.rows.append(out)
        section.table.append(_large_line(out))
    path = str(RESULTS / "profile_large.txt")
    profile = _child(profile_task, overrides, [0], path, 2e-3)
    section.rows.append({"profile": profile})
    section.notes = [
        "peak RSS: VmHWM of the run's own spawned process (/proc/self/status; a warm-up run of "
        "the tiny preset comes first). Not ru_maxrss: on Linux it carries the parent's peak "
        "over fork and exec.",
        *_profile_notes(profile),
    ]
    section.goals = [_large_goal(section.rows, sizes, settings.quick)]
    return section


def _large_line(out: dict[str, Any]) -> list[str]:
    if "error" in out:
        return [str(out["seed"]), out["error"], "", "", ""]
    return [
        str(out["seed"]),
        fmt_s(out["wall_s"]),
        f"{out['solver_s'] / out['wall_s']:.0%}",
        f"{out['rss_peak_bytes'] / MiB:.0f} MiB",
        f"{out['rss_before_bytes'] / MiB:.0f} MiB",
    ]


def _large_goal(rows: list[dict[str, Any]], sizes: str, quick: bool) -> Goal:
    name = "large scenario, 120 min" + (f" (quick: {sizes})" if quick else "")
    target = "< 60 s, < 2 GB peak"
    runs = [r for r in rows if "wall_s" in r]
    if not runs:
        return Goal(name, target, "no run finished", False)
    wall = median([r["wall_s"] for r in runs])
    peak = max(r["rss_peak_bytes"] for r in runs)
    text = f"median {fmt_s(wall)} ({len(runs)} runs), peak RSS {peak / 2**30:.2f} GiB"
    return Goal(name, target, text, None if quick else wall < 60.0 and peak < 2e9)
