"""Geometry shared by the simulator, the controller, the mapper and the planners."""

from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.geometry.rotations import (
    quat_from_rotation_matrix,
    quat_from_yaw,
    quat_to_rotation_matrix,
    tilt_angle,
    wrap_angle,
    yaw_from_quat,
)

__all__ = [
    "AABB",
    "quat_from_rotation_matrix",
    "quat_from_yaw",
    "quat_to_rotation_matrix",
    "tilt_angle",
    "wrap_angle",
    "yaw_from_quat",
]
