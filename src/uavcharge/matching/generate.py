"""Random stage-1 and stage-2 instances on the paper's map (Table I), for tests and benchmarks.

Towers stand on the ground, drones fly at 100 m; positions are uniform on 1299 m x 750 m.
Propulsion power is that of the rotary-wing model (Zeng, Xu & Zhang 2019) with the scenario's
defaults: 177.9 W at 20 m/s, 168.5 W hovering.
"""

from __future__ import annotations

import numpy as np

from uavcharge.matching.instance import FloatArray, Stage1Instance, Stage2Instance

__all__ = ["random_stage1_instance", "random_stage2_instance"]

MAP_M = (1299.0, 750.0)
ALTITUDE_M = 100.0
SPEED_MPS = 20.0
BATTERY_J = 5.870 * 15.2 * 3600.0  # 321 206.4 J
FLIGHT_W = 177.9
HOVER_W = 168.5
ETA = 0.81
TOWER_W = 100.0
RX_CAP_W = 160.0
PHASE_S = 60.0
MBS_RF_W = 58.6  # RF chain at the default transmit power (EARTH model)


def _positions(rng: np.random.Generator, n: int, altitude_m: float) -> FloatArray:
    xy = rng.random((n, 2)) * np.asarray(MAP_M)
    return np.column_stack([xy, np.full(n, altitude_m)])


def _flight(rows: FloatArray, cols: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Travel time and propulsion energy from each column's drone to each row, [rows, cols]."""
    distance = np.linalg.norm(rows[:, None, :] - cols[None, :, :], axis=-1)
    time_s = distance / SPEED_MPS
    return time_s, FLIGHT_W * time_s


def _soc(rng: np.random.Generator, n: int, soc: tuple[float, float]) -> FloatArray:
    return rng.uniform(soc[0], soc[1], n) * BATTERY_J


def random_stage1_instance(
    rng: np.random.Generator,
    n_towers: int,
    n_chargers: int,
    plates: int = 4,
    *,
    soc: tuple[float, float] = (0.2, 1.0),
    reserve_soc: float = 0.0,
    phase_s: float = PHASE_S,
) -> Stage1Instance:
    """Towers with ``plates`` plates each and charging drones with SoC uniform in ``soc``."""
    towers = _positions(rng, n_towers, 0.0)
    time_s, energy_j = _flight(towers, _positions(rng, n_chargers, ALTITUDE_M))
    rate = min(TOWER_W * ETA * ETA, RX_CAP_W)  # eps_k eta_k eta_j, capped by the battery
    return Stage1Instance(
        charger_energy_j=_soc(rng, n_chargers, soc),
        charger_capacity_j=np.full(n_chargers, BATTERY_J),
        charger_reserve_j=np.full(n_chargers, reserve_soc * BATTERY_J),
        tower_plates=np.full(n_towers, plates, dtype=np.int64),
        charge_rate_w=np.full((n_towers, n_chargers), rate),
        travel_time_s=time_s,
        travel_energy_j=energy_j,
        phase_s=phase_s,
    )


def random_stage2_instance(
    rng: np.random.Generator,
    n_mbs: int,
    n_chargers: int,
    plates: int = 1,
    *,
    charger_soc: tuple[float, float] = (0.2, 1.0),
    mbs_soc: tuple[float, float] = (0.2, 1.0),
    reserve_soc: float = 0.0,
    phase_s: float = PHASE_S,
) -> Stage2Instance:
    """MBS drones with ``plates`` plates each and charging drones, SoCs uniform in ranges."""
    mbs = _positions(rng, n_mbs, ALTITUDE_M)
    time_s, energy_j = _flight(mbs, _positions(rng, n_chargers, ALTITUDE_M))
    return Stage2Instance(
        mbs_energy_j=_soc(rng, n_mbs, mbs_soc),
        mbs_capacity_j=np.full(n_mbs, BATTERY_J),
        mbs_plates=np.full(n_mbs, plates, dtype=np.int64),
        mbs_eta=np.full(n_mbs, ETA),
        mbs_power_w=np.full(n_mbs, HOVER_W + MBS_RF_W),
        mbs_max_rx_power_w=np.full(n_mbs, RX_CAP_W),
        mbs_reserve_j=np.full(n_mbs, reserve_soc * BATTERY_J),
        charger_energy_j=_soc(rng, n_chargers, charger_soc),
        charger_eta=np.full(n_chargers, ETA),
        charger_reserve_j=np.full(n_chargers, reserve_soc * BATTERY_J),
        charger_hold_power_w=np.full(n_chargers, HOVER_W),
        travel_time_s=time_s,
        travel_energy_j=energy_j,
        phase_s=phase_s,
    )
