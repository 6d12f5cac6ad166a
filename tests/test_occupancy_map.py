"""Occupancy map semantics on hand-made scans, for both backends: OctoMap's update rules,
clamping, once-per-scan updates, the key grid, queries and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_nav_env.geometry import AABB
from uav_nav_env.mapping import Label, OctreeMap, SensorModel, make_map
from uav_nav_env.mapping.compare import all_labels
from uav_nav_env.sensors import PointCloud

HIT = float(np.float32(math.log(0.7 / 0.3)))
MISS = float(np.float32(math.log(0.4 / 0.6)))
LMIN = float(np.float32(math.log(0.1192 / 0.8808)))
LMAX = float(np.float32(math.log(0.971 / 0.029)))
ARENA = ((0.0, 0.0, 0.0), (4.0, 2.0, 2.0))
BACKENDS = ["octree", "octomap"]


@pytest.fixture(params=BACKENDS)
def new_map(request):
    """A factory of empty 0.1 m maps over a 4 x 2 x 2 m arena, for each backend."""
    return lambda arena=ARENA, res=0.1: make_map(arena, res, backend=request.param)


def lo_at(m, p):
    return float(m.log_odds_at([p])[0])


def test_model_constants_are_octomaps():
    model = SensorModel()
    assert (model.log_hit, model.log_miss) == (HIT, MISS)
    assert (model.log_min, model.log_max) == (LMIN, LMAX)
    assert round(HIT, 2) == 0.85 and round(MISS, 2) == -0.41
    assert round(LMIN, 1) == -2.0 and round(LMAX, 1) == 3.5


def test_new_map_is_all_unknown(new_map):
    m = new_map()
    assert np.all(all_labels(m) == Label.UNKNOWN)
    counts = m.classify_box((0, 0, 0), (4, 2, 2))
    assert counts.unknown == m.num_cells == 40 * 20 * 20 and not counts.clear
    assert np.all(m.window((2, 1, 1), (5, 5, 5)) == Label.UNKNOWN)
    assert m.known_cells()[0].shape == (0, 3)


def test_hits_accumulate_and_clamp(new_map):
    m = new_map()
    cell = (3.05, 1.05, 1.05)
    expected = 0.0
    for _ in range(6):
        m.insert_points((0.05, 1.05, 1.05), [cell])
        expected = min(float(np.float32(expected + HIT)), LMAX)
        assert lo_at(m, cell) == pytest.approx(expected, abs=1e-6)
    assert expected == LMAX
    assert m.label_at(cell) == Label.OCCUPIED


def test_misses_accumulate_and_clamp_then_a_hit_recovers(new_map):
    m = new_map()
    passed = (1.55, 1.05, 1.05)
    expected = 0.0
    for _ in range(6):
        m.insert_points((0.05, 1.05, 1.05), [(3.05, 1.05, 1.05)])
        expected = max(float(np.float32(expected + MISS)), LMIN)
        assert lo_at(m, passed) == pytest.approx(expected, abs=1e-6)
    assert expected == LMIN and m.label_at(passed) == Label.FREE
    m.insert_points((0.05, 1.05, 1.05), [passed])  # now the ray ends there
    assert lo_at(m, passed) == pytest.approx(LMIN + HIT, abs=1e-6)
    assert m.label_at(passed) == Label.FREE  # one hit does not outvote five misses


def test_each_cell_is_updated_at_most_once_per_scan(new_map):
    m = new_map()
    end = (3.05, 1.05, 1.05)
    # Five points in one cell, and many rays through the same cells: one update each.
    pts = [end, (3.01, 1.01, 1.01), (3.09, 1.09, 1.09), (3.05, 1.02, 1.08), (3.06, 1.07, 1.03)]
    m.insert_points((0.05, 1.05, 1.05), pts)
    assert lo_at(m, end) == pytest.approx(HIT, abs=1e-6)
    assert lo_at(m, (1.05, 1.05, 1.05)) == pytest.approx(MISS, abs=1e-6)
    assert lo_at(m, (0.05, 1.05, 1.05)) == pytest.approx(MISS, abs=1e-6)


def test_occupied_wins_within_one_scan(new_map):
    m = new_map()
    wall = (2.05, 1.05, 1.05)
    # One ray ends in `wall`, another passes through it to a cell behind.
    m.insert_points((0.05, 1.05, 1.05), [wall, (3.55, 1.05, 1.05)])
    assert lo_at(m, wall) == pytest.approx(HIT, abs=1e-6)
    assert m.label_at((3.55, 1.05, 1.05)) == Label.OCCUPIED
    assert m.label_at((2.95, 1.05, 1.05)) == Label.FREE


def test_ray_cells_origin_included_end_excluded(new_map):
    m = new_map()
    stats = m.insert_points((0.55, 0.55, 1.05), [(3.05, 0.55, 1.05)])
    xs = np.arange(0.05, 4.0, 0.1)
    labels = m.labels_at(np.column_stack([xs, np.full_like(xs, 0.55), np.full_like(xs, 1.05)]))
    expected = np.full(len(xs), Label.UNKNOWN)
    expected[5:30] = Label.FREE  # the origin's cell 5 up to cell 29
    expected[30] = Label.OCCUPIED
    np.testing.assert_array_equal(labels, expected)
    assert stats.hits == 1 and stats.occupied_updates == 1
    if m.backend == "octree":
        assert stats.free_updates == 25
    # A diagonal ray steps one axis at a time: it never jumps a cell corner.
    m2 = new_map()
    m2.insert_points((0.05, 0.05, 0.05), [(1.95, 1.45, 1.85)])
    idx, _ = m2.known_cells()
    steps = np.abs(np.diff(idx[np.argsort(idx.sum(axis=1))], axis=0)).sum(axis=1)
    assert len(idx) == 19 + 14 + 18 + 1 and np.all(steps == 1)


def test_origin_and_end_in_one_cell_marks_only_the_end(new_map):
    m = new_map()
    m.insert_points((1.01, 1.01, 1.01), [(1.09, 1.02, 1.05)])
    idx, values = m.known_cells()
    assert idx.tolist() == [[10, 10, 10]] and values[0] == pytest.approx(HIT, abs=1e-6)


def test_max_range_cuts_rays_to_free_space_only(new_map):
    m = new_map()
    origin = (0.05, 1.05, 1.05)
    m.insert(PointCloud.from_points(origin, [(3.55, 1.05, 1.05)], max_range=2.0))
    assert m.label_at((3.55, 1.05, 1.05)) == Label.UNKNOWN  # beyond range: not occupied
    assert m.label_at((1.95, 1.05, 1.05)) == Label.FREE
    assert m.label_at((2.05, 1.05, 1.05)) == Label.UNKNOWN  # the cut end cell is excluded
    # A no-return ray (not a hit) within range clears free space and marks nothing.
    cloud = PointCloud(
        np.array(origin), np.array([[2.05, 1.55, 1.05]]), np.array([False]), max_range=2.5
    )
    m.insert(cloud)
    assert m.classify_box((0, 0, 0), (4, 2, 2)).occupied == 0


def test_cells_lie_on_the_key_grid(new_map):
    """Cell boundaries at integer multiples of the resolution, negative side included."""
    m = new_map(((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)), 0.25)
    m.insert_points((0.1, 0.1, 0.1), [(-0.26, 0.1, 0.1)])  # cell [-0.5, -0.25)
    assert m.label_at((-0.49, 0.1, 0.1)) == Label.OCCUPIED
    assert m.label_at((-0.25, 0.1, 0.1)) == Label.FREE  # [-0.25, 0): free
    assert m.label_at((-0.51, 0.1, 0.1)) == Label.UNKNOWN
    # The low corner goes down to a multiple of 16 cells (coarse windows' world-fixed grid).
    assert m.mapped_bounds == AABB((-4.0, -4.0, -4.0), (1.0, 1.0, 1.0))
    assert np.all(m.key_lo % 16 == 0)


def test_nonfinite_points_are_dropped_and_counted(new_map):
    m = new_map()
    pts = [(3.05, 1.05, 1.05), (np.nan, 1.0, 1.0), (np.inf, 1.0, 1.0), (1.0, -np.inf, 1.0)]
    stats = m.insert_points((0.05, 1.05, 1.05), pts)
    assert stats.dropped_nonfinite == 3 and stats.rays == 4 and stats.hits == 1
    assert m.label_at((3.05, 1.05, 1.05)) == Label.OCCUPIED


def test_points_outside_the_arena_are_ignored_not_wrapped(new_map):
    m = new_map()
    # 4 m beyond the arena's end: a wrapped index would land on cell x = 0.05.
    stats = m.insert_points((2.05, 1.05, 1.05), [(8.05, 1.05, 1.05), (0.05, 1.05, 5.05)])
    assert stats.out_of_arena == 2 and stats.hits == 0
    assert m.classify_box((0, 0, 0), (4, 2, 2)).occupied == 0
    # Their rays still clear the free cells they cross inside the arena.
    assert m.label_at((3.95, 1.05, 1.05)) == Label.FREE
    assert m.label_at((1.05, 1.05, 1.05)) == Label.UNKNOWN
    assert m.label_at((9.0, 1.0, 1.0)) == Label.UNKNOWN  # beyond the arena: unknown


@pytest.mark.parametrize("res", [0.0, -0.1, float("nan"), float("inf"), "fine", 0.001, 10.0])
def test_bad_resolution_raises(res):
    with pytest.raises(ValueError, match="resolution"):
        make_map(ARENA, res)


@pytest.mark.parametrize(
    "arena",
    [((0, 0, 0), (0, 2, 2)), ((0, 0, 0), (4, -2, 2)), ((0, 0), (1, 1)), "big", ((0, 0, 0),)],
)
def test_empty_or_malformed_arena_raises(arena):
    with pytest.raises(ValueError, match=r"arena|bounds|lo"):
        make_map(arena, 0.1)


def test_too_many_cells_raises():
    with pytest.raises(ValueError, match="coarser resolution"):
        make_map(((0, 0, 0), (1000, 1000, 100)), 0.05)


@pytest.mark.parametrize(
    "points", [np.zeros((4, 2)), np.zeros((2, 3, 3)), [[1, 2, "x"]], "points", np.zeros(4)]
)
def test_malformed_points_raise(points, new_map):
    with pytest.raises(ValueError, match=r"points|numeric"):
        new_map().insert_points((1, 1, 1), points)


def test_malformed_clouds_raise(new_map):
    m = new_map()
    with pytest.raises(ValueError, match="origin"):
        m.insert_points((1, np.nan, 1), [(2, 1, 1)])
    with pytest.raises(ValueError, match="hit"):
        PointCloud(np.zeros(3), np.zeros((2, 3)), np.array([1, 0]))
    with pytest.raises(ValueError, match="PointCloud"):
        m.insert(np.zeros((3, 3)))  # type: ignore[arg-type]


def scanned_map(backend: str, seed: int = 0) -> OctreeMap:
    """A map with a few random scans in it: some free, some occupied, most unknown."""
    rng = np.random.default_rng(seed)
    m = make_map(ARENA, 0.1, backend=backend)
    for _ in range(4):
        origin = rng.uniform((0.2, 0.2, 0.2), (3.8, 1.8, 1.8))
        pts = origin + rng.normal(size=(300, 3)) * rng.uniform(0.2, 1.5, size=(300, 1))
        m.insert_points(origin, pts)
    return m  # type: ignore[return-value]


def brute_box(labels: np.ndarray, m, lo, hi) -> tuple[int, int, int]:
    a, b = (np.asarray(v) for v in m._box_index_range(lo, hi))
    total = int(np.prod(b - a + 1))
    lo_c, hi_c = np.maximum(a, 0), np.minimum(b, np.asarray(m.shape) - 1)
    if np.any(hi_c < lo_c):
        return 0, total, 0
    block = labels[lo_c[0] : hi_c[0] + 1, lo_c[1] : hi_c[1] + 1, lo_c[2] : hi_c[2] + 1]
    occ = int(np.sum(block == Label.OCCUPIED))
    free = int(np.sum(block == Label.FREE))
    return occ, total - occ - free, free


@pytest.mark.parametrize("backend", BACKENDS)
def test_box_counts_match_brute_force(backend):
    m = scanned_map(backend)
    labels = all_labels(m)
    assert 0 < np.sum(labels == Label.OCCUPIED) < np.sum(labels == Label.FREE)
    rng = np.random.default_rng(1)
    for _ in range(60 if backend == "octree" else 10):
        c = rng.uniform((-0.5, -0.5, -0.5), (4.5, 2.5, 2.5))
        h = rng.uniform(0.0, 1.5, size=3)
        got = m.classify_box(c - h, c + h)
        assert (got.occupied, got.unknown, got.free) == brute_box(labels, m, c - h, c + h)
        assert m.box_is_clear(c - h, c + h) == got.clear


def test_box_touching_a_cell_boundary_does_not_reach_the_next_cell():
    m = scanned_map("octree")
    assert m.classify_box((1.0, 1.0, 1.0), (1.2, 1.1, 1.3)).total == 2 * 1 * 3
    assert m.classify_box((1.05, 1.05, 1.05), (1.05, 1.05, 1.05)).total == 1  # a point


def test_a_clear_box_is_all_known_free():
    m = make_map(ARENA, 0.1)
    for y in np.arange(0.45, 1.6, 0.1):
        for z in np.arange(0.45, 1.6, 0.1):
            m.insert_points((0.05, y, z), [(3.95, y, z)])
    assert m.classify_box((0.5, 0.5, 0.5), (3.0, 1.5, 1.5)).clear
    assert m.box_is_clear((0.5, 0.5, 0.5), (3.0, 1.5, 1.5))
    assert not m.box_is_clear((0.5, 0.5, 0.5), (4.0, 1.5, 1.5))  # the end cells are occupied
    assert not m.box_is_clear((0.5, 0.5, 0.5), (3.0, 1.5, 1.8))  # unknown above
    with pytest.raises(ValueError, match="lo <= hi"):
        m.classify_box((1, 1, 1), (0, 2, 2))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("level", [0, 1, 2])
def test_window_matches_brute_force(backend, level):
    m = scanned_map(backend)
    labels = all_labels(m)
    n = 1 << level
    shape = (7, 6, 5)
    for center in [(2.0, 1.0, 1.0), (0.13, 1.91, 0.37), (3.99, 0.02, 1.5)]:
        got = m.window(center, shape, level)
        assert got.shape == shape and got.dtype == np.int8
        node = (m.cell_index([center])[0]) >> level
        for a in range(shape[0]):
            for b in range(shape[1]):
                for c in range(shape[2]):
                    first = (node + np.array([a, b, c]) - np.asarray(shape) // 2) * n
                    cells = [
                        labels[i, j, k]
                        if 0 <= i < m.shape[0] and 0 <= j < m.shape[1] and 0 <= k < m.shape[2]
                        else Label.UNKNOWN
                        for i in range(first[0], first[0] + n)
                        for j in range(first[1], first[1] + n)
                        for k in range(first[2], first[2] + n)
                    ]
                    cells = np.asarray(cells)
                    want = (
                        Label.OCCUPIED
                        if np.any(cells == Label.OCCUPIED)
                        else Label.FREE
                        if np.all(cells == Label.FREE)
                        else Label.UNKNOWN
                    )
                    assert got[a, b, c] == want, (center, a, b, c)


def test_bad_window_requests_raise():
    m = make_map(ARENA, 0.1)
    with pytest.raises(ValueError, match="window shape"):
        m.window((1, 1, 1), (5, 0, 5))
    with pytest.raises(ValueError, match="window shape"):
        m.window((1, 1, 1), (5, 5))
    with pytest.raises(ValueError, match="level"):
        m.window((1, 1, 1), (5, 5, 5), level=-1)
    with pytest.raises(ValueError, match="center"):
        m.window((1, np.nan, 1), (5, 5, 5))


def test_nothing_but_scans_writes_into_the_map():
    m = scanned_map("octree")
    before = m.log_odds.copy()
    with pytest.raises(ValueError, match="read-only"):
        m.log_odds[0, 0, 0] = 1.0
    # Every query, on every kind of argument, leaves the map as it was.
    m.labels_at([(1, 1, 1), (9, 9, 9)])
    m.label_at((2, 1, 1))
    m.log_odds_at([(1, 1, 1)])
    m.classify_box((0, 0, 0), (4, 2, 2))
    m.box_is_clear((1, 1, 1), (2, 2, 2))
    for level in range(3):
        m.window((2, 1, 1), (9, 9, 9), level)
    m.known_cells()
    m.memory_bytes()
    np.testing.assert_array_equal(m.log_odds, before)
    # The only writers: insert (a scan) and reset (back to unknown).
    m.reset()
    assert np.all(np.isnan(m.log_odds)) and m.scans == 0
    assert m.classify_box((0, 0, 0), (4, 2, 2)).unknown == m.num_cells


def test_unknown_backend_raises():
    with pytest.raises(ValueError, match="unknown map backend 'voxblox'"):
        make_map(ARENA, 0.1, backend="voxblox")


def test_once_per_scan_holds_over_hundreds_of_scans():
    """Scan after scan, each scan updates a cell once, however many of its points land there."""
    m = make_map(ARENA, 0.1)
    cell = (3.05, 1.05, 1.05)
    m.insert_points((0.05, 1.05, 1.05), [cell])
    for _ in range(254):
        m.insert_points((0.05, 1.05, 1.05), np.zeros((0, 3)))
    m.insert_points((0.05, 1.05, 1.05), [cell, cell])  # scan 256
    assert lo_at(m, cell) == pytest.approx(float(np.float32(np.float32(HIT) + np.float32(HIT))))
    assert m.scans == 256


@pytest.mark.parametrize("backend", BACKENDS)
def test_tiny_and_coarse_maps_work(backend):
    one = make_map(((0, 0, 0), (0.1, 0.1, 0.1)), 0.1, backend=backend)
    assert one.shape == (1, 1, 1)
    one.insert_points((0.02, 0.02, 0.02), [(0.08, 0.05, 0.05)])
    assert one.label_at((0.05, 0.05, 0.05)) == Label.OCCUPIED
    assert one.classify_box((0, 0, 0), (0.1, 0.1, 0.1)).occupied == 1
    assert one.window((0.05, 0.05, 0.05), (3, 3, 3))[1, 1, 1] == Label.OCCUPIED
    coarse = make_map(((0, 0, 0), (3.3, 2.2, 1.1)), 0.5, backend=backend)
    assert coarse.shape == (7, 5, 3)  # grown outward to whole cells
    assert coarse.mapped_bounds.hi == (3.5, 2.5, 1.5)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_map_of_few_cells_answers_windows_at_every_level(backend):
    """Levels up to WINDOW_LEVELS (4) on a 4 x 4 x 4 cell map: one node above the root."""
    m = make_map(((0, 0, 0), (0.4, 0.4, 0.4)), 0.1, backend=backend)
    m.insert_points((0.05, 0.05, 0.05), [(0.35, 0.05, 0.05)])
    for level in range(5):
        got = m.window((0.05, 0.05, 0.05), (3, 3, 3), level)
        # The ray's first cell is free; its node of 2 a side is partly unknown; the occupied
        # end cell is in the centre node from level 2 on (4 cells a side).
        want = (Label.FREE, Label.UNKNOWN, Label.OCCUPIED, Label.OCCUPIED, Label.OCCUPIED)[level]
        assert got[1, 1, 1] == want, level
        assert got[0, 1, 1] == Label.UNKNOWN  # beyond the arena


def test_unknown_cells_read_nan_log_odds(new_map):
    m = new_map()
    assert math.isnan(lo_at(m, (1.05, 1.05, 1.05)))  # a new map
    m.insert_points((0.05, 0.05, 0.05), [(1.05, 0.05, 0.05)])
    assert lo_at(m, (0.55, 0.05, 0.05)) == pytest.approx(MISS)
    assert math.isnan(lo_at(m, (1.55, 1.55, 1.55)))


def test_a_no_return_short_of_the_range_marks_nothing_occupied(new_map):
    """Outside PointCloud's rule (a no-return lies at the range), but never a false obstacle:
    the cells up to its end are free in both backends."""
    m = new_map()
    cloud = PointCloud((0.05, 0.05, 0.05), [(0.55, 0.05, 0.05)], [False], max_range=2.0)
    stats = m.insert(cloud)
    labels = m.labels_at([(x, 0.05, 0.05) for x in np.arange(0.05, 1.5, 0.1)])
    assert stats.occupied_updates == 0 and not np.any(labels == Label.OCCUPIED)
    # It clears along its ray up to the range (the cut end cell, 2.0-2.1, excluded).
    assert np.all(labels[:15] == Label.FREE)
    assert m.label_at((1.95, 0.05, 0.05)) == Label.FREE
    assert m.label_at((2.05, 0.05, 0.05)) == Label.UNKNOWN


def test_a_no_return_at_the_origin_changes_nothing(new_map):
    """No direction, so nothing to clear; OctoMap itself would mark the origin occupied."""
    m = new_map()
    origin = (0.05, 0.05, 0.05)
    m.insert(PointCloud(origin, [origin], [False], max_range=2.0))
    assert m.known_cells()[0].shape[0] == 0


def test_the_octomap_backend_refuses_arenas_beyond_its_keys():
    with pytest.raises(ValueError, match="16-bit"):
        make_map(((3300.0, 0.0, 0.0), (3301.0, 1.0, 1.0)), 0.1, backend="octomap")
    m = make_map(((3200.0, 0.0, 0.0), (3201.0, 1.0, 1.0)), 0.1, backend="octomap")
    m.insert_points((3200.05, 0.05, 0.05), [(3200.55, 0.05, 0.05)])
    assert m.label_at((3200.55, 0.05, 0.05)) == Label.OCCUPIED  # within them, it maps


def test_scan_from_outside_the_arena_clears_what_it_crosses_inside():
    """A sensor outside the arena: its rays are walked in from outside, as OctoMap walks them."""
    rng = np.random.default_rng(5)
    origin = np.array([-1.03, 1.01, 1.02])
    pts = rng.uniform((0.1, 0.1, 0.1), (3.9, 1.9, 1.9), size=(400, 3))
    ours, ref = make_map(ARENA, 0.1), make_map(ARENA, 0.1, backend="octomap")
    ours.insert_points(origin, pts)
    ref.insert_points(origin, pts)
    labels = all_labels(ours)
    np.testing.assert_array_equal(labels, all_labels(ref))
    assert np.sum(labels == Label.FREE) > 1000
    assert labels[0, 10, 10] == Label.FREE  # the first cell inside, on the axis


FAR_SCANS = """
import json, sys
from uav_nav_env.mapping import make_map
m = make_map(((0, 0, 0), (10, 10, 4)), 0.1)
out = []
for origin, end in [((1e12, 5, 2), (5, 5, 2)), ((-0.5, 5, 2), (-1e12, 5, 2)),
                    ((-0.5, 5, 2), (1e12, 5, 2)), ((1e18, 1e18, 1e18), (5, 5, 2))]:
    s = m.insert_points(origin, [end])
    out.append([s.occupied_updates, s.free_updates, s.out_of_arena])
