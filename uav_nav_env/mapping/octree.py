"""The default map backend: a sparse, bricked occupancy octree, compiled.

Leaves live in bricks of 8 x 8 x 8 cells, allocated the first time a scan writes one of their
cells, so the map's memory grows with the volume the sensor has observed, not with the arena's
(the real OctoMap, backend ``"octomap"``, likewise allocates only the nodes a scan touched).
Lookups stay index arithmetic, with no pointers to chase.

Storage:

* A dense int32 brick table over the arena's grid of bricks (-1 for a brick never written),
  4 bytes per 512 cells: a 200 x 200 x 30 m arena at 0.1 m has 2.4 M bricks, a 9.5 MB table.
  A two-level table or a hash would save part of that at the cost of a second lookup each
  time a ray enters a brick; the dense table is the fastest, and small next to the bricks.
* A pool of bricks that grows as scans need it (doubling). A brick is one contiguous record
  of 2432 bytes: its 512 float32 log-odds as OctoMap stores them (NaN for unknown; cell
  ``(i, j, k)`` at ``((i & 7) * 8 + (j & 7)) * 8 + (k & 7)``), the counts of its 64 nodes of 2
  cells a side, its 8 nodes of 4 cells a side and of itself (int32: known leaves in the low 16
  bits, occupied above), and 512 "updated in this scan" bits for OctoMap's once-per-scan
  rule. Beside the records, per brick: the scan its bits belong to (they are cleared when a
  scan first touches the brick, so no scan pays for the bricks it does not touch), its table
  key, and its place in the list of bricks the current scan touched. ``reset`` recycles the
  bricks (the pool keeps its size).
* Coarser levels, from nodes of 16 cells a side up, dense over the grid of bricks: two counts
  per node, occupied leaves and known leaves, packed in one int64 (known in the low 32 bits,
  occupied above), about 1.2 bytes per brick of the arena. A scan adds each touched brick's
  changes to them once, when it ends.

A brick never written, and every node over one only, reads as unknown. Memory is capped
(``max_memory_bytes``, 2 GiB by default): the fixed tables are checked when the map is made
and the pool each time it grows, with an error saying what the map holds and how to raise the
cap. ``memory_bytes`` reports what is allocated: the fixed tables (about 5 bytes per 512
cells of the arena) and 2456 bytes per brick the pool holds.

A box query takes every node lying wholly inside the box, and every partial node that is all
unknown, all free or all occupied, from its counts, and reads the rest leaf by leaf, brick by
brick, so its cost grows with the box's surface, not its volume (the ``mapping`` benchmark
section times small, medium and large boxes); the yes/no ``box_is_clear`` stops at the first
occupied or unknown leaf. Windows read brick by brick too.

Scan insertion follows OctoMap's ``computeUpdate`` and ``computeRayKeys`` step by step,
including their float32 arithmetic, so both backends visit the same cells; the free-space walk
goes brick by brick, looking up each brick once per ray that enters it. A brick whose 512
leaves are all at the free clamp (``log_min``; its record counts them) is crossed without
visiting its cells: a free update would change none of them (OctoMap's ``updateNode`` returns
early on a clamped node as well), so only where the walk leaves the brick is computed, from
the same boundary sums the walk makes, and the map is the same bit for bit. In a flight the
space round the UAV is soon clamped free, and most of a ray's bricks are crossed so; the
scan's ``free_updates`` counts the cells a free update changed. When the pool runs out
of bricks mid-scan the compiled kernel stops and says where; the pool grows and the same scan
resumes at the ray it stopped on, whose cells already updated are skipped by the scan's bits.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from uav_nav_env._jit import inline_kernel, kernel
from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.mapping.base import (
    _FAR_KEY,
    MAX_CELLS,
    WINDOW_LEVELS,
    BoxCounts,
    InsertStats,
    OccupancyMap,
    Point,
    as_points,
    cell_count,
    check_window_shape,
)
from uav_nav_env.mapping.model import SensorModel
from uav_nav_env.sensors.pointcloud import PointCloud

__all__ = ["DEFAULT_MAX_MEMORY", "OctreeMap", "fixed_bytes", "size_error"]

DEFAULT_MAX_MEMORY = 2 * 2**30
"""Default cap on an ``OctreeMap``'s storage, bytes (2 GiB)."""

# Per-scan statistics slots filled by the insert kernel.
_ST_HITS, _ST_OCC, _ST_FREE, _ST_NONFINITE, _ST_OUTSIDE, _ST_SKIPPED = range(6)
_N_STATS = 6
# A dense node's count word: known leaves in the low 32 bits, occupied leaves above.
_OCC_SHIFT = 32
_KNOWN_MASK = (1 << _OCC_SHIFT) - 1
# Bricks: 8 cells a side, a cell's place in its brick ((i & 7) * 8 + (j & 7)) * 8 + (k & 7).
_BRICK_SHIFT = 3
_BRICK_CELLS = 512
# A brick's count words (int32, known leaves in the low 16 bits, occupied above): its 64
# level-1 nodes, then its 8 level-2 nodes, each in the order of the cells, then the brick's
# own (level 3), then its changes in this scan not yet added to the dense levels above.
_BRICK_WORDS = 74
_L2_WORDS = 64
_L3_WORD = 72
_UP_WORD = 73
_B_OCC_SHIFT = 16
_B_KNOWN_MASK = (1 << _B_OCC_SHIFT) - 1
_SEEN_BYTES = _BRICK_CELLS // 8
# A brick's record in the pool, contiguous (one or two pages per brick, not one per array):
# its leaves (float32), its count words (int32), its scan bits, padding to a cache line.
_REC = 608
"""Words (4 bytes) per brick record; leaves at word 0, counts at ``_REC_COUNTS``."""
_REC_COUNTS = _BRICK_CELLS
_REC_BYTES = 4 * _REC
_REC_SEEN = 4 * (_REC_COUNTS + _BRICK_WORDS)
"""Byte offset of the scan bits in a brick record."""
_REC_CLAMPED = _REC_COUNTS + _BRICK_WORDS + _SEEN_BYTES // 4
"""Word of a brick record counting its leaves at the free clamp (``log_min``): when all 512
are, a free update changes none of them, and the free-space walk crosses the brick without
visiting its cells (in the record's padding)."""
_BYTES_PER_BRICK = _REC_BYTES + 8 + 8 + 8
"""Pool storage per brick: its record, the scan its bits belong to, its table key and its
place in the list of bricks the current scan touched."""
# The levels above the brick: dense over the grid of bricks.
_DENSE_LEVEL = 4
# The pool's state, shared with the insert kernel: bricks in use, capacity, the current scan,
# where a scan stopped for want of bricks (pass 1 or 2, 0: it finished; and the point), and
# the bricks the current scan has touched.
_M_USED, _M_CAP, _M_SCAN, _M_STOP_PASS, _M_STOP_AT, _M_TOUCHED = range(6)
# Box queries: boxes of at most this many leaves, and partial nodes at or below this level,
# are read leaf by leaf (measured faster than the tree walk for them).
_DIRECT_CELLS = 4096
_SCAN_LEVEL = 2
# A ray from a sensor outside the region: it is clipped to the region grown by this many cells
# on every side (the walk itself decides which cells inside it are reached: the clip only has
# to keep every ray that enters), and its end cell is known to the walk in when it lies within
# this many cells of the region plus four.
_CLIP_PAD = 2
# Such a ray's boundary distances are carried, axis by axis, to just before the grown region
# exactly as the walk adds them up, when it enters within this many cells (more than any two
# of OctoMap's 16-bit keys lie apart); from farther it starts at its entry cell with distances
# measured afresh, which can break a tie another way than a walk from the origin would.
_FAST_FORWARD = 1 << 17
# The end cell of a ray that ends outside the region: no cell the walk can reach.
_NO_CELL = -(1 << 62)
_INITIAL_BRICKS = 1024
"""Bricks the pool holds when a map is made (2.4 MB, committed only as bricks are used)."""


