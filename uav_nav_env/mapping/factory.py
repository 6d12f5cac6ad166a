"""Map backends by name."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.mapping.base import OccupancyMap
from uav_nav_env.mapping.model import SensorModel
from uav_nav_env.mapping.octree import OctreeMap

__all__ = ["BACKENDS", "make_map"]


def _octomap_map(
    bounds: AABB | Sequence[Sequence[float]], resolution: float, model: SensorModel | None
) -> OccupancyMap:
    from uav_nav_env.mapping.octomap_backend import OctoMapMap

    return OctoMapMap(bounds, resolution, model)


BACKENDS: dict[
    str, Callable[[AABB | Sequence[Sequence[float]], float, SensorModel | None], OccupancyMap]
] = {
    "octree": OctreeMap,
    "octomap": _octomap_map,
}
"""Backend name -> constructor ``(bounds, resolution, model)``."""


def make_map(
    bounds: AABB | Sequence[Sequence[float]],
    resolution: float = 0.1,
    backend: str = "octree",
    model: SensorModel | None = None,
) -> OccupancyMap:
    """A new, all-unknown occupancy map.

    Args:
        bounds: The arena, an ``AABB`` or ``(lo, hi)``.
        resolution: Leaf cell size, m.
        backend: ``"octree"`` (compiled, default) or ``"octomap"`` (the OctoMap library).
        model: Occupancy update model (OctoMap's defaults).

    >>> make_map(((0, 0, 0), (10, 10, 3)), 0.2).shape
    (50, 50, 15)
    >>> make_map(((0, 0, 0), (10, 10, 3)), backend="voxblox")
    Traceback (most recent call last):
    ...
    ValueError: unknown map backend 'voxblox'; choose from ['octomap', 'octree']
    """
    try:
        build = BACKENDS[backend]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown map backend {backend!r}; choose from {sorted(BACKENDS)}"
        ) from None
    return build(bounds, resolution, model)
