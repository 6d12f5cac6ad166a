"""The geometric SE(3) tracking controller, its gains, limits, control allocation and references."""

from uav_nav_env.control.allocation import allocation_matrix, allocation_pseudo_inverse
from uav_nav_env.control.gains import ROTORS_GAINS, ControllerLimits, LeeGains, gains_for
from uav_nav_env.control.lee import LeeController
from uav_nav_env.control.reference import MinimumJerkMove

__all__ = [
    "ROTORS_GAINS",
    "ControllerLimits",
    "LeeController",
    "LeeGains",
    "MinimumJerkMove",
    "allocation_matrix",
    "allocation_pseudo_inverse",
    "gains_for",
]
