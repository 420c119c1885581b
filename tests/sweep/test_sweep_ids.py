"""Task ids: a hash of the resolved parameters and seed, the same in every process."""

from __future__ import annotations

import json
import subprocess
import sys

from uavcharge.sweep import SweepSpec, expand, task_id

SPEC = {
    "preset": "tiny",
    "seeds": {"start": 0, "count": 3},
    "grid": {"fleet.n_mbs": [4, 5], "drone.speed_mps": [15, 20.5]},
    "zip": {"policy.power": ["dpp", "max-pa"]},
}
PRINT_IDS = f"""
import json
from uavcharge.sweep import SweepSpec, expand
print(json.dumps([t.id for t in expand(SweepSpec.build({SPEC!r}))]))
"""


def test_ids_are_the_same_in_other_processes(subprocess_env) -> None:
    ids = [t.id for t in expand(SweepSpec.build(SPEC))]
    for hash_seed in ("1", "2"):  # Python's own hash() would differ between these
        env = {**subprocess_env, "PYTHONHASHSEED": hash_seed}
        out = subprocess.run(
            [sys.executable, "-c", PRINT_IDS], env=env, capture_output=True, text=True, check=True
        )
        assert json.loads(out.stdout) == ids


def test_id_is_sha256_of_canonical_json() -> None:
    # Pinned: a change of this value orphans the results of every existing sweep folder.
    assert task_id({"fleet.n_mbs": 10, "policy.stage2": "random"}, 3) == "2af7a4245bec05ef"
    assert task_id({"policy.stage2": "random", "fleet.n_mbs": 10}, 3) == "2af7a4245bec05ef"
    assert task_id({"fleet.n_mbs": 10, "policy.stage2": "random"}, 4) != "2af7a4245bec05ef"


def test_ids_use_the_values_the_scenario_resolves() -> None:
    as_int = expand(SweepSpec.build({"preset": "tiny", "grid": {"drone.speed_mps": [20]}}))
    as_float = expand(SweepSpec.build({"preset": "tiny", "grid": {"drone.speed_mps": [20.0]}}))
    assert [t.id for t in as_int] == [t.id for t in as_float]
