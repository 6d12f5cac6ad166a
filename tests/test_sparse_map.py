"""The default backend against a plain dense reference of OctoMap's scan rules, cell for cell.

``DenseReference`` keeps one float32 log-odds per leaf over the mapped region (NaN unknown) and
applies a scan as OctoMap's ``insertPointCloud`` does, written out in Python with the same
float32 arithmetic: the occupied end cells first, then every ray's cells by ``computeRayKeys``
(origin cell in, end cell out), each cell updated at most once per scan. The compiled map
must hold exactly the same log-odds after every scan, whatever its storage.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_nav_env.mapping import OctreeMap, make_map
from uav_nav_env.sensors import PointCloud

F32 = np.float32


class DenseReference:
    """A dense log-odds grid over a map's mapped region, updated scan by scan in Python."""

    def __init__(self, m) -> None:
        self.res = m.resolution
        self.key_lo = [int(v) for v in m.key_lo]
        self.shape = m.shape
        self.lo = np.full(m.shape, np.nan, dtype=np.float32)
        mod = m.model
        self.hit, self.miss, self.l_min, self.l_max, self.l_occ = (
            F32(v) for v in (mod.log_hit, mod.log_miss, mod.log_min, mod.log_max, mod.log_occupancy)
        )

    def _index(self, key: tuple[int, int, int]) -> tuple[int, int, int] | None:
        idx = tuple(k - lo for k, lo in zip(key, self.key_lo, strict=True))
        if all(0 <= v < n for v, n in zip(idx, self.shape, strict=True)):
            return idx  # type: ignore[return-value]
        return None

    def _key(self, p) -> tuple[int, int, int]:
        inv = 1.0 / self.res
        return tuple(math.floor(inv * float(v)) for v in p)  # type: ignore[return-value]

    def _ray_keys(self, o, e) -> list[tuple[int, int, int]]:
        """OctoMap's ``computeRayKeys``: the cells from o's to e's, o's in, e's out."""
        res = self.res
        key_o, key_e = self._key(o), self._key(e)
        if key_o == key_e:
            return []
        d = [e[a] - o[a] for a in range(3)]
        length = F32(math.sqrt(float(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])))
        direction = [d[a] / length for a in range(3)]
        half = F32(0.5 * res)
        key = list(key_o)
        step, t_max, t_delta = [0] * 3, [math.inf] * 3, [math.inf] * 3
        for a in range(3):
            if direction[a] > 0:
                step[a] = 1
            elif direction[a] < 0:
                step[a] = -1
            else:
                continue
            border = (key[a] + 0.5) * res + float(F32(step[a] * half))
            t_max[a] = (border - float(o[a])) / float(direction[a])
            t_delta[a] = res / abs(float(direction[a]))
        keys = [tuple(key)]
        while True:
            if t_max[0] < t_max[1]:
                a = 0 if t_max[0] < t_max[2] else 2
            else:
                a = 1 if t_max[1] < t_max[2] else 2
            key[a] += step[a]
            t_max[a] += t_delta[a]
            if tuple(key) == key_e or min(t_max) > float(length):
                return keys  # type: ignore[return-value]
            keys.append(tuple(key))

    def insert(self, cloud: PointCloud) -> tuple[int, int, int, int, int]:
        """Apply one scan; (hits, occupied updates, free updates, dropped, out of arena)."""
        seen: set[tuple[int, int, int]] = set()
        o = [F32(v) for v in cloud.origin]
        f_range = F32(cloud.max_range)
        hits = occ = free = dropped = outside = 0
        ends = []
        with np.errstate(over="ignore", invalid="ignore"):
            for p, is_hit in zip(cloud.points, cloud.hit, strict=True):
                r = [float(p[a]) - float(cloud.origin[a]) for a in range(3)]
                length64 = math.sqrt((r[0] * r[0] + r[1] * r[1]) + r[2] * r[2])
                if not is_hit and math.isfinite(cloud.max_range) and length64 > 0.0:
                    # A no-return clears up to the range wherever its point lies: drawn out
                    # past it (at least twice as far), then cut as any ray beyond the range.
                    s = max(2.0, 2.0 * cloud.max_range / length64)
                    p = [float(cloud.origin[a]) + r[a] * s for a in range(3)]
                e = [F32(v) for v in p]
                if not all(math.isfinite(v) for v in e):
                    dropped += 1
                    continue
                d = [e[a] - o[a] for a in range(3)]
                length = F32(math.sqrt(float(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])))
                assert math.isfinite(length), "the reference takes no points beyond float32 squares"
                if float(length) > cloud.max_range:
                    e = [o[a] + d[a] / length * f_range for a in range(3)]
                elif is_hit:
                    idx = self._index(self._key(e))
                    if idx is None:
                        outside += 1
                    else:
                        hits += 1
                        if idx not in seen:
                            seen.add(idx)
                            occ += 1
                            old = self.lo[idx]
                            value = (F32(0.0) if math.isnan(old) else old) + self.hit
                            self.lo[idx] = min(max(value, self.l_min), self.l_max)
                ends.append(e)
            for e in ends:
                for key in self._ray_keys(o, e):
                    idx = self._index(key)
                    if idx is None or idx in seen:
                        continue
                    seen.add(idx)
                    old = self.lo[idx]
                    # A cell at the free clamp is left as it is (and not counted).
                    if math.isnan(old):
                        self.lo[idx] = max(self.miss, self.l_min)
                        free += 1
                    elif old > self.l_min:
                        self.lo[idx] = max(old + self.miss, self.l_min)
                        free += 1
        return hits, occ, free, dropped, outside


