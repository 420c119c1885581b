"""Air-to-ground channel (Al-Hourani et al. 2014) and Shannon rate against hand values."""

from __future__ import annotations

import math

import pytest

from uavcharge.channel import (
    ENVIRONMENTS,
    los_probability,
    mean_path_loss_db,
    noise_power_w,
    shannon_rate_bps,
)
from uavcharge.scenario import ChannelConfig


def test_los_probability_by_hand() -> None:
    env = ENVIRONMENTS["urban"]  # a = 9.61, b = 0.16
    theta = math.degrees(math.atan2(100, 200))  # 26.565 deg
    expected = 1 / (1 + 9.61 * math.exp(-0.16 * (theta - 9.61)))
    assert los_probability(theta, env) == pytest.approx(expected)
    assert expected == pytest.approx(0.6106, abs=1e-4)
    assert los_probability(90.0, env) > 0.99  # overhead: nearly always LoS


def test_mean_path_loss_by_hand() -> None:
    env = ENVIRONMENTS["urban"]
    d = math.hypot(200, 100)
    fspl = 20 * math.log10(4 * math.pi * 2e9 * d / 299_792_458.0)
    p = 1 / (1 + 9.61 * math.exp(-0.16 * (math.degrees(math.atan2(100, 200)) - 9.61)))
    expected = fspl + p * 1.0 + (1 - p) * 20.0
    assert mean_path_loss_db(200, 100, 2e9, env) == pytest.approx(expected)
    assert expected == pytest.approx(93.856, abs=1e-3)


def test_noise_and_rate_by_hand() -> None:
    cfg = ChannelConfig()  # -174 dBm/Hz, 1 MHz, NF 7 dB -> -107 dBm
    assert noise_power_w(cfg) == pytest.approx(10 ** (-137 / 10))
    pl = 93.856
    snr = 0.1 * 10 ** (-pl / 10) / 10 ** (-137 / 10)
    assert shannon_rate_bps(0.1, pl, cfg) == pytest.approx(1e6 * math.log2(1 + snr))
    assert shannon_rate_bps(0.0, pl, cfg) == 0.0
