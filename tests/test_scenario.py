"""Scenario model: Table I values, TOML round trip, overrides and rejected input."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from uavcharge import PRESETS, Scenario, ScenarioError, simulate
from uavcharge.scenario import (
    ASSIGNMENT_STAGE2,
    MAX_MEMORY_BYTES,
    MAX_SLOTS,
    MILP_STAGE2,
    RunSize,
    field_ranges,
    require_scenario,
    require_seed,
)


def test_paper_preset_holds_table_one() -> None:
    sc = Scenario.preset("paper")
    assert (sc.map.width_m, sc.map.height_m, sc.map.altitude_m) == (1299.0, 750.0, 100.0)
    assert (sc.fleet.n_mbs, sc.fleet.n_chargers, sc.fleet.n_towers) == (25, 50, 1)
    assert sc.fleet.tower_plates == 4
    assert sc.drone.speed_mps == 20.0
    # 5870 mAh x 15.2 V = 89.224 Wh = 321 206.4 J
    assert sc.drone.battery_capacity_j == pytest.approx(5.870 * 15.2 * 3600)
    assert sc.drone.battery_capacity_j / 3600 == pytest.approx(89.2, abs=0.05)
    assert sc.drone.max_charge_power_w == 160.0
    assert sc.tower.rated_power_w == 100.0
    assert sc.tower.efficiency == sc.drone.charge_efficiency == 0.81
    assert sc.timing.horizon_s == 7200.0
    assert sc.n_units == 60  # 120 min of u = 60 s + 60 s
    assert sc.slots_per_phase == (60, 60)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_every_preset_round_trips_through_toml(name: str, tmp_path) -> None:
    sc = Scenario.preset(name)
    path = tmp_path / "s.toml"
    path.write_text(sc.to_toml())
    assert Scenario.from_toml(path) == sc


def test_toml_with_preset_base_and_overrides(tmp_path) -> None:
    path = tmp_path / "s.toml"
    path.write_text('preset = "paper"\n[fleet]\nn_mbs = 7\n[policy]\npower = "min-pa"\n')
    sc = Scenario.from_toml(path)
    assert sc.fleet.n_mbs == 7 and sc.policy.power == "min-pa"
    assert sc.fleet.n_chargers == 50


def test_overrides_are_validated_and_do_not_mutate() -> None:
    base = Scenario.preset("paper")
    sc = base.with_overrides({"fleet.n_mbs": 10, "timing.horizon_s": 3600})
    assert sc.fleet.n_mbs == 10 and sc.n_units == 30
    assert base.fleet.n_mbs == 25


@pytest.mark.parametrize(
    ("overrides", "fragment"),
    [
        ({"fleet.n_mbs": 0}, "fleet.n_mbs=0: Input should be greater than or equal to 1"),
        ({"fleet.n_chargers": -3}, "fleet.n_chargers=-3"),
        (
            {"drone.charge_efficiency": 1.2},
            "drone.charge_efficiency=1.2: Input should be less than",
        ),
        ({"tower.efficiency": 0}, "tower.efficiency=0: Input should be greater than or equal"),
        ({"drone.speed_mps": 0}, "drone.speed_mps=0: Input should be greater than or equal to 0.1"),
        (
            {"initial.mbs_soc_high": 1.5},
            "initial.mbs_soc_high=1.5: Input should be less than or equal to 1",
        ),
        ({"initial.charger_soc_low": 0.9, "initial.charger_soc_high": 0.5}, "must not exceed"),
        ({"fleet.bogus": 1}, "fleet.bogus: unknown field 'bogus'"),
        ({"nope.n": 1}, "nope.n: unknown field 'nope'"),
        ({"timing.charge_phase_s": 2.5}, "whole multiple of timing.slot_s"),
        ({"timing.horizon_s": 30}, "at least one unit time"),
        ({"policy.stage2": "Magic rule"}, "policy.stage2='Magic rule': String should match"),
        ({"power.tx_power_levels_w": [0.2, 0.1]}, "strictly increasing"),
        ({"drone.battery_capacity_j": math.inf}, "drone.battery_capacity_j=inf"),
    ],
)
def test_bad_values_name_field_and_range(overrides: dict, fragment: str) -> None:
    with pytest.raises(ScenarioError) as info:
        Scenario.preset("paper").with_overrides(overrides)
    assert fragment in str(info.value)


def test_unknown_key_in_file_and_malformed_toml(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[fleet]\nn_mbs = 3\nsurprise = true\n")
    with pytest.raises(ScenarioError, match=r"fleet\.surprise: unknown field"):
        Scenario.from_toml(bad)
    broken = tmp_path / "broken.toml"
    broken.write_text("[fleet\nn_mbs = ")
    with pytest.raises(ScenarioError, match="is not valid TOML"):
        Scenario.from_toml(broken)
    with pytest.raises(ScenarioError, match="does not exist"):
        Scenario.from_toml(tmp_path / "missing.toml")


def test_unknown_preset() -> None:
    with pytest.raises(ScenarioError, match="preset='x' is not one of"):
        Scenario.preset("x")


# --------------------------------------------------------------------------- strict types
@pytest.mark.parametrize(
    ("overrides", "fragment"),
    [
        ({"timing.charge_phase_s": True}, "timing.charge_phase_s=True: Input should be a valid"),
        ({"map.width_m": "5"}, "map.width_m='5': Input should be a valid number"),
        ({"fleet.n_mbs": "3"}, "fleet.n_mbs='3': Input should be a valid integer"),
        ({"fleet.n_mbs": 3.0}, "fleet.n_mbs=3.0: Input should be a valid integer"),
        ({"fleet.n_mbs": True}, "fleet.n_mbs=True"),
        ({"policy.keep_return_energy": 1}, "policy.keep_return_energy=1: Input should be a valid"),
        ({"power.tx_power_levels_w": [0.1, True]}, "power.tx_power_levels_w.1=True"),
        ({"power.tx_power_levels_w": "0.1"}, "power.tx_power_levels_w='0.1'"),
        ({"name": 5}, "name=5: Input should be a valid string"),
        ({"timing.slot_s": {"a": 1}}, "timing.slot_s: Input should be a valid number"),
        ({"fleet": 3}, "fleet=3"),
        ({"timing.slot_s.a": 1}, "timing.slot_s.a: timing.slot_s is a value, not a section"),
    ],
)
def test_no_coercion(overrides: dict, fragment: str) -> None:
    with pytest.raises(ScenarioError) as info:
        Scenario.preset("paper").with_overrides(overrides)
    assert fragment in str(info.value)


def test_integers_and_numpy_numbers_are_still_numbers() -> None:
    sc = Scenario.preset("paper").with_overrides(
        {
            "timing.horizon_s": 3600,  # a TOML integer for a float field
            "fleet.n_mbs": np.int64(7),
            "drone.speed_mps": np.float32(15.0),
            "power.tx_power_levels_w": np.array([0.05, 0.1]),
        }
    )
    assert sc.timing.horizon_s == 3600.0 and isinstance(sc.timing.horizon_s, float)
    assert sc.fleet.n_mbs == 7 and type(sc.fleet.n_mbs) is int
    assert sc.drone.speed_mps == 15.0 and sc.power.tx_power_levels_w == (0.05, 0.1)
    with pytest.raises(ScenarioError, match=r"drone\.speed_mps=True"):
        Scenario.preset("paper").with_overrides({"drone.speed_mps": np.True_})


def test_nested_overrides_change_only_what_they_name(tmp_path) -> None:
    base = Scenario.preset("paper")
    sc = base.with_overrides({"fleet": {"n_mbs": 3}, "timing": {}})
    assert sc.fleet.n_mbs == 3 and sc.fleet.n_chargers == base.fleet.n_chargers
    assert sc.timing == base.timing
    path = tmp_path / "s.toml"
    path.write_text('preset = "paper"\n[fleet]\n[timing]\nslot_s = 2.0\n')
    assert Scenario.from_toml(path).fleet == base.fleet


@pytest.mark.parametrize(
    ("body", "fragment"),
    [
        ('preset = "paper"\n[bogus]\n', "bogus: unknown field 'bogus'"),
        ('preset = "paper"\n[fleet.extra]\n', "fleet.extra: unknown field 'extra'"),
        ("[bogus]\n", "bogus: unknown field"),
        (
            'preset = "paper"\n[timing]\nslot_s = {a = 1}\n',
            "timing.slot_s: Input should be a valid",
        ),
        ("preset = 5\n", "preset=5 is not one of"),
    ],
)
def test_files_name_the_bad_field(tmp_path, body: str, fragment: str) -> None:
    path = tmp_path / "s.toml"
    path.write_text(body)
    with pytest.raises(ScenarioError) as info:
        Scenario.from_toml(path)
    assert fragment in str(info.value)


# --------------------------------------------------------------------------- API types
@pytest.mark.parametrize("bad", [None, [("fleet.n_mbs", 3)], "fleet.n_mbs=3", 3])
def test_with_overrides_wants_a_mapping(bad) -> None:
    with pytest.raises(TypeError, match="overrides must be a mapping"):
        Scenario.preset("paper").with_overrides(bad)


def test_override_keys_are_field_names() -> None:
    with pytest.raises(TypeError, match="override key must be a dotted field name, got int 1"):
        Scenario.preset("paper").with_overrides({1: 2})


@pytest.mark.parametrize(
    ("value", "hint"),
    [
        ("paper", "Scenario.preset('paper')"),
        ({"fleet": {"n_mbs": 3}}, "Scenario.build"),
        ("my.toml", "Scenario.from_toml"),
        (None, "got NoneType None"),
    ],
)
def test_require_scenario_names_the_argument(value, hint: str) -> None:
    with pytest.raises(TypeError) as info:
        require_scenario(value)
    assert str(info.value).startswith("scenario must be a uavcharge.Scenario, got ")
    assert hint in str(info.value)
    sc = Scenario.preset("tiny")
    assert require_scenario(sc) is sc


def test_require_seed() -> None:
    assert require_seed(0) == 0 and require_seed(np.int64(5)) == 5
    assert require_seed(2**63 - 1) == 2**63 - 1
    with pytest.raises(TypeError, match="seed=None: a run needs a concrete seed"):
        require_seed(None)
    for bad in (True, 1.0, "3"):
        with pytest.raises(TypeError, match="seed must be an int"):
            require_seed(bad)
    for bad in (-1, 2**63):
        with pytest.raises(ValueError, match=r"must be in \[0, 2\*\*63 - 1\]"):
            require_seed(bad)


# --------------------------------------------------------------------------- ranges and size
@pytest.mark.parametrize(
    ("overrides", "fragment"),
    [  # the audit's values: each passed validation and crashed the run
        ({"map.width_m": 1e308}, "map.width_m=1e+308: Input should be less than or equal"),
        ({"timing.slot_s": 1e-308}, "timing.slot_s=1e-308"),
        ({"timing.slot_s": 1e-9}, "timing.slot_s=1e-09"),
        ({"traffic.arrival_rate_bps": 1e308}, "traffic.arrival_rate_bps=1e+308"),
        ({"timing.horizon_s": 1e308}, "timing.horizon_s=1e+308"),
        ({"timing.horizon_s": 1e12}, "timing.horizon_s=1000000000000.0"),
        ({"drone.battery_capacity_j": 1e308}, "(allowed: [1, 1e+09])"),
        ({"drone.charge_efficiency": 1e-300, "tower.efficiency": 1e-300}, "(allowed: [0.01, 1])"),
        ({"timing.horizon_s": 1e8}, "99,999,960 power-control slots"),
        (
            {"fleet.n_mbs": 100_000, "fleet.n_chargers": 100_000},
            "about 957 GiB of memory (estimate), above the limit of 16 GiB",
        ),
    ],
)
def test_what_a_run_cannot_do_is_refused(overrides: dict, fragment: str) -> None:
    with pytest.raises(ScenarioError) as info:
        Scenario.preset("paper").with_overrides(overrides)
    assert fragment in str(info.value)


def _numbers(model: type, prefix: str = "") -> set[str]:
    """Dotted names of every number (and number list) of a section, nested ones included."""
    out: set[str] = set()
    for name, field in model.model_fields.items():
        kind = field.annotation
        if isinstance(kind, type) and issubclass(kind, BaseModel):
            out |= _numbers(kind, f"{prefix}{name}.")
        elif kind in (int, float, int | None, float | None) or "tx_power" in name:
            out.add(f"{prefix}{name}")
        elif name in ("mbs_soc", "charger_soc", "tower_plates", "tower_rated_power_w"):
            out.add(f"{prefix}{name}")  # [layout] values: bounds of their items
    return out


def test_every_number_has_both_bounds() -> None:
    ranges = field_ranges()
    assert set(ranges) == _numbers(Scenario)
    assert all(lo is not None and hi is not None for lo, _, hi, _ in ranges.values())


def test_per_kind_and_layout_values_keep_the_shared_ranges() -> None:
    """docs/limits.md lists each range once: a kind's section and the [layout] lists take
    the range of the shared field they replace."""
    ranges = field_ranges()
    for kind in ("mbs_drone", "charger_drone"):
        for name, bounds in ranges.items():
            if name.startswith(f"{kind}."):
                field = name.removeprefix(f"{kind}.")
                shared = field if field.startswith("propulsion.") else f"drone.{field}"
                assert bounds == ranges[shared], name
    assert ranges["layout.tower_plates"] == ranges["fleet.tower_plates"]
    assert ranges["layout.tower_rated_power_w"] == ranges["tower.rated_power_w"]
    assert ranges["layout.mbs_soc"] == ranges["initial.mbs_soc_low"]


def test_limits_doc_lists_every_range_and_limit() -> None:
    doc = (Path(__file__).parents[1] / "docs" / "limits.md").read_text()
    rows = {
        cells[0].strip("` "): (cells[1].strip(), cells[2].strip())
        for line in doc.splitlines()
        if line.startswith("| `") and (cells := [c.strip() for c in line.strip("|").split("|")])
    }
    for name, (lo, lo_in, hi, hi_in) in field_ranges().items():
        if name.startswith(("mbs_drone.", "charger_drone.")):
            continue  # the shared field's range (test above); the doc says so once
        assert name in rows, name
        low = f"{'≥' if lo_in else '>'} {lo:g}"
        high = f"{'≤' if hi_in else '<'} {hi:g}"
        assert rows[name] == (low, high), name
    assert f"{MAX_SLOTS:,}" in doc and f"{MAX_MEMORY_BYTES // 2**30} GiB" in doc


def test_size_estimate_is_the_documented_sum() -> None:
    sc = Scenario.preset("paper")
    size = sc.size
    assert (size.units, size.slots) == (60, 60 * 120)
    by_hand = (
        300 * 2**20
        + 100 * 25 * 50  # pairs of stage 2 (25 MBS drones x 50 chargers), an assignment
        + 400 * 61 * 75  # 61 unit boundaries x 75 drones
        + 30 * 7200 * 25  # slots x MBS drones
        + 100 * 60 * 75  # slots of one phase x drones
    )
    assert size.memory_bytes == by_hand
    big = Scenario.preset("paper").with_overrides({"fleet.n_towers": 1000})
    assert "1,000 x 50 pairs of each stage-1" in big.size.largest  # towers x chargers


@pytest.mark.parametrize(
    "stage2, plates, per_pair",
    [
        ("paper", 1, 100),
        ("greedy-best-nearest", 3, 300),  # one row per plate
        ("max-lifetime", 1, 100),  # one plate: an assignment
        ("max-energy", 2, 1500),  # several plates: a MILP
        ("max-lifetime", 4, 3000),
        ("some-plugin-rule", 1, 1500),  # nothing is known of a plug-in's rule: as a MILP
        ("some-plugin-rule", 3, 2250),
    ],
)
def test_size_estimate_follows_the_stage2_policy(stage2: str, plates: int, per_pair: int) -> None:
    assert RunSize.stage2_pair_bytes(stage2, plates) == per_pair
    args = (1, (60, 60), 5000, 10_000, 20)
    size = RunSize.of(*args, stage2=stage2, mbs_plates=plates)
    other = RunSize.of(*args, stage2="none", mbs_plates=plates)
    assert size.memory_bytes - other.memory_bytes == (per_pair - 100 * plates) * 5000 * 10_000
    assert f"policy.stage2 = {stage2!r}" in size.largest


def test_every_builtin_stage2_policy_has_its_measured_cost() -> None:
    from uavcharge.policies import STAGE2

    assert set(STAGE2) == ASSIGNMENT_STAGE2 | MILP_STAGE2


def test_5000_mbs_drones_with_an_assignment_fit_and_a_milp_does_not() -> None:
    big = {"fleet.n_mbs": 5000, "fleet.n_chargers": 10_000, "fleet.n_towers": 20}
    big |= {"timing.horizon_s": 120.0}
    greedy = Scenario.preset("paper").with_overrides(big | {"policy.stage2": "greedy-best"})
    assert greedy.size.memory_bytes < MAX_MEMORY_BYTES  # 5.1 GiB; 2.8 GiB measured
    with pytest.raises(ScenarioError, match=r"about 70.3 GiB of memory.*policy.stage2 = 'max-"):
        Scenario.preset("paper").with_overrides(
            big | {"policy.stage2": "max-energy", "fleet.mbs_plates": 2}
        )


_MEASURE = """
import json, sys, tempfile
from uavcharge import Scenario, simulate
from uavcharge.io import write_run

