"""Air-to-ground channel and downlink rate of an MBS drone.

Mean path loss of Al-Hourani, Kandeepan & Lardner, "Optimal LAP altitude for maximum
coverage", IEEE WCL 3(6), 2014: free-space loss plus the LoS/NLoS excess losses weighted by the
LoS probability P_LoS = 1 / (1 + a exp(-b (theta - a))), theta the elevation angle in degrees.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavcharge.scenario import ChannelConfig

__all__ = [
    "ENVIRONMENTS",
    "Environment",
    "los_probability",
    "mean_path_loss_db",
    "noise_power_w",
    "shannon_rate_bps",
]

SPEED_OF_LIGHT_MPS = 299_792_458.0


class Environment(NamedTuple):
    """S-curve parameters (a, b) and excess losses (dB) of one environment."""

    a: float
    b: float
    eta_los_db: float
    eta_nlos_db: float


# Al-Hourani et al. 2014, Table I (ITU-R P.1410 environments at 2 GHz).
ENVIRONMENTS: dict[str, Environment] = {
    "suburban": Environment(4.88, 0.43, 0.1, 21.0),
    "urban": Environment(9.61, 0.16, 1.0, 20.0),
    "dense-urban": Environment(12.08, 0.11, 1.6, 23.0),
    "highrise-urban": Environment(27.23, 0.08, 2.3, 34.0),
}


def los_probability(elevation_deg: ArrayLike, env: Environment) -> NDArray[np.float64]:
    """P_LoS(theta) with theta in degrees."""
    theta = np.asarray(elevation_deg, dtype=float)
    return 1.0 / (1.0 + env.a * np.exp(-env.b * (theta - env.a)))


def mean_path_loss_db(
    horizontal_m: ArrayLike, altitude_m: ArrayLike, carrier_hz: float, env: Environment
) -> NDArray[np.float64]:
    """PL = FSPL(d) + P_LoS eta_LoS + (1 - P_LoS) eta_NLoS, in dB."""
    r = np.asarray(horizontal_m, dtype=float)
    h = np.asarray(altitude_m, dtype=float)
    d = np.hypot(r, h)
    fspl = 20.0 * np.log10(4.0 * np.pi * carrier_hz * d / SPEED_OF_LIGHT_MPS)
    p_los = los_probability(np.degrees(np.arctan2(h, r)), env)
    return fspl + p_los * env.eta_los_db + (1.0 - p_los) * env.eta_nlos_db


def noise_power_w(cfg: ChannelConfig) -> float:
    """Thermal noise N0 B times the receiver noise figure."""
    dbm = cfg.noise_dbm_per_hz + 10.0 * np.log10(cfg.bandwidth_hz) + cfg.noise_figure_db
    return float(10.0 ** ((dbm - 30.0) / 10.0))


def shannon_rate_bps(
    tx_power_w: ArrayLike, path_loss_db: ArrayLike, cfg: ChannelConfig
) -> NDArray[np.float64]:
    """b(alpha) / slot: B log2(1 + alpha g / (N0 B NF)) with g = 10^(-PL/10)."""
    gain = 10.0 ** (-np.asarray(path_loss_db, dtype=float) / 10.0)
    snr = np.asarray(tx_power_w, dtype=float) * gain / noise_power_w(cfg)
    return cfg.bandwidth_hz * np.log2(1.0 + snr)
