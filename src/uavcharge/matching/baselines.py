"""Random matching baselines of Sec. IV-A for both stages."""

from __future__ import annotations

import numpy as np

from uavcharge.matching.allocate import fill_energy
from uavcharge.matching.instance import (
    BoolArray,
    IntArray,
    MatchResult,
    Stage1Instance,
    Stage2Instance,
    stage1_delivery_j,
    stage1_eligible,
    stage2_pair_limits,
)

__all__ = ["random_stage1", "random_stage2"]


def _random_b_matching(eligible: BoolArray, plates: IntArray, rng: np.random.Generator) -> IntArray:
    """Chargers in random order each take a random eligible row that still has a free plate."""
    n_rows, n_chg = eligible.shape
    assignment = np.full(n_chg, -1, dtype=np.int64)
    free = plates.astype(np.int64).copy()
    keys = rng.random((n_rows, n_chg))
    for j in rng.permutation(n_chg):
        options = eligible[:, j] & (free > 0)
        if options.any():
            row = int(np.argmax(np.where(options, keys[:, j], -1.0)))
            assignment[j] = row
            free[row] -= 1
    return assignment


def random_stage1(
    inst: Stage1Instance, rng: np.random.Generator, time_limit_s: float = 0.0
) -> MatchResult:
    """Random towers -> chargers matching (baseline of Sec. IV-A)."""
    assignment = _random_b_matching(stage1_eligible(inst), inst.tower_plates, rng)
    matched = np.flatnonzero(assignment >= 0)
    energy = np.zeros(assignment.shape[0])
    energy[matched] = stage1_delivery_j(inst)[assignment[matched], matched]
    gap = inst.charger_capacity_j - inst.charger_energy_j
    return MatchResult("heuristic", assignment, energy, float(gap[matched].sum()), "random")


def random_stage2(
    inst: Stage2Instance, rng: np.random.Generator, time_limit_s: float = 0.0
) -> MatchResult:
    """Random chargers -> MBS drones matching; each pair then sends the most it may."""
    eligible, _ = stage2_pair_limits(inst)
    assignment = _random_b_matching(eligible, inst.mbs_plates, rng)
    send = fill_energy(inst, assignment)
    matched = assignment >= 0
    eta = np.where(matched, inst.mbs_eta[np.maximum(assignment, 0)] * inst.charger_eta, 0.0)
    return MatchResult("heuristic", assignment, send, float((send * eta).sum()), "random")
