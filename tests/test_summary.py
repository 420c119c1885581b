"""The typed run summary: exact types per key, the same JSON as before it was typed, a mapping
view, and read-back errors that name the key."""

from __future__ import annotations

import dataclasses
import json
import pickle
import typing
from pathlib import Path

import pytest

from uavcharge import RunSummary, Scenario, SummaryError, load_run, simulate
from uavcharge.io import RunFileError, write_run

HINTS = typing.get_type_hints(RunSummary)
KEYS = [f.name for f in dataclasses.fields(RunSummary)]
# Runs that drop drones, hit the censored horizon and use every kind of policy.
RUNS = [
    ("tiny", {}, 0),
    ("tiny", {"policy.stage1": "proposed", "policy.stage2": "paper", "policy.power": "dpp"}, 3),
    ("contact-charging", {"timing.horizon_s": 3600.0}, 1),
    ("paper", {"timing.horizon_s": 1800.0, "drone.battery_capacity_j": 60000.0}, 2),
]


def _summary(preset: str, over: dict, seed: int) -> RunSummary:
    return simulate(Scenario.preset(preset).with_overrides(over), seed).summary


@pytest.fixture(scope="module")
def summaries() -> list[RunSummary]:
    return [_summary(*run) for run in RUNS]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("summary") / "run"
    write_run(simulate(Scenario.preset("tiny"), 4), out)
    return out


def test_every_field_holds_exactly_its_annotated_type(summaries) -> None:
    assert {s.coverage_censored for s in summaries} == {True, False}  # both kinds of run
    for s in summaries:
        for key in KEYS:
            assert type(getattr(s, key)) is HINTS[key], key  # no numpy scalar, no int for float


def test_round_trip_dict_record_dict_is_exact(summaries) -> None:
    for s in summaries:
        d = s.to_dict()
        assert list(d) == KEYS
        again = RunSummary(**d).to_dict()
        read = RunSummary.from_json(json.dumps(d, indent=2, allow_nan=False)).to_dict()
        shipped = pickle.loads(pickle.dumps(s)).to_dict()  # to and from a worker process
        for other in (again, read, shipped):
            assert other == d
            assert [type(v) for v in other.values()] == [type(v) for v in d.values()]
            assert json.dumps(other) == json.dumps(d)


def test_the_record_is_a_read_only_mapping(summaries) -> None:
    s = summaries[0]
    assert s["coverage_time_s"] == s.coverage_time_s and s["scenario"] == "tiny"
    assert dict(s) == s.to_dict() and list(s) == KEYS and len(s) == len(KEYS)
    assert s == s.to_dict() and s != {**s.to_dict(), "seed": s.seed + 1}
    assert "seed" in s and "policy" not in s and s.get("policy") is None
    with pytest.raises(KeyError):
        s["policy"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.seed = 1  # type: ignore[misc]  # the assignment a frozen record refuses


def test_load_run_gives_the_record_and_the_same_bytes_back(run_dir: Path) -> None:
    run = load_run(run_dir)
    assert isinstance(run.summary, RunSummary) and run.seed == run.summary.seed == 4
    text = (run_dir / "summary.json").read_text()
    assert json.dumps(run.summary.to_dict(), indent=2, allow_nan=False) + "\n" == text


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.pop("coverage_time_s"), "key 'coverage_time_s' is missing"),
        (lambda d: d.update(coverage_time=1.0), "key 'coverage_time' is not a summary key"),
        (lambda d: d.update(seed="4"), "seed='4': Input should be a valid integer"),
        (lambda d: d.update(seed=True), "seed=True: Input should be a valid integer"),
        (lambda d: d.update(n_mbs=4.0), "n_mbs=4.0: Input should be a valid integer"),
        (lambda d: d.update(coverage_censored=1), "coverage_censored=1: Input should be a valid"),
        (lambda d: d.update(horizon_s="600"), "horizon_s='600': Input should be a valid number"),
        (lambda d: d.update(scenario=None), "scenario=None: Input should be a valid string"),
    ],
)
def test_a_wrong_or_missing_key_is_one_line_naming_it(run_dir: Path, change, message) -> None:
    data = json.loads((run_dir / "summary.json").read_text())
    change(data)
    with pytest.raises(SummaryError) as caught:
        RunSummary.from_json(json.dumps(data))
    assert str(caught.value).startswith(message) and "\n" not in str(caught.value)


def test_a_bad_summary_file_fails_load_run_naming_the_file_and_the_key(tmp_path: Path) -> None:
    out = tmp_path / "run"
    write_run(simulate(Scenario.preset("tiny"), 0), out)
    path = out / "summary.json"
    data = json.loads(path.read_text())
    del data["mbs_drops"]
    path.write_text(json.dumps(data))
    with pytest.raises(RunFileError) as caught:
        load_run(out)
    assert str(caught.value) == f"{path}: key 'mbs_drops' is missing"
    for text, why in [
        ("[1, 2]", "summary.json: expected a JSON object, got list$"),
        ("{", r"summary.json: not valid JSON \(EOF while parsing"),
        (json.dumps({**data, "mbs_drops": 0}).replace("600.0", "NaN", 1), "=nan: "),
    ]:
        path.write_text(text)
        with pytest.raises(RunFileError, match=why) as caught:
            load_run(out)
        assert "\n" not in str(caught.value)
