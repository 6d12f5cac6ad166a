"""The default map backend: a complete pointerless occupancy octree, compiled.

Complete: every node of every level is allocated, the leaves as a dense grid over the whole
arena, so its memory grows with the arena's volume, not with what the sensor has seen (the
real OctoMap allocates only the nodes a scan touched; backend ``"octomap"``). What it buys is
speed: a leaf or a node is found by index arithmetic, with no pointers to chase.

Storage is a dense leaf level over the arena (float32 log-odds as OctoMap stores them, NaN for
unknown) and coarser levels that summarise their eight children by two counts, occupied leaves
and known leaves, packed in one int64 per node (known in the low 32 bits, occupied above) so
that keeping them current costs one memory access per level. A bit per leaf marks the cells
the current scan has updated, for OctoMap's once-per-scan rule.

A box query takes every node lying wholly inside the box from its counts and reads the rest
leaf by leaf, so its cost grows with the box's surface, not its volume (the ``mapping``
benchmark section times small, medium and large boxes); the yes/no ``box_is_clear`` stops at
the first occupied or unknown leaf.

Scan insertion follows OctoMap's ``computeUpdate`` and ``computeRayKeys`` step by step,
including their float32 arithmetic, so both backends visit the same cells. Label changes
climb the tree as they happen, summed per parent along each ray.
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
    BoxCounts,
    InsertStats,
    OccupancyMap,
    Point,
    as_points,
    check_window_shape,
)
from uav_nav_env.mapping.model import SensorModel
from uav_nav_env.sensors.pointcloud import PointCloud

__all__ = ["OctreeMap"]

# Per-scan statistics slots filled by the insert kernel.
_ST_HITS, _ST_OCC, _ST_FREE, _ST_NONFINITE, _ST_OUTSIDE = range(5)
# A node's count word: known leaves in the low 32 bits, occupied leaves above.
_OCC_SHIFT = 32
_KNOWN_MASK = (1 << _OCC_SHIFT) - 1
# Box queries: boxes of at most this many leaves, and partial nodes at or below this level,
# are read leaf by leaf (measured faster than the tree walk for them).
_DIRECT_CELLS = 4096
_SCAN_LEVEL = 2
# A ray from a sensor outside the region is walked in cell by cell (as OctoMap walks it) when
# it enters within this many cells, and started at its entry cell when farther.
_WALK_IN = 1024
# The end cell of a ray that ends outside the region: no cell the walk can reach.
_NO_CELL = -(1 << 62)


@inline_kernel
def _propagate(
    i: int, j: int, k: int, delta: int, counts: np.ndarray, offsets: np.ndarray,
    dims: np.ndarray,
) -> None:  # fmt: skip
    """Add a count word's change at leaf (i, j, k) to the counts of all its ancestors.

    Deferring the upper levels to one rebuild per scan was measured no faster: the cost is in
    the first levels' cache misses, and the upper levels are small enough to stay in cache.
    """
    for lev in range(1, dims.shape[0]):
        ny, nz = dims[lev, 1], dims[lev, 2]
        counts[offsets[lev] + ((i >> lev) * ny + (j >> lev)) * nz + (k >> lev)] += delta


@inline_kernel
def _update_cell(
    i: int, j: int, k: int, delta: np.float32, lo: np.ndarray,
    l_min: np.float32, l_max: np.float32, l_occ: np.float32,
    counts: np.ndarray, offsets: np.ndarray, dims: np.ndarray,
) -> None:  # fmt: skip
    """OctoMap's ``updateNodeLogOdds`` on one leaf, then the ancestors' counts."""
    old = lo[i, j, k]
    was_known = not math.isnan(old)
    was_occ = was_known and old >= l_occ
    value = (old if was_known else np.float32(0.0)) + delta
    if value < l_min:
        value = l_min
    elif value > l_max:
        value = l_max
    lo[i, j, k] = value
    is_occ = value >= l_occ
    d_known = 0 if was_known else 1
    d_occ = int(is_occ) - int(was_occ)
    if d_known != 0 or d_occ != 0:
        _propagate(i, j, k, d_known + (d_occ << _OCC_SHIFT), counts, offsets, dims)


@kernel
def _insert_kernel(
    origin: np.ndarray, points: np.ndarray, hit: np.ndarray, max_range: float,
    res: float, key_lo: np.ndarray, lo: np.ndarray, seen: np.ndarray,
    l_hit: np.float32, l_miss: np.float32, l_min: np.float32, l_max: np.float32,
    l_occ: np.float32, counts: np.ndarray, offsets: np.ndarray, dims: np.ndarray,
    stats: np.ndarray,
) -> None:  # fmt: skip
    """One scan into the map (see ``OccupancyMap.insert`` for the rules)."""
    inv = 1.0 / res
    nx, ny, nz = dims[0, 0], dims[0, 1], dims[0, 2]
    kx0, ky0, kz0 = key_lo[0], key_lo[1], key_lo[2]
    n = points.shape[0]
    ox, oy, oz = np.float32(origin[0]), np.float32(origin[1]), np.float32(origin[2])
    f_range = np.float32(max_range)
    # The mapped region in world coordinates; nothing beyond ``reach`` from the origin can
    # touch it.
    box = np.empty((3, 2), dtype=np.float64)
    reach2 = 0.0
    for a in range(3):
        box[a, 0] = key_lo[a] * res
        box[a, 1] = (key_lo[a] + dims[0, a]) * res
        o = np.float64((ox, oy, oz)[a])
        far = max(abs(box[a, 0] - o), abs(box[a, 1] - o))
        reach2 += far * far
    reach = math.sqrt(reach2) + res
    # Ends of the free-space ray of each point; NaN marks a dropped point.
    ends = np.empty((n, 3), dtype=np.float32)
    # Pass 1: occupied end cells. Marking them first makes occupied win over free.
    for p in range(n):
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        ex, ey, ez = np.float32(px), np.float32(py), np.float32(pz)
        # Beyond float32's range a point is as unusable as NaN (OctoMap stores float32).
        if not (math.isfinite(ex) and math.isfinite(ey) and math.isfinite(ez)):
            stats[_ST_NONFINITE] += 1
            ends[p, 0] = np.nan
            continue
        dx, dy, dz = ex - ox, ey - oy, ez - oz
        length = np.float32(math.sqrt(dx * dx + dy * dy + dz * dz))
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
        elif length > max_range:
            # OctoMap: origin + direction.normalized() * (float) maxrange, free space only.
            ends[p, 0] = ox + dx / length * f_range
            ends[p, 1] = oy + dy / length * f_range
            ends[p, 2] = oz + dz / length * f_range
        elif hit[p]:
            # Compared before the floor, so that no far point overflows the integer key.
            if _in_region(ex, ey, ez, inv, key_lo, dims):
                i = math.floor(inv * ex) - kx0
                j = math.floor(inv * ey) - ky0
                k = math.floor(inv * ez) - kz0
                stats[_ST_HITS] += 1
                c = (i * ny + j) * nz + k
                if not seen[c >> 3] & (1 << (c & 7)):
                    seen[c >> 3] |= 1 << (c & 7)
                    _update_cell(i, j, k, l_hit, lo, l_min, l_max, l_occ, counts, offsets, dims)
                    stats[_ST_OCC] += 1
            else:
                stats[_ST_OUTSIDE] += 1
    # Pass 2: free cells along every ray, as OctoMap's computeRayKeys walks them. The cell
    # update is written out here rather than called: a call per step costs more than the step.
    flat_lo = lo.reshape(-1)
    half = np.float32(0.5 * res)
    n_free = 0
    o_inside = _in_region(ox, oy, oz, inv, key_lo, dims)
    cells_across = nx + ny + nz
    for p in range(n):
        if math.isnan(ends[p, 0]):
            continue
        ex, ey, ez = ends[p, 0], ends[p, 1], ends[p, 2]
        dx = ex - ox
        dy = ey - oy
        dz = ez - oz
        e_inside = _in_region(ex, ey, ez, inv, key_lo, dims)
        # A ray with an end outside the mapped region is clipped to it first: one that misses
        # it updates nothing, and no walk runs through the space outside it for long. (The
        # region is convex: a ray with both ends in it stays in it.)
        u_in = 0.0
        if not (o_inside and e_inside):
            u_in = _segment_entry(ox, oy, oz, dx, dy, dz, box)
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
        length = np.float32(math.sqrt(dx * dx + dy * dy + dz * dz))
        d0, d1, d2 = dx / length, dy / length, dz / length
        if o_inside or u_in * length * inv <= _WALK_IN:
            o_key0 = math.floor(inv * ox)
            o_key1 = math.floor(inv * oy)
            o_key2 = math.floor(inv * oz)
            s0, tm0, td0 = _axis_setup(o_key0, ox, d0, res, half)
            s1, tm1, td1 = _axis_setup(o_key1, oy, d1, res, half)
            s2, tm2, td2 = _axis_setup(o_key2, oz, d2, res, half)
            # Indices relative to the mapped region from here on.
            i, j, k = o_key0 - kx0, o_key1 - ky0, o_key2 - kz0
            budget += int(u_in * length * inv) * 3
        else:
            # From far outside: start at the cell where the ray enters, with each axis's
            # next boundary measured from the origin as the walk would have found it.
            t_in = u_in * np.float64(length)
            i = _entry_index(ox, d0, t_in, inv, kx0, nx)
            j = _entry_index(oy, d1, t_in, inv, ky0, ny)
            k = _entry_index(oz, d2, t_in, inv, kz0, nz)
            s0, tm0, td0 = _axis_setup(i + kx0, ox, d0, res, half)
            s1, tm1, td1 = _axis_setup(j + ky0, oy, d1, res, half)
            s2, tm2, td2 = _axis_setup(k + kz0, oz, d2, res, half)
        # A ray from just outside the arena (rare: the sensor left it) is walked without
        # updates until it enters; the walk is the same, only the first cells are skipped.
        live = True
        while not (0 <= i < nx and 0 <= j < ny and 0 <= k < nz):
            budget -= 1
            if tm0 < tm1:
                if tm0 < tm2:
                    i += s0
                    tm0 += td0
                else:
                    k += s2
                    tm2 += td2
            elif tm1 < tm2:
                j += s1
                tm1 += td1
            else:
                k += s2
                tm2 += td2
            if budget <= 0 or (i == ei and j == ej and k == ek) or min(tm0, tm1, tm2) > length:
                live = False
                break
        if not live:
            continue
        # Inside the arena every step moves one axis, so only that axis can leave it; the arena
        # is convex, so a ray that left it never comes back.
        cell = (i * ny + j) * nz + k
        stride0, stride1 = s0 * ny * nz, s1 * nz
        # Label changes along the ray are summed per parent before they go up the tree:
        # consecutive cells mostly share their parents.
        pend_parent, pend_i, pend_j, pend_k, pend_delta = -1, 0, 0, 0, 0
        while True:
            if not seen[cell >> 3] & (1 << (cell & 7)):
                seen[cell >> 3] |= 1 << (cell & 7)
                n_free += 1
                old = flat_lo[cell]
                delta = 0
                if old > l_min:
                    value = max(old + l_miss, l_min)
                    flat_lo[cell] = value
                    if old >= l_occ and value < l_occ:
                        delta = -(1 << _OCC_SHIFT)
                elif math.isnan(old):
                    value = max(l_miss, l_min)
                    flat_lo[cell] = value
                    delta = 1 + (int(value >= l_occ) << _OCC_SHIFT)
                if delta != 0:
                    parent = ((i >> 1) * ny + (j >> 1)) * nz + (k >> 1)
                    if parent != pend_parent:
                        if pend_delta != 0:
                            _propagate(pend_i, pend_j, pend_k, pend_delta, counts, offsets, dims)
                        pend_parent, pend_i, pend_j, pend_k, pend_delta = parent, i, j, k, 0
                    pend_delta += delta
            budget -= 1
            if budget <= 0:
                break
            if tm0 < tm1:
                if tm0 < tm2:
                    i += s0
                    tm0 += td0
                    cell += stride0
                    if not 0 <= i < nx:
                        break
                else:
                    k += s2
                    tm2 += td2
                    cell += s2
                    if not 0 <= k < nz:
                        break
            elif tm1 < tm2:
                j += s1
                tm1 += td1
                cell += stride1
                if not 0 <= j < ny:
                    break
            else:
                k += s2
                tm2 += td2
                cell += s2
                if not 0 <= k < nz:
                    break
            if i == ei and j == ej and k == ek:
                break
            if min(tm0, tm1, tm2) > length:
                break
        if pend_delta != 0:
            _propagate(pend_i, pend_j, pend_k, pend_delta, counts, offsets, dims)
    stats[_ST_FREE] += n_free


@inline_kernel
def _in_region(
    x: np.float32, y: np.float32, z: np.float32, inv: float, key_lo: np.ndarray, dims: np.ndarray
) -> bool:
    """Whether a point's cell lies in the mapped region, decided without an integer key.

    ``key_lo <= floor(inv * x) < key_lo + n`` holds exactly when ``key_lo <= inv * x <
    key_lo + n``; comparing the floats keeps far points from overflowing the int64 key.
    """
    return (
        key_lo[0] <= inv * x < key_lo[0] + dims[0, 0]
        and key_lo[1] <= inv * y < key_lo[1] + dims[0, 1]
        and key_lo[2] <= inv * z < key_lo[2] + dims[0, 2]
    )


@inline_kernel
def _segment_entry(
    ox: np.float32, oy: np.float32, oz: np.float32, dx: np.float32, dy: np.float32,
    dz: np.float32, box: np.ndarray,
) -> float:  # fmt: skip
    """Where the segment ``o + u d``, ``u`` in [0, 1], enters the box (2.0: it misses it)."""
    u0, u1 = 0.0, 1.0
    for a in range(3):
        o = np.float64((ox, oy, oz)[a])
        d = np.float64((dx, dy, dz)[a])
        lo, hi = box[a, 0], box[a, 1]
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
    points: np.ndarray, inv: float, key_lo: np.ndarray, lo: np.ndarray, l_occ: np.float32,
    out: np.ndarray,
) -> None:  # fmt: skip
    nx, ny, nz = lo.shape
    for p in range(points.shape[0]):
        x, y, z = points[p, 0], points[p, 1], points[p, 2]
        out[p] = -1
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            continue
        # Compared before the floor, so that no far point overflows the integer key.
        if (
            key_lo[0] <= x * inv < key_lo[0] + nx
            and key_lo[1] <= y * inv < key_lo[1] + ny
            and key_lo[2] <= z * inv < key_lo[2] + nz
        ):
            i = math.floor(x * inv) - key_lo[0]
            j = math.floor(y * inv) - key_lo[1]
            k = math.floor(z * inv) - key_lo[2]
            v = lo[i, j, k]
            if not math.isnan(v):
                out[p] = 1 if v >= l_occ else 0


@inline_kernel
def _scan_leaves(
    x0: int, x1: int, y0: int, y1: int, z0: int, z1: int, lo: np.ndarray, l_occ: np.float32
) -> tuple[int, int]:
    """(occupied, known) leaves of the inclusive index block, read one by one."""
    n_occ = 0
    n_known = 0
    for i in range(x0, x1 + 1):
        for j in range(y0, y1 + 1):
            row = lo[i, j]
            # Branch-free so the compiler can vectorise the contiguous z run; NaN (unknown)
            # compares false both ways.
            for k in range(z0, z1 + 1):
                v = row[k]
                n_known += v == v
                n_occ += v >= l_occ
    return n_occ, n_known


@kernel
def _box_kernel(
    a0: int, a1: int, a2: int, b0: int, b1: int, b2: int, lo: np.ndarray, l_occ: np.float32,
    counts: np.ndarray, offsets: np.ndarray, dims: np.ndarray, stop_early: bool,
) -> tuple[int, int, int]:  # fmt: skip
    """(occupied, known, cells) of the leaves within the inclusive index box [a, b].

    Only leaves inside the mapped region are counted. Small boxes are read leaf by leaf. For
    larger ones the walk starts at the level whose nodes are as large as the box (at most two
    per axis overlap it), takes each node that lies wholly inside from its counts, and reads
    the partial nodes of the lowest levels leaf by leaf, which is cheaper than descending
    into them. With ``stop_early`` the walk ends at the first occupied or unknown leaf.
    """
    nx, ny, nz = dims[0, 0], dims[0, 1], dims[0, 2]
    ax, ay, az = max(a0, 0), max(a1, 0), max(a2, 0)
    bx, by, bz = min(b0, nx - 1), min(b1, ny - 1), min(b2, nz - 1)
    if ax > bx or ay > by or az > bz:
        return 0, 0, 0
    n_cells = (bx - ax + 1) * (by - ay + 1) * (bz - az + 1)
    if n_cells <= _DIRECT_CELLS:
        n_occ, n_known = _scan_leaves(ax, bx, ay, by, az, bz, lo, l_occ)
        return n_occ, n_known, n_cells
    extent = max(bx - ax, by - ay, bz - az) + 1
    top = 0
    while (1 << top) < extent and top < dims.shape[0] - 1:
        top += 1
    stack = np.empty((8 * (top + 2), 4), dtype=np.int64)
    sp = 0
    for i in range(ax >> top, (bx >> top) + 1):
        for j in range(ay >> top, (by >> top) + 1):
            for k in range(az >> top, (bz >> top) + 1):
                stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3] = top, i, j, k
                sp += 1
    n_occ = 0
    n_known = 0
    n_seen = 0
    while sp > 0:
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
        if (
            lev > 0
            and cx0 == x0
            and cx1 == x1
            and cy0 == y0
            and cy1 == y1
            and cz0 == z0
            and cz1 == z1
        ):
            word = counts[offsets[lev] + (i * dims[lev, 1] + j) * dims[lev, 2] + k]
            n_occ += word >> _OCC_SHIFT
            n_known += word & _KNOWN_MASK
        elif lev <= _SCAN_LEVEL:
            d_occ, d_known = _scan_leaves(cx0, cx1, cy0, cy1, cz0, cz1, lo, l_occ)
            n_occ += d_occ
            n_known += d_known
        else:
            cl = lev - 1
            for di in range(2):
                for dj in range(2):
                    for dk in range(2):
                        ci, cj, ck = 2 * i + di, 2 * j + dj, 2 * k + dk
                        if (ci << cl) < nx and (cj << cl) < ny and (ck << cl) < nz:
                            stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3] = cl, ci, cj, ck
                            sp += 1
            continue
        n_seen += size
        if stop_early and (n_occ > 0 or n_known < n_seen):
            return n_occ, n_known, n_seen
    return n_occ, n_known, n_cells


@kernel
def _window_kernel(
    center: np.ndarray, level: int, lo: np.ndarray, l_occ: np.float32, counts: np.ndarray,
    offsets: np.ndarray, dims: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    wx, wy, wz = out.shape
    nx, ny, nz = dims[level, 0], dims[level, 1], dims[level, 2]
    full = 1 << (3 * level)
    for a in range(wx):
        i = center[0] + a - wx // 2
        for b in range(wy):
            j = center[1] + b - wy // 2
            for c in range(wz):
                k = center[2] + c - wz // 2
                label = -1
                if 0 <= i < nx and 0 <= j < ny and 0 <= k < nz:
                    if level == 0:
                        v = lo[i, j, k]
                        if not math.isnan(v):
                            label = 1 if v >= l_occ else 0
                    else:
                        word = counts[offsets[level] + (i * ny + j) * nz + k]
                        if (word >> _OCC_SHIFT) > 0:
                            label = 1
                        elif (word & _KNOWN_MASK) == full:
                            label = 0
                out[a, b, c] = label


class OctreeMap(OccupancyMap):
    """The compiled pointerless occupancy octree (backend ``"octree"``, the default).

    Args:
        bounds: The arena, an ``AABB`` or ``(lo, hi)``.
        resolution: Leaf cell size, m.
        model: Occupancy update model (OctoMap's defaults).

    >>> m = OctreeMap(((0, 0, 0), (4, 4, 2)), resolution=0.1)
    >>> m.classify_box((1, 1, 0.5), (2, 2, 1.5)).unknown  # a new map knows nothing
    1000
    >>> stats = m.insert_points((0.55, 0.55, 1.05), [(3.05, 0.55, 1.05)])
    >>> stats.occupied_updates, stats.free_updates
    (1, 25)
    >>> m.label_at((3.0, 0.5, 1.0)).name, m.label_at((2.0, 0.5, 1.0)).name
    ('OCCUPIED', 'FREE')
    """

    backend = "octree"

    def __init__(
        self,
        bounds: AABB | Sequence[Sequence[float]],
        resolution: float = 0.1,
        model: SensorModel | None = None,
    ) -> None:
        super().__init__(bounds, resolution, model)
        levels = [np.array(self.shape, dtype=np.int64)]
        while np.any(levels[-1] > 1):
            levels.append((levels[-1] + 1) // 2)
        self._dims = np.array(levels, dtype=np.int64)
        sizes = [0] + [int(np.prod(d)) for d in levels[1:]]
        self._offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self._offsets[0] = 0
        total = int(sum(sizes))
        self._log_odds = np.empty(self.shape, dtype=np.float32)
        # One bit per leaf: updated in the current scan (cleared before each scan).
        self._seen = np.zeros((self.num_cells + 7) // 8, dtype=np.uint8)
        self._counts = np.zeros(max(total, 1), dtype=np.int64)

        m = self.model
        self._consts = tuple(
            np.float32(v) for v in (m.log_hit, m.log_miss, m.log_min, m.log_max, m.log_occupancy)
        )
        self.reset()

    @property
    def levels(self) -> int:
        """Levels of the octree, the leaf level included."""
        return int(self._dims.shape[0])

    @property
    def log_odds(self) -> np.ndarray:
        """Read-only view of the leaf log-odds, shape ``self.shape``; NaN where unknown."""
        view = self._log_odds.view()
        view.setflags(write=False)
        return view

    def reset(self) -> None:
        """Forget everything: the map becomes all unknown."""
        self._log_odds.fill(np.nan)
        self._counts.fill(0)
        self.scans = 0

    def _insert(self, cloud: PointCloud) -> InsertStats:
        stats = np.zeros(5, dtype=np.int64)
        self._seen.fill(0)
        l_hit, l_miss, l_min, l_max, l_occ = self._consts
        _insert_kernel(
            cloud.origin, cloud.points, cloud.hit, cloud.max_range, self.resolution,
            self.key_lo, self._log_odds, self._seen,
            l_hit, l_miss, l_min, l_max, l_occ, self._counts, self._offsets,
            self._dims, stats,
        )  # fmt: skip
        return InsertStats(
            rays=len(cloud),
            hits=int(stats[_ST_HITS]),
            occupied_updates=int(stats[_ST_OCC]),
            free_updates=int(stats[_ST_FREE]),
            dropped_nonfinite=int(stats[_ST_NONFINITE]),
            out_of_arena=int(stats[_ST_OUTSIDE]),
        )

    def labels_at(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N,) int8 labels (see ``Label``) of the cells holding the points."""
        pts = as_points(points)
        out = np.empty(pts.shape[0], dtype=np.int8)
        _labels_kernel(
            pts, 1.0 / self.resolution, self.key_lo, self._log_odds, self._consts[4], out
        )
        return out

    def log_odds_at(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N,) float32 log-odds of the cells holding the points; NaN where unknown."""
        idx = self.cell_index(points)
        inside = np.all((idx >= 0) & (idx < np.asarray(self.shape)), axis=1)
        out = np.full(idx.shape[0], np.nan, dtype=np.float32)
        i = idx[inside]
        out[inside] = self._log_odds[i[:, 0], i[:, 1], i[:, 2]]
        return out

    def _box(self, lo: Point, hi: Point, stop_early: bool) -> BoxCounts:
        a, b = self._box_index_range(lo, hi)
        total = (b[0] - a[0] + 1) * (b[1] - a[1] + 1) * (b[2] - a[2] + 1)
        n_occ, n_known, _ = _box_kernel(
            a[0], a[1], a[2], b[0], b[1], b[2], self._log_odds, self._consts[4], self._counts,
            self._offsets, self._dims, stop_early,
        )  # fmt: skip
        # After an early stop the counts are partial, but they still say "not clear".
        return BoxCounts(
            occupied=int(n_occ), unknown=total - int(n_known), free=int(n_known - n_occ)
        )

    def classify_box(self, lo: Point, hi: Point) -> BoxCounts:
        """Count the leaf cells that the closed box ``[lo, hi]`` touches, by label."""
        return self._box(lo, hi, stop_early=False)

    def box_is_clear(self, lo: Point, hi: Point) -> bool:
        """Whether every cell the box touches is known free (stops at the first that is not)."""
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
            leaf >> lev, lev, self._log_odds, self._consts[4], self._counts,
            self._offsets, self._dims, out,
        )  # fmt: skip
        return out

    def known_cells(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices (K, 3) and float32 log-odds (K,) of every known leaf cell."""
        idx = np.argwhere(~np.isnan(self._log_odds))
        return idx, self._log_odds[idx[:, 0], idx[:, 1], idx[:, 2]]

    def memory_bytes(self) -> int:
        """Memory the map's storage takes, bytes."""
        arrays = (self._log_odds, self._seen, self._counts, self._dims, self._offsets)
        return int(sum(a.nbytes for a in arrays))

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