print(json.dumps(out))
"""


def test_rays_from_far_outside_are_clipped_to_the_arena_and_finish():
    """A cloud origin far outside the arena once walked cell by cell towards it (hours, deaf
    to Ctrl-C); every ray is now clipped to the mapped region first. Run in a subprocess so a
    regression fails on the timeout instead of hanging the suite."""
    import json
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", FAR_SCANS], capture_output=True, text=True,
                          timeout=120, check=True)  # fmt: skip
    towards, away, through, diagonal = json.loads(done.stdout.strip().splitlines()[-1])
    assert towards == [1, 49, 0]  # enters at x = 10 m, free down to the hit at 5 m
    assert away == [0, 0, 1]  # points away from the arena: nothing to update
    assert through == [0, 100, 1]  # crosses the whole 10 m
    assert diagonal[0] == 1 and diagonal[1] > 0


@pytest.mark.parametrize("far", [1e19, 1e20, 1e30, 3e38])
def test_far_end_points_clear_the_cells_they_cross(far):
    """End points beyond int64 keys (and beyond float32 squares) clear the cells crossed."""
    m = make_map(((0, 0, 0), (10, 10, 4)), 0.1)
    stats = m.insert_points((5.05, 5.05, 2.05), [(far, 5.05, 2.05)])
    assert (stats.free_updates, stats.out_of_arena, stats.dropped_nonfinite) == (50, 1, 0)
    assert m.label_at((9.95, 5.05, 2.05)) == Label.FREE


def test_points_beyond_float32_count_as_non_finite():
    m = make_map(((0, 0, 0), (10, 10, 4)), 0.1)
    stats = m.insert_points((5.05, 5.05, 2.05), [(1e39, 5.05, 2.05), (-1e300, 1.0, 1.0)])
    assert stats.dropped_nonfinite == 2 and stats.free_updates == 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_far_queries_are_unknown_not_wrapped(backend, recwarn):
    m = make_map(((0, 0, 0), (4, 2, 2)), 0.1, backend=backend)
    m.insert_points((0.05, 1.05, 1.05), [(3.05, 1.05, 1.05)])
    far = [(1e19, 1.05, 1.05), (-1e30, 1.05, 1.05), (2**63 * 0.1, 1.05, 1.05)]
    assert (m.labels_at(far) == Label.UNKNOWN).all()
    assert np.isnan(m.log_odds_at(far)).all()
    assert (m.window((1e19, 0.0, 0.0), (3, 3, 3)) == Label.UNKNOWN).all()
    assert m.classify_box((1e19, 0, 0), (2e19, 1, 1)).occupied == 0
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_an_arena_too_large_says_how_large():
    # The default backend's fixed tables (brick table, coarse levels) must fit its memory cap.
    with pytest.raises(ValueError, match=r"spans 50000 x 50000 x 5000 cells, 2\.441e\+10 bricks "
                       r"of 8 x 8 x 8; the map's fixed tables .* take 1\.198e\+05 MiB, more than "
                       r"max_memory_bytes=2147483648 \(2048 MiB\)"):  # fmt: skip
        make_map(((0, 0, 0), (1000, 1000, 100)), 0.02)
    with pytest.raises(ValueError, match="coarser resolution"):
        make_map(((0, 0, 0), (1e300, 1, 1)), 0.1)
    with pytest.raises(ValueError, match="too large for cell keys"):
        make_map(((0, 0, 0), (1e308, 1, 1)), 0.01)
    # The octomap backend reads cells one by one: it keeps its cell limit.
    with pytest.raises(ValueError, match=r"2\.063e\+08 cells, more than the 64000000 \(MAX_CELLS\) "
                       "the octomap backend maps"):  # fmt: skip
        make_map(((-1, -1, 0), (451, 451, 8)), 0.2, backend="octomap")


def test_label_at_takes_one_point(new_map):
    m = new_map()
    m.insert_points((0.05, 0.05, 0.05), [(0.55, 0.05, 0.05)])
    assert m.label_at([[0.55, 0.05, 0.05]]) == Label.OCCUPIED
    with pytest.raises(ValueError, match=r"point must be one point .* got 2 points"):
        m.label_at([[0.55, 0.05, 0.05], [0.25, 0.05, 0.05]])


def test_map_size_error_names_what_make_map_refuses_far_out():
    from uav_nav_env.mapping import map_size_error

    for bounds, res in (
        (((1e15, 0, 0), (1e15 + 1, 1, 1)), 0.1),
        (((-1e308, 0, 0), (1e308, 1, 1)), 0.01),
    ):
        reason = map_size_error(bounds, res)
        assert reason is not None
        with pytest.raises(ValueError) as refused:
            make_map(bounds, res)
        assert str(refused.value).split(" m ")[1] == reason.split(" m ")[1]
