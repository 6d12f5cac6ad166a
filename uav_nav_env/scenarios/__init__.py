"""Scenarios as data: the paper's cases and random layouts, JSON-serialisable for replay."""

from uav_nav_env.scenarios.dynamic_obstacle import (
    CROSSING_KINDS,
    TABLE_III,
    DynamicObstacleScenario,
    ObstaclePath,
    random_crossing,
)
from uav_nav_env.scenarios.navigation import (
    NAVIGATION_CASES,
    NavigationScenario,
    random_navigation,
)
from uav_nav_env.scenarios.restricted_area import (
    TABLE_I,
    RestrictedAreaScenario,
    Zone,
    random_restricted_area,
)
from uav_nav_env.scenarios.static_obstacles import (
    DENSITIES,
    STATIC_CASES,
    BoxObstacle,
    CylinderObstacle,
    StaticObstacleScenario,
    random_static_obstacles,
)

__all__ = [
    "CROSSING_KINDS",
    "DENSITIES",
    "NAVIGATION_CASES",
    "STATIC_CASES",
    "TABLE_I",
    "TABLE_III",
    "BoxObstacle",
    "CylinderObstacle",
    "DynamicObstacleScenario",
    "NavigationScenario",
    "ObstaclePath",
    "RestrictedAreaScenario",
    "StaticObstacleScenario",
    "Zone",
    "random_crossing",
    "random_navigation",
    "random_restricted_area",
    "random_static_obstacles",
]
