"""Transmit-power allocation of an MBS drone: Lyapunov drift-plus-penalty and baselines.

Every policy maps the queue backlogs Q[t] (bits, [n_mbs]) to an index into the power set A;
all are vectorized over drones and need no information from other drones (Sec. III-B-2).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uavcharge.channel import ENVIRONMENTS, mean_path_loss_db, shannon_rate_bps
from uavcharge.scenario import Scenario

__all__ = ["POWER", "PowerProblem", "dpp", "max_pa", "min_pa", "serve"]


@dataclass(frozen=True, slots=True)
class PowerProblem:
    """Per-slot quantities of eq. (25) for each level of A."""

    levels_w: NDArray[np.float64]  # [n_levels] alpha in A, radiated power
    bits_per_slot: NDArray[np.float64]  # [n_levels] b(alpha): rate times slot length
    energy_j: NDArray[np.float64]  # [n_levels] E(alpha): RF-chain input energy per slot
    tradeoff_v: float  # V

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> PowerProblem:
        """Rate to the reference user over the mean air-to-ground path loss; EARTH power model."""
        p, ch = scenario.power, scenario.channel
        levels = np.asarray(p.tx_power_levels_w, dtype=float)
        env = ENVIRONMENTS[ch.environment]
        pl_db = mean_path_loss_db(ch.user_distance_m, scenario.map.altitude_m, ch.carrier_hz, env)
        slot = scenario.timing.slot_s
        return cls(
            levels_w=levels,
            bits_per_slot=shannon_rate_bps(levels, pl_db, ch) * slot,
            energy_j=(p.static_power_w + p.power_slope * levels) * slot,
            tradeoff_v=p.tradeoff_v,
        )


PowerPolicy = Callable[[PowerProblem, NDArray[np.float64]], NDArray[np.int64]]


def dpp(problem: PowerProblem, backlog_bits: NDArray[np.float64]) -> NDArray[np.int64]:
    """Eq. (25): alpha*[t] = argmin_{alpha in A} V E(alpha) - Q[t] b(alpha), per drone."""
    cost = problem.tradeoff_v * problem.energy_j[None, :]
    cost = cost - backlog_bits[:, None] * problem.bits_per_slot[None, :]
    return np.argmin(cost, axis=1)  # ties go to the lower power level


def max_pa(problem: PowerProblem, backlog_bits: NDArray[np.float64]) -> NDArray[np.int64]:
    """'Max PA' baseline: always the largest level of A."""
    return np.full(backlog_bits.shape, problem.levels_w.size - 1, dtype=np.int64)


def min_pa(problem: PowerProblem, backlog_bits: NDArray[np.float64]) -> NDArray[np.int64]:
    """'min PA' baseline: always the smallest level of A."""
    return np.zeros(backlog_bits.shape, dtype=np.int64)


POWER: dict[str, PowerPolicy] = {"dpp": dpp, "max-pa": max_pa, "min-pa": min_pa}


def serve(
    policy: PowerPolicy,
    problem: PowerProblem,
    backlog_bits: NDArray[np.float64],
    arrivals_bits: NDArray[np.float64],
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Run the queues Q[t+1] = max(Q[t] - b(alpha[t]), 0) + a[t] under a policy.

    ``backlog_bits`` is Q at the start ([n]); ``arrivals_bits`` is a[t] ([n_slots, n]).
    Returns the chosen level indices and Q after each slot, both [n_slots, n].
    """
    n_slots = arrivals_bits.shape[0]
    levels = np.empty(arrivals_bits.shape, dtype=np.int64)
    backlog = np.empty(arrivals_bits.shape)
    q = np.asarray(backlog_bits, dtype=float)
    for t in range(n_slots):  # eq. (25) needs Q[t]: sequential in time, vectorized over drones
        lv = policy(problem, q)
        levels[t] = lv
        q = np.maximum(q - problem.bits_per_slot[lv], 0.0) + arrivals_bits[t]
        backlog[t] = q
    return levels, backlog
