"""The interface every occupancy-map backend implements, and the values its queries return."""

from __future__ import annotations

import abc
import math
import numbers
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uav_nav_env._validate import finite_triple, integer, is_real
from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.mapping.model import Label, SensorModel
from uav_nav_env.sensors.pointcloud import PointCloud

__all__ = ["MAX_CELLS", "BoxCounts", "InsertStats", "OccupancyMap", "Point"]

Point = Sequence[float] | np.ndarray
"""A point in the world frame: three floats, m."""

MAX_CELLS = 64_000_000
"""Largest number of leaf cells a window may hold, and an ``octomap``-backend map may span
(that backend reads cells one by one). The default backend is bounded by memory instead
(``OctreeMap``'s ``max_memory_bytes``)."""
_FAR_KEY = 2**52
"""Cell keys are clamped to +-this before the int64 cast (far outside any region)."""

MIN_RESOLUTION, MAX_RESOLUTION = 0.01, 5.0

WINDOW_LEVELS = 4
"""Coarsest window level whose cells lie on a world-fixed grid (2**4 = 16 leaves a side)."""


@dataclass(frozen=True)
class InsertStats:
    """What one scan did to the map.

    Attributes:
        rays: Points in the scan.
        hits: Rays whose end cell was marked occupied (hits within range inside the arena).
        occupied_updates: Cells updated as occupied (each once per scan).
        free_updates: Cells a free update changed (each once per scan, never one marked
            occupied). A cell already at the free clamp is left as it is, as OctoMap leaves
            it, and not counted.
        dropped_nonfinite: Points with a NaN or infinite coordinate, dropped.
        out_of_arena: Hit end points outside the arena; ignored (their rays still clear the
            free cells they cross inside the arena).
    """

    rays: int
    hits: int
    occupied_updates: int
    free_updates: int
    dropped_nonfinite: int
    out_of_arena: int


@dataclass(frozen=True)
class BoxCounts:
    """Leaf cells of a box query by label.

    Cells beyond the arena count as unknown: nothing is known there.
    """

    occupied: int
    unknown: int
    free: int

    @property
    def total(self) -> int:
        """Cells the box overlaps."""
        return self.occupied + self.unknown + self.free

    @property
    def clear(self) -> bool:
        """No occupied and no unknown cell: the paper's test for a box the UAV may enter."""
        return self.occupied == 0 and self.unknown == 0


def region_keys(
    bounds: AABB, resolution: float
) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
    """The key of the mapped region's low corner cell and its shape in cells.

    The region is the arena grown outward to whole cells, its low corner down to a multiple
    of ``2**WINDOW_LEVELS`` cells, so coarse windows (levels up to ``WINDOW_LEVELS``) fall on
    a grid fixed in the world, not in the arena. Counted in Python ints: an absurd arena gives
    absurd numbers here, never an overflow.
    """
    inv = 1.0 / resolution
    if not all(math.isfinite(v * inv) for v in (*bounds.lo, *bounds.hi)):
        raise ValueError(
            f"arena {bounds.lo} to {bounds.hi} m is too large for cell keys at {resolution} m; "
            "use a coarser resolution or a smaller arena"
        )
    lo = [(math.floor(v * inv) >> WINDOW_LEVELS) << WINDOW_LEVELS for v in bounds.lo]
    hi = [math.ceil(v * inv) for v in bounds.hi]
    shape = [max(h - low, 1) for low, h in zip(lo, hi, strict=True)]
    return (lo[0], lo[1], lo[2]), (shape[0], shape[1], shape[2])


def cell_count(shape: Sequence[int]) -> float:
    """Cells of a block of this shape, as a float (formattable however absurd the shape)."""
    return math.prod(float(min(n, 10**307)) for n in shape)


def cells_error(bounds: AABB, resolution: float, shape: Sequence[int], backend: str) -> str | None:
    """Why a backend limited to ``MAX_CELLS`` cannot map this region, or ``None``."""
    cells = cell_count(shape)
    if cells <= MAX_CELLS:
        return None
    return (
        f"arena {tuple(bounds.size)} m at {resolution} m spans {cells:.4g} cells, more than "
        f"the {MAX_CELLS} (MAX_CELLS) the {backend} backend maps; use a coarser resolution, a "
        "smaller arena or the octree backend"
    )


