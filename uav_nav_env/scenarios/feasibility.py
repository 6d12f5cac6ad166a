"""Feasibility of obstacle worlds: A* on a ground-truth occupancy grid.

A random world is only worth flying if a collision-free route from start to goal exists, so
the generator proves one on the ground truth before the episode starts; the grid and the path
never reach the policy. The world is rasterised once into a dense grid of cell centres: a cell
is blocked when its centre lies within ``clearance`` (the vehicle radius plus a safety margin)
of a box, a cylinder or the ground (``z <= 0``), or outside the arena bounds. The vehicle's
centre then only has to move between free cell centres, which makes the planner a plain A* on
a 26-connected grid.

A diagonal move is allowed only when every axis-aligned cell it sweeps past is free as well,
so a path never slips between two obstacles that touch at a cell corner. Costs and the
heuristic are Euclidean; the heuristic is consistent, so each cell is expanded at most once.
The search runs in one compiled kernel over flat arrays with an indexed binary heap; proving
a world infeasible visits every reachable cell, so it costs the most.

The clearance holds at cell centres. A straight move between two free centres can pass a
little nearer a solid: at 0.25 m cells and 0.3 m clearance no nearer than about 0.25 m, so the
safety margin in ``clearance`` should cover that.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from uav_nav_env._jit import inline_kernel, kernel
from uav_nav_env._validate import finite_triple, positive_number
from uav_nav_env.geometry.aabb import AABB

__all__ = ["MAX_GRID_CELLS", "GroundTruthGrid", "is_feasible", "path_length", "plan"]

Point3 = tuple[float, float, float]
"""A point in the world frame, m."""

MAX_GRID_CELLS = 8_000_000
"""Most cells a grid may have: 125 000 m^3 at 0.25 m, ten times the largest of 300 random
worlds drawn (0.78 M cells). A plan takes about 50 bytes a cell (the grid, its padded copy and
the search's six arrays), so 400 MB at most; proving a world of 7.7 M cells infeasible was
measured at 7 s."""
BYTES_PER_CELL = 50
"""Memory a plan takes per grid cell, bytes."""

# Slack on the distance tests, m: a centre at exactly ``clearance`` counts as blocked whatever
# the rounding of the subtraction that produced it.
_EPS = 1e-9


def _bounds(value: AABB | Sequence[Sequence[float]]) -> AABB:
    if isinstance(value, AABB):
        return value
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ValueError(f"bounds must be an AABB or (lo, hi), got {value!r}") from None
    return AABB(finite_triple("bounds lo", lo), finite_triple("bounds hi", hi))


def _boxes(boxes: Iterable[Any]) -> list[tuple[Point3, Point3]]:
    out = []
    for i, item in enumerate(boxes):
        # Obstacle objects with these attributes are taken as they are, tuples unpacked.
        if hasattr(item, "center") and hasattr(item, "half_extents"):
            center, half = item.center, item.half_extents
        else:
            try:
                center, half = item
            except (TypeError, ValueError):
                raise ValueError(
                    f"boxes[{i}] must be (center, half_extents), got {item!r}"
                ) from None
        c = finite_triple(f"boxes[{i}] center", center)
        h = finite_triple(f"boxes[{i}] half_extents", half)
        if min(h) <= 0:
            raise ValueError(f"boxes[{i}] half_extents must be positive, got {h}")
        out.append((c, h))
    return out


def _cylinders(cylinders: Iterable[Any]) -> list[tuple[Point3, float, float]]:
    out = []
    for i, item in enumerate(cylinders):
        if all(hasattr(item, a) for a in ("center", "radius", "height")):
            center, radius, height = item.center, item.radius, item.height
        else:
            try:
                center, radius, height = item
            except (TypeError, ValueError):
                raise ValueError(
                    f"cylinders[{i}] must be (center, radius, height), got {item!r}"
                ) from None
        c = finite_triple(f"cylinders[{i}] center", center)
        r = positive_number(f"cylinders[{i}] radius", radius)
        h = positive_number(f"cylinders[{i}] height", height)
        out.append((c, r, h))
    return out


class GroundTruthGrid:
    """Occupancy of cell centres over an arena, with obstacles inflated by a clearance.

    Cells are cubes of edge ``resolution`` from ``bounds.lo``, enough to cover the bounds; a
    cell whose centre falls past ``bounds.hi`` is blocked. A cell is blocked when its centre
    lies within ``clearance`` of a solid: the exact point-to-box and point-to-cylinder
    distances are used, and the ground (``z <= 0``) blocks every centre at or below
    ``clearance``. The arena faces themselves are not inflated: the bounds are taken as the
    region the vehicle's centre may use.

    >>> grid = GroundTruthGrid(
    ...     AABB((0, 0, 0), (4, 4, 2)), resolution=0.5, clearance=0.3,
    ...     boxes=[((2, 2, 1), (0.5, 0.5, 1))],
    ... )
    >>> grid.shape
    (8, 8, 4)
    >>> grid.blocked((2.0, 2.0, 1.0)), grid.blocked((0.5, 0.5, 1.0)), grid.blocked((5, 1, 1))
    (True, False, True)
    >>> grid.index((0.6, 0.1, 1.9)), grid.center((1, 0, 3))
    ((1, 0, 3), (0.75, 0.25, 1.75))

    Args:
        bounds: The arena, an ``AABB`` or a ``(lo, hi)`` pair, m.
        resolution: Cell edge, m.
        clearance: Vehicle radius plus safety margin, m; solids are inflated by it.
        boxes: Axis-aligned boxes as ``(center, half_extents)``, m (or objects with those
            attributes).
        cylinders: Upright cylinders as ``(center, radius, height)``, m, ``center`` being the
            middle of the axis (or objects with those attributes).

    Raises:
        ValueError: A non-positive or non-finite resolution or clearance, a malformed box
            or cylinder, or bounds that need more than ``MAX_GRID_CELLS`` cells at this
            resolution; the message names the value.
    """

    def __init__(
        self,
        bounds: AABB | Sequence[Sequence[float]],
        resolution: float = 0.25,
        clearance: float = 0.3,
        boxes: Iterable[Any] = (),
        cylinders: Iterable[Any] = (),
    ) -> None:
        self._bounds = _bounds(bounds)
        self._res = positive_number("resolution", resolution)
        self._clearance = positive_number("clearance", clearance)
        box_list = _boxes(boxes)
        cyl_list = _cylinders(cylinders)

        lo = np.array(self._bounds.lo)
        hi = np.array(self._bounds.hi)
        # Counted in floats first: absurd bounds must not overflow the int64 shape.
        estimate = float(np.prod(np.maximum(np.ceil((hi - lo) / self._res - 1e-9), 1.0)))
        if not estimate <= MAX_GRID_CELLS:
            size = tuple(round(float(v), 3) for v in hi - lo)
            raise ValueError(
                f"bounds {size} m at resolution {self._res} m need {estimate:.3g} grid cells "
                f"(about {estimate * BYTES_PER_CELL / 2**30:.3g} GiB to plan on), more than "
                f"the {MAX_GRID_CELLS} allowed; use smaller bounds or a coarser resolution"
            )
        # The tolerance keeps an arena that is a whole number of cells from gaining a sliver.
        shape = np.maximum(np.ceil((hi - lo) / self._res - 1e-9), 1).astype(np.int64)
        self._lo = lo
        self._shape: tuple[int, int, int] = (int(shape[0]), int(shape[1]), int(shape[2]))
        self._axes = [lo[a] + (np.arange(shape[a]) + 0.5) * self._res for a in range(3)]

        occ = np.zeros(self._shape, dtype=bool)
        for a, axis in enumerate(self._axes):
            past = axis > hi[a]
            occ[(slice(None),) * a + (past,)] = True
        occ[:, :, self._axes[2] <= self._clearance + _EPS] = True
        for center, half in box_list:
            self._mark_box(occ, center, half)
        for center, radius, height in cyl_list:
            self._mark_cylinder(occ, center, radius, height)
        occ.setflags(write=False)
        self._occ = occ
        # The planner reads a copy padded by one blocked cell, so it needs no bounds checks.
        self._free_padded = np.ascontiguousarray(~np.pad(occ, 1, constant_values=True)).ravel()
        self._padded_shape = (self._shape[0] + 2, self._shape[1] + 2, self._shape[2] + 2)
        self._moves = _neighbours(self._padded_shape)

    def _span(self, axis: int, lo: float, hi: float) -> slice:
        """The cells whose centres on ``axis`` lie in ``[lo, hi]``."""
        first = math.ceil((lo - self._lo[axis]) / self._res - 0.5)
        last = math.floor((hi - self._lo[axis]) / self._res - 0.5)
        return slice(max(first, 0), max(min(last, self._shape[axis] - 1) + 1, 0))

    def _mark_box(self, occ: np.ndarray, center: Point3, half: Point3) -> None:
        c = self._clearance
        sl = tuple(
            self._span(a, center[a] - half[a] - c, center[a] + half[a] + c) for a in range(3)
        )
        # Per axis the distance outside the slab; their squares sum to the squared distance.
        d = [np.maximum(np.abs(self._axes[a][sl[a]] - center[a]) - half[a], 0.0) for a in range(3)]
        d2 = d[0][:, None, None] ** 2 + d[1][None, :, None] ** 2 + d[2][None, None, :] ** 2
        occ[sl] |= d2 <= (c + _EPS) ** 2

    def _mark_cylinder(self, occ: np.ndarray, center: Point3, radius: float, height: float) -> None:
        c = self._clearance
        reach = radius + c
        sl = (
            self._span(0, center[0] - reach, center[0] + reach),
            self._span(1, center[1] - reach, center[1] + reach),
            self._span(2, center[2] - height / 2 - c, center[2] + height / 2 + c),
        )
        dx = self._axes[0][sl[0]] - center[0]
        dy = self._axes[1][sl[1]] - center[1]
        rho = np.sqrt(dx[:, None] ** 2 + dy[None, :] ** 2)
        radial = np.maximum(rho - radius, 0.0)
        vertical = np.maximum(np.abs(self._axes[2][sl[2]] - center[2]) - height / 2, 0.0)
        d2 = radial[:, :, None] ** 2 + vertical[None, None, :] ** 2
        occ[sl] |= d2 <= (c + _EPS) ** 2

    @property
    def bounds(self) -> AABB:
        """The arena, m."""
        return self._bounds

    @property
    def resolution(self) -> float:
        """Cell edge, m."""
        return self._res

    @property
    def clearance(self) -> float:
        """Inflation of every solid, m."""
        return self._clearance

    @property
    def shape(self) -> tuple[int, int, int]:
        """Cells per axis."""
        return self._shape

    @property
    def occupancy(self) -> np.ndarray:
        """Read-only bool array of ``shape``, True where a cell is blocked."""
        return self._occ

    def index(self, point: Sequence[float]) -> tuple[int, int, int]:
        """The cell holding a point.

        Raises:
            ValueError: The point is not 3 finite numbers or lies outside the bounds.
        """
        p = finite_triple("point", point)
        if not self._bounds.contains(p):
            raise ValueError(f"point {p} lies outside the bounds {self._bounds}")
        ijk = [
            min(math.floor((p[a] - self._lo[a]) / self._res), self._shape[a] - 1) for a in range(3)
        ]
        return (max(ijk[0], 0), max(ijk[1], 0), max(ijk[2], 0))

    def center(self, index: Sequence[int]) -> Point3:
        """The centre of a cell, m.

        Raises:
            ValueError: The index is not 3 integers inside ``shape``.
        """
        try:
            ijk = [int(v) for v in index]
        except (TypeError, ValueError):
            raise ValueError(f"index must be 3 integers, got {index!r}") from None
        if len(ijk) != 3 or not all(0 <= v < n for v, n in zip(ijk, self._shape, strict=True)):
            raise ValueError(f"index must be 3 integers inside {self._shape}, got {index!r}")
        return (
            float(self._axes[0][ijk[0]]),
            float(self._axes[1][ijk[1]]),
            float(self._axes[2][ijk[2]]),
        )

    def blocked(self, point: Sequence[float]) -> bool:
        """Whether the cell holding a point is blocked; points outside the bounds are."""
        p = finite_triple("point", point)
        if not self._bounds.contains(p):
            return True
        return bool(self._occ[self.index(p)])


def _neighbours(shape: tuple[int, int, int]) -> tuple[np.ndarray, ...]:
    """The 26 moves as flat offsets in a C-ordered grid of ``shape``, with their costs.

    Also the cells each move sweeps past: for a move ``d``, every offset whose components are
    0 or ``d``'s, other than none and all of them (2 for an edge move, 6 for a corner move),
    as flat offsets ``swept[swept_start[m]:swept_start[m + 1]]``.
    """
    strides = np.array([shape[1] * shape[2], shape[2], 1], dtype=np.int64)
    deltas, costs, swept, starts = [], [], [], [0]
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                d = np.array([dx, dy, dz], dtype=np.int64)
                nonzero = np.flatnonzero(d)
                if nonzero.size == 0:
                    continue
                deltas.append(int(d @ strides))
                costs.append(math.sqrt(nonzero.size))
                for mask in range(1, (1 << nonzero.size) - 1):
                    sub = np.zeros(3, dtype=np.int64)
                    for bit, a in enumerate(nonzero):
                        if mask >> bit & 1:
                            sub[a] = d[a]
                    swept.append(int(sub @ strides))
                starts.append(len(swept))
    return (
        np.array(deltas, dtype=np.int64),
        np.array(costs, dtype=np.float64),
        np.array(swept, dtype=np.int64),
        np.array(starts, dtype=np.int64),
    )


@inline_kernel
def _before(a: int, b: int, f: np.ndarray, h: np.ndarray) -> bool:
    """Heap order: lower f first; on a tie the cell nearer the goal, then the lower id.

    Preferring the nearer cell makes the search run straight at the goal through the many
    equal-f cells of open space instead of filling them in.
    """
    if f[a] != f[b]:
        return f[a] < f[b]
    if h[a] != h[b]:
        return h[a] < h[b]
    return a < b


@inline_kernel
def _sift_up(heap: np.ndarray, pos: np.ndarray, f: np.ndarray, h: np.ndarray, i: int) -> None:
    cell = heap[i]
    while i > 0:
        parent = (i - 1) >> 1
        other = heap[parent]
        if not _before(cell, other, f, h):
            break
        heap[i] = other
        pos[other] = i
        i = parent
    heap[i] = cell
    pos[cell] = i


@inline_kernel
def _sift_down(
    heap: np.ndarray, pos: np.ndarray, f: np.ndarray, h: np.ndarray, size: int, i: int
) -> None:
    cell = heap[i]
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and _before(heap[child + 1], heap[child], f, h):
            child += 1
        other = heap[child]
        if not _before(other, cell, f, h):
            break
        heap[i] = other
        pos[other] = i
        i = child
    heap[i] = cell
    pos[cell] = i


@kernel
def _astar_kernel(
    free: np.ndarray, ny: int, nz: int, start: int, goal: int, deltas: np.ndarray,
    costs: np.ndarray, swept: np.ndarray, swept_start: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Cells of a shortest path from ``start`` to ``goal``, both included; empty if none.

    ``free`` is the flat C-ordered grid of ``(nx, ny, nz)`` cells with a blocked border, so
    no move from a free cell leaves it. Costs and heuristic are in cells.
    """
    n = free.size
    plane = ny * nz
    gi = goal // plane
    gj = (goal - gi * plane) // nz
    gk = goal - gi * plane - gj * nz
    g = np.full(n, np.inf)
    f = np.empty(n)
    h = np.empty(n)
    parent = np.empty(n, dtype=np.int64)
    # Heap slot of a cell: -1 never reached, -2 expanded.
    pos = np.full(n, -1, dtype=np.int64)
    heap = np.empty(n, dtype=np.int64)

    si = start // plane
    sj = (start - si * plane) // nz
    sk = start - si * plane - sj * nz
    g[start] = 0.0
    h[start] = math.sqrt((si - gi) ** 2 + (sj - gj) ** 2 + (sk - gk) ** 2)
    f[start] = h[start]
    parent[start] = start
    heap[0] = start
    pos[start] = 0
    size = 1
    found = False
    while size > 0:
        cur = heap[0]
        pos[cur] = -2
        size -= 1
        if size > 0:
            heap[0] = heap[size]
            pos[heap[0]] = 0
            _sift_down(heap, pos, f, h, size, 0)
        if cur == goal:
            found = True
            break
        g_cur = g[cur]
        for m in range(deltas.size):
            nb = cur + deltas[m]
            if not free[nb] or pos[nb] == -2:
                continue
            clear = True
            for s in range(swept_start[m], swept_start[m + 1]):
                if not free[cur + swept[s]]:
                    clear = False
                    break
            if not clear:
                continue
            g_new = g_cur + costs[m]
            if g_new >= g[nb]:
                continue
            if pos[nb] == -1:
                i = nb // plane
                j = (nb - i * plane) // nz
                k = nb - i * plane - j * nz
                h[nb] = math.sqrt((i - gi) ** 2 + (j - gj) ** 2 + (k - gk) ** 2)
                heap[size] = nb
                pos[nb] = size
                size += 1
            g[nb] = g_new
            f[nb] = g_new + h[nb]
            parent[nb] = cur
            _sift_up(heap, pos, f, h, pos[nb])

    if not found:
        return np.empty(0, dtype=np.int64)
    count = 1
    cell = goal
    while cell != start:
        cell = parent[cell]
        count += 1
    path = np.empty(count, dtype=np.int64)
    cell = goal
    for idx in range(count - 1, -1, -1):
        path[idx] = cell
        cell = parent[cell]
    return path


def plan(
    grid: GroundTruthGrid, start: Sequence[float], goal: Sequence[float]
) -> list[Point3] | None:
    """A shortest collision-free path on the grid from ``start`` to ``goal``.

    Start and goal snap to their cells. The path runs through cell centres, with the exact
    start and goal in place of the first and last centre; when both lie in one cell it is
    just ``[start, goal]``. Ties between equal-cost paths break the same way on every run.

    >>> grid = GroundTruthGrid(AABB((0, 0, 0), (3, 3, 2)), resolution=1.0, clearance=0.2)
    >>> plan(grid, (0.5, 0.5, 0.5), (2.5, 1.5, 0.5))
    [(0.5, 0.5, 0.5), (1.5, 1.5, 0.5), (2.5, 1.5, 0.5)]
    >>> plan(grid, (0.5, 0.5, 0.5), (3.5, 1.5, 0.5)) is None  # the goal is outside
    True

    Args:
        grid: The ground truth.
        start: Where the path begins, m.
        goal: Where it ends, m.

    Returns:
        The waypoints, m, or None if the start or goal cell is blocked (or outside the
        bounds) or no path joins them.

    Raises:
        ValueError: ``start`` or ``goal`` is not 3 finite numbers.
    """
    s = finite_triple("start", start)
    t = finite_triple("goal", goal)
    if grid.blocked(s) or grid.blocked(t):
        return None
    padded = grid._padded_shape
    s_flat = int(np.ravel_multi_index(tuple(v + 1 for v in grid.index(s)), padded))
    t_flat = int(np.ravel_multi_index(tuple(v + 1 for v in grid.index(t)), padded))
    deltas, costs, swept, swept_start = grid._moves
    cells = _astar_kernel(
        grid._free_padded, padded[1], padded[2], s_flat, t_flat, deltas, costs, swept,
        swept_start,
    )  # fmt: skip
    if cells.size == 0:
        return None
    ijk = np.stack(np.unravel_index(cells, padded), axis=1) - 1
    centres = np.asarray(grid.bounds.lo) + (ijk + 0.5) * grid.resolution
    path: list[Point3] = [(float(x), float(y), float(z)) for x, y, z in centres]
    if len(path) == 1:
        return [s, t]
    path[0], path[-1] = s, t
    return path


def path_length(path: Sequence[Sequence[float]]) -> float:
    """Total length of a polyline, m; 0 for fewer than two points.

    >>> path_length([(0, 0, 0), (3, 4, 0), (3, 4, 1)])
    6.0

    Raises:
        ValueError: The points are not rows of 3 finite numbers.
    """
    pts = np.asarray(path, dtype=float)
    if pts.size == 0:
        return 0.0
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
        raise ValueError(f"path must be rows of 3 finite numbers, got {path!r}")
    return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def is_feasible(
    bounds: AABB | Sequence[Sequence[float]],
    boxes: Iterable[Any],
    cylinders: Iterable[Any],
    start: Sequence[float],
    goal: Sequence[float],
    clearance: float,
    resolution: float = 0.25,
) -> bool:
    """Whether a vehicle of this clearance can fly from ``start`` to ``goal``.

    A ``GroundTruthGrid`` of the world and ``plan`` on it; see those for the rules.

    Raises:
        ValueError: Any input is malformed (see ``GroundTruthGrid`` and ``plan``).
    """
    grid = GroundTruthGrid(bounds, resolution, clearance, boxes, cylinders)
    return plan(grid, start, goal) is not None
