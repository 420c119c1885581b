"""A schedule that holds charging drones in reserve: a lower bound on the optimum at scale.

Not a policy of the registry: a fixed rule driven through the steppable engine
(``Simulation.advance`` with its own decisions, every one checked by the engine), used in
docs/bounds.md §10 to tell how much of the gap between the best policy and the bound on the
Fig. 6 grid is the policies'. Every run it makes is a run of the engine, so its coverage-time
is at most the exact optimum (and the bound).

The rule follows what the relaxation's optimum does there: it serves only the weakest MBS
drones and parks every other charging drone on the tower (a parked drone draws nothing, an
idle airborne one hovers at h):

- stage 2: the MBS drones within ``spread_j`` of the weakest one (energy above the drop level),
  weakest first, each get the eligible free charging drone already beside it, else the nearest
  airborne one, parked ones last; energies by the stage rule (``fill_energy``);
- stage 1: airborne drones not beside one of those MBS drones fly to the nearest tower with a
  free plate, nearest first; the plates left go to parked drones, the emptiest first.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from uavcharge.engine import Decision, Problem, Simulation
from uavcharge.matching.instance import (
    Stage1Instance,
    Stage2Instance,
    stage1_eligible,
    stage2_pair_limits,
)
from uavcharge.result import Result
from uavcharge.scenario import Scenario
from uavcharge.state import State

__all__ = ["reserve_best", "reserve_run"]


def _weakest(
    energy_j: NDArray[np.float64], reserve_j: NDArray[np.float64], spread_j: float
) -> NDArray[np.int64]:
    """[n] indices of the MBS drones within ``spread_j`` of the weakest, weakest first."""
    margin = energy_j - reserve_j
    order = np.argsort(margin, kind="stable")
    return order[margin[order] <= margin[order[0]] + spread_j] if margin.size else order


def _state(pb: Problem) -> State:
    if pb.context.state is None:
        raise ValueError("the reserve schedule decides inside a simulation (context.state)")
    return pb.context.state


def _stage2(pb: Problem, spread_j: float) -> Decision:
    inst = pb.instance
    if not isinstance(inst, Stage2Instance):
        raise TypeError(f"a stage-2 decision needs a Stage2Instance, not {type(inst).__name__}")
    ok, limit = stage2_pair_limits(inst)  # [n_mbs, n_chg]
    landed = _state(pb).charger_landed[pb.cols]  # [n_chg]
    answer = np.full(pb.cols.size, -1, dtype=np.int64)
    for r in _weakest(inst.mbs_energy_j, inst.mbs_reserve_j, spread_j):
        cand = np.flatnonzero(ok[r] & (answer < 0))
        if cand.size:
            # lexicographic: airborne first, then the shortest flight, then the most to send
            best = np.lexsort((-limit[r, cand], inst.travel_time_s[r, cand], landed[cand]))[0]
            answer[cand[best]] = r
    return pb.decision(answer)


def _stage1(pb: Problem, spread_j: float) -> Decision:
    inst = pb.instance
    if not isinstance(inst, Stage1Instance):
        raise TypeError(f"a stage-1 decision needs a Stage1Instance, not {type(inst).__name__}")
    st = _state(pb)
    ok = stage1_eligible(inst)  # [n_towers, n_chg]
    landed = st.charger_landed[pb.cols]  # [n_chg]
    # the MBS drones share one drop level: ranking raw energies is ranking margins
    weak = st.mbs_pos_m[_weakest(st.mbs_energy_j, np.zeros_like(st.mbs_energy_j), spread_j)]
    pos = st.charger_pos_m[pb.cols]  # [n_chg, 3]
    near = np.linalg.norm(pos[:, None, :] - weak[None, :, :], axis=2) < 1e-6  # [n_chg, n_weak]
    free = ~landed & ~near.any(axis=1)
    plates = inst.tower_plates.copy()  # [n_towers]
    answer = np.full(pb.cols.size, -1, dtype=np.int64)
    order = np.r_[
        np.flatnonzero(free)[np.argsort(inst.travel_time_s.min(axis=0)[free], kind="stable")],
        np.flatnonzero(landed)[np.argsort(inst.charger_energy_j[landed], kind="stable")],
    ]
    for j in order:
        towers = np.flatnonzero(ok[:, j] & (plates > 0))
        if towers.size:
            answer[j] = towers[np.argmin(inst.travel_time_s[towers, j])]
            plates[answer[j]] -= 1
    return pb.decision(answer)


def reserve_run(scenario: Scenario, seed: int, spread_j: float) -> Result:
    """The schedule's run until the first MBS drop (then the engine's own policy finishes the
    unit time, which changes nothing before the drop)."""
    sim = Simulation(scenario, seed)
    while not sim.done and sim.state.mbs_alive.all():
        pb = sim.problem()
        sim.advance(_stage1(pb, spread_j) if pb.kind == "stage1" else _stage2(pb, spread_j))
    if not sim.done and sim.pending == "stage2":
        sim.advance()
    return sim.result()


def reserve_best(scenario: Scenario, seed: int, spreads_j: Iterable[float]) -> tuple[float, float]:
    """The longest coverage-time over ``spreads_j`` and the spread that reached it."""
    runs = {s: reserve_run(scenario, seed, s).coverage_time_s for s in spreads_j}
    best = max(runs, key=runs.__getitem__)
    return runs[best], best
