"""Small scenarios for the property tests of the planning policies (tests/test_lookahead.py,
tests/test_reserve.py): a few drones on a small map with short phases, drawn over the regimes
a policy must survive (idle modes, drop levels, plates, return energy, towers)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hypothesis import strategies as st

from uavcharge.scenario import Scenario


@st.composite
def small_scenarios(
    draw: st.DrawFn,
    policy: Mapping[str, str],
    extra: Mapping[str, st.SearchStrategy[Any]],
    max_mbs: int,
    max_chargers: int,
    horizon_s: float,
) -> Scenario:
    """The paper preset shrunk, with ``policy``'s names and the ``extra`` fields drawn."""
    over = {
        "fleet.n_mbs": draw(st.integers(1, max_mbs)),
        "fleet.n_chargers": draw(st.integers(1, max_chargers)),
        "fleet.n_towers": draw(st.integers(1, 2)),
        "fleet.tower_plates": draw(st.integers(1, 3)),
        "fleet.mbs_plates": draw(st.integers(1, 2)),
        "drone.charger_idle": draw(st.sampled_from(["hover", "land"])),
        "drone.drop_soc": draw(st.sampled_from([0.0, 0.1])),
        "drone.battery_capacity_j": draw(st.floats(5e3, 4e4)),
        "policy.keep_return_energy": draw(st.booleans()),
        **{key: draw(values) for key, values in extra.items()},
        "timing.charge_phase_s": 20.0,
        "timing.mbs_phase_s": draw(st.sampled_from([20.0, 40.0])),
        "timing.horizon_s": horizon_s,
        "map.width_m": draw(st.floats(50.0, 500.0)),
        "map.height_m": draw(st.floats(50.0, 300.0)),
        "map.altitude_m": 20.0,
        "initial.mbs_soc_low": 0.3,
        "initial.charger_soc_low": draw(st.sampled_from([0.3, 0.9])),
    }
    return Scenario.preset("paper").with_overrides({**over, **policy})
