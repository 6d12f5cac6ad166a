"""Geometry shared by the simulator, the controller, the mapper and the planners."""

from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.geometry.planar import (
    SIDES,
    Crossing,
    Point,
    Rect,
    segment_intersects_rect,
    segment_rect_crossing,
    shared_corner,
    shortest_path_around,
    side_corners,
)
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
    "SIDES",
    "Crossing",
    "Point",
    "Rect",
    "quat_from_rotation_matrix",
    "quat_from_yaw",
    "quat_to_rotation_matrix",
    "segment_intersects_rect",
    "segment_rect_crossing",
    "shared_corner",
    "shortest_path_around",
    "side_corners",
    "tilt_angle",
    "wrap_angle",
    "yaw_from_quat",
]
