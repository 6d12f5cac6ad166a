"""Map backends by name."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.mapping.base import (
    OccupancyMap,
    cells_error,
    check_bounds,
    check_resolution,
    far_error,
    region_keys,
)
from uav_nav_env.mapping.model import SensorModel
from uav_nav_env.mapping.octree import DEFAULT_MAX_MEMORY, OctreeMap, size_error

__all__ = ["BACKENDS", "make_map", "map_size_error"]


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


def map_size_error(
    bounds: AABB | Sequence[Sequence[float]], resolution: float, backend: str = "octree"
) -> str | None:
    """Why ``make_map`` would refuse a map this large, or ``None``; allocates nothing.

    The ``octree`` backend holds any arena whose fixed tables (about 5 bytes per 8 x 8 x 8
    cells) fit its default memory cap, ``DEFAULT_MAX_MEMORY``; the ``octomap`` backend at most
    ``MAX_CELLS`` cells, within the reach of OctoMap's 16-bit keys.

    >>> map_size_error(((0, 0, 0), (200, 200, 30)), 0.1) is None
    True
    >>> map_size_error(((0, 0, 0), (200, 200, 30)), 0.1, "octomap")[:40]
    'arena (200.0, 200.0, 30.0) m at 0.1 m sp'
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown map backend {backend!r}; choose from {sorted(BACKENDS)}")
    box = check_bounds(bounds)
    res = check_resolution(resolution)
    try:
        key_lo, shape = region_keys(box, res)
    except ValueError as err:  # too many cells to count
        return str(err)
    if backend == "octree":
        return size_error(box, res, shape, DEFAULT_MAX_MEMORY) or far_error(box, res, key_lo)
    too_many = cells_error(box, res, shape, backend)
    if too_many is not None:
        return too_many
    from uav_nav_env.mapping.octomap_backend import key_range_error

    return key_range_error(box, res, key_lo, shape)
