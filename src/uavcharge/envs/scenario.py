"""The scenario an env runs: a preset, a TOML file or a Scenario, plus overrides and policies."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from uavcharge.policies import check_scenario
from uavcharge.scenario import MAX_SEED, PRESETS, Scenario, ScenarioError

__all__ = ["env_scenario", "next_seed"]


def env_scenario(
    scenario: Scenario | str | Path = "tiny",
    overrides: Mapping[str, Any] | None = None,
    *,
    min_units: int = 1,
    **policies: str | None,
) -> Scenario:
    """``scenario`` (a preset name, a TOML path or a Scenario) with dotted ``overrides`` and the
    named policies (``stage1="proposed"``: ``policy.stage1``) applied, checked to be runnable.

    Raises :class:`ScenarioError` naming the field, as every scenario error does.
    """
    if isinstance(scenario, Scenario):
        sc = scenario
    elif isinstance(scenario, str) and scenario in PRESETS:
        sc = Scenario.preset(scenario)
    elif isinstance(scenario, str | Path) and str(scenario).endswith(".toml"):
        sc = Scenario.from_toml(scenario)
    else:
        raise ScenarioError(
            f"scenario={scenario!r}: a preset ({sorted(PRESETS)}), a .toml path or a Scenario"
        )
    over = dict(overrides or {})
    over.update({f"policy.{k}": v for k, v in policies.items() if v is not None})
    if over:
        sc = sc.with_overrides(over)
    if sc.n_units < min_units:
        raise ScenarioError(
            f"timing.horizon_s={sc.timing.horizon_s}: {sc.n_units} unit time(s); this env "
            f"needs at least {min_units} (one step is one unit time)"
        )
    check_scenario(sc)
    return sc


def next_seed(seed: int | None, rng: np.random.Generator) -> int:
    """The simulation seed of a reset: ``seed`` itself, or one drawn from the env's stream."""
    return int(seed) if seed is not None else int(rng.integers(0, MAX_SEED))
