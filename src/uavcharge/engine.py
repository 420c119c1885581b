"""Time-stepped simulation: two-stage charging every unit time, power control every slot.

Each unit time u = u^c + u^m (Fig. 3): stage 1 (towers -> charging drones) for u^c, then
stage 2 (charging drones -> MBS drones, with energy amounts) for u^m; throughout, every MBS
drone hovers and transmits slot by slot under a power policy with the queue of eq. (19)ff.
Energy follows piecewise-linear paths between events, so drop instants are exact and the
ledger balances to rounding.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.distance import cdist

from uavcharge.layout import place
from uavcharge.ledger import Ledger
from uavcharge.matching import Stage1Instance, Stage2Instance
from uavcharge.physics import hover_power_w, propulsion_power_w, tower_charge_j, trip
from uavcharge.policies import POWER, STAGE1, STAGE2
from uavcharge.power import PowerProblem, serve
from uavcharge.result import DropEvent, Result
from uavcharge.scenario import Scenario

__all__ = ["simulate"]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class _Constants:
    """Per-run constants derived once from the scenario."""

    capacity_j: float
    reserve_j: float  # drop level drop_soc x capacity
    eta_drone: float  # eta_j^c = eta_i^m
    eta_tower: float
    speed_mps: float
    fly_w: float  # f_e at cruise speed
    hover_w: float
    tower_rate_w: float  # eps_k eta_k eta_j
    rx_cap_w: float
    idle_lands: bool
    slot_s: float
    phase_s: tuple[float, float]  # (u^c, u^m)
    phase_slots: tuple[int, int]
    power: PowerProblem

    @classmethod
    def of(cls, sc: Scenario) -> _Constants:
        d = sc.drone
        return cls(
            capacity_j=d.battery_capacity_j,
            reserve_j=d.drop_soc * d.battery_capacity_j,
            eta_drone=d.charge_efficiency,
            eta_tower=sc.tower.efficiency,
            speed_mps=d.speed_mps,
            fly_w=float(propulsion_power_w(d.speed_mps, sc.propulsion)),
            hover_w=hover_power_w(sc.propulsion),
            tower_rate_w=sc.tower.rated_power_w * sc.tower.efficiency * d.charge_efficiency,
            rx_cap_w=d.max_charge_power_w,
            idle_lands=d.charger_idle == "land",
            slot_s=sc.timing.slot_s,
            phase_s=(sc.timing.charge_phase_s, sc.timing.mbs_phase_s),
            phase_slots=sc.slots_per_phase,
            power=PowerProblem.from_scenario(sc),
        )


@dataclass(slots=True)
class _State:
    """Mutable fleet state, vectorized along each drone axis."""

    charger_pos_m: Array  # [n_chg, 3]
    charger_energy_j: Array  # [n_chg]
    charger_alive: NDArray[np.bool_]  # [n_chg]
    charger_landed: NDArray[np.bool_]  # [n_chg] parked at a tower (draws nothing)
    mbs_energy_j: Array  # [n_mbs]
    mbs_alive: NDArray[np.bool_]  # [n_mbs]
    backlog_bits: Array  # [n_mbs]
    level: NDArray[np.int64]  # [n_mbs] last power level chosen


def simulate(scenario: Scenario, seed: int = 0) -> Result:
    """Run one scenario; the seed fixes the layout, the traffic and the random policies.

    The three random streams are independent children of one ``SeedSequence(seed)``, so runs
    of two policies with the same seed share the layout and the arrival trace.
    """
    started = time.perf_counter()
    rng_layout, rng_traffic, rng_policy = (
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3)
    )
    k = _Constants.of(scenario)
    fleet, geo, init = scenario.fleet, scenario.map, scenario.initial
    towers = place(
        fleet.n_towers, fleet.tower_placement, geo.width_m, geo.height_m, 0.0, rng_layout
    )
    mbs_pos = place(
        fleet.n_mbs, fleet.mbs_placement, geo.width_m, geo.height_m, geo.altitude_m, rng_layout
    )
    charger_pos = place(
        fleet.n_chargers, "uniform", geo.width_m, geo.height_m, geo.altitude_m, rng_layout
    )
    cap = k.capacity_j
    state = _State(
        charger_pos_m=charger_pos,
        charger_energy_j=cap
        * rng_layout.uniform(init.charger_soc_low, init.charger_soc_high, fleet.n_chargers),
        charger_alive=np.ones(fleet.n_chargers, dtype=bool),
        charger_landed=np.zeros(fleet.n_chargers, dtype=bool),
        mbs_energy_j=cap * rng_layout.uniform(init.mbs_soc_low, init.mbs_soc_high, fleet.n_mbs),
        mbs_alive=np.ones(fleet.n_mbs, dtype=bool),
        backlog_bits=np.zeros(fleet.n_mbs),
        level=np.zeros(fleet.n_mbs, dtype=np.int64),
    )
    run = _Run(scenario, k, state, towers, mbs_pos, rng_traffic, rng_policy)
    run.ledger.stored_start_j = float(state.charger_energy_j.sum() + state.mbs_energy_j.sum())
    for unit in range(scenario.n_units):
        run.unit(unit)
    run.ledger.stored_end_j = float(
        state.charger_energy_j[state.charger_alive].sum()
        + state.mbs_energy_j[state.mbs_alive].sum()
    )
    return run.result(seed, time.perf_counter() - started)


class _Run:
    """The loop of one simulation; holds the records while it runs."""

    def __init__(
        self,
        sc: Scenario,
        k: _Constants,
        state: _State,
        towers: Array,
        mbs_pos: Array,
        rng_traffic: np.random.Generator,
        rng_policy: np.random.Generator,
    ) -> None:
        self.sc, self.k, self.s = sc, k, state
        self.towers, self.mbs_pos = towers, mbs_pos
        self.rng_traffic, self.rng_policy = rng_traffic, rng_policy
        self.stage1 = STAGE1[sc.policy.stage1]
        self.stage2 = STAGE2[sc.policy.stage2]
        self.power = POWER[sc.policy.power]
        self.ledger = Ledger()
        self.events: list[DropEvent] = []
        self.delivered_to_mbs_j = 0.0
        self.solver_time_s = 0.0
        n_u, n_c, n_m = sc.n_units, sc.fleet.n_chargers, sc.fleet.n_mbs
        n_slots = n_u * sum(k.phase_slots)
        self.rec_charger_e = np.empty((n_u + 1, n_c))
        self.rec_charger_s1 = np.empty((n_u, n_c))
        self.rec_mbs_e = np.empty((n_u + 1, n_m))
        self.rec_pos = np.empty((n_u + 1, n_c, 3))
        self.rec_s1 = np.full((n_u, n_c), -1, dtype=np.int32)
        self.rec_s2 = np.full((n_u, n_c), -1, dtype=np.int32)
        self.rec_sent = np.zeros((n_u, n_c))
        self.rec_status1: list[str] = []
        self.rec_status2: list[str] = []
        self.rec_backlog = np.zeros((n_slots + 1, n_m), dtype=np.float32)
        self.rec_tx = np.zeros((n_slots, n_m), dtype=np.float32)
        self.rec_mbs_alive = np.ones((n_slots + 1, n_m), dtype=bool)
        self.rec_charger_alive = np.ones((n_u + 1, n_c), dtype=bool)
        self.slot = 0  # slots elapsed
        self._record_boundary(0)

    # ------------------------------------------------------------------ one unit time
    def unit(self, unit: int) -> None:
        t0 = unit * self.sc.unit_time_s
        self._stage1(unit, t0)
        self.rec_charger_s1[unit] = self.s.charger_energy_j
        self._stage2(unit, t0 + self.k.phase_s[0])
        self._record_boundary(unit + 1)

    def _stage1(self, unit: int, t0: float) -> None:
        """Towers -> charging drones for u^c, eq. (2)-(4)."""
        k, s = self.k, self.s
        cols = np.flatnonzero(s.charger_alive)
        t_fly, e_fly = trip(
            cdist(self.towers, s.charger_pos_m[cols]), k.speed_mps, self.sc.propulsion
        )
        n_t = self.towers.shape[0]
        inst = Stage1Instance(
            charger_energy_j=s.charger_energy_j[cols],
            charger_capacity_j=np.full(cols.size, k.capacity_j),
            charger_reserve_j=np.full(cols.size, k.reserve_j),
            tower_plates=np.full(n_t, self.sc.fleet.tower_plates, dtype=np.int64),
            charge_rate_w=np.full((n_t, cols.size), k.tower_rate_w),
            travel_time_s=t_fly,
            travel_energy_j=e_fly,
            phase_s=k.phase_s[0],
        )
        res = self.stage1(inst, self.rng_policy, self.sc.policy.solver_time_limit_s)
        self.solver_time_s += res.solve_time_s
        self.rec_status1.append(res.status)
        sel = np.flatnonzero(res.assignment >= 0)
        chg, tower = cols[sel], res.assignment[sel]
        # Physics from the state, not from the solver's report of it.
        fly = e_fly[tower, sel]
        arrived = s.charger_energy_j[chg] - fly
        stored = tower_charge_j(
            k.tower_rate_w, k.phase_s[0] - t_fly[tower, sel], k.capacity_j - arrived
        )
        s.charger_energy_j[chg] = arrived + stored
        drawn = stored / (k.eta_tower * k.eta_drone)
        self.ledger.flight_j += float(fly.sum())
        self.ledger.tower_output_j += float(drawn.sum())
        self.ledger.tower_loss_j += float((drawn - stored).sum())
        s.charger_pos_m[chg] = self.towers[tower]
        s.charger_landed[chg] = True
        self.rec_s1[unit, chg] = tower
        self._idle(np.setdiff1d(cols, chg, assume_unique=True), 0, unit, t0)
        self._mbs_phase(0, unit, t0, received_j=None)

    def _stage2(self, unit: int, t0: float) -> None:
        """Charging drones -> MBS drones with energy amounts for u^m, eq. (5)-(18)."""
        k, s, sc = self.k, self.s, self.sc
        rows = np.flatnonzero(s.mbs_alive)
        cols = np.flatnonzero(s.charger_alive)
        phase = k.phase_s[1]
        t_fly, e_fly = trip(
            cdist(self.mbs_pos[rows], s.charger_pos_m[cols]), k.speed_mps, sc.propulsion
        )
        # A transfer starts at the first slot boundary after arrival, so that within a slot
        # every drone's power is constant; the short wait is spent hovering.
        t_start = np.ceil(t_fly / k.slot_s - 1e-9) * k.slot_s
        committed = e_fly + k.hover_w * (t_start - t_fly)
        if sc.policy.keep_return_energy:
            back = cdist(self.mbs_pos[rows], self.towers).min(axis=1)
            committed = committed + trip(back, k.speed_mps, sc.propulsion)[1][:, None]
        n_r, n_c = rows.size, cols.size
        rf_w = k.power.energy_j[s.level[rows]] / k.slot_s
        inst = Stage2Instance(
            mbs_energy_j=s.mbs_energy_j[rows],
            mbs_capacity_j=np.full(n_r, k.capacity_j),
            mbs_plates=np.full(n_r, sc.fleet.mbs_plates, dtype=np.int64),
            mbs_eta=np.full(n_r, k.eta_drone),
            mbs_power_w=k.hover_w + rf_w,
            mbs_max_rx_power_w=np.full(n_r, k.rx_cap_w),
            mbs_reserve_j=np.full(n_r, k.reserve_j),
            charger_energy_j=s.charger_energy_j[cols],
            charger_eta=np.full(n_c, k.eta_drone),
            charger_reserve_j=np.full(n_c, k.reserve_j),
            charger_hold_power_w=np.full(n_c, k.hover_w),
            travel_time_s=t_start,
            travel_energy_j=committed,
            phase_s=phase,
        )
        res = self.stage2(inst, self.rng_policy, sc.policy.solver_time_limit_s)
        self.solver_time_s += res.solve_time_s
        self.rec_status2.append(res.status)
        sel = np.flatnonzero(res.assignment >= 0)
        chg, r = cols[sel], res.assignment[sel]
        mbs = rows[r]
        eta2 = k.eta_drone * k.eta_drone
        start = t_start[r, sel]
        window = phase - start
        send = np.asarray(res.energy_j, dtype=float)[sel]
        rx_w = send * eta2 / window  # received power over the transfer window
        n_slots = k.phase_slots[1]
        first = np.rint(start / k.slot_s).astype(np.int64)
        active = np.arange(n_slots)[:, None] >= first[None, :]  # [n_slots, n_matched]
        received = np.bincount(
            (np.arange(n_slots)[:, None] * s.mbs_energy_j.size + mbs[None, :]).ravel(),
            weights=(active * (rx_w * k.slot_s)[None, :]).ravel(),
            minlength=n_slots * s.mbs_energy_j.size,
        ).reshape(n_slots, -1)
        self._idle(np.setdiff1d(cols, chg, assume_unique=True), 1, unit, t0)
        drop_at = self._mbs_phase(1, unit, t0, received_j=received)
        # An MBS drone that dropped mid-transfer takes no more energy; its charger keeps it.
        got = rx_w * np.clip(drop_at[mbs] - start, 0.0, window)
        sent = got / eta2
        fly = e_fly[r, sel]
        hover = k.hover_w * (phase - t_fly[r, sel])
        s.charger_energy_j[chg] -= fly + hover + sent
        self.ledger.flight_j += float(fly.sum())
        self.ledger.hover_j += float(hover.sum())
        self.ledger.transfer_loss_j += float((sent - got).sum())
        self.delivered_to_mbs_j += float(got.sum())
        s.charger_pos_m[chg] = self.mbs_pos[mbs]
        s.charger_landed[chg] = False
        self.rec_s2[unit, chg] = mbs
        self.rec_sent[unit, chg] = sent
        # A charger that gave all it could spare ends the phase at its drop level: stranded.
        spent = chg[s.charger_energy_j[chg] <= k.reserve_j + 1e-9 * k.capacity_j]
        for j in spent:
            self._drop("charger", int(j), 1, unit, t0, phase, self.slot - k.phase_slots[1])
        self._kill_chargers(spent)

    # ------------------------------------------------------------------ consumption
    def _idle(self, idx: NDArray[np.int64], phase: int, unit: int, t0: float) -> None:
        """Unmatched charging drones: hover in place, or draw nothing when parked/landed."""
        k, s = self.k, self.s
        duration = k.phase_s[phase]
        p = np.where(s.charger_landed[idx] | k.idle_lands, 0.0, k.hover_w)
        spare = s.charger_energy_j[idx] - k.reserve_j
        with np.errstate(divide="ignore"):
            t_empty = np.where(p > 0, spare / np.where(p > 0, p, 1.0), np.inf)
        used = p * np.minimum(t_empty, duration)
        s.charger_energy_j[idx] -= used
        self.ledger.hover_j += float(used.sum())
        dropped = t_empty <= duration
        for j, t in zip(idx[dropped], t_empty[dropped], strict=True):
            self._drop("charger", int(j), phase, unit, t0, float(t), self.slot)
        self._kill_chargers(idx[dropped])

    def _kill_chargers(self, idx: NDArray[np.int64]) -> None:
        s = self.s
        self.ledger.lost_with_drops_j += float(s.charger_energy_j[idx].sum())
        s.charger_energy_j[idx] = 0.0
        s.charger_alive[idx] = False

    def _drop(
        self, kind: str, index: int, phase: int, unit: int, t0: float, t_in: float, slot0: int
    ) -> None:
        slot = slot0 + min(int(t_in // self.k.slot_s), self.k.phase_slots[phase] - 1)
        self.events.append(DropEvent(t0 + t_in, slot, unit, ("charge", "mbs")[phase], kind, index))

    def _mbs_phase(self, phase: int, unit: int, t0: float, received_j: Array | None) -> Array:
        """Hover, transmit and serve the queue slot by slot; return each MBS drone's drop instant
        within the phase (the phase length if it did not drop)."""
        k, s = self.k, self.s
        n, n_m = k.phase_slots[phase], s.mbs_energy_j.size
        prob = k.power
        traffic = self.sc.traffic
        mean_packets = traffic.arrival_rate_bps * k.slot_s / traffic.packet_bits
        arrivals = self.rng_traffic.poisson(mean_packets, size=(n, n_m)) * float(
            traffic.packet_bits
        )
        alive0 = s.mbs_alive.copy()
        levels, backlog = serve(self.power, prob, s.backlog_bits, arrivals)
        rf = prob.energy_j[levels]  # [n, n_m] RF-chain energy per slot
        net = -(k.hover_w * k.slot_s + rf)
        if received_j is not None:
            net = net + received_j
        path = s.mbs_energy_j[None, :] + np.cumsum(net, axis=0)
        below = (path <= k.reserve_j) & alive0[None, :]
        drops = below.any(axis=0)
        first = np.where(drops, below.argmax(axis=0), n)
        # Fraction of each slot a drone was in service: 1 before its drop slot, the exact
        # fraction within it (energy is linear within a slot), 0 after; 0 if already dropped.
        steps = np.arange(n)[:, None]
        prev = np.where(first > 0, path[np.maximum(first - 1, 0), np.arange(n_m)], s.mbs_energy_j)
        with np.errstate(divide="ignore", invalid="ignore"):
            frac_drop = (prev - k.reserve_j) / -net[np.minimum(first, n - 1), np.arange(n_m)]
        frac_drop = np.where(drops, np.clip(frac_drop, 0.0, 1.0), 1.0)
        w = np.where(
            steps < first[None, :], 1.0, np.where(steps == first[None, :], frac_drop[None, :], 0.0)
        )
        w *= alive0[None, :]
        self.ledger.hover_j += float(k.hover_w * k.slot_s * w.sum())
        self.ledger.transmit_j += float((rf * w).sum())
        new_e = s.mbs_energy_j + (net * w).sum(axis=0)
        s.mbs_energy_j = np.where(alive0, new_e, s.mbs_energy_j)
        assert np.all(s.mbs_energy_j[alive0] <= k.capacity_j * (1 + 1e-9)), "MBS battery overfilled"
        # Queues freeze at the drop; dropped drones radiate nothing.
        in_service = steps < first[None, :]
        frozen = np.where(
            first > 0, backlog[np.maximum(first - 1, 0), np.arange(n_m)], s.backlog_bits
        )
        backlog = np.where(
            in_service & alive0, backlog, np.where(alive0, frozen, s.backlog_bits)[None, :]
        )
        tx = np.where(w > 0, prob.levels_w[levels], 0.0)
        sl = slice(self.slot, self.slot + n)
        self.rec_backlog[self.slot + 1 : self.slot + n + 1] = backlog
        self.rec_tx[sl] = tx
        self.rec_mbs_alive[self.slot + 1 : self.slot + n + 1] = in_service & alive0
        s.backlog_bits = backlog[-1].astype(float)
        s.level = np.where(alive0, levels[-1], s.level)
        drop_t = np.where(drops, (first + frac_drop) * k.slot_s, k.phase_s[phase])
        newly = np.flatnonzero(drops)
        for i in newly:
            self._drop("mbs", int(i), phase, unit, t0, float(drop_t[i]), self.slot)
        self.ledger.lost_with_drops_j += float(s.mbs_energy_j[newly].sum())
        s.mbs_energy_j[newly] = 0.0
        s.mbs_alive[newly] = False
        self.slot += n
        return drop_t

    # ------------------------------------------------------------------ records
    def _record_boundary(self, b: int) -> None:
        s = self.s
        self.rec_charger_e[b] = s.charger_energy_j
        self.rec_mbs_e[b] = s.mbs_energy_j
        self.rec_pos[b] = s.charger_pos_m
        self.rec_charger_alive[b] = s.charger_alive

    def result(self, seed: int, elapsed_s: float) -> Result:
        return Result(
            scenario=self.sc,
            seed=seed,
            charger_energy_j=self.rec_charger_e,
            charger_energy_after_stage1_j=self.rec_charger_s1,
            mbs_energy_j=self.rec_mbs_e,
            charger_pos_m=self.rec_pos,
            mbs_pos_m=self.mbs_pos,
            tower_pos_m=self.towers,
            stage1_assignment=self.rec_s1,
            stage2_assignment=self.rec_s2,
            stage2_sent_j=self.rec_sent,
            stage1_status=tuple(self.rec_status1),
            stage2_status=tuple(self.rec_status2),
            backlog_bits=self.rec_backlog,
            tx_power_w=self.rec_tx,
            mbs_alive=self.rec_mbs_alive,
            charger_alive=self.rec_charger_alive,
            events=tuple(sorted(self.events, key=lambda e: (e.time_s, e.kind, e.index))),
            ledger=self.ledger,
            elapsed_s=elapsed_s,
            solver_time_s=self.solver_time_s,
            extra={"delivered_to_mbs_j": self.delivered_to_mbs_j},
        )