def status(key):  # bytes, from the kernel's account of this process
    line = next(x for x in open("/proc/self/status") if x.startswith(key))
    return int(line.split()[1]) * 1024

over = json.loads(sys.argv[1])
policies = {k: v for k, v in over.items() if k.startswith("policy") or k == "fleet.mbs_plates"}
with tempfile.TemporaryDirectory() as d:  # imports and first-use pools, before measuring
    write_run(simulate(Scenario.preset("tiny").with_overrides(policies), 0), d + "/w")
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")  # reset the peak (VmHWM) to the present resident size
    before = status("VmRSS:")
    write_run(simulate(Scenario.preset("paper").with_overrides(over), 0), d + "/r")
    print(json.dumps([before, status("VmHWM:")]))
"""


@pytest.mark.skipif(not os.path.exists("/proc/self/clear_refs"), reason="Linux /proc only")
@pytest.mark.parametrize(
    "overrides",
    [
        {"fleet.n_mbs": 150, "fleet.n_chargers": 200, "timing.horizon_s": 240.0}
        | {"policy.stage2": "max-lifetime", "fleet.mbs_plates": 2},  # pairs, the MILP
        {"fleet.n_mbs": 1000, "fleet.n_chargers": 2000, "fleet.n_towers": 20}
        | {"timing.horizon_s": 120.0, "policy.stage2": "max-lifetime"},  # an assignment's
        {"timing.slot_s": 0.02, "timing.horizon_s": 1200.0, "fleet.n_mbs": 40},  # slots
        {"timing.horizon_s": 36_000.0, "fleet.n_chargers": 300},  # unit times
    ],
    ids=["pairs", "assignment-pairs", "slots", "units"],
)
def test_size_estimate_bounds_the_memory_used(overrides: dict) -> None:
    """The peak resident memory a run adds (simulate and write, in a fresh process after a
    warm-up run) stays below the estimate less its base; the whole process below the
    estimate."""
    over = {"policy.stage1": "random", "policy.stage2": "random", **overrides}
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.run(
        [sys.executable, "-c", _MEASURE, json.dumps(over)],
        capture_output=True,
        text=True,
        check=True,
        env=env,
    )
    before, peak = json.loads(proc.stdout)
    size = Scenario.preset("paper").with_overrides(over).size
    assert peak - before <= size.memory_bytes - RunSize.BASE_BYTES, (before, peak, size)
    assert peak <= size.memory_bytes, (before, peak, size)


# --------------------------------------------------------------------------- reading files
def _fifo(path):
    os.mkfifo(path)


def _loop(path):
    os.symlink(path.with_name("b"), path)
    os.symlink(path, path.with_name("b"))


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda p: p.mkdir(), "is a directory, not a file"),
        (_fifo, "is not a regular file"),
        (_loop, "cannot be read: Too many levels of symbolic links"),
        (lambda p: p.write_bytes('name = "café"\n'.encode("latin-1")), "is not UTF-8 text"),
        (lambda p: p.write_bytes('name = "x"\n'.encode("utf-16")), "binary or UTF-16"),
        (lambda p: p.write_bytes(bytes(range(256))), "binary or UTF-16"),
        (lambda p: p.write_text("v = " + "[" * 1000 + "]" * 1000), "nests arrays or tables"),
        (lambda p: p.write_text("a = " + "{b = " * 1000 + "1" + "}" * 1000), "nests arrays"),
        (lambda p: p.write_bytes(b"#" * (32 * 2**20 + 1)), "larger than 32 MiB"),
    ],
    ids=[
        "directory",
        "fifo",
        "symlink-loop",
        "latin-1",
        "utf-16",
        "binary",
        "deep",
        "deep-t",
        "big",
    ],
)
def test_unreadable_files_give_one_line(tmp_path, make, fragment: str) -> None:
    path = tmp_path / "s.toml"
    make(path)
    with pytest.raises(ScenarioError) as info:
        Scenario.from_toml(path)  # a FIFO must not hang here
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_unreadable_base_scenario_of_a_sweep(tmp_path) -> None:
    from uavcharge.sweep.spec import SweepSpec

    (tmp_path / "base.toml").mkdir()
    (tmp_path / "sweep.toml").write_text('scenario = "base.toml"\n[grid]\n"fleet.n_mbs" = [2]\n')
    with pytest.raises(ScenarioError, match=r"base\.toml' is a directory"):
        SweepSpec.from_toml(tmp_path / "sweep.toml").base_scenario()


def test_a_utf8_bom_is_read(tmp_path) -> None:
    path = tmp_path / "s.toml"
    path.write_bytes(b'\xef\xbb\xbfpreset = "tiny"\n[fleet]\nn_mbs = 2\n')
    assert Scenario.from_toml(path).fleet.n_mbs == 2


@settings(max_examples=60, deadline=None)
@given(st.binary(max_size=200))
def test_any_bytes_read_or_refused_in_one_line(tmp_path_factory, raw: bytes) -> None:
    path = tmp_path_factory.mktemp("toml") / "s.toml"
    path.write_bytes(raw)
    try:
        Scenario.from_toml(path)
    except ScenarioError as exc:
        assert "\n" not in str(exc)


# --------------------------------------------------------------------------- extremes run
_SKIP = (
    "timing.",
    "fleet.",
    "initial.",
    "layout.",
    "drone.drop_soc",
    "mbs_drone.drop_soc",
    "charger_drone.drop_soc",
    "power.tx_power_levels_w",
)


_INTEGER_FIELDS = ("traffic.packet_bits", "policy.lookahead_units")


@st.composite
def extreme_scenarios(draw) -> Scenario:
    """Small fleets and short runs, every other bounded number at random at an end of its
    range, inside it, or at its default."""
    over: dict = {}
    for name, (lo, lo_in, hi, _) in field_ranges().items():
        if name.startswith(_SKIP):
            continue
        low = lo if lo_in else (lo + 1e-9 if lo == 0 else lo * (1 + 1e-9))
        choice = draw(st.sampled_from(["default", "low", "high", "inside"]))
        if choice == "low":
            over[name] = low
        elif choice == "high":
            over[name] = hi
        elif choice == "inside":
            over[name] = draw(st.floats(low, hi))
        if isinstance(over.get(name), float) and name in _INTEGER_FIELDS:
            over[name] = max(1, int(over[name]))
    slot = draw(st.sampled_from([1e-3, 1.0, 3600.0]))
    phases = (draw(st.integers(1, 20)) * slot, draw(st.integers(1, 20)) * slot)
    over |= {
        "timing.slot_s": slot,
        "timing.charge_phase_s": phases[0],
        "timing.mbs_phase_s": phases[1],
        "timing.horizon_s": draw(st.integers(1, 4)) * sum(phases),
        "fleet.n_mbs": draw(st.integers(1, 4)),
        "fleet.n_chargers": draw(st.integers(1, 4)),
        "fleet.n_towers": draw(st.integers(1, 3)),
        "fleet.mbs_plates": draw(st.integers(1, 3)),
        "power.tx_power_levels_w": sorted(
            draw(st.sets(st.sampled_from([0.0, 1e-3, 0.13, 10.0, 1e3]), min_size=1))
        ),
        "policy.stage1": draw(st.sampled_from(["proposed", "random", "greedy-best"])),
        "policy.stage2": draw(st.sampled_from(["paper", "max-energy", "max-lifetime", "random"])),
        "policy.power": draw(st.sampled_from(["dpp", "max-pa", "min-pa"])),
    }
    return Scenario.preset("tiny").with_overrides(over)


@settings(max_examples=100, deadline=None)
@given(extreme_scenarios())
def test_what_validates_runs_to_finite_numbers(sc: Scenario) -> None:
    from uavcharge.io import check_finite

    result = simulate(sc, 0)
    check_finite(result)  # summary, ledger and records all finite
    assert result.ledger.rel_error < 1e-6


# --------------------------------------------------------------------------- schema
_UNITS = {"", "1", "m", "m/s", "m^2", "kg/m^3", "s", "J", "W", "Hz", "dB", "dBm/Hz", "bit"}
_UNITS |= {"bit/s", "bit^2/J"}


def _leaves(schema: dict, node: dict, path: str) -> list[tuple[str, dict, dict]]:
    """(dotted name, property, its value schema) of every field under ``node``; a section's
    fields stand for it, and the section itself needs a description."""
    out = []
    for name, prop in node["properties"].items():
        value = next((s for s in prop.get("anyOf", [prop]) if s.get("type") != "null"), prop)
        ref = value.get("$ref")
        if ref is not None:
            section = schema["$defs"][ref.rsplit("/", 1)[1]]
            assert prop.get("description") or section.get("description"), f"{path}{name}"
            out += _leaves(schema, section, f"{path}{name}.")
        else:
            out.append((f"{path}{name}", prop, value))
    return out


def test_every_field_in_the_schema_has_a_description_and_a_unit() -> None:
    schema = Scenario.model_json_schema()
    leaves = _leaves(schema, schema, "")
    assert len(leaves) > 80  # every section was walked, the per-kind ones included
    for name, prop, value in leaves:
        assert prop.get("description", "").strip(), f"{name}: no description"
        assert prop.get("unit") in _UNITS, f"{name}: unit {prop.get('unit')!r}"
        kind = value.get("items", value)
        kind = kind.get("items", kind)  # a list of sites: its numbers
        number = kind.get("type") in ("number", "integer")
        # a number has a unit ("1" if dimensionless); a name, a choice or a flag has ""
        assert (prop["unit"] != "") == number, f"{name}: unit {prop['unit']!r} for {kind}"
    # the dotted names are the fields whose ranges docs/limits.md lists, and more
    assert set(field_ranges()) <= {name for name, _, _ in leaves}


def test_a_kinds_section_describes_a_field_as_the_shared_one() -> None:
    schema = Scenario.model_json_schema()
    leaves = {name: prop for name, prop, _ in _leaves(schema, schema, "")}
    for name, prop in leaves.items():
        if name.startswith(("mbs_drone.", "charger_drone.")):
            field = name.split(".", 1)[1]
            shared = leaves[field if field.startswith("propulsion.") else f"drone.{field}"]
            assert (prop["description"], prop["unit"]) == (shared["description"], shared["unit"])


def test_a_file_with_the_old_reserve_spread_in_joules_still_loads(tmp_path: Path) -> None:
    """Resolved scenario.toml files written before policy.reserve_spread_s carry
    policy.reserve_spread_j: it is read as the time the MBS drones' receive cap needs for it."""
    text = (
        Scenario.preset("paper")
        .to_toml()
        .replace("reserve_spread_s = 187.5", "reserve_spread_j = 50000.0")
    )
    assert "reserve_spread_j = 50000.0" in text
    old = tmp_path / "scenario.toml"
    old.write_text(text)
    assert Scenario.from_toml(old).policy.reserve_spread_s == 50e3 / 160.0
    # on a preset with its own airframe, over that airframe's cap
    over = tmp_path / "over.toml"
    over.write_text('preset = "large-airframe"\n[policy]\nreserve_spread_j = 54800.0\n')
    assert Scenario.from_toml(over).policy.reserve_spread_s == pytest.approx(100.0)
    # both keys: the old one is an unknown field, in one line
    both = tmp_path / "both.toml"
    both.write_text("[policy]\nreserve_spread_s = 10.0\nreserve_spread_j = 5.0\n")
    with pytest.raises(ScenarioError, match="reserve_spread_j") as err:
        Scenario.from_toml(both)
    assert "\n" not in str(err.value)


def test_the_old_reserve_spread_key_in_an_override_names_its_successor() -> None:
    with pytest.raises(ScenarioError) as err:
        Scenario.preset("paper").with_overrides({"policy.reserve_spread_j": 5.0})
    text = str(err.value)
    assert "unknown field 'reserve_spread_j'" in text and "policy.reserve_spread_s" in text
    assert "\n" not in text
