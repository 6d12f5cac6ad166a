"""The one place the envs are registered with Gymnasium (idempotent)."""

from __future__ import annotations

import gymnasium as gym

__all__ = ["ENVS", "register_envs"]

ENVS: dict[str, tuple[str, int]] = {
    "UavRestrictedArea-v0": ("uav_nav_env.envs.restricted_area:UavRestrictedAreaEnv", 1200),
    "UavStaticObstacles-v0": ("uav_nav_env.envs.static_obstacles:UavStaticObstaclesEnv", 1200),
    "UavDynamicObstacle-v0": ("uav_nav_env.envs.dynamic_obstacle:UavDynamicObstacleEnv", 600),
}
"""Env id -> (entry point, max_episode_steps at 10 Hz decisions)."""


def register_envs() -> None:
    """Register every env id that is not registered yet."""
    for env_id, (entry_point, max_steps) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=max_steps)
