"""Shared fixtures: small scenarios that run in milliseconds."""

from __future__ import annotations

import pytest

from uavcharge import Scenario


@pytest.fixture
def tiny() -> Scenario:
    return Scenario.preset("tiny")
