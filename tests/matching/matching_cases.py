"""Instances, brute force and independent MILPs for the matching tests.

The MILPs here are written from the paper's equations with scipy.optimize.milp, apart from
the package's own formulations, so that they check them rather than repeat them.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import scipy.sparse as sp
from hypothesis import strategies as st
from scipy.optimize import Bounds, LinearConstraint, milp

from uavcharge.matching import (
    Stage1Instance,
    Stage2Instance,
    random_stage1_instance,
    random_stage2_instance,
    stage1_eligible,
    stage2_pair_limits,
)
from uavcharge.matching.verify import urgency

GAP = 1e-9  # relative gap asked of the reference MILPs


# --------------------------------------------------------------------------- instances
def stage1_case(seed: int, n_towers: int, n_chg: int, plates: int, ties: bool) -> Stage1Instance:
    """A small stage-1 instance; ``ties`` draws SoCs from four values so weights tie."""
    rng = np.random.default_rng(seed)
    inst = random_stage1_instance(rng, n_towers, n_chg, plates, phase_s=rng.choice([40.0, 60.0]))
    if ties:
        soc = rng.choice([0.3, 0.6, 0.9, 1.0], n_chg)
        inst = replace(inst, charger_energy_j=soc * inst.charger_capacity_j)
    return inst


def stage2_case(
    seed: int, n_mbs: int, n_chg: int, plates: int | list[int], full: bool, low: bool
) -> Stage2Instance:
    """A small stage-2 instance; ``full`` MBS drones near full (eq. 14 binds), ``low``
    chargers nearly empty (their spare energy binds)."""
    rng = np.random.default_rng(seed)
    inst = random_stage2_instance(
        rng,
        n_mbs,
        n_chg,
        1,
        mbs_soc=(0.97, 1.0) if full else (0.2, 1.0),
        charger_soc=(0.02, 0.2) if low else (0.2, 1.0),
        phase_s=float(rng.choice([40.0, 60.0])),
    )
    plates = np.broadcast_to(np.asarray(plates, dtype=np.int64), (n_mbs,)).copy()
    return replace(inst, mbs_plates=plates)


@st.composite
def stage1_instances(draw, max_towers: int = 3, max_chg: int = 5) -> Stage1Instance:
    return stage1_case(
        draw(st.integers(0, 2**32 - 1)),
        draw(st.integers(1, max_towers)),
        draw(st.integers(1, max_chg)),
        draw(st.integers(1, 2)),
        draw(st.booleans()),
    )


@st.composite
def stage2_instances(
    draw, max_mbs: int = 3, max_chg: int = 4, plates: tuple[int, ...] = (1, 2)
) -> Stage2Instance:
    n_mbs = draw(st.integers(1, max_mbs))
    return stage2_case(
        draw(st.integers(0, 2**32 - 1)),
        n_mbs,
        draw(st.integers(1, max_chg)),
        draw(st.lists(st.sampled_from(plates), min_size=n_mbs, max_size=n_mbs)),
        draw(st.booleans()),
        draw(st.booleans()),
    )


# --------------------------------------------------------------------------- brute force
def all_matchings(eligible: np.ndarray, plates: np.ndarray):
    """Every assignment [n_chg] (row or -1) using eligible pairs within the plates."""
    n_rows, n_chg = eligible.shape
    options = [[-1, *np.flatnonzero(eligible[:, j]).tolist()] for j in range(n_chg)]
    for choice in itertools.product(*options):
        a = np.asarray(choice, dtype=np.int64)
        if np.all(np.bincount(a[a >= 0], minlength=n_rows) <= plates):
            yield a


# --------------------------------------------------------------------------- reference MILPs
def _pair_rows(rows: np.ndarray, n: int) -> sp.csr_array:
    """[n, n_pairs] incidence: row r sums the pairs whose index is r."""
    return sp.csr_array((np.ones(rows.size), (rows, np.arange(rows.size))), shape=(n, rows.size))


def milp_stage1(inst: Stage1Instance) -> float:
    """Optimum of eq. (2)-(4) over the eligible pairs."""
    k, j = np.nonzero(stage1_eligible(inst))
    if k.size == 0:
        return 0.0
    gap = (inst.charger_capacity_j - inst.charger_energy_j)[j]
    n_towers, n_chg = inst.shape
    cons = [
        LinearConstraint(_pair_rows(k, n_towers), -np.inf, inst.tower_plates),
        LinearConstraint(_pair_rows(j, n_chg), -np.inf, 1),
    ]
    res = milp(-gap, integrality=np.ones(k.size), bounds=Bounds(0, 1), constraints=cons,
               options={"mip_rel_gap": GAP})  # fmt: skip
    assert res.status == 0, res.message
    return -res.fun


def milp_stage2(inst: Stage2Instance, floor_s: float | None = None, lifetime: bool = False):
    """Optimum of the urgency-weighted max-energy MILP, eq. (14)-(18), Theorem 2 per pair.

    Variables x_p (binary) and e_p (sent), p over eligible pairs. With ``floor_s`` every MBS
    drone's time-to-drop must be at least ``floor_s``; ``lifetime`` maximizes the smallest
    time-to-drop instead (an extra variable). Returns (objective, x, e, pairs).
    """
    eligible, max_send = stage2_pair_limits(inst)
    i, j = np.nonzero(eligible)
    n = i.size
    n_mbs, n_chg = inst.shape
    left = inst.mbs_energy_j - inst.mbs_reserve_j  # time-to-drop x power without charging
    if n == 0:  # nothing can be sent
        objective = float((left / inst.mbs_power_w).min()) if lifetime else 0.0
        return objective, np.zeros(0), np.zeros(0), (i, j)
    eta = inst.mbs_eta[i] * inst.charger_eta[j]
    room = inst.mbs_capacity_j - inst.mbs_energy_j
    w = urgency(inst)[i]
    zeros = sp.csr_array((n_mbs, n))
    rx_i = sp.csr_array((eta, (i, np.arange(n))), shape=(n_mbs, n))  # received per MBS
    link = sp.hstack([-sp.diags_array(room[i]), sp.diags_array(eta)])  # eta e <= room x
    cons = [
        LinearConstraint(sp.hstack([zeros, rx_i]), -np.inf, room),  # (14)
        LinearConstraint(link, -np.inf, 0.0),  # Theorem 2 per pair
        LinearConstraint(sp.hstack([_pair_rows(i, n_mbs), zeros]), -np.inf, inst.mbs_plates),
        LinearConstraint(sp.hstack([_pair_rows(j, n_chg), sp.csr_array((n_chg, n))]), -np.inf, 1),
        LinearConstraint(  # (17)
            sp.hstack([sp.csr_array((n_chg, n)), _pair_rows(j, n_chg)]),
            -np.inf,
            inst.charger_energy_j,
        ),
        LinearConstraint(  # e <= e^max x: nothing is sent by an unmatched pair
            sp.hstack([-sp.diags_array(max_send[i, j]), sp.eye_array(n)]), -np.inf, 0.0
        ),
    ]
    if floor_s is not None:
        cons.append(LinearConstraint(sp.hstack([zeros, rx_i]), floor_s * inst.mbs_power_w - left))
    c = np.r_[np.zeros(n), -w * eta]
    integrality = np.r_[np.ones(n), np.zeros(n)]
    upper = np.r_[np.ones(n), max_send[i, j]]
    if lifetime:  # tau P_i - received_i <= left_i
        cons = [sp.hstack([con.A, sp.csr_array((con.A.shape[0], 1))]) for con in cons], cons
        cons = [LinearConstraint(a, con.lb, con.ub) for a, con in zip(*cons, strict=True)]
        tau = sp.hstack([sp.csr_array((n_mbs, n)), -rx_i, sp.csr_array(inst.mbs_power_w[:, None])])
        cons.append(LinearConstraint(tau, -np.inf, left))
        c, integrality = np.r_[np.zeros(2 * n), -1.0], np.r_[integrality, 0]
        upper = np.r_[upper, np.inf]
    res = milp(c, integrality=integrality, bounds=Bounds(0, upper), constraints=cons,
               options={"mip_rel_gap": GAP})  # fmt: skip
    assert res.status == 0, res.message
    return -res.fun, res.x[:n], res.x[n : 2 * n], (i, j)
