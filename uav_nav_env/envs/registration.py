"""The one place the envs are registered with Gymnasium (idempotent), and their named cases."""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping

import gymnasium as gym

__all__ = ["CASES", "ENVS", "ENV_KWARGS", "LATEST", "register_envs"]

_RESTRICTED = "uav_nav_env.envs.restricted_area:UavRestrictedAreaEnv"
_STATIC = "uav_nav_env.envs.static_obstacles:UavStaticObstaclesEnv"
_DYNAMIC = "uav_nav_env.envs.dynamic_obstacle:UavDynamicObstacleEnv"
_NAVIGATION = "uav_nav_env.envs.navigation:UavNavigationEnv"

ENVS: dict[str, tuple[str, int]] = {
    "UavRestrictedArea-v0": (_RESTRICTED, 1200),
    "UavStaticObstacles-v0": (_STATIC, 1200),
    "UavDynamicObstacle-v0": (_DYNAMIC, 600),
    "UavRestrictedArea-v1": (_RESTRICTED, 1200),
    "UavStaticObstacles-v1": (_STATIC, 1200),
    "UavDynamicObstacle-v1": (_DYNAMIC, 600),
    "UavNavigation-v1": (_NAVIGATION, 1200),
    "UavDynamicObstacle-v2": (_DYNAMIC, 600),
    "UavNavigation-v2": (_NAVIGATION, 1200),
}
"""Env id -> (entry point, max_episode_steps at 10 Hz decisions)."""

ENV_KWARGS: dict[str, dict[str, object]] = {
    "UavRestrictedArea-v0": {"sensor_every": 2, "depth_method": "render"},
    "UavStaticObstacles-v0": {"sensor_every": 3, "depth_method": "render"},
    "UavDynamicObstacle-v0": {
        "sensor_every": 3, "depth_method": "render", "crossing_rules": 1,
    },
    "UavDynamicObstacle-v1": {"crossing_rules": 1},
    "UavNavigation-v1": {"crossing_rules": 1},
}  # fmt: skip
"""Env id -> the keyword arguments its registration pins (an id without an entry takes the
classes' defaults, which are the latest version's). v0 sensed every second (restricted area)
or third decision through PyBullet's renderer; v1 senses at every decision (10 Hz) with the
exact ray cast; the moving obstacles' v2 draws random conflicts by crossing rules 2 (timed
"from below" climbs, obstacles kept apart), v0 and v1 by rules 1 (see each env's version
history)."""

LATEST: dict[str, str] = {
    "UavRestrictedArea": "UavRestrictedArea-v1",
    "UavStaticObstacles": "UavStaticObstacles-v1",
    "UavDynamicObstacle": "UavDynamicObstacle-v2",
    "UavNavigation": "UavNavigation-v2",
}
"""Env name -> its latest id: what the commands use by default."""

_TABLES = {
    "UavRestrictedArea": "uav_nav_env.scenarios.restricted_area:TABLE_I",
    "UavStaticObstacles": "uav_nav_env.scenarios.static_obstacles:STATIC_CASES",
    "UavDynamicObstacle": "uav_nav_env.scenarios.dynamic_obstacle:TABLE_III",
    "UavNavigation": "uav_nav_env.scenarios.navigation:NAVIGATION_CASES",
}
CASE_TABLES: dict[str, str] = {env_id: _TABLES[env_id.split("-")[0]] for env_id in ENVS}
"""Env id -> the table of its named cases (``module:NAME``, a mapping of name -> scenario)."""


class _NamedCases(Mapping[str, tuple[str, ...]]):
    """Env id -> the names of its cases, read from the scenario tables when first asked.

    By reference, as the entry points are, so importing the package (which registers the
    envs) does not load the scenarios.
    """

    def __getitem__(self, env_id: str) -> tuple[str, ...]:
        module, _, name = CASE_TABLES[env_id].partition(":")
        return tuple(getattr(importlib.import_module(module), name))

    def __iter__(self) -> Iterator[str]:
        return iter(CASE_TABLES)

    def __len__(self) -> int:
        return len(CASE_TABLES)

    def __repr__(self) -> str:
        return repr(dict(self))


CASES: Mapping[str, tuple[str, ...]] = _NamedCases()
"""The named cases of each env id (the paper's Table I for the restricted area), e.g.
``CASES["UavRestrictedArea-v0"] == ("1.1", "1.2", "1.3", "1.4")``."""


def register_envs() -> None:
    """Register every env id that is not registered yet."""
    for env_id, (entry_point, max_steps) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id, entry_point=entry_point, max_episode_steps=max_steps,
                kwargs=dict(ENV_KWARGS.get(env_id, {})),
            )  # fmt: skip
