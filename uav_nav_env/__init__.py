"""uav-nav-env: Gymnasium environments for autonomous multirotor navigation on PyBullet.

Importing the package registers the envs (``UavRestrictedArea-v1``, ...) with Gymnasium.
"""

from uav_nav_env.envs.registration import register_envs

__version__ = "0.1.0"

register_envs()
