"""uavcharge: mobile wireless charging of drone base stations.

Two-stage charging matching (towers -> charging drones -> MBS drones) and Lyapunov transmit
power control, after Park, Shin, Choi & Kim, "Joint Mobile Charging and Coverage-Time
Extension for Unmanned Aerial Vehicles", IEEE Access.
"""

from uavcharge.engine import simulate
from uavcharge.ledger import Ledger
from uavcharge.result import DropEvent, Result
from uavcharge.scenario import PRESETS, Scenario, ScenarioError

__all__ = ["PRESETS", "DropEvent", "Ledger", "Result", "Scenario", "ScenarioError", "simulate"]
__version__ = "0.1.0"
