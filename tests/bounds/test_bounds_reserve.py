"""The reserve schedule: engine runs that never beat the exact optimum, serving the weakest."""

from __future__ import annotations

import numpy as np
import pytest

from uavcharge import Scenario
from uavcharge.bounds import coverage_bound, exhaustive_optimum
from uavcharge.bounds.reserve import _stage1, _stage2, reserve_best, reserve_run
from uavcharge.bounds.study import tiny_cases
from uavcharge.engine import Simulation

CASES = [(n, sc) for n, sc in tiny_cases() if n in ("2 MBS, 1 chg, table-i", "2 MBS, 2 chg, land")]


@pytest.mark.parametrize(("name", "sc"), CASES, ids=[n for n, _ in CASES])
def test_the_schedule_stays_below_the_optimum_and_the_bound(name: str, sc: Scenario) -> None:
    opt = exhaustive_optimum(sc, 0)
    cov, _ = reserve_best(sc.with_overrides({"policy.power": "min-pa"}), 0, (0.0, 2e3, 20e3))
    assert 0.0 < cov <= opt.coverage_time_s <= coverage_bound(sc, 0).bound_s


def _paper(n_mbs: int, n_chg: int) -> Scenario:
    return Scenario.preset("paper-coverage").with_overrides(
        {"fleet.n_mbs": n_mbs, "fleet.n_chargers": n_chg, "timing.horizon_s": 600.0}
    )


def test_a_zero_spread_serves_the_weakest_alone_and_parks_the_rest() -> None:
    sim = Simulation(_paper(4, 6), 3)
    first = sim.problem()
    parked = np.asarray(_stage1(first, 0.0).assignment)
    # no drone is beside an MBS drone at the start: the tower's 4 plates fill, nearest first
    plates = int(first.instance.tower_plates.sum())
    assert (parked >= 0).sum() == min(plates, first.cols.size)
    sim.advance(parked)
    pb = sim.problem()
    served = np.asarray(_stage2(pb, 0.0).assignment)
    weakest = int(np.argmin(sim.state.mbs_energy_j))
    assert set(served[served >= 0].tolist()) == {weakest}
    assert (served >= 0).sum() == 1


def test_a_run_is_the_engine_s_and_ends_at_the_first_drop() -> None:
    sc = _paper(3, 3).with_overrides({"policy.power": "min-pa", "timing.horizon_s": 3600.0})
    r = reserve_run(sc, 0, 30e3)
    drops = [e.time_s for e in r.events if e.kind == "mbs"]
    assert r.coverage_time_s == min(drops) <= coverage_bound(sc, 0, tol_s=1.0).bound_s