def _level_dims(shape: Sequence[int]) -> list[tuple[int, int, int]]:
    """Nodes per axis at every level, the leaves first, up to the single root.

    At least up to ``WINDOW_LEVELS``, the coarsest a window may ask for: a map of 8 cells or
    fewer a side has a root of one node repeated up to there.
    """
    dims = [(int(shape[0]), int(shape[1]), int(shape[2]))]
    while max(dims[-1]) > 1 or len(dims) <= WINDOW_LEVELS:
        dims.append(tuple((n + 1) // 2 for n in dims[-1]))  # type: ignore[arg-type]
    return dims


def _brick_grid(shape: Sequence[int]) -> tuple[int, int, int]:
    return (
        -(-int(shape[0]) // 8),
        -(-int(shape[1]) // 8),
        -(-int(shape[2]) // 8),
    )


def fixed_bytes(shape: Sequence[int]) -> float:
    """Bytes of an ``OctreeMap``'s fixed tables over a region of this shape (in cells).

    The brick table and the dense levels from the brick up, however few bricks it holds.
    """
    if cell_count(shape) > 2.0**80:  # far beyond any cap: estimated, not counted level by level
        return cell_count(_brick_grid(shape)) * (4 + 8 / 7)
    dims = _level_dims(shape)
    dense = sum(d[0] * d[1] * d[2] for d in dims[_DENSE_LEVEL:])
    b = _brick_grid(shape)
    return 4 * b[0] * b[1] * b[2] + 8 * max(dense, 1) + 32 * len(dims)


def size_error(
    bounds: AABB, resolution: float, shape: Sequence[int], max_memory_bytes: int
) -> str | None:
    """Why an ``OctreeMap`` of this region cannot be made under the cap, or ``None``."""
    fixed = fixed_bytes(shape)
    need = fixed + _BYTES_PER_BRICK
    if need <= max_memory_bytes:
        return None
    cells = " x ".join(str(n) if n < 10**9 else f"{cell_count((n,)):.3g}" for n in shape)
    fixed_mib = fixed / 2**20
    bricks = cell_count(_brick_grid(shape))
    return (
        f"arena {tuple(bounds.size)} m at {resolution} m spans {cells} cells, "
        f"{bricks:.4g} bricks of 8 x 8 x 8; the map's fixed tables (brick table and coarse "
        f"levels) take {fixed_mib:.4g} MiB, more than max_memory_bytes="
        f"{max_memory_bytes} ({max_memory_bytes / 2**20:.4g} MiB) allows with one brick; use a "
        "coarser resolution or a smaller arena, or raise max_memory_bytes"
    )


def _check_cap(name: str, value: object, lo: int) -> int:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ValueError(
            f"{name} must be a whole number of bytes >= {lo} (an int, e.g. 2 * 2**30), "
            f"got {value!r}"
        )
    if int(value) < lo:
        raise ValueError(f"{name} must be a whole number of bytes >= {lo}, got {value!r}")
    return int(value)


@inline_kernel
def _clamped_crossing(
    tm0: float, tm1: float, tm2: float, td0: float, td1: float, td2: float, s0: int, s1: int,
    s2: int, c0: int, c1: int, c2: int,
) -> tuple[int, int, int, int, float, float, float, float]:  # fmt: skip
    """Where the free-space walk leaves a brick, without walking it.

    The walk's state per axis: its step ``s`` (0: the ray keeps that axis), the distance of
    its next boundary ``tm``, the boundaries' spacing ``td`` and the steps ``c`` left before
    the brick's (or the region's) edge. Each axis's boundary distances are its own sum
    (``tm += td`` at each of its steps) and the walk takes them in order of distance, the
    higher axis first on a tie (axis 2 before 1 and 0, 1 before 0); the axis whose countdown
    runs out first leaves. The sums are made as the walk makes them, so the result is the
    walk's, bit for bit.

    Returns:
        The steps along each axis up to and including the one that leaves, that axis, the
        distance at which it leaves, and each axis's next boundary distance after it.
    """
    t0, t1, t2 = np.inf, np.inf, np.inf
    if s0 != 0:
        t0 = tm0
        for _ in range(c0 - 1):
            t0 += td0
    if s1 != 0:
        t1 = tm1
        for _ in range(c1 - 1):
            t1 += td1
    if s2 != 0:
        t2 = tm2
        for _ in range(c2 - 1):
            t2 += td2
    if t0 < t1:
        out = 0 if t0 < t2 else 2
    elif t1 < t2:
        out = 1
    else:
        out = 2
    t_out = t0 if out == 0 else t1 if out == 1 else t2
    # The other axes' steps before the one that leaves, ties by the walk's order.
    m0, m1, m2 = c0, c1, c2
    u0, u1, u2 = t0 + td0, t1 + td1, t2 + td2
    if out != 0:
        m0, u0 = 0, tm0
        while u0 < t_out:
            u0 += td0
            m0 += 1
    if out != 1:
        m1, u1 = 0, tm1
        while u1 < t_out or (u1 == t_out and out == 0):
            u1 += td1
            m1 += 1
    if out != 2:
        m2, u2 = 0, tm2
        while u2 <= t_out:
            u2 += td2
            m2 += 1
    return m0, m1, m2, out, t_out, u0, u1, u2


@kernel
def _insert_kernel(
    origin: np.ndarray, points: np.ndarray, hit: np.ndarray, max_range: float,
    res: float, key_lo: np.ndarray, ends: np.ndarray, table: np.ndarray, owner: np.ndarray,
    stamp: np.ndarray, leaves: np.ndarray, bcounts: np.ndarray, seen: np.ndarray,
    touched: np.ndarray, meta: np.ndarray, l_hit: np.float32, l_miss: np.float32,
    l_min: np.float32, l_max: np.float32, l_occ: np.float32, dims: np.ndarray,
    bdims: np.ndarray, stats: np.ndarray, start_pass: int, start_at: int,
) -> None:  # fmt: skip
    """One scan into the map (see ``OccupancyMap.insert`` for the rules).

    Starts at point ``start_at`` of pass ``start_pass`` (1: occupied end cells, 2: free
    cells along the rays). When a brick is needed and the pool is full it stops before that
    point's update and records where in ``meta``; ``ends`` keeps pass 1's work for pass 2.
    The bricks' changes reach the dense levels afterwards (``_propagate_touched``).
    """
    meta[_M_STOP_PASS] = 0
    scan = meta[_M_SCAN]
    inv = 1.0 / res
    nx, ny, nz = dims[0, 0], dims[0, 1], dims[0, 2]
    bny, bnz = bdims[1], bdims[2]
    bnyz = bny * bnz
    kx0, ky0, kz0 = key_lo[0], key_lo[1], key_lo[2]
    k_lo = (kx0, ky0, kz0)
    n_region = (nx, ny, nz)
    n = points.shape[0]
    ox, oy, oz = np.float32(origin[0]), np.float32(origin[1]), np.float32(origin[2])
    f_range = np.float32(max_range)
    # The mapped region in world coordinates; nothing beyond ``reach`` from the origin can
    # touch it.
    box_lo = (kx0 * res, ky0 * res, kz0 * res)
    box_hi = ((kx0 + nx) * res, (ky0 + ny) * res, (kz0 + nz) * res)
    reach2 = 0.0
    for a in range(3):
        o = np.float64((ox, oy, oz)[a])
        far = max(abs(box_lo[a] - o), abs(box_hi[a] - o))
        reach2 += far * far
    reach = math.sqrt(reach2) + res
    # Pass 1: occupied end cells. Marking them first makes occupied win over free. ``ends``
    # gets the end of each point's free-space ray; NaN marks a dropped point.
    stretch_misses = math.isfinite(max_range)
    for p in range(start_at if start_pass == 1 else n, n):
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        if stretch_misses and not hit[p]:
            # A ray that is not a hit clears free space up to ``max_range`` wherever its
            # point lies: drawn out past the range (``no_return_far_points``), as the octomap
            # backend hands it to OctoMap, and cut back below, so both cut it to the bit.
            rx, ry, rz = px - origin[0], py - origin[1], pz - origin[2]
            length = math.sqrt((rx * rx + ry * ry) + rz * rz)
            if length > 0.0:
                s = max(2.0, 2.0 * max_range / length)
                px, py, pz = origin[0] + rx * s, origin[1] + ry * s, origin[2] + rz * s
        ex, ey, ez = np.float32(px), np.float32(py), np.float32(pz)
        # Beyond float32's range a point is as unusable as NaN (OctoMap stores float32).
        if not (math.isfinite(ex) and math.isfinite(ey) and math.isfinite(ez)):
            stats[_ST_NONFINITE] += 1
            ends[p, 0] = np.nan
            continue
        dx, dy, dz = ex - ox, ey - oy, ez - oz
        # OctoMap's range test roots the float sum of squares in double (``Vector3::norm``);
        # the ray's direction divides by that root as a float.
        norm = math.sqrt(np.float64(dx * dx + dy * dy + dz * dz))
        length = np.float32(norm)
        ends[p, 0], ends[p, 1], ends[p, 2] = ex, ey, ez
        if not math.isfinite(length):
            # The squares overflow float32: take the direction in float64 and end the free
            # ray just beyond the mapped region (the rest of it cannot touch the map).
            fx, fy, fz = np.float64(ex) - ox, np.float64(ey) - oy, np.float64(ez) - oz
            big = math.sqrt(fx * fx + fy * fy + fz * fz)
            if not math.isfinite(big):
                stats[_ST_NONFINITE] += 1
                ends[p, 0] = np.nan
                continue
            cut = min(max_range, reach)
            ends[p, 0] = ox + fx / big * cut
            ends[p, 1] = oy + fy / big * cut
            ends[p, 2] = oz + fz / big * cut
            if hit[p] and big <= max_range:
                stats[_ST_OUTSIDE] += 1
        elif norm > max_range:
            # OctoMap: origin + direction.normalized() * (float) maxrange, free space only.
            ends[p, 0] = ox + dx / length * f_range
            ends[p, 1] = oy + dy / length * f_range
            ends[p, 2] = oz + dz / length * f_range
        elif hit[p]:
            # Compared before the floor, so that no far point overflows the integer key.
            if _in_region(ex, ey, ez, inv, k_lo, n_region):
                i = math.floor(inv * ex) - kx0
                j = math.floor(inv * ey) - ky0
                k = math.floor(inv * ez) - kz0
                # The brick, allocated if new; its scan bits cleared when this scan first
                # touches it. (Written out here and in pass 2: see ``_in_region``.)
                key = ((i >> 3) * bny + (j >> 3)) * bnz + (k >> 3)
                b = np.int64(table[key])
                if b < 0:
                    b = meta[_M_USED]
                    if b >= meta[_M_CAP]:
                        meta[_M_STOP_PASS], meta[_M_STOP_AT] = 1, p
                        return
                    meta[_M_USED] = b + 1
                    table[key] = b
                    owner[b] = key
                    stamp[b] = scan
                    touched[meta[_M_TOUCHED]] = b
                    meta[_M_TOUCHED] += 1
                    for c in range(b * _REC, b * _REC + _BRICK_CELLS):
                        leaves[c] = np.nan
                    for c in range(b * _REC + _REC_COUNTS, b * _REC + _REC_COUNTS + _BRICK_WORDS):
                        bcounts[c] = 0
                    bcounts[b * _REC + _REC_CLAMPED] = 0
                    for c in range(
                        b * _REC_BYTES + _REC_SEEN, b * _REC_BYTES + _REC_SEEN + _SEEN_BYTES
                    ):
                        seen[c] = 0
                elif stamp[b] != scan:
                    stamp[b] = scan
                    touched[meta[_M_TOUCHED]] = b
                    meta[_M_TOUCHED] += 1
                    for c in range(
                        b * _REC_BYTES + _REC_SEEN, b * _REC_BYTES + _REC_SEEN + _SEEN_BYTES
                    ):
                        seen[c] = 0
                stats[_ST_HITS] += 1
                local = ((i & 7) << 6) | ((j & 7) << 3) | (k & 7)
                sb = b * _REC_BYTES + _REC_SEEN + (local >> 3)
                if not seen[sb] & (1 << (local & 7)):
                    seen[sb] |= 1 << (local & 7)
                    # OctoMap's ``updateNodeLogOdds`` on the leaf, then the ancestors' counts.
                    cell = b * _REC + local
                    old = leaves[cell]
                    was_known = not math.isnan(old)
                    was_occ = was_known and old >= l_occ
                    value = (old if was_known else np.float32(0.0)) + l_hit
                    if value < l_min:
                        value = l_min
                    elif value > l_max:
                        value = l_max
                    leaves[cell] = value
                    bcounts[b * _REC + _REC_CLAMPED] += int(value == l_min) - int(old == l_min)
                    d_known = 0 if was_known else 1
                    d_occ = int(value >= l_occ) - int(was_occ)
                    if d_known != 0 or d_occ != 0:
                        # The brick's nodes of 2, 4 and 8 cells a side; the dense levels
                        # above at the end of the scan.
                        d_brick = d_known + (d_occ << _B_OCC_SHIFT)
                        words = b * _REC + _REC_COUNTS
                        w = words + (((i & 6) << 3) | ((j & 6) << 1) | ((k & 6) >> 1))
                        bcounts[w] += d_brick
                        w = words + _L2_WORDS + ((i & 4) | ((j & 4) >> 1) | ((k & 4) >> 2))
                        bcounts[w] += d_brick
                        bcounts[words + _L3_WORD] += d_brick
                        bcounts[words + _UP_WORD] += d_brick
                    stats[_ST_OCC] += 1
            else:
                stats[_ST_OUTSIDE] += 1
    # Pass 2: free cells along every ray, as OctoMap's computeRayKeys walks them. The cell
    # update is written out here rather than called: a call per step costs more than the step.
    half = np.float32(0.5 * res)
    n_free = 0
    o_inside = _in_region(ox, oy, oz, inv, k_lo, n_region)
    cells_across = nx + ny + nz
    pad = _CLIP_PAD * res
    clip_lo = (box_lo[0] - pad, box_lo[1] - pad, box_lo[2] - pad)
    clip_hi = (box_hi[0] + pad, box_hi[1] + pad, box_hi[2] + pad)
    near_lo = (kx0 - _CLIP_PAD - 4, ky0 - _CLIP_PAD - 4, kz0 - _CLIP_PAD - 4)
    near_n = (nx + 2 * _CLIP_PAD + 8, ny + 2 * _CLIP_PAD + 8, nz + 2 * _CLIP_PAD + 8)
    for p in range(start_at if start_pass == 2 else 0, n):
        if math.isnan(ends[p, 0]):
            continue
        ex, ey, ez = ends[p, 0], ends[p, 1], ends[p, 2]
        dx = ex - ox
        dy = ey - oy
        dz = ez - oz
        e_inside = _in_region(ex, ey, ez, inv, k_lo, n_region)
        # A ray with an end outside the mapped region is clipped first, to the region grown by
        # ``_CLIP_PAD`` cells: one that misses it updates nothing, and no walk runs through the
        # space outside it for long. (The region is convex: a ray with both ends in it stays
        # in it.) The walk's direction is rounded to float32, so a ray that ends just inside
        # a face of the exact region may miss it: the grown region keeps it.
        u_in = 0.0
        if not (o_inside and e_inside):
            u_in = _segment_entry(ox, oy, oz, dx, dy, dz, clip_lo, clip_hi)
            if u_in > 1.0:
                continue
        if o_inside and e_inside:
            o_key0 = math.floor(inv * ox)
            o_key1 = math.floor(inv * oy)
            o_key2 = math.floor(inv * oz)
            e_key0 = math.floor(inv * ex)
            e_key1 = math.floor(inv * ey)
            e_key2 = math.floor(inv * ez)
            if o_key0 == e_key0 and o_key1 == e_key1 and o_key2 == e_key2:
                continue
            budget = abs(e_key0 - o_key0) + abs(e_key1 - o_key1) + abs(e_key2 - o_key2) + 3
            ei, ej, ek = e_key0 - kx0, e_key1 - ky0, e_key2 - kz0
        else:
            # An end outside the region is never reached inside it: the walk ends where the
            # ray leaves the region.
            budget = cells_across + 3
            ei, ej, ek = _NO_CELL, _NO_CELL, _NO_CELL
            if e_inside:
                ei = math.floor(inv * ex) - kx0
                ej = math.floor(inv * ey) - ky0
                ek = math.floor(inv * ez) - kz0
        # The end cell for the walk in from outside: there it may lie outside the region (a
        # ray ending on a face, walked from beyond it, stops in the cell outside).
        wi, wj, wk = ei, ej, ek
        if not o_inside and not e_inside and _in_region(ex, ey, ez, inv, near_lo, near_n):
            wi = math.floor(inv * ex) - kx0
            wj = math.floor(inv * ey) - ky0
            wk = math.floor(inv * ez) - kz0
        length = np.float32(math.sqrt(dx * dx + dy * dy + dz * dz))
        d0, d1, d2 = dx / length, dy / length, dz / length
        if o_inside or u_in * length * inv <= _FAST_FORWARD:
            o_key0 = math.floor(inv * ox)
            o_key1 = math.floor(inv * oy)
            o_key2 = math.floor(inv * oz)
            s0, tm0, td0 = _axis_setup(o_key0, ox, d0, res, half)
            s1, tm1, td1 = _axis_setup(o_key1, oy, d1, res, half)
            s2, tm2, td2 = _axis_setup(o_key2, oz, d2, res, half)
            # Indices relative to the mapped region from here on.
            i, j, k = o_key0 - kx0, o_key1 - ky0, o_key2 - kz0
            if not o_inside:
                # From outside: the walk from the origin's cell, carried forward axis by
                # axis. The walk takes its steps in the order of their boundary distances,
                # each axis's summed one step at a time; so after all the steps at distances
                # below ``t_stop`` every axis has taken exactly those of its own below it,
                # whatever the ties, and each distance is the same sum. Below ``t_stop``
                # (three cells before the grown region) no cell is in the region and none is
                # the end cell.
                t_stop = u_in * np.float64(length) - 3.0 * res
                i, tm0, moved0 = _carry_forward(i, tm0, s0, td0, t_stop)
                j, tm1, moved1 = _carry_forward(j, tm1, s1, td1, t_stop)
                k, tm2, moved2 = _carry_forward(k, tm2, s2, td2, t_stop)
                # The walk's test after its last step (every earlier one passed: t_stop <
                # length).
                if (moved0 or moved1 or moved2) and min(tm0, tm1, tm2) > length:
                    continue
        else:
            # From farther than OctoMap's keys reach: start at the cell where the ray enters,
            # with each axis's next boundary measured afresh from the origin (not summed step
            # by step as the walk would: a tie may go another way).
            t_in = u_in * np.float64(length)
            i = _entry_index(ox, d0, t_in, inv, kx0, nx)
            j = _entry_index(oy, d1, t_in, inv, ky0, ny)
            k = _entry_index(oz, d2, t_in, inv, kz0, nz)
            s0, tm0, td0 = _axis_setup(i + kx0, ox, d0, res, half)
            s1, tm1, td1 = _axis_setup(j + ky0, oy, d1, res, half)
            s2, tm2, td2 = _axis_setup(k + kz0, oz, d2, res, half)
        # A ray from outside the arena (rare: the sensor left it) is walked without updates
        # until it enters; the walk is the same, only the first cells are skipped. It stops
        # at its end cell, inside the region or not, past its length, or once an axis has
        # gone past the region (the walk never turns back along an axis).
        live = True
        while not (0 <= i < nx and 0 <= j < ny and 0 <= k < nz):
            if _past(i, s0, nx) or _past(j, s1, ny) or _past(k, s2, nz):
                live = False
                break
            i, j, k, tm0, tm1, tm2 = _ray_step(
                i, j, k, tm0, tm1, tm2, s0, s1, s2, td0, td1, td2
            )  # fmt: skip
            if (i == wi and j == wj and k == wk) or min(tm0, tm1, tm2) > length:
                live = False
                break
        if not live:
            continue
        if not o_inside:
            # In the region a walk takes at most one step per cell across it.
            budget = cells_across + 3
        # Inside the arena every step moves one axis, so only that axis can leave it; the arena
        # is convex, so a ray that left it never comes back. The walk goes brick by brick: the
        # outer loop finds (or allocates) the brick, the inner one walks the ray's cells in
        # it. A countdown per axis says how many steps along it stay in the brick and the
        # region, so the inner loop tests neither; the cell's place in the brick moves by a
        # fixed stride per step.
        stopped = False
        # The end cell can be reached only after as many steps as it lies cells away (each
        # step moves one cell along the ray's signs), so it is looked for only then.
        end_budget = -1
        if ei != _NO_CELL:
            end_budget = budget - (abs(ei - i) + abs(ej - j) + abs(ek - k))
        # Label changes go into the brick's nodes as they happen, and are summed over the
        # ray's run through the brick for the brick's own count.
        pend_delta = 0
        far = nx + ny + nz + 8  # a countdown that never runs out (an axis the ray keeps)
        # The brick, the cell's place in it, and per axis the cell index where its countdown
        # started (p), its length (n) and what is left of it (c): the walk's only state on
        # the way through a brick. A countdown runs to the brick's or the region's edge.
        bi, bj, bk = i >> 3, j >> 3, k >> 3
        key = (bi * bny + bj) * bnz + bk
        local = ((i & 7) << 6) | ((j & 7) << 3) | (k & 7)
        p0, p1, p2 = i, j, k
        n0 = far if s0 == 0 else min(8 - (i & 7), nx - i) if s0 > 0 else (i & 7) + 1
        n1 = far if s1 == 0 else min(8 - (j & 7), ny - j) if s1 > 0 else (j & 7) + 1
        n2 = far if s2 == 0 else min(8 - (k & 7), nz - k) if s2 > 0 else (k & 7) + 1
        c0, c1, c2 = n0, n1, n2
        l0, l1 = s0 << 6, s1 << 3
        while True:
            b = np.int64(table[key])
            # The end cell's place, if it is in this brick (-1: it is not).
            e_local = -1
            if end_budget >= 0 and (ei >> 3) == bi and (ej >> 3) == bj and (ek >> 3) == bk:
                e_local = ((ei & 7) << 6) | ((ej & 7) << 3) | (ek & 7)
            # The inner loop keeps no cell index: only the place in the brick, and which
            # axis's step left the brick when one does (-1: the ray is done).
            left = -1
            walk = True
            if b >= 0 and e_local < 0 and bcounts[b * _REC + _REC_CLAMPED] == _BRICK_CELLS:
                # Every leaf of the brick is at the free clamp: the walk through it changes
                # nothing, so only where it leaves is needed (``_clamped_crossing``). The
                # brick is not marked touched by this scan: nothing in it changes.
                m0, m1, m2, out, t_out, u0, u1, u2 = _clamped_crossing(
                    tm0, tm1, tm2, td0, td1, td2, s0, s1, s2, c0, c1, c2
                )
                steps = m0 + m1 + m2
                # The walk would stop inside the brick if its budget ran out or the ray
                # ended there (a distance beyond its length before the last step).
                if budget > steps and (steps == 1 or t_out <= length):
                    walk = False
                    stats[_ST_SKIPPED] += 1
                    budget -= steps
                    tm0, tm1, tm2 = u0, u1, u2
                    local += m0 * l0 + m1 * l1 + m2 * s2
                    c0 -= m0
                    c1 -= m1
                    c2 -= m2
                    left = out
            if walk:
                if b < 0:
                    b = meta[_M_USED]
                    if b >= meta[_M_CAP]:
                        stopped = True
                        break
                    meta[_M_USED] = b + 1
                    table[key] = b
                    owner[b] = key
                    stamp[b] = scan
                    touched[meta[_M_TOUCHED]] = b
                    meta[_M_TOUCHED] += 1
                    for c in range(b * _REC, b * _REC + _BRICK_CELLS):
                        leaves[c] = np.nan
                    for c in range(b * _REC + _REC_COUNTS, b * _REC + _REC_COUNTS + _BRICK_WORDS):
                        bcounts[c] = 0
                    bcounts[b * _REC + _REC_CLAMPED] = 0
                    for c in range(
                        b * _REC_BYTES + _REC_SEEN, b * _REC_BYTES + _REC_SEEN + _SEEN_BYTES
                    ):
                        seen[c] = 0
                elif stamp[b] != scan:
                    stamp[b] = scan
                    touched[meta[_M_TOUCHED]] = b
                    meta[_M_TOUCHED] += 1
                    for c in range(
                        b * _REC_BYTES + _REC_SEEN, b * _REC_BYTES + _REC_SEEN + _SEEN_BYTES
                    ):
                        seen[c] = 0
            seen0, cell0 = b * _REC_BYTES + _REC_SEEN, b * _REC
            words0 = cell0 + _REC_COUNTS
            pend_clamped = 0
            while walk:
                # Unsigned indices: no negative-index wraparound on the hot path.
                sb = np.uint64(seen0 + (local >> 3))
                bit = np.uint8(1 << (local & 7))
                byte = seen[sb]
                if not byte & bit:
                    seen[sb] = byte | bit
                    # The update as a select, not branches: whether a leaf changes comes
                    # about at random along a ray. An unknown leaf (NaN) starts from 0; one
                    # at the clamp stays there (``l_miss`` < 0).
                    cell = np.uint64(cell0 + local)
                    old = leaves[cell]
                    unknown = old != old
                    value = max((np.float32(0.0) if unknown else old) + l_miss, l_min)
                    changed = unknown | (old > l_min)
                    leaves[cell] = value if changed else old
                    n_free += changed
                    pend_clamped += changed & (value == l_min)
                    if changed & (unknown | ((old >= l_occ) & (value < l_occ))):
                        if unknown:
                            d_brick = 1 + (int(value >= l_occ) << _B_OCC_SHIFT)
                        else:
                            d_brick = -(1 << _B_OCC_SHIFT)
                        # The brick's nodes of 2 and 4 cells a side, from the cell's place.
                        w = np.uint64(words0 + (((local >> 3) & 0o60) | ((local >> 2) & 0o14)
                                                | ((local >> 1) & 0o3)))  # fmt: skip
                        bcounts[w] += d_brick
                        w = np.uint64(words0 + _L2_WORDS + (((local >> 6) & 4)
                                      | ((local >> 4) & 2) | ((local >> 2) & 1)))  # fmt: skip
                        bcounts[w] += d_brick
                        pend_delta += d_brick
                budget -= 1
                if budget <= 0:
                    break
                if tm0 < tm1:
                    if tm0 < tm2:
                        tm0 += td0
                        local += l0
                        c0 -= 1
                        if c0 == 0:
                            left = 0
                            break
                    else:
                        tm2 += td2
                        local += s2
                        c2 -= 1
                        if c2 == 0:
                            left = 2
                            break
                elif tm1 < tm2:
                    tm1 += td1
                    local += l1
                    c1 -= 1
                    if c1 == 0:
                        left = 1
                        break
                else:
                    tm2 += td2
                    local += s2
                    c2 -= 1
                    if c2 == 0:
                        left = 2
                        break
                if budget == end_budget and local == e_local:
                    break
                if min(tm0, tm1, tm2) > length:
                    break
            if pend_clamped != 0:
                bcounts[cell0 + _REC_CLAMPED] += pend_clamped
            if pend_delta != 0:
                # The brick's own count, and its change for the levels above.
                bcounts[words0 + _L3_WORD] += pend_delta
                bcounts[words0 + _UP_WORD] += pend_delta
                pend_delta = 0
            if left < 0:
                break
            # The step along axis ``left`` ran its countdown out: into the next brick along
            # it, unless it left the region; the place in the brick wraps round on that axis.
            if left == 0:
                p0 += s0 * n0
                if not 0 <= p0 < nx:
                    break
                bi += s0
                key += s0 * bnyz
                local -= s0 << 9
                n0 = 8 if s0 < 0 else min(8, nx - p0)
                c0 = n0
            elif left == 1:
                p1 += s1 * n1
                if not 0 <= p1 < ny:
                    break
                bj += s1
                key += s1 * bnz
                local -= s1 << 6
                n1 = 8 if s1 < 0 else min(8, ny - p1)
                c1 = n1
            else:
                p2 += s2 * n2
                if not 0 <= p2 < nz:
                    break
                bk += s2
                key += s2
                local -= s2 << 3
                n2 = 8 if s2 < 0 else min(8, nz - p2)
                c2 = n2
            # Unless the step reached the end cell or passed the ray's end.
            if budget == end_budget:
                i, j, k = p0 + s0 * (n0 - c0), p1 + s1 * (n1 - c1), p2 + s2 * (n2 - c2)
                if i == ei and j == ej and k == ek:
                    break
            if min(tm0, tm1, tm2) > length:
                break
        if stopped:
            # The ray is walked again from its start when the scan resumes: the cells it has
            # updated are marked, so none is updated twice.
            stats[_ST_FREE] += n_free
            meta[_M_STOP_PASS], meta[_M_STOP_AT] = 2, p
            return
    stats[_ST_FREE] += n_free


@kernel
def _propagate_touched(
    touched: np.ndarray, owner: np.ndarray, bcounts: np.ndarray, counts: np.ndarray,
    offsets: np.ndarray, dims: np.ndarray, bdims: np.ndarray, meta: np.ndarray,
) -> None:  # fmt: skip
    """Add the label changes of the bricks a scan touched to the dense levels above them.

    Once per brick and scan, so the levels above cost nothing per ray.
    """
    bny, bnz = bdims[1], bdims[2]
    bnyz = bny * bnz
    for t in range(meta[_M_TOUCHED]):
        b = touched[t]
        w = np.int64(bcounts[b * _REC + _REC_COUNTS + _UP_WORD])
        if w == 0:
            continue
        bcounts[b * _REC + _REC_COUNTS + _UP_WORD] = 0
        d_occ = w >> _B_OCC_SHIFT
        delta = (w - (d_occ << _B_OCC_SHIFT)) + (d_occ << _OCC_SHIFT)
        key = owner[b]
        bi, bj, bk = key // bnyz, (key // bnz) % bny, key % bnz
        for lev in range(_DENSE_LEVEL, dims.shape[0]):
            sh = lev - _BRICK_SHIFT
            counts[offsets[lev] + ((bi >> sh) * dims[lev, 1] + (bj >> sh)) * dims[lev, 2]
                   + (bk >> sh)] += delta  # fmt: skip
    meta[_M_TOUCHED] = 0


@inline_kernel
def _in_region(
    x: np.float32, y: np.float32, z: np.float32, inv: float, key_lo: tuple[int, int, int],
    n: tuple[int, int, int],
) -> bool:  # fmt: skip
    """Whether a point's cell lies in the mapped region, decided without an integer key.

    ``key_lo <= floor(inv * x) < key_lo + n`` holds exactly when ``key_lo <= inv * x <
    key_lo + n``; comparing the floats keeps far points from overflowing the int64 key.

    Hot-path helpers take scalars and tuples, never arrays: an inlined helper with branches
    that takes an array costs two atomic reference-count updates per array and call.
    """
    return (
        key_lo[0] <= inv * x < key_lo[0] + n[0]
        and key_lo[1] <= inv * y < key_lo[1] + n[1]
        and key_lo[2] <= inv * z < key_lo[2] + n[2]
    )


@inline_kernel
def _ray_step(
    i: int, j: int, k: int, tm0: float, tm1: float, tm2: float, s0: int, s1: int, s2: int,
    td0: float, td1: float, td2: float,
) -> tuple[int, int, int, float, float, float]:  # fmt: skip
    """One step of computeRayKeys' walk, along the axis whose next boundary is nearest.

    The higher axis goes first on a tie. Returns the cell and each axis's next boundary
    distance.
    """
    if tm0 < tm1:
        if tm0 < tm2:
            return i + s0, j, k, tm0 + td0, tm1, tm2
        return i, j, k + s2, tm0, tm1, tm2 + td2
    if tm1 < tm2:
        return i, j + s1, k, tm0, tm1 + td1, tm2
    return i, j, k + s2, tm0, tm1, tm2 + td2


@inline_kernel
def _past(i: int, s: int, n: int) -> bool:
    """Whether a walk at index ``i``, stepping by ``s`` along an axis, never gets into [0, n)."""
    return (s >= 0 and i >= n) or (s <= 0 and i < 0)


@inline_kernel
def _segment_entry(
    ox: np.float32, oy: np.float32, oz: np.float32, dx: np.float32, dy: np.float32,
    dz: np.float32, box_lo: tuple[float, float, float], box_hi: tuple[float, float, float],
) -> float:  # fmt: skip
    """Where the segment ``o + u d``, ``u`` in [0, 1], enters the box (2.0: it misses it)."""
    u0, u1 = 0.0, 1.0
    for a in range(3):
        o = np.float64((ox, oy, oz)[a])
        d = np.float64((dx, dy, dz)[a])
        lo, hi = box_lo[a], box_hi[a]
        if d == 0.0:
            if o < lo or o >= hi:
                return 2.0
            continue
        ua, ub = (lo - o) / d, (hi - o) / d
        if ua > ub:
            ua, ub = ub, ua
        u0, u1 = max(u0, ua), min(u1, ub)
        if u0 > u1:
            return 2.0
    return u0


@inline_kernel
def _entry_index(o: np.float32, d: np.float32, t: float, inv: float, key_lo: int, n: int) -> int:
    """Index along one axis of the cell at distance ``t`` along the ray, clamped into [0, n)."""
    key = math.floor(inv * (np.float64(o) + np.float64(d) * t)) - key_lo
    return min(max(key, 0), n - 1)


@inline_kernel
def _carry_forward(
    index: int, t_max: float, step: int, t_delta: float, t_stop: float
) -> tuple[int, float, bool]:
    """One axis's steps of the walk at boundary distances below ``t_stop``.

    The distances are summed one step at a time, as the walk sums them. Returns the cell
    index, the next boundary distance, and whether the axis moved.
    """
    moved = False
    if step != 0:
        while t_max < t_stop:
            t_max += t_delta
            index += step
            moved = True
    return index, t_max, moved


@inline_kernel
def _axis_setup(
    key: int, origin: np.float32, direction: np.float32, res: float, half: np.float32
) -> tuple[int, float, float]:
    """Step, first boundary distance and boundary spacing along one axis (computeRayKeys)."""
    if direction > 0.0:
        step = 1
    elif direction < 0.0:
        step = -1
    else:
        return 0, np.inf, np.inf
    border = (key + 0.5) * res + np.float64(np.float32(step * half))
    return (
        step,
        (border - np.float64(origin)) / np.float64(direction),
        res / abs(np.float64(direction)),
    )


@kernel
def _labels_kernel(
    points: np.ndarray, inv: float, geo: np.ndarray, table: np.ndarray, records: np.ndarray,
    l_occ: np.float32, out: np.ndarray,
) -> None:  # fmt: skip
    """Labels of the cells holding the points.

    ``geo`` is the region's low key, its shape and its grid of bricks; ``records`` holds the
    brick records.
    """
    leaves = records.view(np.float32)
    kx0, ky0, kz0 = geo[0], geo[1], geo[2]
    nx, ny, nz = geo[3], geo[4], geo[5]
    bny, bnz = geo[7], geo[8]
    for p in range(points.shape[0]):
        x, y, z = points[p, 0], points[p, 1], points[p, 2]
        out[p] = -1
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            continue
        # Compared before the floor, so that no far point overflows the integer key.
        if kx0 <= x * inv < kx0 + nx and ky0 <= y * inv < ky0 + ny and kz0 <= z * inv < kz0 + nz:
            i = math.floor(x * inv) - kx0
            j = math.floor(y * inv) - ky0
            k = math.floor(z * inv) - kz0
            b = table[((i >> 3) * bny + (j >> 3)) * bnz + (k >> 3)]
            if b >= 0:
                v = leaves[b * _REC + (((i & 7) << 6) | ((j & 7) << 3) | (k & 7))]
                if not math.isnan(v):
                    out[p] = 1 if v >= l_occ else 0


@kernel
def _box_kernel(
    a0: int, a1: int, a2: int, b0: int, b1: int, b2: int, bny: int, bnz: int,
    table: np.ndarray, bcounts: np.ndarray, l_occ: np.float32, counts: np.ndarray,
    offsets: np.ndarray, dims: np.ndarray, stop_early: bool,
) -> tuple[int, int, int]:  # fmt: skip
    """(occupied, known, cells) of the leaves within the inclusive index box [a, b].

    Only leaves inside the mapped region are counted. Small boxes are read leaf by leaf. For
    larger ones the walk starts at the level whose nodes are as large as the box (at most two
    per axis overlap it), takes each node that lies wholly inside, or is all unknown, all free
    or all occupied, from its counts, and reads the other partial nodes of the lowest levels
    leaf by leaf (brick by brick: one table lookup per brick), which is cheaper than
    descending into them. With ``stop_early`` the walk ends at the first occupied or unknown
    leaf. ``bcounts`` holds the brick records (their leaves seen as float32).
    """
    leaves = bcounts.view(np.float32)
    nx, ny, nz = dims[0, 0], dims[0, 1], dims[0, 2]
    ax, ay, az = max(a0, 0), max(a1, 0), max(a2, 0)
    bx, by, bz = min(b0, nx - 1), min(b1, ny - 1), min(b2, nz - 1)
    if ax > bx or ay > by or az > bz:
        return 0, 0, 0
    n_cells = (bx - ax + 1) * (by - ay + 1) * (bz - az + 1)
    # A small box is one block read leaf by leaf: the first pass of the loop below.
    direct = n_cells <= _DIRECT_CELLS
    extent = max(bx - ax, by - ay, bz - az) + 1
    top = 0
    while (1 << top) < extent and top < dims.shape[0] - 1:
        top += 1
    stack = np.empty((8 * (top + 2), 4), dtype=np.int64)
    sp = 0
    if not direct:
        for i in range(ax >> top, (bx >> top) + 1):
            for j in range(ay >> top, (by >> top) + 1):
                for k in range(az >> top, (bz >> top) + 1):
                    stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3] = top, i, j, k
                    sp += 1
    n_occ = 0
    n_known = 0
    n_seen = 0
    while direct or sp > 0:
        if direct:
            direct = False
            cx0, cy0, cz0, cx1, cy1, cz1 = ax, ay, az, bx, by, bz
            size = n_cells
        else:
            sp -= 1
            lev, i, j, k = stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3]
            x0, y0, z0 = i << lev, j << lev, k << lev
            x1 = min((i + 1) << lev, nx) - 1
            y1 = min((j + 1) << lev, ny) - 1
            z1 = min((k + 1) << lev, nz) - 1
            cx0, cy0, cz0 = max(x0, ax), max(y0, ay), max(z0, az)
            cx1, cy1, cz1 = min(x1, bx), min(y1, by), min(z1, bz)
            if cx0 > cx1 or cy0 > cy1 or cz0 > cz1:
                continue
            size = (cx1 - cx0 + 1) * (cy1 - cy0 + 1) * (cz1 - cz0 + 1)
            # The node's counts: dense from the brick up, in its brick below.
            node_occ, node_known = 0, 0
            if lev >= _DENSE_LEVEL:
                word = counts[offsets[lev] + (i * dims[lev, 1] + j) * dims[lev, 2] + k]
                node_occ, node_known = word >> _OCC_SHIFT, word & _KNOWN_MASK
            else:
                s = _BRICK_SHIFT - lev
                m = (1 << s) - 1
                brick = table[((i >> s) * bny + (j >> s)) * bnz + (k >> s)]
                if brick >= 0:
                    w = np.int64(
                        bcounts[brick * _REC + _REC_COUNTS
                                + (0 if lev == 1 else _L2_WORDS if lev == 2 else _L3_WORD)
                                + (((i & m) << (2 * s)) | ((j & m) << s) | (k & m))]
                    )  # fmt: skip
                    node_occ, node_known = w >> _B_OCC_SHIFT, w & _B_KNOWN_MASK
            node_size = (x1 - x0 + 1) * (y1 - y0 + 1) * (z1 - z0 + 1)
            if size == node_size:
                n_occ += node_occ
                n_known += node_known
                cx1 = cx0 - 1  # nothing to read
            elif node_known == 0:
                cx1 = cx0 - 1  # all unknown
            elif node_known == node_size and (node_occ == 0 or node_occ == node_size):
                n_known += size  # all free, or all occupied
                if node_occ != 0:
                    n_occ += size
                cx1 = cx0 - 1
            elif lev > _SCAN_LEVEL:
                cl = lev - 1
                for di in range(2):
                    for dj in range(2):
                        for dk in range(2):
                            ci, cj, ck = 2 * i + di, 2 * j + dj, 2 * k + dk
                            if (ci << cl) < nx and (cj << cl) < ny and (ck << cl) < nz:
                                stack[sp, 0], stack[sp, 1] = cl, ci
                                stack[sp, 2], stack[sp, 3] = cj, ck
                                sp += 1
                continue
        # Read the block [c0, c1] leaf by leaf, brick by brick (a brick never written
        # holds no known leaf). Branch-free inner loop over a contiguous z run, so the
        # compiler can vectorise it; NaN (unknown) compares false both ways.
        if cx0 <= cx1:
            for bi in range(cx0 >> 3, (cx1 >> 3) + 1):
                i0, i1 = max(cx0, bi << 3), min(cx1, (bi << 3) + 7)
                for bj in range(cy0 >> 3, (cy1 >> 3) + 1):
                    j0, j1 = max(cy0, bj << 3), min(cy1, (bj << 3) + 7)
                    row = (bi * bny + bj) * bnz
                    for bk in range(cz0 >> 3, (cz1 >> 3) + 1):
                        brick = table[row + bk]
                        if brick < 0:
                            continue
                        k0, k1 = max(cz0, bk << 3) & 7, min(cz1, (bk << 3) + 7) & 7
                        base = brick * _REC
                        for ii in range(i0, i1 + 1):
                            for jj in range(j0, j1 + 1):
                                first = base + ((ii & 7) << 6) + ((jj & 7) << 3)
                                for c in range(first + k0, first + k1 + 1):
                                    v = leaves[c]
                                    n_known += v == v
                                    n_occ += v >= l_occ
        n_seen += size
        if stop_early and (n_occ > 0 or n_known < n_seen):
            return n_occ, n_known, n_seen
    return n_occ, n_known, n_cells


@kernel
def _window_kernel(
    center: np.ndarray, level: int, bny: int, bnz: int, table: np.ndarray, bcounts: np.ndarray,
    l_occ: np.float32, counts: np.ndarray, offsets: np.ndarray, dims: np.ndarray,
    out: np.ndarray,
) -> None:  # fmt: skip
    """A window's labels (see ``OctreeMap.window``); ``bcounts`` holds the brick records."""
    leaves = bcounts.view(np.float32)
    wx, wy, wz = out.shape
    nx, ny, nz = dims[level, 0], dims[level, 1], dims[level, 2]
    full = 1 << (3 * level)
    fi, fj, fk = center[0] - wx // 2, center[1] - wy // 2, center[2] - wz // 2
    flat = out.reshape(-1)
    for c in range(flat.shape[0]):
        flat[c] = -1  # unknown, unless a brick or a node below says otherwise
    # The window's nodes inside the region.
    i0, i1 = max(fi, 0), min(fi + wx, nx) - 1
    j0, j1 = max(fj, 0), min(fj + wy, ny) - 1
    k0, k1 = max(fk, 0), min(fk + wz, nz) - 1
    if i0 > i1 or j0 > j1 or k0 > k1:
        return
    if level >= _DENSE_LEVEL:
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                row = offsets[level] + (i * ny + j) * nz
                for k in range(k0, k1 + 1):
                    word = counts[row + k]
                    if (word >> _OCC_SHIFT) > 0:
                        out[i - fi, j - fj, k - fk] = 1
                    elif (word & _KNOWN_MASK) == full:
                        out[i - fi, j - fj, k - fk] = 0
        return
    # Below the brick level, brick by brick: one table lookup per brick, none for the bricks
    # never written. A node's brick is node >> s; its count word's place in the brick
    # ((i & m) << 2 s) | ((j & m) << s) | (k & m), after the words of the levels below.
    s = _BRICK_SHIFT - level
    m = (1 << s) - 1
    words = 0 if level == 1 else _L2_WORDS if level == 2 else _L3_WORD
    for bi in range(i0 >> s, (i1 >> s) + 1):
        ia, ib = max(i0, bi << s), min(i1, (bi << s) + m)
        for bj in range(j0 >> s, (j1 >> s) + 1):
            ja, jb = max(j0, bj << s), min(j1, (bj << s) + m)
            row = (bi * bny + bj) * bnz
            for bk in range(k0 >> s, (k1 >> s) + 1):
                brick = table[row + bk]
                if brick < 0:
                    continue
                ka, kb = max(k0, bk << s), min(k1, (bk << s) + m)
                for i in range(ia, ib + 1):
                    for j in range(ja, jb + 1):
                        if level == 0:
                            first = brick * _REC + ((i & 7) << 6) + ((j & 7) << 3)
                            for k in range(ka, kb + 1):
                                v = leaves[first + (k & 7)]
                                # -1 unknown (NaN compares false both ways), 1 occupied, 0 free.
                                out[i - fi, j - fj, k - fk] = (v >= l_occ) - (v != v)
                        else:
                            first = (brick * _REC + _REC_COUNTS + words + ((i & m) << (2 * s))
                                     + ((j & m) << s))  # fmt: skip
                            for k in range(ka, kb + 1):
                                w = np.int64(bcounts[first + (k & m)])
                                if (w >> _B_OCC_SHIFT) > 0:
                                    out[i - fi, j - fj, k - fk] = 1
                                elif (w & _B_KNOWN_MASK) == full:
                                    out[i - fi, j - fj, k - fk] = 0


class OctreeMap(OccupancyMap):
    """The compiled, sparse, bricked occupancy octree (backend ``"octree"``, the default).

    Leaves are stored in 8 x 8 x 8 bricks allocated when a scan first writes into them, so the
    map's memory grows with the volume observed (about 2.4 KB per 512 cells a scan has
    touched), plus fixed tables of about 5 bytes per 512 cells of the arena: the brick table
    and the coarse levels above the brick, dense over the arena's grid of bricks (see the
    module docstring). A scan that needs more bricks than ``max_memory_bytes`` allows raises
    ``MemoryError`` and leaves the map with what the scan applied before: a scan marks its
    occupied end cells first, then the free cells along its rays, so a scan that runs out
    while marking the occupied cells leaves those of the points before the one that needed a
    brick and none of its free cells, and one that runs out while clearing free space leaves
    all its occupied cells, the free cells of the rays before the one that needed a brick and
    that ray's free cells in the bricks it had already walked.

    Args:
        bounds: The arena, an ``AABB`` or ``(lo, hi)``.
        resolution: Leaf cell size, m.
        model: Occupancy update model (OctoMap's defaults).
        max_memory_bytes: Cap on the map's storage (``memory_bytes``), bytes: the fixed
            tables must fit it when the map is made (else ``ValueError``), and the brick pool
            never grows past it (``MemoryError`` from the scan that would need more).
        initial_bricks: Bricks the pool holds before it first grows.

    >>> m = OctreeMap(((0, 0, 0), (4, 4, 2)), resolution=0.1)
    >>> m.classify_box((1, 1, 0.5), (2, 2, 1.5)).unknown  # a new map knows nothing
    1000
    >>> stats = m.insert_points((0.55, 0.55, 1.05), [(3.05, 0.55, 1.05)])
    >>> stats.occupied_updates, stats.free_updates
    (1, 25)
    >>> m.label_at((3.0, 0.5, 1.0)).name, m.label_at((2.0, 0.5, 1.0)).name
    ('OCCUPIED', 'FREE')
    >>> m.bricks  # the ray crossed four bricks
    4
    """

    backend = "octree"

    def __init__(
        self,
        bounds: AABB | Sequence[Sequence[float]],
        resolution: float = 0.1,
        model: SensorModel | None = None,
        *,
        max_memory_bytes: int = DEFAULT_MAX_MEMORY,
        initial_bricks: int = _INITIAL_BRICKS,
    ) -> None:
        self.max_memory_bytes = _check_cap("max_memory_bytes", max_memory_bytes, 1)
        initial = _check_cap("initial_bricks", initial_bricks, 1)
        super().__init__(bounds, resolution, model)
        dims = _level_dims(self.shape)
        self._dims = np.array(dims, dtype=np.int64)
        self._bdims = np.array(_brick_grid(self.shape), dtype=np.int64)
        self._geo = np.concatenate([self.key_lo, self._dims[0], self._bdims])
        self._bny, self._bnz = int(self._bdims[1]), int(self._bdims[2])
        self._n_bricks = int(np.prod(self._bdims))
        # Dense count words for the levels from the brick up, level by level.
        sizes = [0] * len(dims)
        for lev in range(_DENSE_LEVEL, len(dims)):
            sizes[lev] = dims[lev][0] * dims[lev][1] * dims[lev][2]
        self._offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self._counts = np.zeros(max(sum(sizes), 1), dtype=np.int64)
        self._table = np.full(self._n_bricks, -1, dtype=np.int32)
        self._fixed_bytes = int(
            sum(a.nbytes for a in (self._table, self._counts, self._dims, self._offsets))
        )
        # The pool: leaves, the bricks' own counts, scan bits, the scan they belong to and
        # each brick's table key; sized by ``_alloc_pool``.
        self._meta = np.zeros(6, dtype=np.int64)
        self._leaves = np.empty(0, dtype=np.float32)
        self._bcounts = np.empty(0, dtype=np.int32)
        self._seen = np.empty(0, dtype=np.uint8)
        self._stamp = np.empty(0, dtype=np.int64)
        self._owner = np.empty(0, dtype=np.int64)
        self._touched = np.empty(0, dtype=np.int64)
        fits = (self.max_memory_bytes - self._fixed_bytes) // _BYTES_PER_BRICK
        self._alloc_pool(min(initial, self._n_bricks, max(fits, 1)))
        m = self.model
        self._consts = tuple(
            np.float32(v) for v in (m.log_hit, m.log_miss, m.log_min, m.log_max, m.log_occupancy)
        )
        self.skipped_runs = 0
        """Runs of a ray through a brick whose every leaf was at the free clamp, crossed
        without visiting its cells (none would change), since the map was made or reset."""

    def _check_size(self, shape: tuple[int, int, int]) -> None:
        problem = size_error(self.bounds, self.resolution, shape, self.max_memory_bytes)
        if problem is not None:
            raise ValueError(problem)

    def _alloc_pool(self, capacity: int) -> None:
        """A pool of ``capacity`` bricks holding the bricks in use (none for a new map)."""
        used = int(self._meta[_M_USED])
        records = np.empty(capacity * _REC, dtype=np.int32)
        stamp = np.empty(capacity, dtype=np.int64)
        owner = np.empty(capacity, dtype=np.int64)
        touched = np.empty(capacity, dtype=np.int64)
        if used:
            records[: used * _REC] = self._bcounts[: used * _REC]
            stamp[:used] = self._stamp[:used]
            owner[:used] = self._owner[:used]
            touched[: self._meta[_M_TOUCHED]] = self._touched[: self._meta[_M_TOUCHED]]
        # The records seen as leaves, as count words and as scan bytes: one buffer.
        self._bcounts = records
        self._leaves = records.view(np.float32)
        self._seen = records.view(np.uint8)
        self._stamp, self._owner, self._touched = stamp, owner, touched
        self._meta[_M_CAP] = capacity

    def _grow_pool(self) -> None:
        """Make room for more bricks, within ``max_memory_bytes``."""
        capacity = int(self._meta[_M_CAP])
        want = min(max(2 * capacity, capacity + 64), self._n_bricks)
        fits = (self.max_memory_bytes - self._fixed_bytes) // _BYTES_PER_BRICK
        new = min(want, fits)
        if new <= capacity:
            used = int(self._meta[_M_USED])
            held = self.memory_bytes() / 2**20
            if int(self._meta[_M_STOP_PASS]) == 1:
                kept = (
                    "it ran out marking the scan's occupied end cells, so the map keeps those of "
                    "the points before the one that needed it and none of the scan's free cells"
                )
            else:
                kept = (
                    "it ran out clearing free space, so the map keeps all the scan's occupied "
                    "cells, the free cells of the rays before the one that needed it and that "
                    "ray's free cells in the bricks it had walked"
                )
            raise MemoryError(
                f"the map's storage would outgrow max_memory_bytes={self.max_memory_bytes} "
                f"({self.max_memory_bytes / 2**20:.4g} MiB): it holds {used} bricks of 8 x 8 x 8 "
                f"cells (of the {self._n_bricks} its arena spans), {held:.4g} MiB with its "
                f"fixed tables, and the scan needs another brick; {kept}. Raise the cap "
                "(OctreeMap(..., max_memory_bytes=...)) or use a coarser resolution"
            )
        self._alloc_pool(new)

    @property
    def levels(self) -> int:
        """Levels of the octree, the leaf level included."""
        return int(self._dims.shape[0])

    @property
    def bricks(self) -> int:
        """Bricks of 8 x 8 x 8 leaves in use: the ones scans have written into."""
        return int(self._meta[_M_USED])

    @property
    def log_odds(self) -> np.ndarray:
        """A read-only dense copy of the leaf log-odds, shape ``self.shape``; NaN where unknown.

        Materialised on each call, for small maps (tests, inspection); ``known_cells`` gives
        the same without the unknown space.
        """
        if self.num_cells > MAX_CELLS:
            raise ValueError(
                f"a dense copy of this map's {self.num_cells:.4g} cells would take "
                f"{self.num_cells * 4 / 2**30:.3g} GiB, more than MAX_CELLS ({MAX_CELLS}) cells; "
                "read known_cells() instead"
            )
        dense = np.full(self.shape, np.nan, dtype=np.float32)
        idx, values = self.known_cells()
        dense[idx[:, 0], idx[:, 1], idx[:, 2]] = values
        dense.setflags(write=False)
        return dense

    def reset(self) -> None:
        """Forget everything: the map becomes all unknown; its bricks are kept for reuse."""
        used = int(self._meta[_M_USED])
        self._table[self._owner[:used]] = -1
        self._counts.fill(0)  # the dense levels: one word per 4096 cells of the arena
        self._meta[_M_USED] = 0
        self._meta[_M_TOUCHED] = 0
        self.scans = 0
        self.skipped_runs = 0

    def _insert(self, cloud: PointCloud) -> InsertStats:
        stats = np.zeros(_N_STATS, dtype=np.int64)
        ends = np.empty((len(cloud), 3), dtype=np.float32)
        l_hit, l_miss, l_min, l_max, l_occ = self._consts
        meta = self._meta
        meta[_M_SCAN] += 1
        start_pass, start_at = 1, 0
        while True:
            _insert_kernel(
                cloud.origin, cloud.points, cloud.hit, cloud.max_range, self.resolution,
                self.key_lo, ends, self._table, self._owner, self._stamp, self._leaves,
                self._bcounts, self._seen, self._touched, meta, l_hit, l_miss, l_min, l_max,
                l_occ, self._dims, self._bdims, stats,
                start_pass, start_at,
            )  # fmt: skip
            if meta[_M_STOP_PASS] == 0:
                break
            # Out of bricks: grow the pool and resume the same scan where it stopped.
            start_pass, start_at = int(meta[_M_STOP_PASS]), int(meta[_M_STOP_AT])
            try:
                self._grow_pool()
            except MemoryError:
                self._propagate()  # what the scan did so far, consistent in every level
                raise
        self._propagate()
        self.skipped_runs += int(stats[_ST_SKIPPED])
        return InsertStats(
            rays=len(cloud),
            hits=int(stats[_ST_HITS]),
            occupied_updates=int(stats[_ST_OCC]),
            free_updates=int(stats[_ST_FREE]),
            dropped_nonfinite=int(stats[_ST_NONFINITE]),
            out_of_arena=int(stats[_ST_OUTSIDE]),
        )

    def _propagate(self) -> None:
        _propagate_touched(
            self._touched, self._owner, self._bcounts, self._counts, self._offsets, self._dims,
            self._bdims, self._meta,
        )  # fmt: skip

    def labels_at(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N,) int8 labels (see ``Label``) of the cells holding the points."""
        pts = as_points(points)
        out = np.empty(pts.shape[0], dtype=np.int8)
        _labels_kernel(
            pts, 1.0 / self.resolution, self._geo, self._table, self._bcounts, self._consts[4],
            out,
        )  # fmt: skip
        return out

    def log_odds_at(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N,) float32 log-odds of the cells holding the points; NaN where unknown."""
        idx = self.cell_index(points)
        inside = np.all((idx >= 0) & (idx < np.asarray(self.shape)), axis=1)
        out = np.full(idx.shape[0], np.nan, dtype=np.float32)
        i = idx[inside]
        bny, bnz = int(self._bdims[1]), int(self._bdims[2])
        b = self._table[((i[:, 0] >> 3) * bny + (i[:, 1] >> 3)) * bnz + (i[:, 2] >> 3)]
        local = ((i[:, 0] & 7) << 6) | ((i[:, 1] & 7) << 3) | (i[:, 2] & 7)
        cell = b.astype(np.int64) * _REC + local
        written = b >= 0
        values = np.full(len(i), np.nan, dtype=np.float32)
        values[written] = self._leaves[cell[written]]
        out[inside] = values
        return out

    def _box(self, lo: Point, hi: Point, stop_early: bool) -> BoxCounts:
        a, b = self._box_index_range(lo, hi)
        total = (b[0] - a[0] + 1) * (b[1] - a[1] + 1) * (b[2] - a[2] + 1)
        n_occ, n_known, _ = _box_kernel(
            a[0], a[1], a[2], b[0], b[1], b[2], self._bny, self._bnz, self._table, self._bcounts,
            self._consts[4], self._counts, self._offsets, self._dims, stop_early,
        )  # fmt: skip
        # After an early stop the counts are partial, but they still say "not clear".
        return BoxCounts(
            occupied=int(n_occ), unknown=total - int(n_known), free=int(n_known - n_occ)
        )

    def classify_box(self, lo: Point, hi: Point) -> BoxCounts:
        """The leaf cells the box ``[lo, hi]`` overlaps, counted by label (see ``OccupancyMap``)."""
        return self._box(lo, hi, stop_early=False)

    def box_is_clear(self, lo: Point, hi: Point) -> bool:
        """Whether every cell the box overlaps is known free (stops at the first that is not)."""
        return self._box(lo, hi, stop_early=True).clear

    def window(
        self, center: Point, shape: Sequence[int] = (21, 21, 11), level: int = 0
    ) -> np.ndarray:
        """A world-axis-aligned int8 block of labels around a point (see ``OccupancyMap``)."""
        s = check_window_shape(shape)
        lev = self._check_level(level)
        if lev >= self.levels:
            raise ValueError(f"level must be below {self.levels} for this map, got {level!r}")
        c = as_points(center, "center")[0]
        if not np.all(np.isfinite(c)):
            raise ValueError(f"center must be finite, got {tuple(c.tolist())}")
        # Plain floats (NumPy's per-call cost on a 3-vector is most of a window's time),
        # clamped so that a far centre cannot overflow the int64 key.
        inv, far = 1.0 / self.resolution, _FAR_KEY
        leaf = (
            np.array([min(max(math.floor(float(v) * inv), -far), far) for v in c], dtype=np.int64)
            - self.key_lo
        )
        out = np.empty(s, dtype=np.int8)
        _window_kernel(
            leaf >> lev, lev, self._bny, self._bnz, self._table, self._bcounts, self._consts[4],
            self._counts, self._offsets, self._dims, out,
        )  # fmt: skip
        return out

    def known_cells(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices (K, 3) and float32 log-odds (K,) of every known leaf cell, in index order."""
        used = int(self._meta[_M_USED])
        block = self._leaves[: used * _REC].reshape(used, _REC)[:, :_BRICK_CELLS]
        brick, local = np.nonzero(~np.isnan(block))
        values = block[brick, local]
        key = self._owner[:used][brick]
        bny, bnz = int(self._bdims[1]), int(self._bdims[2])
        idx = np.empty((len(key), 3), dtype=np.int64)
        idx[:, 0] = (key // (bny * bnz)) * 8 + (local >> 6)
        idx[:, 1] = ((key // bnz) % bny) * 8 + ((local >> 3) & 7)
        idx[:, 2] = (key % bnz) * 8 + (local & 7)
        ny, nz = self.shape[1], self.shape[2]
        order = np.argsort((idx[:, 0] * ny + idx[:, 1]) * nz + idx[:, 2], kind="stable")
        return idx[order], values[order]

    def memory_bytes(self) -> int:
        """Memory the map's storage takes, bytes: its fixed tables and its pool of bricks."""
        return self._fixed_bytes + int(self._meta[_M_CAP]) * _BYTES_PER_BRICK

    def to_octomap(self) -> Any:
        """The map as a real ``octomap.OcTree`` with the same leaves and log-odds."""
        from uav_nav_env.mapping.octomap_backend import octree_from_cells

        idx, values = self.known_cells()
        return octree_from_cells(self.cell_centers(idx), values, self.resolution, self.model)

    def export_bt(self, path: str | os.PathLike[str]) -> None:
        """Write the map as an OctoMap binary tree (``.bt``) through the OctoMap library."""
        tree = self.to_octomap()
        if not tree.writeBinary(os.fsencode(path)):
            raise OSError(f"OctoMap could not write {os.fspath(path)!r}")
