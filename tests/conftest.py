"""Shared fixtures for the test-suite."""

from __future__ import annotations

import pytest

VEHICLES = ["firefly", "hummingbird"]


@pytest.fixture(params=VEHICLES)
def vehicle(request: pytest.FixtureRequest) -> str:
    """Each RotorS preset in turn."""
    return request.param
