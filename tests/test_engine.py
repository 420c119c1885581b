"""Engine invariants: ledger balance, energy bounds, determinism, exact drop times."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavcharge import Scenario, simulate
from uavcharge.physics import hover_power_w
from uavcharge.policies import POWER, STAGE1, STAGE2

CAP = Scenario().drone.battery_capacity_j
MBS_CAPS = (None, 2.0e5, 5.0e5)  # None: the shared [drone] battery


@st.composite
def scenarios(draw: st.DrawFn) -> Scenario:
    low = draw(st.floats(0.05, 0.9))
    high = draw(st.floats(low, 1.0))
    mlow = draw(st.floats(0.05, 0.9))
    over = {
        "fleet.n_mbs": draw(st.integers(1, 6)),
        "fleet.n_chargers": draw(st.integers(1, 8)),
        "fleet.n_towers": draw(st.integers(1, 3)),
        "fleet.tower_plates": draw(st.integers(1, 3)),
        "fleet.mbs_plates": draw(st.integers(1, 3)),
        "fleet.mbs_placement": draw(st.sampled_from(["grid", "uniform"])),
        "drone.charger_idle": draw(st.sampled_from(["hover", "land"])),
        "drone.drop_soc": draw(st.sampled_from([0.0, 0.02])),
        "initial.charger_soc_low": low,
        "initial.charger_soc_high": high,
        "initial.mbs_soc_low": mlow,
        "initial.mbs_soc_high": draw(st.floats(mlow, 1.0)),
        "timing.charge_phase_s": draw(st.sampled_from([20.0, 60.0])),
        "timing.mbs_phase_s": draw(st.sampled_from([30.0, 60.0])),
        "timing.horizon_s": draw(st.sampled_from([1200.0, 2400.0])),
        "propulsion.model": draw(st.sampled_from(["rotary-wing", "constant"])),
        "policy.power": draw(st.sampled_from(sorted(POWER))),
        "policy.stage1": draw(st.sampled_from(sorted(STAGE1))),
        "policy.stage2": draw(st.sampled_from(sorted(STAGE2))),
        "policy.keep_return_energy": draw(st.booleans()),
        # two kinds, and plates above the receive cap (stored at the cap)
        "mbs_drone.battery_capacity_j": draw(st.sampled_from(MBS_CAPS)),
        "charger_drone.max_charge_power_w": draw(st.sampled_from([None, 60.0])),
        "charger_drone.speed_mps": draw(st.sampled_from([None, 12.0])),
        "mbs_drone.propulsion.model": draw(st.sampled_from([None, "constant"])),
        "tower.rated_power_w": draw(st.sampled_from([100.0, 500.0])),
    }
    return Scenario.preset("paper").with_overrides(over)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sc=scenarios(), seed=st.integers(0, 2**32 - 1))
def test_ledger_balances_and_energies_stay_in_bounds(sc: Scenario, seed: int) -> None:
    r = simulate(sc, seed)
    assert r.ledger.rel_error < 1e-9, r.ledger.to_dict()
    cap_c, cap_m = (sc.airframe(k).battery_capacity_j for k in ("charger", "mbs"))
    for e, cap in (
        (r.charger_energy_j, cap_c),
        (r.charger_energy_after_stage1_j, cap_c),
        (r.mbs_energy_j, cap_m),
    ):
        assert np.all(e >= 0.0) and np.all(e <= cap * (1 + 1e-12))
    reserve = sc.airframe("charger").reserve_j
    alive_c = r.charger_alive
    assert np.all(r.charger_energy_j[alive_c] >= reserve - 1e-6)
    assert np.all(r.charger_energy_j[~alive_c] == 0.0)
    every_unit = sum(sc.slots_per_phase)
    alive_m = r.mbs_alive[::every_unit]
    assert np.all(r.mbs_energy_j[~alive_m] == 0.0)
    # each drone drops at most once, and a dropped drone never comes back
    kinds = [(e.kind, e.index) for e in r.events]
    assert len(kinds) == len(set(kinds))
    assert np.all(np.diff(r.mbs_alive.astype(int), axis=0) <= 0)
    assert np.all(np.diff(r.charger_alive.astype(int), axis=0) <= 0)
    # every solve ended with a feasible answer of the policy itself or of the fallback
    assert set(r.stage1_status) | set(r.stage2_status) <= {"optimal", "feasible", "heuristic"}
    # the ledger's consumption categories are all non-negative
    led = r.ledger
    for v in (led.tower_loss_j, led.transfer_loss_j, led.flight_j, led.hover_j, led.transmit_j):
        assert v >= 0.0


def test_same_seed_same_result_and_seeds_differ(tiny: Scenario) -> None:
    a, b, c = simulate(tiny, 3), simulate(tiny, 3), simulate(tiny, 4)
    assert replace(a.summary, elapsed_s=0.0) == replace(b.summary, elapsed_s=0.0)
    assert np.array_equal(a.mbs_energy_j, b.mbs_energy_j)
    assert np.array_equal(a.backlog_bits, b.backlog_bits)
    assert not np.array_equal(a.mbs_energy_j, c.mbs_energy_j)


def test_policies_share_layout_and_traffic_for_one_seed(tiny: Scenario) -> None:
    a = simulate(tiny.with_overrides({"policy.power": "max-pa"}), 5)
    b = simulate(tiny.with_overrides({"policy.power": "min-pa"}), 5)
    assert np.array_equal(a.mbs_energy_j[0], b.mbs_energy_j[0])
    assert np.array_equal(a.charger_pos_m[0], b.charger_pos_m[0])
    # same arrivals, less service: min PA's backlog exceeds Max PA's at every slot after the first
    assert np.all(b.backlog_bits[2:] > a.backlog_bits[2:])


def _lonely_mbs(soc: float, **extra: object) -> Scenario:
    """One MBS drone whose only charger cannot spare anything: nothing reaches it."""
    return Scenario.preset("paper").with_overrides(
        {
            "fleet.n_mbs": 1,
            "fleet.n_chargers": 1,
            "initial.mbs_soc_low": soc,
            "initial.mbs_soc_high": soc,
            "initial.charger_soc_low": 0.01,
            "initial.charger_soc_high": 0.01,
            "policy.power": "max-pa",
            **extra,
        }
    )


def test_mbs_drop_time_is_exact() -> None:
    sc = _lonely_mbs(0.1)
    r = simulate(sc, 0)
    assert r.extra["delivered_to_mbs_j"] == 0.0  # the premise: nothing reached the drone
    draw_w = hover_power_w(sc.propulsion) + sc.power.static_power_w + sc.power.power_slope * 0.13
    expected = 0.1 * CAP / draw_w  # 32 120.64 J / 175.81 W = 182.70 s
    (event,) = [e for e in r.events if e.kind == "mbs"]
    assert event.time_s == pytest.approx(expected, rel=1e-12)
    assert event.slot == int(expected // 1.0)
    assert r.coverage_time_s == pytest.approx(expected, rel=1e-12)
    assert not r.coverage_censored
    assert not r.mbs_alive[event.slot + 1, 0] and r.mbs_alive[event.slot, 0]
    # after the drop: no power, frozen queue
    assert np.all(r.tx_power_w[event.slot + 1 :, 0] == 0.0)
    q = r.backlog_bits[event.slot + 1 :, 0]
    assert np.all(q == q[0])


def test_idle_hovering_charger_drop_time_is_exact() -> None:
    sc = _lonely_mbs(1.0, **{"fleet.n_towers": 1, "timing.charge_phase_s": 10.0})
    r = simulate(sc, 0)
    # u^c = 10 s: no tower reachable in 10 s from a random point -> the charger hovers from t=0
    dist = np.linalg.norm(r.charger_pos_m[0, 0] - r.tower_pos_m[0])
    assert dist / sc.drone.speed_mps >= 10.0
    (event,) = [e for e in r.events if e.kind == "charger"]
    assert event.time_s == pytest.approx(0.01 * CAP / hover_power_w(sc.propulsion), rel=1e-12)


def test_censored_coverage_when_nobody_drops(tiny: Scenario) -> None:
    sc = tiny.with_overrides({"timing.horizon_s": 240.0})
    r = simulate(sc, 0)
    assert r.coverage_censored and r.coverage_time_s == 240.0
    assert r.summary["coverage_units"] == 2.0


def test_charging_raises_mbs_energy_by_what_chargers_sent() -> None:
    sc = Scenario.preset("paper").with_overrides(
        {
            "fleet.n_mbs": 2,
            "fleet.n_chargers": 6,
            "timing.horizon_s": 120.0,
            "policy.power": "max-pa",
        }
    )
    r = simulate(sc, 1)
    sent = r.stage2_sent_j[0]
    assert sent.sum() > 0
    received = (sent * 0.81**2).sum()
    assert r.extra["delivered_to_mbs_j"] == pytest.approx(received, rel=1e-12)
    assert r.ledger.transfer_loss_j == pytest.approx(sent.sum() - received, rel=1e-12)


def test_alive_fraction_matches_drop_events() -> None:
    r = simulate(_lonely_mbs(0.1), 0)
    frame = r.alive_fraction()
    (event,) = [e for e in r.events if e.kind == "mbs"]
    assert frame["mbs"].iloc[: event.slot + 1].eq(1.0).all()
    assert frame["mbs"].iloc[event.slot + 1 :].eq(0.0).all()
    assert len(frame) == r.mbs_alive.shape[0]


# --------------------------------------------------------------------------- issue 10 physics
def test_a_plate_never_delivers_more_than_the_receive_cap() -> None:
    """500 W plates at 0.81 x 0.81 would store 328 W; a charging drone takes its 160 W cap."""
    from uavcharge import Simulation
    from uavcharge.physics import trip

    sc = Scenario.preset("paper").with_overrides(
        {"tower.rated_power_w": 500.0, "policy.stage1": "proposed", "initial.charger_soc_high": 0.6}
    )
    sim = Simulation(sc, 1)
    before = sim.state
    sim.advance()  # stage 1 and its phase
    after = sim.state
    chg = np.flatnonzero(after.stage1_assignment >= 0)
    assert chg.size == sc.fleet.tower_plates  # the one tower's four plates in use
    t_fly, e_fly = trip(
        np.linalg.norm(before.charger_pos_m[chg] - sim.towers[0], axis=1),
        sc.drone.speed_mps,
        sc.propulsion,
    )
    stored = after.charger_energy_j[chg] - (before.charger_energy_j[chg] - e_fly)
    window = sc.timing.charge_phase_s - t_fly
    np.testing.assert_allclose(stored, 160.0 * window, rtol=1e-12)  # the cap, not 328 W
    assert np.all(stored <= 160.0 * window * (1 + 1e-12))
    # the towers put out what the batteries stored over the hop's efficiency, nothing more
    stored_total = sim.ledger.tower_output_j * 0.81 * 0.81
    assert stored_total == pytest.approx(stored.sum(), rel=1e-12)


def test_idle_landing_pays_the_descent_and_parks() -> None:
    """With nothing matched, every airborne charging drone descends h / s at cruise power once
    (booked as flight), then draws nothing: the ledger shows exactly that."""
    from uavcharge import Simulation
    from uavcharge.physics import propulsion_power_w

    sc = Scenario.preset("tiny").with_overrides(
        {"drone.charger_idle": "land", "policy.stage1": "none", "policy.stage2": "none"}
    )
    sim = Simulation(sc, 2)
    start = sim.state.charger_energy_j
    while not sim.done:
        sim.step()
    cruise = float(propulsion_power_w(sc.drone.speed_mps, sc.propulsion))
    descent_j = cruise * sc.map.altitude_m / sc.drone.speed_mps  # 178.30 W x 5 s
    n = sc.fleet.n_chargers
    assert sim.ledger.flight_j == pytest.approx(n * descent_j, rel=1e-12)
    np.testing.assert_allclose(sim.state.charger_energy_j, start - descent_j, rtol=1e-12)
    assert np.all(sim.state.charger_pos_m[:, 2] == 0.0) and sim.state.charger_landed.all()
    mbs_hover = hover_power_w(sc.propulsion) * sim.slot * sc.fleet.n_mbs * sc.timing.slot_s
    assert sim.ledger.hover_j == pytest.approx(mbs_hover, rel=1e-12)  # no charger hovered
    result = sim.result()
    assert result.ledger.rel_error < 1e-12


def test_a_landed_charger_climbs_in_its_next_trip_and_one_too_weak_drops_descending() -> None:
    from uavcharge import Simulation

    sc = Scenario.preset("tiny").with_overrides(
        {"drone.charger_idle": "land", "policy.stage2": "none"}
    )
    sim = Simulation(sc, 4)
    sim.advance(np.full(sc.fleet.n_chargers, -1))  # stage 1: nobody charges, all land
    prob = sim.problem()  # stage 2 from the ground: a 3-D line, the 100 m climb included
    pos, mbs = sim.state.charger_pos_m, sim.mbs_pos
    assert np.all(pos[:, 2] == 0.0)
    dist = np.linalg.norm(mbs[prob.rows][:, None, :] - pos[prob.cols][None, :, :], axis=2)
    np.testing.assert_allclose(prob.instance.travel_time_s, np.ceil(dist / 20.0 - 1e-9))
    # a drone whose spare energy is below the descent's drops during it, at the exact instant
    weak = Scenario.preset("tiny").with_overrides(
        {
            "drone.charger_idle": "land",
            "policy.stage1": "none",
            "charger_drone.drop_soc": 0.5,
            "initial.charger_soc_low": 0.5005,
            "initial.charger_soc_high": 0.501,
        }
    )
    r = simulate(weak, 0)
    drops = [e for e in r.events if e.kind == "charger"]
    assert len(drops) == weak.fleet.n_chargers and all(e.unit == 0 for e in drops)
    spare = r.charger_energy_j[0] - 0.5 * CAP
    cruise = float(propulsion_power_w_of(weak))
    times = sorted(e.time_s for e in drops)
    np.testing.assert_allclose(times, np.sort(spare / cruise), rtol=1e-9)
    assert r.ledger.rel_error < 1e-12


def propulsion_power_w_of(sc: Scenario) -> float:
    from uavcharge.physics import propulsion_power_w

    return float(propulsion_power_w(sc.drone.speed_mps, sc.propulsion))


def test_two_kinds_from_a_csv_run_repeat_exactly_and_balance(tmp_path) -> None:
    """The issue's first done-when: towers from a CSV, MBS drones at given sites, two drone
    types; the run repeats from its resolved scenario.toml and its ledger balances."""
    from uavcharge.io import load_run, write_run

    (tmp_path / "sites.csv").write_text(
        "kind,x_m,y_m,plates,rated_power_w\n"
        "tower,200,200,2,300\ntower,1000,500,3,150\n"
        "mbs,300,300,,\nmbs,650,375,,\nmbs,1000,450,,\n"
    )
    (tmp_path / "s.toml").write_text(
        'preset = "tiny"\n'
        '[layout]\nfile = "sites.csv"\n'
        "[mbs_drone]\nbattery_capacity_j = 500000.0\nmax_charge_power_w = 250.0\n"
        "[charger_drone]\nbattery_capacity_j = 200000.0\nspeed_mps = 15.0\n"
        '[charger_drone.propulsion]\nmodel = "constant"\nconstant_power_w = 150.0\n'
        '[policy]\nstage1 = "proposed"\nstage2 = "max-lifetime"\n'
    )
    sc = Scenario.from_toml(tmp_path / "s.toml")
    assert sc.airframe("charger").propulsion.constant_power_w == 150.0
    assert sc.airframe("mbs").propulsion.model == "rotary-wing"
    result = simulate(sc, 9)
    assert result.ledger.rel_error < 1e-12
    assert np.all(result.mbs_energy_j <= 5e5 * (1 + 1e-12))
    assert np.all(result.charger_energy_j <= 2e5 * (1 + 1e-12))
    assert result.mbs_energy_j[0].max() > 2e5  # MBS drones hold more than a charger can
    np.testing.assert_array_equal(result.mbs_pos_m[:, :2], [[300, 300], [650, 375], [1000, 450]])
    assert any(result.stage1_assignment.ravel() >= 0) and any(result.stage2_sent_j.ravel() > 0)
    write_run(result, tmp_path / "run")
    run = load_run(tmp_path / "run")
    again = simulate(run.scenario, run.seed)
    for name in ("mbs_energy_j", "charger_energy_j", "charger_pos_m", "stage2_sent_j"):
        np.testing.assert_array_equal(getattr(again, name), getattr(result, name))
    assert again.ledger == result.ledger
