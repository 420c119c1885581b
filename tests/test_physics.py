"""Propulsion, trip and tower-charging formulas against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from uavcharge.physics import (
    hover_power_w,
    propulsion_power_w,
    rotary_wing_power_w,
    tower_charge_j,
    trip,
)
from uavcharge.scenario import PropulsionConfig


def test_rotary_wing_hover_is_p0_plus_pi() -> None:
    assert hover_power_w(PropulsionConfig()) == pytest.approx(79.86 + 88.63)


def test_rotary_wing_at_20_mps_by_hand() -> None:
    # Zeng et al. eq. (12) term by term at V = 20 m/s:
    blade = 79.86 * (1 + 3 * 400 / 120**2)  # 86.515
    v0 = 4.03
    induced = 88.63 * np.sqrt(np.sqrt(1 + 20**4 / (4 * v0**4)) - 400 / (2 * v0**2))
    parasite = 0.5 * 0.6 * 1.225 * 0.05 * 0.503 * 20**3  # 73.94
    expected = blade + induced + parasite
    assert rotary_wing_power_w(20.0, PropulsionConfig()) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(178.30, abs=0.01)


def test_rotary_wing_is_u_shaped() -> None:
    v = np.linspace(0, 30, 61)
    p = rotary_wing_power_w(v, PropulsionConfig())
    i = int(np.argmin(p))
    assert 0 < i < v.size - 1  # minimum-power speed lies strictly inside
    assert np.all(np.diff(p[: i + 1]) < 0) and np.all(np.diff(p[i:]) > 0)


def test_constant_model_is_spec_battery_over_flight_time() -> None:
    cfg = PropulsionConfig(model="constant")
    assert propulsion_power_w([0.0, 5.0, 20.0], cfg) == pytest.approx([178.448] * 3, abs=1e-3)


def test_trip_time_and_energy() -> None:
    t, e = trip([0.0, 600.0], 20.0, PropulsionConfig(model="constant", constant_power_w=100.0))
    assert t.tolist() == [0.0, 30.0]
    assert e.tolist() == [0.0, 3000.0]


def test_tower_charge_eq3_eq4() -> None:
    rate = 100 * 0.81 * 0.81  # 65.61 W received
    # 60 s phase, 10 s flight: 50 s of charging; plenty of room.
    assert tower_charge_j(rate, 50.0, 1e6) == pytest.approx(3280.5)
    # capped at the room left (eq. 4)
    assert tower_charge_j(rate, 50.0, 1000.0) == pytest.approx(1000.0)
    # out of reach: the window is clamped at zero
    assert tower_charge_j(rate, -5.0, 1e6) == 0.0