def check_resolution(resolution: float) -> float:
    """A validated leaf size, m."""
    if not is_real(resolution):
        raise ValueError(
            f"resolution must be a number of metres in [{MIN_RESOLUTION}, {MAX_RESOLUTION}], "
            f"got {resolution!r}"
        )
    res = float(resolution)
    if not (math.isfinite(res) and MIN_RESOLUTION <= res <= MAX_RESOLUTION):
        raise ValueError(
            f"resolution must lie in [{MIN_RESOLUTION}, {MAX_RESOLUTION}] m, got {resolution!r}"
        )
    return res


def check_bounds(bounds: AABB | Sequence[Sequence[float]]) -> AABB:
    """Arena bounds as an ``AABB``; ``(lo, hi)`` pairs are accepted."""
    if isinstance(bounds, AABB):
        return bounds
    try:
        lo, hi = bounds
    except (TypeError, ValueError):
        raise ValueError(f"bounds must be an AABB or a (lo, hi) pair, got {bounds!r}") from None
    try:
        return AABB(tuple(lo), tuple(hi))  # type: ignore[arg-type]
    except ValueError as err:
        raise ValueError(
            f"bounds must be (lo, hi), 3 finite numbers each (m), lo < hi on every axis: {err}"
        ) from None


def as_points(
    points: np.ndarray | Sequence[Sequence[float]] | Sequence[float], name: str = "points"
) -> np.ndarray:
    """An (N, 3) float64 array, or a ``ValueError`` naming what is wrong."""
    if isinstance(points, np.ndarray) and points.dtype == np.float64:
        arr = points
    else:
        try:
            raw = np.asarray(points)
        except (TypeError, ValueError):  # ragged nesting
            raise ValueError(
                f"{name} must be an (N, 3) array of numbers, got {points!r:.120}"
            ) from None
        if raw.dtype.kind not in "fiu":
            raise ValueError(
                f"{name} must be an (N, 3) array of numbers, got {raw.dtype} values {points!r:.120}"
            )
        arr = raw.astype(np.float64, copy=False)
    if arr.ndim == 1 and arr.shape[0] == 3:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must be an (N, 3) array, got shape {arr.shape}")
    return arr


def check_window_shape(shape: Sequence[int]) -> tuple[int, int, int]:
    """A validated window shape of three positive ints, at most ``MAX_CELLS`` cells in all."""
    if type(shape) is tuple and len(shape) == 3 and all(type(v) is int for v in shape):
        s: tuple[int, ...] = shape  # the env's own shape, every step: no more checks than this
    elif (
        isinstance(shape, Sequence | np.ndarray)
        and not isinstance(shape, str | bytes)
        and all(
            isinstance(v, numbers.Integral) and not isinstance(v, bool | np.bool_) for v in shape
        )
    ):
        s = tuple(int(v) for v in shape)
    else:
        raise ValueError(f"window shape must be 3 positive ints (nx, ny, nz), got {shape!r}")
    if len(s) != 3 or min(s) < 1:
        raise ValueError(f"window shape must be 3 positive ints (nx, ny, nz), got {shape!r}")
    if s[0] * s[1] * s[2] > MAX_CELLS:
        raise ValueError(
            f"window shape {s} holds {s[0] * s[1] * s[2]:.3g} cells, more than the {MAX_CELLS} "
            "a map may span"
        )
    return (s[0], s[1], s[2])


def far_error(bounds: AABB, resolution: float, key_lo: Sequence[int]) -> str | None:
    """Why an arena whose region starts at cell ``key_lo`` lies too far out for cell keys."""
    if all(abs(k) <= _FAR_KEY for k in key_lo):
        return None
    return (
        f"arena {bounds.lo} to {bounds.hi} m lies too far from the origin for cell keys at "
        f"{resolution} m; move it towards the origin"
    )


