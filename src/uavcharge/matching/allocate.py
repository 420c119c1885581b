"""Energy amounts for a given stage-2 matching: each pair sends the most the constraints allow."""

from __future__ import annotations

import numpy as np

from uavcharge.matching.instance import FloatArray, IntArray, Stage2Instance, stage2_pair_limits

__all__ = ["fill_energy"]


def fill_energy(inst: Stage2Instance, assignment: IntArray) -> FloatArray:
    """Energy e_(i,j) each matched charger sends, [n_chg].

    Each pair sends up to its own limit (spare energy, receive-cap share, eq. 17); where an MBS
    drone has several chargers, its free capacity (eq. 14) is shared by water-filling on the
    received energy, so no charger gets more than an equal share unless others are capped lower.
    """
    eligible, max_send = stage2_pair_limits(inst)
    n_chg = inst.charger_energy_j.shape[0]
    send = np.zeros(n_chg)
    matched = np.flatnonzero(assignment >= 0)
    if matched.size == 0:
        return send
    rows = assignment[matched]
    if not np.all(eligible[rows, matched]):
        bad = matched[~eligible[rows, matched]]
        raise ValueError(f"fill_energy: chargers {bad.tolist()} are matched to ineligible pairs")
    eta = inst.mbs_eta[rows] * inst.charger_eta[matched]
    cap_rx = max_send[rows, matched] * eta  # [n_matched] receivable from each pair
    room = inst.mbs_capacity_j - inst.mbs_energy_j  # [n_mbs]
    counts = np.bincount(rows, minlength=room.shape[0])
    single = counts[rows] == 1
    rx = np.where(single, np.minimum(cap_rx, room[rows]), 0.0)
    for i in np.flatnonzero(counts > 1):  # only MBS drones with several plates in use
        idx = np.flatnonzero(rows == i)
        rx[idx] = _water_fill(cap_rx[idx], room[i])
    send[matched] = rx / eta
    return send


def _water_fill(caps: FloatArray, total: float) -> FloatArray:
    """Largest equal level L with sum(min(caps, L)) <= total."""
    if caps.sum() <= total:
        return caps.copy()
    order = np.sort(caps)
    n = order.size
    prefix = np.concatenate(([0.0], np.cumsum(order)))
    for k in range(n):  # level lies between order[k-1] and order[k]
        level = (total - prefix[k]) / (n - k)
        if level <= order[k]:
            return np.minimum(caps, level)
    return caps.copy()  # pragma: no cover - unreachable: caps.sum() > total
