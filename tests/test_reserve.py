"""The reserve policies: every answer is one the engine accepts, a zero spread serves the
weakest MBS drone alone and parks the other charging drones, and the spread is checked like
any scenario field. (Runs against the exact optimum and the bound: tests/bounds.)"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavcharge.engine import Simulation
from uavcharge.matching import verify_stage1, verify_stage2
from uavcharge.policies import get_policy
from uavcharge.reserve import reserve_stage1, reserve_stage2
from uavcharge.scenario import Scenario, ScenarioError

BOTH = {"policy.stage1": "reserve", "policy.stage2": "reserve"}


@st.composite
def small_scenarios(draw: st.DrawFn) -> Scenario:
    over = {
        "fleet.n_mbs": draw(st.integers(1, 5)),
        "fleet.n_chargers": draw(st.integers(1, 6)),
        "fleet.n_towers": draw(st.integers(1, 2)),
        "fleet.tower_plates": draw(st.integers(1, 3)),
        "fleet.mbs_plates": draw(st.integers(1, 2)),
        "drone.charger_idle": draw(st.sampled_from(["hover", "land"])),
        "drone.drop_soc": draw(st.sampled_from([0.0, 0.1])),
        "drone.battery_capacity_j": draw(st.floats(5e3, 4e4)),
        "policy.keep_return_energy": draw(st.booleans()),
        "policy.reserve_spread_j": draw(st.sampled_from([0.0, 2e3, 1e4, 1e9])),
        "timing.charge_phase_s": 20.0,
        "timing.mbs_phase_s": draw(st.sampled_from([20.0, 40.0])),
        "timing.horizon_s": 400.0,
        "map.width_m": draw(st.floats(50.0, 500.0)),
        "map.height_m": draw(st.floats(50.0, 300.0)),
        "map.altitude_m": 20.0,
        "initial.mbs_soc_low": 0.3,
        "initial.charger_soc_low": draw(st.sampled_from([0.3, 0.9])),
    }
    return Scenario.preset("paper").with_overrides({**over, **BOTH})


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sc=small_scenarios(), seed=st.integers(0, 2**16))
def test_every_answer_is_a_decision_the_engine_accepts(sc: Scenario, seed: int) -> None:
    """Each decision, past the first drops too: the rule's own answer (no fallback), which
    verify_stage1/2 accept and the engine accepts as a decision from outside."""
    sim = Simulation(sc, seed)
    while not sim.done:
        p = sim.problem()
        if p.kind == "stage1":
            res = reserve_stage1(p.instance, p.context)
            problems = verify_stage1(p.instance, res)
        else:
            res = reserve_stage2(p.instance, p.context)
            problems = verify_stage2(p.instance, res)
        assert problems == [], problems
        assert res.status == "heuristic", res.message
        sim.advance(p.decision(res))  # PolicyError if the engine refused it


def _paper(n_mbs: int, n_chg: int, spread_j: float) -> Scenario:
    return Scenario.preset("paper-coverage").with_overrides(
        {
            "fleet.n_mbs": n_mbs,
            "fleet.n_chargers": n_chg,
            "timing.horizon_s": 600.0,
            "policy.reserve_spread_j": spread_j,
        }
    )


def test_a_zero_spread_serves_the_weakest_first_and_parks_the_rest() -> None:
    sim = Simulation(_paper(4, 6, 0.0), 3)
    first = sim.problem()
    parked = reserve_stage1(first.instance, first.context).assignment
    # no drone is beside an MBS drone at the start: the tower's 4 plates fill, nearest first
    plates = int(first.instance.tower_plates.sum())
    assert (parked >= 0).sum() == min(plates, first.cols.size) == 4
    flight = first.instance.travel_time_s.min(axis=0)  # [n_chg]
    assert flight[parked >= 0].max() <= flight[parked < 0].min()
    sim.advance(first.decision(parked))
    pb = sim.problem()
    inst = pb.instance
    served = reserve_stage2(inst, pb.context).assignment
    landed = sim.state.charger_landed[pb.cols]  # [n_chg]
    ok, limit = pb.context.arrays.limits
    weakest = int(np.argmin(inst.mbs_energy_j))
    # the weakest takes the drone that can send it the most (then the nearest, the fullest)
    (j,) = np.flatnonzero(served == weakest)
    assert limit[weakest, j] == limit[weakest][ok[weakest]].max()
    # the airborne drones left idle would hover anyway: each serves the weakest MBS drone it
    # can reach; the parked ones stay parked
    others = np.flatnonzero((served >= 0) & (served != weakest))
    assert not landed[others].any()
    assert (served[~landed] >= 0).all()
    left = np.delete(np.arange(inst.mbs_energy_j.size), weakest)
    for k in others:
        reachable = left[ok[left, k]]
        assert inst.mbs_energy_j[served[k]] == inst.mbs_energy_j[reachable].min()
    beside_other = pb.cols[others]
    sim.advance(pb.decision(served))
    # next unit: the plates stay full, first with the airborne drones beside no weakest drone
    nxt = sim.problem()
    again = reserve_stage1(nxt.instance, nxt.context).assignment
    assert (again >= 0).sum() == plates
    assert beside_other.size >= 1
    assert (again[np.isin(nxt.cols, beside_other)] >= 0).all()


def test_outside_a_simulation_it_falls_back_to_the_named_rule() -> None:
    sim = Simulation(_paper(2, 2, 0.0), 0)
    p = sim.problem()
    res = reserve_stage1(p.instance, type(p.context)(rng=np.random.default_rng(0)))
    assert res.status == "fallback" and "proposed" in res.message


def test_it_is_registered_by_name_for_both_stages() -> None:
    for kind in ("stage1", "stage2"):
        spec = get_policy(kind, "reserve")
        assert spec.builtin and spec.doc.startswith("Charging drones in reserve")
    assert "reserve_spread_j" in get_policy("stage2", "reserve").doc


@pytest.mark.parametrize("value", [-1.0, 2e9, float("nan")])
def test_reserve_spread_out_of_range_is_a_one_line_error(value: float) -> None:
    with pytest.raises(ScenarioError) as err:
        Scenario.preset("paper").with_overrides({"policy.reserve_spread_j": value})
    text = str(err.value)
    assert "policy.reserve_spread_j" in text and "\n" not in text