class OccupancyMap(abc.ABC):
    """A probabilistic occupancy map over a box-shaped arena, written only by sensor scans.

    A new map is all unknown. ``insert`` applies one scan with OctoMap's update rules; every
    other method only reads. Leaf cells are cubes of side ``resolution`` whose boundaries lie
    at integer multiples of the resolution (OctoMap's key grid), so cell ``(i, j, k)`` spans
    ``[i r, (i + 1) r)`` on each axis. The mapped region is the arena's bounds grown outward
    to whole cells (its low corner to a multiple of 16 cells); queries beyond it answer
    unknown. Window cells of level L span ``[k 2^L r, (k + 1) 2^L r)`` for L up to 4.

    Args:
        bounds: The arena, an ``AABB`` or ``(lo, hi)``.
        resolution: Leaf cell size, m.
        model: Occupancy update model (OctoMap's defaults).
    """

    backend: str = ""

    def __init__(
        self,
        bounds: AABB | Sequence[Sequence[float]],
        resolution: float = 0.1,
        model: SensorModel | None = None,
    ) -> None:
        self.bounds = check_bounds(bounds)
        self.resolution = check_resolution(resolution)
        self.model = model if model is not None else SensorModel()
        if not isinstance(self.model, SensorModel):
            raise ValueError(f"model must be a SensorModel, got {model!r}")
        lo, shape = region_keys(self.bounds, self.resolution)
        self._check_size(shape)
        far = far_error(self.bounds, self.resolution, lo)
        if far is not None:
            raise ValueError(far)
        self.key_lo = np.array(lo, dtype=np.int64)
        self._key_lo = lo
        self.shape = shape
        self.scans = 0

    def _check_size(self, shape: tuple[int, int, int]) -> None:
        """Refuse a region the backend cannot hold (here: more than ``MAX_CELLS`` cells)."""
        problem = cells_error(self.bounds, self.resolution, shape, self.backend)
        if problem is not None:
            raise ValueError(problem)

    # -- geometry of the key grid ------------------------------------------------------------

    @property
    def num_cells(self) -> int:
        """Leaf cells in the mapped region."""
        return self.shape[0] * self.shape[1] * self.shape[2]

    @property
    def mapped_bounds(self) -> AABB:
        """The mapped region: the arena grown outward to whole cells, m."""
        r = self.resolution
        lo = self.key_lo * r
        hi = (self.key_lo + np.asarray(self.shape)) * r
        return AABB(tuple(lo.tolist()), tuple(hi.tolist()))

    def cell_index(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N, 3) int64 indices into the mapped region of the cells holding the points.

        Indices may lie outside ``[0, shape)`` for points beyond the mapped region.
        """
        pts = as_points(points)
        # Clamped before the cast: a far (or non-finite) point must not overflow the int64 key
        # and wrap into the region; 2**52 cells lie far outside any region.
        keys = np.clip(np.nan_to_num(np.floor(pts * (1.0 / self.resolution)), nan=-float(_FAR_KEY)),
                       -_FAR_KEY, _FAR_KEY)  # fmt: skip
        return keys.astype(np.int64) - self.key_lo

    def cell_centers(self, index: np.ndarray) -> np.ndarray:
        """(N, 3) world coordinates of the centres of cells given by index."""
        idx = np.asarray(index, dtype=np.int64).reshape(-1, 3)
        return (idx + self.key_lo + 0.5) * self.resolution

    # -- writing -----------------------------------------------------------------------------

    def insert(self, cloud: PointCloud) -> InsertStats:
        """Integrate one scan: free cells along each ray, occupied end cells.

        OctoMap's rules: the cells a ray crosses (the origin's cell included, the end cell
        excluded) are updated as free, the end cell of a hit within ``max_range`` as
        occupied; a cell is updated at most once per scan and occupied wins over free. Rays
        longer than ``max_range`` and rays that are not hits are cut at ``max_range`` and
        clear free space only: a ray that is not a hit clears up to ``max_range`` wherever
        its point lies along it (one at the origin, with no direction, clears nothing). With
        an infinite ``max_range`` it clears up to its point; the ``octomap`` backend refuses
        that (OctoMap says "free" only by a point beyond a finite range).
        Non-finite points are dropped; hits outside the arena mark nothing occupied.
        """
        if not isinstance(cloud, PointCloud):
            raise ValueError(f"insert takes a PointCloud, got {type(cloud).__name__}")
        stats = self._insert(cloud)
        self.scans += 1
        return stats

    def insert_points(
        self,
        origin: Sequence[float],
        points: np.ndarray | Sequence[Sequence[float]],
        max_range: float = math.inf,
    ) -> InsertStats:
        """Integrate end points that are all hits, like OctoMap's ``insertPointCloud``."""
        return self.insert(PointCloud.from_points(origin, as_points(points), max_range))

    @abc.abstractmethod
    def _insert(self, cloud: PointCloud) -> InsertStats: ...

    @abc.abstractmethod
    def reset(self) -> None:
        """Forget everything: the map becomes all unknown."""

    # -- reading -----------------------------------------------------------------------------

    @abc.abstractmethod
    def labels_at(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N,) int8 labels (see ``Label``) of the cells holding the points."""

    def label_at(self, point: Point) -> Label:
        """The label of the cell holding a point (``labels_at`` takes several)."""
        pts = as_points(point, "point")
        if pts.shape[0] != 1:
            raise ValueError(f"point must be one point (x, y, z), got {pts.shape[0]} points")
        return Label(int(self.labels_at(pts)[0]))

    @abc.abstractmethod
    def log_odds_at(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N,) float32 log-odds of the cells holding the points; NaN where unknown."""

    @abc.abstractmethod
    def classify_box(self, lo: Point, hi: Point) -> BoxCounts:
        """Count the leaf cells that the box ``[lo, hi]`` overlaps, by label.

        A face exactly on a cell boundary reaches no further: at 0.1 m the box from x = 0 to
        x = 0.5 holds cells 0 to 4 along x, not cell 5 beyond its face (though ``label_at`` of
        a point on that face reads cell 5). A box flat on an axis (``lo == hi`` there) holds
        the one cell containing that coordinate.
        """

    def box_is_clear(self, lo: Point, hi: Point) -> bool:
        """Whether every cell the box overlaps (as ``classify_box`` counts them) is known free."""
        return self.classify_box(lo, hi).clear

    @abc.abstractmethod
    def window(
        self, center: Point, shape: Sequence[int] = (21, 21, 11), level: int = 0
    ) -> np.ndarray:
        """A world-axis-aligned int8 block of labels around a point.

        Element ``[a, b, c]`` is the label of the cell ``(a - shape[0] // 2, ...)`` cells
        away from the cell holding ``center``. At ``level`` L > 0 the cells are blocks of
        ``2**L`` leaves per side on the octree's grid, labelled occupied if any leaf is,
        free if all are free and unknown otherwise.
        """

    @abc.abstractmethod
    def known_cells(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices (K, 3) and float32 log-odds (K,) of every known leaf cell."""

    @abc.abstractmethod
    def memory_bytes(self) -> int:
        """Memory the map's storage takes, bytes."""

    @abc.abstractmethod
    def export_bt(self, path: str | os.PathLike[str]) -> None:
        """Write the map as an OctoMap binary tree (``.bt``, free/occupied only)."""

    # -- helpers for backends ----------------------------------------------------------------

    def _box_index_range(
        self, lo: Point, hi: Point
    ) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
        """Inclusive cell index range ``[a, b]`` of the cells a box overlaps (``classify_box``).

        Plain-float arithmetic: planners call box queries often, and NumPy's per-call overhead
        on three-vectors would cost more than the query itself.
        """
        box_lo = finite_triple("box corner lo", lo)
        box_hi = finite_triple("box corner hi", hi)
        if not all(p <= q for p, q in zip(box_lo, box_hi, strict=True)):
            raise ValueError(f"box needs lo <= hi on every axis, got lo={box_lo} hi={box_hi}")
        inv = 1.0 / self.resolution
        k0, k1, k2 = self._key_lo
        # A face exactly on a cell boundary does not reach into the next cell.
        a = (math.floor(box_lo[0] * inv) - k0, math.floor(box_lo[1] * inv) - k1,
             math.floor(box_lo[2] * inv) - k2)  # fmt: skip
        b = (math.ceil(box_hi[0] * inv) - 1 - k0, math.ceil(box_hi[1] * inv) - 1 - k1,
             math.ceil(box_hi[2] * inv) - 1 - k2)  # fmt: skip
        # Far corners are clamped like far points: compiled queries take int64 indices.
        far = _FAR_KEY
        a = tuple(min(max(v, -far), far) for v in a)  # type: ignore[assignment]
        b = tuple(min(max(v, -far), far) for v in b)  # type: ignore[assignment]
        return a, (max(a[0], b[0]), max(a[1], b[1]), max(a[2], b[2]))

    def _check_level(self, level: int) -> int:
        if type(level) is int and 0 <= level <= WINDOW_LEVELS:
            return level
        return integer("level", level, 0, WINDOW_LEVELS)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(bounds={self.bounds}, resolution={self.resolution}, "
            f"shape={self.shape}, scans={self.scans})"
        )
