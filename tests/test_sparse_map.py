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

from uav_nav_env.mapping import make_map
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
                    free += 1
                    old = self.lo[idx]
                    if math.isnan(old):
                        self.lo[idx] = max(self.miss, self.l_min)
                    elif old > self.l_min:
                        self.lo[idx] = max(old + self.miss, self.l_min)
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
