"""Propulsion, flight and tower-charging physics: pure, vectorized functions."""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavcharge.scenario import PropulsionConfig

__all__ = [
    "flight_energy_j",
    "hover_power_w",
    "propulsion_power_w",
    "rotary_wing_power_w",
    "tower_charge_j",
    "trip",
]


def rotary_wing_power_w(speed_mps: ArrayLike, cfg: PropulsionConfig) -> NDArray[np.float64]:
    """Rotary-wing propulsion power at forward speed V (Zeng, Xu & Zhang, IEEE TWC 2019, eq. 12).

    P(V) = P0 (1 + 3V^2/U_tip^2) + Pi (sqrt(1 + V^4/(4 v0^4)) - V^2/(2 v0^2))^(1/2)
    + 1/2 d0 rho s A V^3. At V = 0 it is the hover power P0 + Pi.
    """
    v = np.asarray(speed_mps, dtype=float)
    v0 = cfg.mean_induced_velocity_mps
    blade = cfg.blade_profile_w * (1.0 + 3.0 * v**2 / cfg.tip_speed_mps**2)
    inner = np.sqrt(1.0 + v**4 / (4.0 * v0**4)) - v**2 / (2.0 * v0**2)
    # inner >= 0 analytically; clip the rounding error at high V before the square root.
    induced = cfg.induced_w * np.sqrt(np.maximum(inner, 0.0))
    drag = 0.5 * cfg.fuselage_drag_ratio * cfg.air_density_kg_m3
    parasite = drag * (cfg.rotor_solidity * cfg.rotor_disc_area_m2 * v**3)
    return blade + induced + parasite


def propulsion_power_w(speed_mps: ArrayLike, cfg: PropulsionConfig) -> NDArray[np.float64]:
    """f_e of eq. (8): power drawn to fly at ``speed_mps`` under the configured model.

    ``constant`` is the spec-sheet model: battery energy over the 30 min flight time (Table I),
    the same at every speed, hover included.
    """
    if cfg.model == "constant":
        return np.full(np.shape(speed_mps), cfg.constant_power_w)
    return rotary_wing_power_w(speed_mps, cfg)


def hover_power_w(cfg: PropulsionConfig) -> float:
    """Power to hold position (V = 0)."""
    return float(propulsion_power_w(0.0, cfg))


def trip(
    distance_m: ArrayLike, speed_mps: ArrayLike, cfg: PropulsionConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Flight time d/s and energy e^c = integral of f_e over d/s (eq. 8) at constant speed."""
    time_s = np.asarray(distance_m, dtype=float) / np.asarray(speed_mps, dtype=float)
    return time_s, flight_energy_j(time_s, speed_mps, cfg)


def flight_energy_j(
    time_s: ArrayLike, speed_mps: ArrayLike, cfg: PropulsionConfig
) -> NDArray[np.float64]:
    """Propulsion energy of a flight of ``time_s`` at constant speed, f_e x time (eq. 8)."""
    if np.ndim(speed_mps) == 0:  # one speed for all: its power once per configuration
        return _power_at(float(np.asarray(speed_mps)), cfg) * np.asarray(time_s)
    return propulsion_power_w(np.asarray(speed_mps, dtype=float), cfg) * np.asarray(time_s)


@functools.lru_cache(maxsize=32)
def _power_at(speed_mps: float, cfg: PropulsionConfig) -> NDArray[np.float64]:
    return propulsion_power_w(np.asarray(speed_mps, dtype=float), cfg)


def tower_charge_j(
    rate_w: ArrayLike, window_s: ArrayLike, room_j: ArrayLike
) -> NDArray[np.float64]:
    """Energy stored by a tower plate, eq. (3)-(4).

    ``rate_w`` is eps_k eta_k eta_j (received power), ``window_s`` is u^c - d/s, ``room_j`` is
    E_j - e_j on arrival. The window is clamped at 0 (tower out of reach) and the result capped
    at the room left in the battery (eq. 4).
    """
    window = np.maximum(np.asarray(window_s, dtype=float), 0.0)
    return np.minimum(np.asarray(rate_w, dtype=float) * window, np.maximum(room_j, 0.0))
