"""The default map against OctoMap for scans taken from outside the mapped region.

From outside, the default backend clips each ray to the region and carries the walk to it;
OctoMap walks every ray from its origin (``computeRayKeys``). The two must leave the same
cells with the same log-odds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_nav_env.mapping import make_map
from uav_nav_env.mapping.compare import compare_maps
from uav_nav_env.sensors.pointcloud import PointCloud

pytest.importorskip("octomap")


def _both(bounds, resolution, origin, points, hit=None, max_range=math.inf):
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    hit = np.ones(len(points), dtype=bool) if hit is None else np.asarray(hit, dtype=bool)
    cloud = PointCloud(np.asarray(origin, dtype=np.float64), points, hit, max_range)
    maps = []
    for backend in ("octree", "octomap"):
        m = make_map(bounds, resolution, backend)
        m.insert(cloud)
        maps.append(m)
    return maps


def _assert_same(ours, ref):
    agreement = compare_maps(ours, ref)
    assert agreement.agreement == 1.0, agreement
    (ia, va), (ib, vb) = ours.known_cells(), ref.known_cells()
    oa = np.lexsort(ia.T[::-1])
    ob = np.lexsort(ib.T[::-1])
    np.testing.assert_array_equal(ia[oa], ib[ob])
    np.testing.assert_array_equal(np.asarray(va, np.float32)[oa], np.asarray(vb, np.float32)[ob])
    return agreement


def test_a_ray_ending_just_inside_a_face_is_not_clipped_away():
    ours, ref = _both(
        ((-4.46, -3.09, -0.65), (-0.69, -2.29, 2.0500000000000003)),
        0.2,
        (1.672993280961875, -2.4501945667754264, 1.8921048977591242),
        [(-0.6000000000000001, -3.2, -0.6000000000000001)],
    )
    agreement = _assert_same(ours, ref)
    assert agreement.known_cells >= 1  # the cell [28, 0, 12] is free in both


def test_the_walk_in_stops_at_an_end_cell_outside_the_region():
    origin = (32.43390274352005, -20.392728424064668, 5.67123187144686)
    ours, ref = _both(((-2, -2, -1), (2, 2, 2)), 0.2, origin, [(0.8, -1.2, 2.0)])
    _assert_same(ours, ref)
    # Key (4, -7, 9), below the end cell (4, -7, 10) outside the region: OctoMap stops there.
    assert ours.labels_at([(0.9, -1.3, 1.9)]).tolist() == [-1]


def test_a_ray_from_far_outside_breaks_ties_as_the_walk_from_its_origin():
    ours, ref = _both(((-1, -1, -1), (1, 1, 1)), 0.1, (-3000.0, 0.05, 0.05), [(0.5, 0.5, 0.5)])
    agreement = _assert_same(ours, ref)
    assert agreement.known_cells > 5


def test_random_scans_from_outside_random_arenas_match_octomap():
    rng = np.random.default_rng(20261218)
    known = 0
    for _ in range(40):
        res = float(rng.choice([0.1, 0.2, 0.25]))
        lo = rng.uniform(-6.0, -0.5, 3)
        hi = lo + rng.uniform(0.6, 1.6, 3)
        bounds = (tuple(lo), tuple(hi))
        # An origin 0.5 to 20 m outside the arena, in a random direction from its centre.
        centre = (lo + hi) / 2
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        # Distance along d from the centre to the arena's surface, then beyond it.
        with np.errstate(divide="ignore"):
            exit_t = np.min(np.abs((hi - lo) / 2 / d))
        origin = centre + d * (exit_t + rng.uniform(0.5, 20.0))
        n = 40
        # Points on the grid, on cell faces, in and around the arena; some beyond it.
        pts = np.round(rng.uniform(lo - 0.5, hi + 0.5, (n, 3)) / res) * res
        jitter = rng.random(n) < 0.4
        pts[jitter] += rng.uniform(-res, res, (int(jitter.sum()), 3))
        hit = rng.random(n) < 0.7
        max_range = float(rng.uniform(5.0, 30.0))
        ours, ref = _both(bounds, res, origin, pts, hit, max_range)
        known += _assert_same(ours, ref).known_cells
    assert known > 400
