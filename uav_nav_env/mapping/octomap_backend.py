"""The ``octomap`` backend: the real OctoMap library (``octomap-python``) behind ``OccupancyMap``.

It is the reference the default backend is held to, and the choice for paper-faithful runs.
Scans go through OctoMap's own ``insertPointCloud``; queries ask the tree cell by cell, so they
are far slower than the default backend's.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.mapping.base import (
    MAX_CELLS,
    BoxCounts,
    InsertStats,
    OccupancyMap,
    Point,
    as_points,
    check_window_shape,
)
from uav_nav_env.mapping.model import Label, SensorModel
from uav_nav_env.sensors.pointcloud import PointCloud

__all__ = ["OctoMapMap", "octree_from_cells"]

_OCTOMAP_KEYS = 32768
"""OctoMap's keys per axis on either side of the origin (16 bits)."""


def _octomap() -> Any:
    try:
        import octomap
    except ImportError as err:  # pragma: no cover - octomap-python is a dependency
        raise ImportError(
            "the 'octomap' map backend and .bt export need octomap-python "
            "(pip install octomap-python)"
        ) from err
    return octomap


def new_octree(resolution: float, model: SensorModel) -> Any:
    """An empty ``octomap.OcTree`` with this resolution and sensor model."""
    tree = _octomap().OcTree(resolution)
    tree.setProbHit(model.prob_hit)
    tree.setProbMiss(model.prob_miss)
    tree.setClampingThresMin(model.clamp_min)
    tree.setClampingThresMax(model.clamp_max)
    tree.setOccupancyThres(model.occupancy)
    return tree


def key_range_error(
    bounds: AABB, resolution: float, key_lo: Sequence[int] | np.ndarray, shape: Sequence[int]
) -> str | None:
    """Why OctoMap's keys cannot reach a region (cells ``key_lo`` on, ``shape`` of them).

    None if they can: its keys are 16 bits, centred on the origin (cells -32768 .. 32767 per
    axis).
    """
    lo, hi = np.asarray(key_lo), np.asarray(key_lo) + np.asarray(shape) - 1
    if np.any(lo < -_OCTOMAP_KEYS) or np.any(hi >= _OCTOMAP_KEYS):
        reach = _OCTOMAP_KEYS * resolution
        return (
            f"the octomap backend maps within +-{reach:g} m of the origin at "
            f"{resolution:g} m (OctoMap's 16-bit keys); the arena {bounds} is "
            f"beyond that: use the default backend, or a coarser resolution"
        )
    return None


def octree_from_cells(
    centers: np.ndarray, log_odds: np.ndarray, resolution: float, model: SensorModel
) -> Any:
    """An ``octomap.OcTree`` whose leaves at ``centers`` hold exactly ``log_odds``."""
    tree = new_octree(resolution, model)
    values = np.asarray(log_odds, dtype=np.float32)
    # OctoMap sets values one scalar at a time; group the leaves by value (clamped cells share).
    for value in np.unique(values):
        tree.updateNodes(np.ascontiguousarray(centers[values == value]), float(value), True)
    tree.updateInnerOccupancy()
    return tree


def no_return_far_points(
    origin: np.ndarray, points: np.ndarray, hit: np.ndarray, max_range: float
) -> tuple[np.ndarray, np.ndarray]:
    """The points with each no-return drawn out past ``max_range``, and which are kept.

    A ray that is not a hit clears free space up to ``max_range`` wherever its point lies,
    and OctoMap clears only up to a point it cuts at ``maxrange``: so each such point moves
    along its ray to at least twice the range. The default backend draws its no-returns out
    with the same arithmetic before cutting them as OctoMap does, so both walk the same
    cells. A no-return at the origin has no direction and is left out (the ``bool`` mask).
    """
    pts = np.array(points, dtype=np.float64)
    miss = ~np.asarray(hit, dtype=bool)
    ray = pts[miss] - origin
    # The sum of squares in the order the default backend's kernel adds them.
    length = np.sqrt((ray[:, 0] * ray[:, 0] + ray[:, 1] * ray[:, 1]) + ray[:, 2] * ray[:, 2])
    with np.errstate(divide="ignore"):
        stretch = np.maximum(2.0, 2.0 * max_range / length)
    pts[miss] = origin + ray * np.where(length > 0.0, stretch, 1.0)[:, None]
    keep = np.ones(len(pts), dtype=bool)
    keep[np.flatnonzero(miss)[length == 0.0]] = False
    return pts[keep], keep