def dense_log_odds(m) -> np.ndarray:
    """The map's leaves as a dense grid, NaN where unknown, from ``known_cells``."""
    out = np.full(m.shape, np.nan, dtype=np.float32)
    idx, values = m.known_cells()
    out[idx[:, 0], idx[:, 1], idx[:, 2]] = values
    return out


def random_cloud(rng: np.random.Generator, lo, hi, outside: float) -> PointCloud:
    """A scan from a random origin (up to ``outside`` m beyond the arena): hits near and far,
    no-return rays, rays past the maximum range and a few non-finite points."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    origin = rng.uniform(lo - outside, hi + outside)
    n = 400
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    points = origin + directions * rng.uniform(0.0, 9.0, size=(n, 1))
    points[rng.random(n) < 0.03] = np.nan
    points[rng.random(n) < 0.02, rng.integers(0, 3)] = np.inf
    hit = rng.random(n) < 0.8
    max_range = float(rng.choice([4.0, 6.5, math.inf]))
    return PointCloud(origin, points, hit, max_range)


@pytest.mark.parametrize(
    ("arena", "res", "outside"),
    [
        (((-1.3, 0.2, -0.4), (5.1, 3.3, 2.6)), 0.1, 0.0),
        (((-1.3, 0.2, -0.4), (5.1, 3.3, 2.6)), 0.1, 3.0),
        (((0.0, 0.0, 0.0), (13.0, 7.0, 3.0)), 0.25, 2.0),
    ],
)
def test_scans_give_the_dense_references_log_odds(arena, res, outside):
    rng = np.random.default_rng(int(res * 100 + outside))
    m = make_map(arena, res)
    ref = DenseReference(m)
    for _ in range(12):
        cloud = random_cloud(rng, *arena, outside)
        stats = m.insert(cloud)
        want = ref.insert(cloud)
        got = (stats.hits, stats.occupied_updates, stats.free_updates,
               stats.dropped_nonfinite, stats.out_of_arena)  # fmt: skip
        assert got == want
        np.testing.assert_array_equal(dense_log_odds(m), ref.lo)
    assert np.sum(~np.isnan(ref.lo)) > 2000
    assert np.sum(ref.lo >= ref.l_occ) > 100


def labels_of(lo: np.ndarray, l_occ: float) -> np.ndarray:
    """Dense labels (-1 unknown, 0 free, 1 occupied) of dense log-odds."""
    out = np.full(lo.shape, -1, dtype=np.int8)
    known = ~np.isnan(lo)
    out[known] = lo[known] >= l_occ
    return out


def scanned_pair(seed: int = 3, **kwargs):
    """An octree map and its dense reference after a few random scans."""
    arena = ((-1.3, 0.2, -0.4), (5.1, 3.3, 2.6))
    rng = np.random.default_rng(seed)
    m = OctreeMap(arena, 0.1, **kwargs)
    ref = DenseReference(m)
    for _ in range(8):
        cloud = random_cloud(rng, *arena, 1.0)
        m.insert(cloud)
        ref.insert(cloud)
    return m, ref


def test_queries_read_bricks_never_written_as_unknown():
    """Boxes (leaf by leaf and through the tree) and windows at every level against the dense
    reference's labels, cells beyond the region and in bricks no scan wrote unknown."""
    m, ref = scanned_pair()
    labels = labels_of(ref.lo, ref.l_occ)
    padded = np.pad(labels, 40, constant_values=-1)  # beyond the region: unknown
    assert m.bricks < np.prod([-(-n // 8) for n in m.shape])  # some bricks never written
    rng = np.random.default_rng(4)
    for _ in range(60):
        c = rng.uniform((-2.0, -1.0, -1.0), (6.0, 4.0, 3.0))
        h = rng.uniform(0.0, 2.5, size=3)
        a, b = (np.asarray(v) for v in m._box_index_range(c - h, c + h))
        block = padded[a[0] + 40 : b[0] + 41, a[1] + 40 : b[1] + 41, a[2] + 40 : b[2] + 41]
        got = m.classify_box(c - h, c + h)
        want = (int(np.sum(block == 1)), int(np.sum(block == -1)), int(np.sum(block == 0)))
        assert (got.occupied, got.unknown, got.free) == want
        assert m.box_is_clear(c - h, c + h) == (want[0] == 0 and want[1] == 0)
    for level in range(5):
        n = 1 << level
        for center in [(2.0, 1.7, 1.0), (-1.2, 0.3, -0.3), (5.0, 3.2, 2.5)]:
            shape = (9, 7, 5)
            got = m.window(center, shape, level)
            node = m.cell_index([center])[0] >> level
            for idx in np.ndindex(*shape):
                first = (node + np.array(idx) - np.array(shape) // 2) * n + 40
                if np.any(first < 0) or np.any(first + n > np.array(padded.shape)):
                    want = -1
                else:
                    cells = padded[first[0] : first[0] + n, first[1] : first[1] + n,
                                   first[2] : first[2] + n]  # fmt: skip
                    want = 1 if np.any(cells == 1) else 0 if np.all(cells == 0) else -1
                assert got[idx] == want, (level, center, idx)


def test_a_pool_that_grows_mid_scan_gives_the_same_map():
    small, ref = scanned_pair(initial_bricks=1)
    large, _ = scanned_pair(initial_bricks=100_000)
    assert small.bricks == large.bricks > 100
    np.testing.assert_array_equal(dense_log_odds(small), ref.lo)
    np.testing.assert_array_equal(dense_log_odds(small), dense_log_odds(large))
    for level in range(5):
        np.testing.assert_array_equal(
            small.window((2, 1.7, 1), (41, 41, 31), level),
            large.window((2, 1.7, 1), (41, 41, 31), level),
        )
    assert small.classify_box((-1, 0, 0), (5, 3, 2)) == large.classify_box((-1, 0, 0), (5, 3, 2))
    # One scan that needs many bricks at once, from a pool of one: the same statistics.
    rng = np.random.default_rng(9)
    cloud = random_cloud(rng, (0.0, 0.0, 0.0), (4.0, 3.0, 2.0), 0.0)
    a = OctreeMap(((-1.3, 0.2, -0.4), (5.1, 3.3, 2.6)), 0.1, initial_bricks=1)
    b = OctreeMap(((-1.3, 0.2, -0.4), (5.1, 3.3, 2.6)), 0.1)
    assert a.insert(cloud) == b.insert(cloud)
    np.testing.assert_array_equal(dense_log_odds(a), dense_log_odds(b))


BIG_ARENA = ((0.0, 0.0, 0.0), (200.0, 200.0, 30.0))


def test_a_large_arena_takes_memory_for_what_was_seen():
    m = OctreeMap(BIG_ARENA, 0.1)
    dense = m.num_cells * (4 + 8 / 7 + 1 / 8)  # a dense leaf level, its counts and scan bits
    assert m.num_cells == 1_200_000_000 and m.memory_bytes() < 0.01 * dense
    rng = np.random.default_rng(0)
    for x in np.arange(10.0, 30.0, 2.0):  # a 20 m path, a scan of 3072 rays to 8 m every 2 m
        origin = np.array([x, 100.0, 2.0])
        directions = rng.normal(size=(3072, 3))
        directions /= np.linalg.norm(directions, axis=1)[:, None]
        points = origin + directions * rng.uniform(1.0, 10.0, size=(3072, 1))
        m.insert(PointCloud(origin, points, np.ones(3072, dtype=bool), 8.0))
    assert m.bricks > 1000
    assert m.memory_bytes() < 0.01 * dense
    idx, _ = m.known_cells()
    assert len(idx) > 100_000
    assert m.label_at((20.0, 100.0, 2.0)).name == "FREE"
    assert m.label_at((150.0, 150.0, 10.0)).name == "UNKNOWN"
    with pytest.raises(ValueError, match=r"dense copy .* read known_cells\(\) instead"):
        m.log_odds  # noqa: B018


def test_the_memory_cap_is_checked_when_made_and_when_the_pool_grows():
    refused = r"fixed tables .* more than max_memory_bytes=100000 \(0\.09537 MiB\) allows"
    with pytest.raises(ValueError, match=refused + r" with one brick; .* raise max_memory_bytes"):
        OctreeMap(BIG_ARENA, 0.1, max_memory_bytes=100_000)
    arena = ((0.0, 0.0, 0.0), (10.0, 10.0, 4.0))
    one, two = (OctreeMap(arena, 0.1, initial_bricks=n).memory_bytes() for n in (1, 2))
    per_brick = two - one  # 2 KiB of leaves, their counts and scan bits
    assert 2048 < per_brick < 2600
    m = OctreeMap(arena, 0.1, max_memory_bytes=one - per_brick + 20 * per_brick)
    assert m.memory_bytes() <= m.max_memory_bytes
    rng = np.random.default_rng(1)
    points = rng.uniform((0, 0, 0), (10, 10, 4), size=(500, 3))
    with pytest.raises(MemoryError, match=r"outgrow max_memory_bytes=\d+ .* it holds 20 bricks "
                       r"of 8 x 8 x 8 cells .* Raise the cap \(OctreeMap\(\.\.\., "
                       r"max_memory_bytes=\.\.\.\)\)"):  # fmt: skip
        m.insert_points((5.0, 5.0, 2.0), points)
    assert m.bricks == 20 and m.memory_bytes() <= m.max_memory_bytes
    # What was applied stays readable, every level agreeing with the leaves.
    labels = labels_of(dense_log_odds(m), float(np.float32(m.model.log_occupancy)))
    got = m.classify_box((0, 0, 0), (10, 10, 4))
    assert got.occupied == np.sum(labels == 1) > 0 and got.free == np.sum(labels == 0)
    coarse = m.window((5.0, 5.0, 2.0), (7, 7, 3), 4)  # nodes of 16 cells a side: all inside
    node = m.cell_index([(5.0, 5.0, 2.0)])[0] >> 4
    for idx in np.ndindex(*coarse.shape):
        first = (node + np.array(idx) - np.array(coarse.shape) // 2) * 16
        block = labels[first[0] : first[0] + 16, first[1] : first[1] + 16, first[2] : first[2] + 16]
        full = block.size == 16**3
        want = 1 if np.any(block == 1) else 0 if full and np.all(block == 0) else -1
        assert coarse[idx] == want, idx
    assert np.sum(coarse == 1) > 0


@pytest.mark.parametrize("cap", [0, -5, 2.5, True, "2G", None])
def test_a_bad_memory_cap_is_refused(cap):
    with pytest.raises(ValueError, match=r"max_memory_bytes must be a whole number of bytes >= 1"):
        OctreeMap(((0, 0, 0), (1, 1, 1)), 0.1, max_memory_bytes=cap)


def test_reset_recycles_the_bricks():
    m = OctreeMap(BIG_ARENA, 0.1)
    rng = np.random.default_rng(2)
    sizes = []
    for episode in range(6):
        m.reset()
        assert m.bricks == 0 and m.known_cells()[0].shape == (0, 3)
        assert m.classify_box((0, 0, 0), (200, 200, 30)).unknown == m.num_cells
        assert np.all(m.window((50.0, 100.0, 2.0), (9, 9, 9), 4) == -1)
        start = 20.0 + 30.0 * episode  # each episode maps another place
        for x in np.arange(start, start + 10.0, 2.5):
            origin = np.array([x, 100.0, 2.0])
            points = origin + rng.normal(size=(2000, 3)) * 3.0
            m.insert_points(origin, points, max_range=8.0)
        sizes.append(m.memory_bytes())
    assert m.bricks > 500
    assert max(sizes) == min(sizes[1:]) and max(sizes) < 1.5 * sizes[0]


def _clamping_cloud(rng: np.random.Generator, origin, n: int, jitter: float) -> PointCloud:
    """Rays from within ``jitter`` of ``origin``: random directions, axis-aligned ones and
    exact diagonals (from a cell's centre, ties of the walk), no-returns at the maximum range
    and hits on a wall at x = 2.85 m."""
    o = np.asarray(origin, dtype=float) + rng.uniform(-jitter, jitter, 3)
    d = rng.normal(size=(n, 3))
    special = np.array([[1, 0, 0], [0, -1, 0], [0, 0, 1], [1, 1, 0], [-1, 1, 0], [1, 1, 1],
                        [1, -1, -1], [0, 1, 1], [-1, 0, 0], [1, 0, 1]], dtype=float)  # fmt: skip
    d[: len(special)] = special
    d /= np.linalg.norm(d, axis=1)[:, None]
    length = rng.uniform(0.5, 3.0, n)
    with np.errstate(divide="ignore"):
        to_wall = np.where(d[:, 0] > 0, (2.85 - o[0]) / d[:, 0], np.inf)
    hit = to_wall < length
    length = np.where(hit, to_wall, length)
    points = o + d * length[:, None]
    # The special rays point along the axes and diagonals, so that from a cell's centre on a
    # binary-exact grid their boundary distances tie (as no-returns they clear up to the
    # range, 2.5 m, cut from a point drawn out past it, as every no-return is).
    points[: len(special)] = o + special * 1.25
    hit[: len(special)] = False
    return PointCloud(o, points, hit, 2.5)


@pytest.mark.parametrize(("res", "rays"), [(0.1, 1000), (0.25, 1500)])
def test_bricks_at_the_free_clamp_are_crossed_without_changing_anything(res, rays):
    """Scans from almost the same place clamp the space around it free, and most rays then
    cross whole bricks without visiting their cells: the map, cell for cell, and every
    scan's figures stay the dense reference's, which visits every cell."""
    arena = ((-0.3, -2.1, -1.7), (4.4, 2.3, 2.2))
    rng = np.random.default_rng(int(res * 10))
    m = make_map(arena, res)
    ref = DenseReference(m)
    skipped = []
    centre = (np.floor(np.array([0.6, 0.85, 1.1]) / res) + 0.5) * res
    for scan in range(25):
        # Every third scan from a cell's centre exactly: there, at 0.25 m, the diagonal rays
        # cross the boundaries of two or three axes at once.
        cloud = _clamping_cloud(rng, centre, rays, 0.0 if scan % 3 == 2 else 0.02)
        stats = m.insert(cloud)
        want = ref.insert(cloud)
        got = (stats.hits, stats.occupied_updates, stats.free_updates,
               stats.dropped_nonfinite, stats.out_of_arena)  # fmt: skip
        assert got == want, scan
        np.testing.assert_array_equal(dense_log_odds(m), ref.lo, err_msg=f"scan {scan}")
        skipped.append(m.skipped_runs)
    # Then, from the cell's centre, every diagonal and axis ray out through the clamped bricks
    # into space not yet seen, where a cell the walk visits wrongly shows.
    dirs = np.array([(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)
                     if (a, b, c) != (0, 0, 0)], dtype=float)  # fmt: skip
    cloud = PointCloud(centre, centre + dirs * 2.5, np.zeros(len(dirs), bool), math.inf)
    before = m.skipped_runs
    assert m.insert(cloud).free_updates == ref.insert(cloud)[2]
    np.testing.assert_array_equal(dense_log_odds(m), ref.lo)
    assert m.skipped_runs - before >= 20
    assert skipped[3] == 0  # five free updates clamp a cell: nothing to skip before the fifth scan
    assert skipped[-1] - skipped[-2] > 100  # later scans cross clamped bricks by the hundred
    assert np.sum(ref.lo == ref.l_min) > 2000 and np.sum(ref.lo >= ref.l_occ) > 20
    m.reset()
    assert m.skipped_runs == 0


def _walk_to_exit(tm, td, s, c):
    """The free-space walk's own steps until an axis's countdown runs out (the kernel's
    branches, in Python): steps per axis, the axis that left, its distance."""
    tm, c, m = list(tm), list(c), [0, 0, 0]
    while True:
        # The kernel's branches: the nearest boundary, axis 2 before 1 before 0 on a tie.
        a = (0 if tm[0] < tm[2] else 2) if tm[0] < tm[1] else (1 if tm[1] < tm[2] else 2)
        t = tm[a]
        tm[a] += td[a]
        m[a] += 1
        c[a] -= 1
        if c[a] == 0:
            return (*m, a, t, *tm)


def test_crossing_a_clamped_brick_lands_where_the_walk_does():
    """The skip's arithmetic against the walk step by step: random rays from random places in
    a brick, exact ties (a binary grid, a cell's centre, diagonals), axes the ray keeps."""
    from uav_nav_env.mapping.octree import _clamped_crossing

    rng = np.random.default_rng(7)
    ties = 0
    for trial in range(4000):
        res = 0.25
        if trial % 2:
            d = rng.choice([-1.0, 0.0, 1.0], size=3)
            if not d.any():
                d[rng.integers(3)] = 1.0
            o = (rng.integers(0, 8, 3) + 0.5) * res  # a cell's centre: boundaries tie
        else:
            d = rng.normal(size=3)
            d[rng.random(3) < 0.1] = 0.0
            if not d.any():
                d[0] = 1.0
            o = rng.uniform(0.0, 8 * res, 3)
        d = d / np.linalg.norm(d)
        s, tm, td, c = [0] * 3, [math.inf] * 3, [math.inf] * 3, [0] * 3
        for a in range(3):
            key = math.floor(o[a] / res)
            if d[a] != 0.0:
                s[a] = 1 if d[a] > 0 else -1
                tm[a] = ((key + 0.5) * res + s[a] * 0.5 * res - o[a]) / d[a]
                td[a] = res / abs(d[a])
                c[a] = 8 - key if s[a] > 0 else key + 1
            else:
                c[a] = 99  # never runs out
        want = _walk_to_exit(tm, td, s, c)
        got = _clamped_crossing(*tm, *td, *s, *c)
        assert tuple(got) == want, (o, d, c)
        ties += len({tm[a] for a in range(3) if s[a]}) < sum(1 for a in range(3) if s[a])
    assert ties > 500  # the tie rules were exercised
