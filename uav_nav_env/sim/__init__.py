"""The PyBullet world; no other package calls PyBullet."""

from uav_nav_env.sim.wind import Wind, WindConfig
from uav_nav_env.sim.world import BodyKinematics, Contact, SimConfig, SimWorld

__all__ = ["BodyKinematics", "Contact", "SimConfig", "SimWorld", "Wind", "WindConfig"]