class OctoMapMap(OccupancyMap):
    """OctoMap's ``OcTree`` as an ``OccupancyMap`` (backend ``"octomap"``).

    The tree itself is unbounded; this wrapper answers unknown beyond the arena, exactly as
    the default backend does, and reads ``tree`` for anything else OctoMap offers.

    Args:
        bounds: The arena, an ``AABB`` or ``(lo, hi)``.
        resolution: Leaf cell size, m.
        model: Occupancy update model (OctoMap's defaults).
    """

    backend = "octomap"

    def __init__(
        self,
        bounds: AABB | Sequence[Sequence[float]],
        resolution: float = 0.1,
        model: SensorModel | None = None,
    ) -> None:
        super().__init__(bounds, resolution, model)
        problem = key_range_error(self.bounds, self.resolution, self.key_lo, self.shape)
        if problem is not None:
            raise ValueError(problem)
        self.tree = new_octree(self.resolution, self.model)

    def reset(self) -> None:
        """Forget everything: the map becomes all unknown."""
        self.tree.clear()
        self.scans = 0

    def _insert(self, cloud: PointCloud) -> InsertStats:
        points = cloud.points
        finite = np.all(np.isfinite(points), axis=1)
        pts = points[finite]
        hit = cloud.hit[finite]
        if not np.all(hit):
            if not math.isfinite(cloud.max_range):
                raise ValueError("rays that are not hits need a finite max_range for OctoMap")
            # OctoMap's only way to say "free, no obstacle": a point beyond maxrange. A ray
            # with no direction (its point at the origin) clears nothing, as in the default
            # backend (OctoMap would mark the origin's cell occupied).
            pts, keep = no_return_far_points(cloud.origin, pts, hit, cloud.max_range)
            hit = hit[keep]
        maxrange = cloud.max_range if math.isfinite(cloud.max_range) else -1.0
        self.tree.insertPointCloud(
            np.ascontiguousarray(pts), np.ascontiguousarray(cloud.origin), maxrange=maxrange
        )
        # As OctoMap keys and measures them: float32 points, the float sum of squares rooted
        # in double (``Vector3::norm``).
        p32 = pts.astype(np.float32)
        d32 = p32 - np.asarray(cloud.origin, dtype=np.float32)
        dist = np.sqrt(np.sum(d32 * d32, axis=1, dtype=np.float32).astype(np.float64))
        hits = hit & (dist <= cloud.max_range)
        idx = self.cell_index(p32[hits].astype(np.float64))
        inside = np.all((idx >= 0) & (idx < np.asarray(self.shape)), axis=1)
        return InsertStats(
            rays=len(cloud),
            hits=int(inside.sum()),
            occupied_updates=len({tuple(i) for i in idx[inside].tolist()}),
            free_updates=-1,  # OctoMap does not report it
            dropped_nonfinite=int((~finite).sum()),
            out_of_arena=int((~inside).sum()),
        )

    def _inside(self, idx: np.ndarray) -> np.ndarray:
        return np.all((idx >= 0) & (idx < np.asarray(self.shape)), axis=1)

    def labels_at(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N,) int8 labels (see ``Label``) of the cells holding the points."""
        pts = as_points(points)
        out = np.full(pts.shape[0], Label.UNKNOWN, dtype=np.int8)
        finite = np.all(np.isfinite(pts), axis=1)
        idx = np.zeros((pts.shape[0], 3), dtype=np.int64)
        idx[finite] = self.cell_index(pts[finite])
        ok = finite & self._inside(idx)
        if np.any(ok):
            centers = np.ascontiguousarray(self.cell_centers(idx[ok]))
            out[ok] = np.asarray(self.tree.getLabels(centers), dtype=np.int8)
        return out

    def log_odds_at(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N,) float32 log-odds of the cells holding the points; NaN where unknown."""
        pts = as_points(points)
        idx = self.cell_index(pts)
        ok = self._inside(idx)
        out = np.full(pts.shape[0], np.nan, dtype=np.float32)
        null = _octomap().NullPointerException
        for n, c in zip(np.flatnonzero(ok), self.cell_centers(idx[ok]), strict=True):
            # An unknown cell: ``search`` gives a null node, whose value raises.
            try:
                out[n] = self.tree.search(c).getLogOdds()
            except null:
                continue
        return out

    def _index_labels(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Labels of the inclusive index block [a, b], unknown beyond the arena."""
        axes = [np.arange(a[d], b[d] + 1) for d in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        out = np.full(grid.shape[0], Label.UNKNOWN, dtype=np.int8)
        ok = self._inside(grid)
        if np.any(ok):
            centers = np.ascontiguousarray(self.cell_centers(grid[ok]))
            out[ok] = np.asarray(self.tree.getLabels(centers), dtype=np.int8)
        return out.reshape(tuple(len(x) for x in axes))

    def classify_box(self, lo: Point, hi: Point) -> BoxCounts:
        """The leaf cells the box ``[lo, hi]`` overlaps, counted by label (see ``OccupancyMap``)."""
        a, b = self._box_index_range(lo, hi)
        total = (b[0] - a[0] + 1) * (b[1] - a[1] + 1) * (b[2] - a[2] + 1)
        # Only the part inside the mapped region is read: beyond it every cell is unknown,
        # and a box reaching far out must not allocate a label per cell it spans.
        inner_a = np.maximum(np.asarray(a), 0)
        inner_b = np.minimum(np.asarray(b), np.asarray(self.shape) - 1)
        if np.any(inner_a > inner_b):
            return BoxCounts(occupied=0, unknown=total, free=0)
        labels = self._index_labels(inner_a, inner_b)
        occupied = int(np.sum(labels == Label.OCCUPIED))
        free = int(np.sum(labels == Label.FREE))
        return BoxCounts(occupied=occupied, unknown=total - occupied - free, free=free)

    def window(
        self, center: Point, shape: Sequence[int] = (21, 21, 11), level: int = 0
    ) -> np.ndarray:
        """A world-axis-aligned int8 block of labels around a point (see ``OccupancyMap``)."""
        s = np.asarray(check_window_shape(shape), dtype=np.int64)
        lev = self._check_level(level)
        n_leaves = int(np.prod(s)) << (3 * lev)
        if n_leaves > MAX_CELLS:
            raise ValueError(
                f"window shape {tuple(s.tolist())} at level {lev} spans {n_leaves:.3g} leaf cells, "
                f"more than the {MAX_CELLS} the octomap backend reads one by one; use a "
                "smaller window or the octree backend"
            )
        c = as_points(center, "center")[0]
        if not np.all(np.isfinite(c)):
            raise ValueError(f"center must be finite, got {tuple(c.tolist())}")
        node = self.cell_index(c)[0] >> lev
        first = (node - s // 2) << lev
        leaves = self._index_labels(first, first + (s << lev) - 1)
        if lev == 0:
            return leaves
        n = 1 << lev
        blocks = leaves.reshape(s[0], n, s[1], n, s[2], n).transpose(0, 2, 4, 1, 3, 5)
        blocks = blocks.reshape(s[0], s[1], s[2], -1)
        out = np.full(tuple(s), Label.UNKNOWN, dtype=np.int8)
        out[np.all(blocks == Label.FREE, axis=-1)] = Label.FREE
        out[np.any(blocks == Label.OCCUPIED, axis=-1)] = Label.OCCUPIED
        return out

    def known_cells(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices (K, 3) and float32 log-odds (K,) of every known leaf cell in the arena."""
        return self._leaf_cells(inside_only=True)

    def _leaf_cells(self, inside_only: bool) -> tuple[np.ndarray, np.ndarray]:
        """The tree's leaves cell by cell (a pruned leaf as all its cells).

        In the arena only, or wherever the tree holds them.
        """
        r = self.resolution
        cells: list[np.ndarray] = []
        values: list[np.ndarray] = []
        for leaf in self.tree.begin_leafs():
            size = leaf.getSize()
            n = max(1, round(size / r))
            lo = np.asarray(leaf.getCoordinate()) - 0.5 * size
            first = np.floor(lo / r + 0.5).astype(np.int64) - self.key_lo
            axes = [np.arange(first[d], first[d] + n) for d in range(3)]
            block = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
            if inside_only:
                block = block[self._inside(block)]
            cells.append(block)
            values.append(np.full(block.shape[0], leaf.getValue(), dtype=np.float32))
        if not cells:
            return np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.float32)
        return np.concatenate(cells), np.concatenate(values)

    def memory_bytes(self) -> int:
        """Memory OctoMap reports for the tree, bytes."""
        return int(self.tree.memoryUsage())

    def export_bt(self, path: str | os.PathLike[str]) -> None:
        """Write the tree as an OctoMap binary tree (``.bt``); the map is left as it was.

        OctoMap's ``writeBinary`` turns the tree it writes to maximum likelihood and prunes
        it, so a copy of every leaf (outside the arena too) is written, not the map's tree.
        """
        idx, values = self._leaf_cells(inside_only=False)
        copy = octree_from_cells(self.cell_centers(idx), values, self.resolution, self.model)
        if not copy.writeBinary(os.fsencode(path)):
            raise OSError(f"OctoMap could not write {os.fspath(path)!r}")
