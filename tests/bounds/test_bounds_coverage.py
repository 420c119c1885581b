"""The coverage-time bound: hand-computed cases, the layout it starts from, and that no policy
the engine runs ever beats it."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavcharge import Scenario, simulate
from uavcharge.bounds import FlowRelaxation, Physics, coverage_bound
from uavcharge.engine import Simulation
from uavcharge.physics import hover_power_w
from uavcharge.policies import POWER, STAGE1, STAGE2

HOVER_W = hover_power_w(Scenario().propulsion)
RF_MIN_W = 6.8 + 4.0 * 0.01  # EARTH P0 + Delta_p alpha_min (docs/model.md)


def _one_mbs(**extra: object) -> Scenario:
    return Scenario.preset("paper").with_overrides(
        {"fleet.n_mbs": 1, "fleet.n_chargers": 1, "timing.horizon_s": 3600.0, **extra}
    )


def test_a_useless_charger_leaves_the_drop_under_the_least_draw() -> None:
    """A charging drone with 321 J can neither reach the tower (100 m up: 891 J) nor serve
    (10 kJ of hover): the bound is the MBS drone's own drop time at hover + least RF."""
    sc = _one_mbs(**{"initial.charger_soc_low": 0.001, "initial.charger_soc_high": 0.001})
    e0 = Simulation(sc, 0).state.mbs_energy_j[0]
    exact = e0 / (HOVER_W + RF_MIN_W)
    b = coverage_bound(sc, 0, tol_s=1e-3)
    assert exact <= b.bound_s <= exact + 1e-3
    assert simulate(sc.with_overrides({"policy.power": "min-pa"}), 0).coverage_time_s == (
        pytest.approx(exact, rel=1e-12)
    )
    assert not b.censored and b.proved_by == "duals" and b.intake_bound_s > b.bound_s


def _hand_drop_s(e0: float, first_wait_s: float) -> float:
    """An MBS drone charged at the full cap from the first slot after arrival, every stage 2:
    drains at the least draw d in stage 1, at d - 160 W in stage 2."""
    d, t, unit = HOVER_W + RF_MIN_W, 0.0, 0
    e = e0
    while True:
        if e <= d * 60.0:
            return t + e / d
        e, t = e - d * 60.0, t + 60.0
        wait = first_wait_s if unit == 0 else 0.0
        if e <= d * wait:
            return t + e / d
        e -= d * wait
        if e <= (d - 160.0) * (60.0 - wait):
            return t + wait + e / (d - 160.0)
        e, t, unit = e - (d - 160.0) * (60.0 - wait), t + 60.0, unit + 1


def test_a_charger_beside_its_mbs_drone_reaches_the_bound() -> None:
    """A 1 m map: the charging drone starts within a metre of the MBS drone (first transfer
    one slot late), is full and outlasts it. Serving every stage 2 at the cap is optimal, the
    hand-computed drop time is what the engine does, and the bound meets it."""
    sc = _one_mbs(
        **{
            "map.width_m": 1.0,
            "map.height_m": 1.0,
            "initial.charger_soc_low": 1.0,
            "initial.charger_soc_high": 1.0,
            "initial.mbs_soc_low": 0.2,
            "initial.mbs_soc_high": 0.2,
            "policy.stage1": "none",
            "policy.stage2": "greedy-best",
            "policy.power": "min-pa",
        }
    )
    exact = _hand_drop_s(Simulation(sc, 0).state.mbs_energy_j[0], first_wait_s=1.0)
    assert simulate(sc, 0).coverage_time_s == pytest.approx(exact, rel=1e-12)
    b = coverage_bound(sc, 0, tol_s=1e-3)
    assert exact <= b.bound_s <= exact + 1e-3


def test_a_bound_from_a_running_simulation_holds_for_the_rest_of_it() -> None:
    """From the state after 4 unit times (drones parked, drones beside MBS drones, energies
    spent) the bound covers what the run then does; it is never below the run's start bound's
    share of the time left."""
    sc = Scenario.preset("paper").with_overrides(
        {"fleet.n_mbs": 3, "fleet.n_chargers": 5, "timing.horizon_s": 3600.0}
    )
    sc = sc.with_overrides({"policy.stage2": "max-lifetime", "policy.power": "min-pa"})
    sim = Simulation(sc, 1)
    for _ in range(4):
        sim.step()
    state = sim.state
    assert state.charger_landed.any() and not state.charger_landed.all()
    later = coverage_bound(sc, 1, state=state)
    start = coverage_bound(sc, 1)
    while not sim.done:
        sim.step()
    assert sim.result().coverage_time_s <= later.bound_s <= start.bound_s + 1e-6
    assert later.horizon_s == start.horizon_s == 3600.0


