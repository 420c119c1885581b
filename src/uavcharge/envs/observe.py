"""Normalized observations of the envs: every entry a float32 in [0, 1].

An observation is read off the simulation (its :class:`~uavcharge.state.State` and the pending
stage-2 instance), never computed by physics of its own. The scales:

- state of charge: energy / battery capacity;
- distance: metres / the diagonal of the service volume (width, height, altitude);
- backlog: Q / (Q + Q_ref), Q_ref the bits that arrive at an MBS drone in one unit time on
  average, so a queue of one unit's arrivals reads 0.5;
- pair energy: the most an MBS drone can receive from a charging drone this round
  (``stage2_pair_limits`` times eta_i eta_j, as ``fill_energy`` would send alone) / capacity;
- time: unit times run / unit times in the horizon.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.distance import cdist

from uavcharge.engine import Simulation
from uavcharge.scenario import Scenario
from uavcharge.state import State

__all__ = ["Observation", "Scales", "agent_space", "dispatch_space", "power_space"]

F32 = NDArray[np.float32]


def _box(*shape: int) -> gym.spaces.Box:
    return gym.spaces.Box(0.0, 1.0, shape=shape, dtype=np.float32)


def dispatch_space(sc: Scenario) -> gym.spaces.Dict:
    """The dispatch env's observation: the fleet at a stage-2 decision."""
    n_m, n_c = sc.fleet.n_mbs, sc.fleet.n_chargers
    return gym.spaces.Dict(
        {
            "charger_soc": _box(n_c),
            "charger_alive": _box(n_c),
            "charger_at_tower": _box(n_c),
            "mbs_soc": _box(n_m),
            "mbs_alive": _box(n_m),
            "backlog": _box(n_m),
            "distance": _box(n_m, n_c),
            "pair_energy": _box(n_m, n_c),
            "time": _box(1),
        }
    )


def agent_space(sc: Scenario) -> gym.spaces.Box:
    """One charging drone's view: [own soc, alive, at tower, time] + 5 values per MBS drone
    (soc, alive, backlog, distance to it, pair energy from this drone)."""
    return _box(4 + 5 * sc.fleet.n_mbs)


def power_space(sc: Scenario) -> gym.spaces.Dict:
    """The power env's observation: the MBS drones at the start of a slot."""
    n_m = sc.fleet.n_mbs
    return gym.spaces.Dict(
        {
            "mbs_soc": _box(n_m),
            "mbs_alive": _box(n_m),
            "backlog": _box(n_m),
            "phase": _box(1),  # 0 in u^c (stage 1), 1 in u^m (stage 2: chargers deliver)
            "time": _box(1),
        }
    )


class Observation:
    """An env's observation space: the Dict itself, or (``mode="flat"``) it flattened into one
    Box in the Dict's key order."""

    def __init__(self, dict_space: gym.spaces.Dict, mode: str) -> None:
        if mode not in ("dict", "flat"):
            raise ValueError(f"observation={mode!r}: 'dict' or 'flat'")
        self.dict_space, self.flat = dict_space, mode == "flat"
        self.space = gym.spaces.flatten_space(dict_space) if self.flat else dict_space

    def __call__(self, obs: dict[str, F32]) -> dict[str, F32] | F32:
        return self.flatten(obs) if self.flat else obs

    def flatten(self, obs: dict[str, F32]) -> F32:
        """``gymnasium.spaces.flatten`` of a Dict of float32 Boxes, the same array: each entry
        raveled, in the space's key order, concatenated (without flatten's dispatch per key)."""
        return np.concatenate([obs[key].ravel() for key in self.dict_space.spaces])


class Scales:
    """The normalizing constants of one scenario, and the readings that use them."""

    def __init__(self, sc: Scenario) -> None:
        geo = sc.map
        self.n_units = sc.n_units
        self.capacity_j = sc.airframe("mbs").battery_capacity_j  # what MBS drones hold
        self.diagonal_m = math.sqrt(geo.width_m**2 + geo.height_m**2 + geo.altitude_m**2)
        t = sc.traffic
        self.backlog_ref_bits = max(t.arrival_rate_bps * sc.unit_time_s, float(t.packet_bits))
        self.eta2 = sc.airframe("charger").charge_efficiency * sc.airframe("mbs").charge_efficiency
        self.horizon_s = sc.n_units * sc.unit_time_s

    def backlog(self, q_bits: NDArray[Any]) -> F32:
        q = np.asarray(q_bits, dtype=np.float64)
        return (q / (q + self.backlog_ref_bits)).astype(np.float32)

    def dispatch(self, sim: Simulation, st: State) -> dict[str, F32]:
        """The dispatch observation now (``pair_energy`` is 0 unless stage 2 is pending)."""
        n_m, n_c = st.mbs_alive.size, st.charger_alive.size
        pair = np.zeros((n_m, n_c), dtype=np.float32)
        if st.pending == "stage2":
            prob = sim.problem()
            _, max_send = prob.context.arrays.limits
            rx = np.clip(max_send * self.eta2 / self.capacity_j, 0.0, 1.0)
            if prob.rows.size == n_m and prob.cols.size == n_c:  # everyone in service
                pair[:] = rx
            else:
                pair[np.ix_(prob.rows, prob.cols)] = rx
        dist = cdist(st.mbs_pos_m, st.charger_pos_m) / self.diagonal_m
        return {
            "charger_soc": np.clip(st.charger_soc, 0.0, 1.0).astype(np.float32),
            "charger_alive": st.charger_alive.astype(np.float32),
            "charger_at_tower": (st.charger_landed & st.charger_alive).astype(np.float32),
            "mbs_soc": np.clip(st.mbs_soc, 0.0, 1.0).astype(np.float32),
            "mbs_alive": st.mbs_alive.astype(np.float32),
            "backlog": self.backlog(st.backlog_bits),
            "distance": np.clip(dist, 0.0, 1.0).astype(np.float32),
            "pair_energy": pair,
            "time": np.array([st.unit / self.n_units], dtype=np.float32),
        }

    @staticmethod
    def agents(obs: dict[str, F32]) -> F32:
        """[n_chg, 4 + 5 n_mbs] each charging drone's row of :func:`agent_space`."""
        n_c = obs["charger_soc"].size
        own = np.stack(
            [
                obs["charger_soc"],
                obs["charger_alive"],
                obs["charger_at_tower"],
                np.repeat(obs["time"], n_c),
            ],
            axis=1,
        )
        fleet = np.concatenate([obs["mbs_soc"], obs["mbs_alive"], obs["backlog"]])
        return np.concatenate(
            [own, np.broadcast_to(fleet, (n_c, fleet.size)), obs["distance"].T,
             obs["pair_energy"].T],
            axis=1,
        )  # fmt: skip

    def power(
        self,
        q_bits: NDArray[Any],
        soc: NDArray[Any],
        alive: NDArray[Any],
        phase: int,
        time_s: float,
    ) -> dict[str, F32]:
        """The power observation at the start of a slot."""
        return {
            "mbs_soc": np.clip(np.asarray(soc), 0.0, 1.0).astype(np.float32),
            "mbs_alive": np.asarray(alive, dtype=np.float32),
            "backlog": self.backlog(q_bits),
            "phase": np.array([phase], dtype=np.float32),
            "time": np.array([min(time_s / self.horizon_s, 1.0)], dtype=np.float32),
        }
