"""A world of known boxes and a tour of sensor poses through it, for mapping tests and benchmarks.

The boxes' faces lie off the map grids, so no test depends on a face on a cell boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uav_nav_env.geometry import AABB, quat_from_yaw
from uav_nav_env.mapping import Label, OccupancyMap
from uav_nav_env.mapping.compare import all_labels
from uav_nav_env.sensors import DepthCamera, DepthCameraConfig, PointCloud
from uav_nav_env.sim import SimWorld

__all__ = [
    "ARENA",
    "BoxWorld",
    "add_boxes",
    "box_world",
    "occupied_precision",
    "scan_tour",
    "surface_recall",
    "tour_poses",
]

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


def add_boxes(world: SimWorld) -> tuple[AABB, ...]:
    """Put the boxes into a world; returns them as ``AABB`` for ground truth."""
    boxes = []
    for center, half in BOXES:
        world.add_box(center, half)
        boxes.append(AABB.from_center(center, half))
    return tuple(boxes)


def box_world() -> BoxWorld:
    """Build the world of boxes (the caller closes ``world``)."""
    world = SimWorld()
    return BoxWorld(world, add_boxes(world))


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


def occupied_precision(m: OccupancyMap, boxes: tuple[AABB, ...], tol: float = 0.01) -> float:
    """Fraction of the occupied cells that touch a box or the ground (z <= 0), within ``tol``."""
    occupied = np.argwhere(all_labels(m) == Label.OCCUPIED)
    if len(occupied) == 0:
        return 1.0
    lo = m.cell_centers(occupied) - m.resolution / 2
    hi = lo + m.resolution
    touch = lo[:, 2] <= tol
    for box in boxes:
        b_lo, b_hi = np.asarray(box.lo) - tol, np.asarray(box.hi) + tol
        touch |= np.all((lo <= b_hi) & (hi >= b_lo), axis=1)
    return float(np.mean(touch))


def surface_recall(
    m: OccupancyMap, world: SimWorld, views: list[tuple[np.ndarray, np.ndarray]],
    camera: DepthCamera, tol: float = 0.01,
) -> tuple[float, int]:  # fmt: skip
    """Recall of the surfaces in view, against exact ray casts along the camera's pixels.

    ``views`` are the (eye, camera-to-world rotation) pairs the scans were taken from. The
    truth cells are those holding a ray-cast hit point. A surface exactly on a cell boundary
    (the ground, z = 0) belongs to either cell, so a truth cell counts as found when the map
    marks occupied a cell within ``tol`` of a hit point in it.

    Returns:
        The recall and the number of truth cells.
    """
    hits = []
    for eye, rot in views:
        rays = camera._rays @ rot.T
        ends = eye + rays / np.linalg.norm(rays, axis=1)[:, None] * camera.config.max_range
        frac, body = world.ray_test(np.repeat(eye[None], len(ends), 0), ends)
        hits.append((eye + (ends - eye) * frac[:, None])[body >= 0])
    points = np.concatenate(hits)
    idx = m.cell_index(points)
    inside = np.all((idx >= 0) & (idx < np.asarray(m.shape)), axis=1)
    points, idx = points[inside], idx[inside]
    found = np.zeros(len(points), dtype=bool)
    for offset in np.stack(np.meshgrid(*[[-tol, 0.0, tol]] * 3), -1).reshape(-1, 3):
        found |= m.labels_at(points + offset) == Label.OCCUPIED
    cells, cell_of_point = np.unique(idx, axis=0, return_inverse=True)
    cell_found = np.zeros(len(cells), dtype=bool)
    np.logical_or.at(cell_found, cell_of_point.ravel(), found)
    return float(np.mean(cell_found)) if len(cells) else 1.0, len(cells)
