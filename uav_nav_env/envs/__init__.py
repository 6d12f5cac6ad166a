"""Gymnasium envs: one small base that owns ``step()``, and thin scenario classes.

Importing ``uav_nav_env`` registers them (see ``registration``); the env classes themselves are
loaded only when an env is made.
"""

from uav_nav_env.envs.registration import ENVS, register_envs

__all__ = ["ENVS", "register_envs"]