def test_margin_at_zero_is_the_weakest_drone_and_falls_with_time() -> None:
    sc = Scenario.preset("tiny").with_overrides({"drone.drop_soc": 0.1})
    st0 = Simulation(sc, 2).state
    relax = FlowRelaxation(Physics.of(sc), st0, 3)
    reserve = 0.1 * sc.drone.battery_capacity_j
    m0 = relax.margin(0.0)
    assert m0.margin_j == pytest.approx(st0.mbs_energy_j.min() - reserve, rel=1e-12)
    assert m0.binding_mbs == int(np.argmin(st0.mbs_energy_j))
    times = np.linspace(0.0, relax.horizon_s, 9)
    margins = [relax.margin(t).proved_max_j for t in times]
    assert np.all(np.diff(margins) <= 1e-6)  # more instants checked, never more margin


def test_the_horizon_caps_the_bound_when_the_relaxation_survives_it() -> None:
    sc = Scenario.preset("tiny")  # 10 min, drops come after about 20
    b = coverage_bound(sc, 0)
    assert b.censored and b.proved_by == "horizon"
    assert b.bound_s == b.reached_s == sc.n_units * sc.unit_time_s == b.horizon_s


# ---------------------------------------------------------------------------------------
@st.composite
def tiny_scenarios(draw: st.DrawFn) -> Scenario:
    phase = st.sampled_from([10.0, 20.0, 30.0])
    over = {
        "fleet.n_mbs": draw(st.integers(1, 3)),
        "fleet.n_chargers": draw(st.integers(1, 4)),
        "fleet.n_towers": draw(st.integers(1, 3)),
        "fleet.tower_plates": draw(st.integers(1, 3)),
        "fleet.mbs_plates": draw(st.integers(1, 2)),
        "fleet.mbs_placement": draw(st.sampled_from(["grid", "uniform"])),
        "fleet.tower_placement": draw(st.sampled_from(["grid", "uniform"])),
        "drone.charger_idle": draw(st.sampled_from(["hover", "land"])),
        "drone.drop_soc": draw(st.sampled_from([0.0, 0.05, 0.2])),
        "drone.battery_capacity_j": draw(st.floats(5e3, 4e4)),
        "drone.max_charge_power_w": draw(st.sampled_from([160.0, 400.0, 1000.0])),
        "drone.speed_mps": draw(st.sampled_from([8.0, 20.0])),  # 8 m/s: flying beats hovering
        "tower.rated_power_w": draw(st.sampled_from([100.0, 500.0])),
        "propulsion.model": draw(st.sampled_from(["rotary-wing", "constant"])),
        "policy.keep_return_energy": draw(st.booleans()),
        "timing.charge_phase_s": draw(phase),
        "timing.mbs_phase_s": draw(phase),
        "timing.horizon_s": 240.0,
        "map.width_m": draw(st.floats(50.0, 600.0)),
        "map.height_m": draw(st.floats(50.0, 400.0)),
        "map.altitude_m": draw(st.floats(10.0, 100.0)),
        "initial.mbs_soc_low": 0.3,
        "initial.charger_soc_low": draw(st.sampled_from([0.3, 0.9])),
    }
    return Scenario.preset("paper").with_overrides(over)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    sc=tiny_scenarios(),
    seed=st.integers(0, 2**16),
    policies=st.lists(
        st.tuples(
            st.sampled_from(sorted([*STAGE1, "lookahead", "reserve"])),
            st.sampled_from(sorted([*STAGE2, "lookahead", "reserve"])),
            st.sampled_from(sorted(POWER)),
        ),
        min_size=2,
        max_size=2,
    ),
)
def test_no_policy_outlasts_the_bound(
    sc: Scenario, seed: int, policies: list[tuple[str, str, str]]
) -> None:
    b = coverage_bound(sc, seed, tol_s=1.0)  # a coarse search is still a proved bound
    assert b.reached_s <= b.bound_s <= b.horizon_s
    for s1, s2, pw in policies:
        run = sc.with_overrides({"policy.stage1": s1, "policy.stage2": s2, "policy.power": pw})
        cov = simulate(run, seed).coverage_time_s
        assert cov <= b.bound_s, (s1, s2, pw, cov, b)
