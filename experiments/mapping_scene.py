"""A world of known boxes and a tour of sensor poses through it, for mapping tests and benchmarks.

The boxes' faces lie off the map grids, so no test depends on a face on a cell boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uav_nav_env.geometry import AABB, quat_from_yaw
from uav_nav_env.sensors import DepthCamera, DepthCameraConfig, PointCloud
from uav_nav_env.sim import SimWorld

__all__ = ["BoxWorld", "box_world", "scan_tour"]

# The arena reaches below the ground: the ground's surface z = 0 lies on a cell boundary, and
# depth noise of a few micrometres puts its hits on either side; both must be in the map.
ARENA = AABB((-1.0, -6.0, -0.5), (13.0, 6.0, 4.0))

# (centre, half extents): walls, pillars and blocks with faces off the 0.05 m grid.
BOXES: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = (
    ((12.43, 0.0, 2.0), (0.27, 5.5, 2.0)),
    ((6.17, 5.41, 1.5), (5.5, 0.23, 1.5)),
    ((6.17, -5.37, 1.5), (5.5, 0.21, 1.5)),
    ((4.33, 1.27, 1.1), (0.42, 0.61, 1.1)),
    ((7.71, -1.83, 0.8), (0.55, 0.35, 0.8)),
    ((9.12, 2.38, 1.7), (0.31, 0.33, 1.7)),
    ((3.08, -2.66, 0.45), (0.6, 0.4, 0.45)),
)


@dataclass
class BoxWorld:
    """A ``SimWorld`` with the boxes in it, and the boxes as ``AABB`` for ground truth."""

    world: SimWorld
    boxes: tuple[AABB, ...]
    arena: AABB = ARENA


def box_world() -> BoxWorld:
    """Build the world of boxes (the caller closes ``world``)."""
    world = SimWorld()
    boxes = []
    for center, half in BOXES:
        world.add_box(center, half)
        boxes.append(AABB.from_center(center, half))
    return BoxWorld(world, tuple(boxes))


Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


def tour_poses(n: int = 20) -> list[Pose]:
    """``n`` sensor poses (position, quaternion) along a path through the world."""
    poses: list[Pose] = []
    for s in np.linspace(0.0, 1.0, n):
        x = 0.5 + 6.0 * s
        y = 1.5 * math.sin(2.0 * math.pi * s)
        z = 1.0 + 0.8 * s
        yaw = 0.9 * math.sin(3.0 * math.pi * s)
        poses.append(((float(x), float(y), float(z)), quat_from_yaw(yaw)))
    return poses


def scan_tour(
    scene: BoxWorld, n: int = 20, config: DepthCameraConfig | None = None
) -> list[PointCloud]:
    """The point clouds a camera takes at each pose of the tour."""
    camera = DepthCamera(config)
    return [camera.capture(scene.world, p, q) for p, q in tour_poses(n)]
