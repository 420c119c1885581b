"""uavcharge: mobile wireless charging of drone base stations.

Two-stage charging matching (towers -> charging drones -> MBS drones) and Lyapunov transmit
power control, after Park, Shin, Choi & Kim, "Joint Mobile Charging and Coverage-Time
Extension for Unmanned Aerial Vehicles", IEEE Access.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from uavcharge.scenario import PRESETS, Scenario, ScenarioError

if TYPE_CHECKING:
    from uavcharge.budget import Budget, energy_budget
    from uavcharge.contract import PolicyContext, PolicyError, PowerContext
    from uavcharge.engine import Decision, Problem, Simulation, SimulationError, simulate
    from uavcharge.io import RunRecord, load_run
    from uavcharge.ledger import Ledger
    from uavcharge.policies import register_policy
    from uavcharge.result import DropEvent, Result
    from uavcharge.state import State
    from uavcharge.summary import RunSummary, SummaryError

__all__ = [
    "PRESETS",
    "Budget",
    "Decision",
    "DropEvent",
    "Ledger",
    "PolicyContext",
    "PolicyError",
    "PowerContext",
    "Problem",
    "Result",
    "RunRecord",
    "RunSummary",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SimulationError",
    "State",
    "SummaryError",
    "energy_budget",
    "load_run",
    "register_policy",
    "simulate",
]
__version__ = "0.1.0"

# The rest is imported on first use: the engine and the policies bring numpy and scipy, and a
# command that only reads a scenario (presets, validate) should not wait for them.
_LAZY = {
    "Budget": "uavcharge.budget",
    "energy_budget": "uavcharge.budget",
    "RunRecord": "uavcharge.io",
    "load_run": "uavcharge.io",
    "PolicyContext": "uavcharge.contract",
    "PolicyError": "uavcharge.contract",
    "PowerContext": "uavcharge.contract",
    "Decision": "uavcharge.engine",
    "Problem": "uavcharge.engine",
    "Simulation": "uavcharge.engine",
    "SimulationError": "uavcharge.engine",
    "simulate": "uavcharge.engine",
    "Ledger": "uavcharge.ledger",
    "register_policy": "uavcharge.policies",
    "DropEvent": "uavcharge.result",
    "Result": "uavcharge.result",
    "RunSummary": "uavcharge.summary",
    "SummaryError": "uavcharge.summary",
    "State": "uavcharge.state",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'uavcharge' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
