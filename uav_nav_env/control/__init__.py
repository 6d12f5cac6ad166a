"""The geometric SE(3) tracking controller, its gains, limits and control allocation."""

from uav_nav_env.control.allocation import allocation_matrix, allocation_pseudo_inverse
from uav_nav_env.control.gains import ROTORS_GAINS, ControllerLimits, LeeGains, gains_for
from uav_nav_env.control.lee import LeeController

__all__ = [
    "ROTORS_GAINS",
    "ControllerLimits",
    "LeeController",
    "LeeGains",
    "allocation_matrix",
    "allocation_pseudo_inverse",
    "gains_for",
]
