"""Scenarios as data: the paper's cases and random layouts, JSON-serialisable for replay."""

from uav_nav_env.scenarios.restricted_area import (
    TABLE_I,
    RestrictedAreaScenario,
    Zone,
    random_restricted_area,
)

__all__ = ["TABLE_I", "RestrictedAreaScenario", "Zone", "random_restricted_area"]
