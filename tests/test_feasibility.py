"""Ground-truth feasibility: occupancy of inflated solids and A* on the grid."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.scenarios.feasibility import GroundTruthGrid, is_feasible, path_length, plan

ARENA = AABB((0.0, 0.0, -0.5), (10.0, 10.0, 4.0))
START = (1.0, 1.0, 2.0)
GOAL = (9.0, 9.0, 2.0)


def wall(x: float, y_lo: float, y_hi: float, z_lo: float = -1.0, z_hi: float = 5.0):
    """A 0.5 m thick box across x = ``x`` over ``[y_lo, y_hi] x [z_lo, z_hi]``."""
    return ((x, (y_lo + y_hi) / 2, (z_lo + z_hi) / 2), (0.25, (y_hi - y_lo) / 2, (z_hi - z_lo) / 2))


def wall_with_gap(gap: float, centre: float = 5.0):
    """A full-height wall across the arena at x = 5 with an opening of ``gap`` m in y."""
    return [wall(5.0, -1.0, centre - gap / 2), wall(5.0, centre + gap / 2, 11.0)]


def assert_valid(grid: GroundTruthGrid, path, start, goal):
    """A path joins start to goal through free, neighbouring, uncut cells."""
    assert path[0] == tuple(map(float, start)) and path[-1] == tuple(map(float, goal))
    cells = [grid.index(p) for p in path]
    assert cells[0] == grid.index(start) and cells[-1] == grid.index(goal)
    for p in path[1:-1]:
        assert grid.center(grid.index(p)) == pytest.approx(p, abs=1e-12)
    for a, b in itertools.pairwise(cells):
        d = np.subtract(b, a)
        assert np.abs(d).max() == 1
        axes = np.flatnonzero(d)
        for mask in range(1, 1 << axes.size):
            step = np.zeros(3, dtype=int)
            for bit, ax in enumerate(axes):
                if mask >> bit & 1:
                    step[ax] = d[ax]
            assert not grid.occupancy[tuple(np.add(a, step))]
    assert not grid.occupancy[cells[0]]


def test_empty_world_path_is_near_straight():
    grid = GroundTruthGrid(ARENA, 0.25, 0.3)
    path = plan(grid, START, GOAL)
    assert path is not None
    assert_valid(grid, path, START, GOAL)
    straight = math.dist(START, GOAL)
    assert straight <= path_length(path) <= 1.05 * straight
    # The diagonal is the only optimum: 32 diagonal steps at the start cell's height.
    assert len(path) == 33
    assert path[1:-1] == [(1.125 + 0.25 * i, 1.125 + 0.25 * i, 2.125) for i in range(1, 32)]


def test_grid_layout_and_ground():
    grid = GroundTruthGrid(ARENA, 0.25, 0.3)
    assert grid.shape == (40, 40, 18)
    assert grid.index((0.0, 0.0, -0.5)) == (0, 0, 0)
    assert grid.index((10.0, 10.0, 4.0)) == (39, 39, 17)
    assert grid.center((0, 0, 0)) == (0.125, 0.125, -0.375)
    # Centres at z = -0.375 ... 0.125 are at most 0.3 above the ground; 0.375 is free.
    heights = [grid.center((0, 0, k))[2] for k in range(18)]
    blocked = [bool(grid.occupancy[5, 5, k]) for k in range(18)]
    assert blocked == [z <= 0.3 for z in heights]
    assert blocked[:3] == [True] * 3 and not blocked[3]
    assert grid.blocked((5.0, 5.0, 0.2)) and not grid.blocked((5.0, 5.0, 0.4))


def test_points_outside_the_bounds_are_blocked():
    grid = GroundTruthGrid(ARENA, 0.25, 0.3)
    assert not grid.blocked((5.0, 5.0, 2.0))
    for p in [(-0.01, 5, 2), (10.01, 5, 2), (5, -1, 2), (5, 11, 2), (5, 5, 4.5), (5, 5, -0.6)]:
        assert grid.blocked(p)
    assert plan(grid, (-1.0, 1.0, 2.0), GOAL) is None
    assert plan(grid, START, (9.0, 9.0, 5.0)) is None
    with pytest.raises(ValueError, match="outside the bounds"):
        grid.index((11.0, 5.0, 2.0))


def test_partial_cells_past_the_bounds_are_blocked():
    grid = GroundTruthGrid(AABB((0, 0, 0), (1.1, 1, 1)), 0.25, 0.1)
    assert grid.shape == (5, 4, 4)
    # The fifth column's centres (x = 1.125) lie past x = 1.1.
    assert grid.occupancy[4].all() and not grid.occupancy[3, :, 1:].any()
    assert grid.blocked((1.05, 0.5, 0.5))


def test_full_wall_is_infeasible():
    boxes = [wall(5.0, -1.0, 11.0)]
    assert plan(GroundTruthGrid(ARENA, 0.25, 0.3, boxes), START, GOAL) is None
    assert not is_feasible(ARENA, boxes, [], START, GOAL, clearance=0.3)


def test_wall_with_a_wide_gap_is_passed_through_the_gap():
    grid = GroundTruthGrid(ARENA, 0.25, 0.3, wall_with_gap(1.5))
    path = plan(grid, START, GOAL)
    assert path is not None
    assert_valid(grid, path, START, GOAL)
    in_gap = [p for p in path if 4.75 <= p[0] <= 5.25]
    assert in_gap and all(4.25 <= p[1] <= 5.75 for p in in_gap)
    # Inside the gap the centre keeps the clearance from both jambs.
    assert all(4.55 <= p[1] <= 5.45 for p in in_gap)
    assert is_feasible(ARENA, wall_with_gap(1.5), [], START, GOAL, clearance=0.3)


def test_gap_narrower_than_twice_the_clearance_is_infeasible():
    assert not is_feasible(ARENA, wall_with_gap(0.4), [], START, GOAL, clearance=0.4)
    # The same opening lets a vehicle through whose clearance fits it with a cell to spare.
    assert is_feasible(ARENA, wall_with_gap(0.8), [], START, GOAL, clearance=0.1)


def test_low_wall_is_passed_over():
    boxes = [wall(5.0, -1.0, 11.0, z_lo=0.0, z_hi=3.0)]
    grid = GroundTruthGrid(ARENA, 0.25, 0.3, boxes)
    path = plan(grid, START, GOAL)
    assert path is not None
    assert_valid(grid, path, START, GOAL)
    assert max(p[2] for p in path) > 3.0 + 0.3
    assert all(p[2] > 3.3 for p in path if 4.75 <= p[0] <= 5.25)


def test_overhang_is_passed_under_but_not_through_the_ground():
    # A slab from z = 1 to above the arena top across the whole width.
    ceiling = [wall(5.0, -1.0, 11.0, z_lo=1.0, z_hi=5.0)]
    grid = GroundTruthGrid(ARENA, 0.25, 0.3, ceiling)
    path = plan(grid, START, GOAL)
    assert path is not None
    assert_valid(grid, path, START, GOAL)
    under = [p[2] for p in path if 4.75 <= p[0] <= 5.25]
    assert under and all(0.3 < z < 0.7 for z in under)
    # Lower it to 0.6 m and the ground's clearance and the slab's leave nothing between.
    low = [wall(5.0, -1.0, 11.0, z_lo=0.6, z_hi=5.0)]
    assert not is_feasible(ARENA, low, [], START, GOAL, clearance=0.3)


def ring(gap: float, n: int = 8, radius: float = 2.5, centre=(5.0, 5.0)):
    """``n`` full-height pillars on a circle, ``gap`` m apart surface to surface."""
    chord = 2 * radius * math.sin(math.pi / n)
    r = (chord - gap) / 2
    return [
        (
            (centre[0] + radius * math.cos(2 * math.pi * i / n),
             centre[1] + radius * math.sin(2 * math.pi * i / n), 2.0),
            r,
            6.0,
        )
        for i in range(n)
    ]  # fmt: skip


def test_ring_of_pillars_blocks_only_narrow_gaps():
    inside = (5.0, 5.0, 2.0)
    assert not is_feasible(ARENA, [], ring(0.45), START, inside, clearance=0.3)
    assert not is_feasible(ARENA, [], ring(0.55), START, inside, clearance=0.3)
    grid = GroundTruthGrid(ARENA, 0.25, 0.3, cylinders=ring(1.4))
    path = plan(grid, START, inside)
    assert path is not None
    assert_valid(grid, path, START, inside)


def test_cylinder_occupancy_uses_the_distance_to_the_solid():
    # A pillar of radius 1 and height 2 centred at (5, 5, 2): top at 3, bottom at 1.
    grid = GroundTruthGrid(ARENA, 0.25, 0.5, cylinders=[((5.0, 5.0, 2.0), 1.0, 2.0)])
    assert grid.blocked((5.1, 5.1, 2.1))  # inside
    assert grid.blocked((6.4, 5.1, 2.1))  # centre 6.375: 0.375 beside the wall
    assert not grid.blocked((6.6, 5.1, 2.1))  # centre 6.625: 0.625 beside it
    assert grid.blocked((5.1, 5.1, 3.4))  # centre 3.375 over the top
    assert not grid.blocked((5.1, 5.1, 3.6))
    # Diagonally past the rim: 0.375 out and 0.375 up is 0.53 from the edge.
    assert not grid.blocked((6.4, 5.1, 3.4))


def test_start_or_goal_in_an_obstacle_gives_none():
    boxes = [((2.0, 2.0, 2.0), (0.5, 0.5, 0.5))]
    grid = GroundTruthGrid(ARENA, 0.25, 0.3, boxes)
    assert plan(grid, (2.0, 2.0, 2.0), GOAL) is None
    assert plan(grid, GOAL, (2.0, 2.0, 2.0)) is None
    # Outside the box but within the clearance of it.
    assert plan(grid, (2.7, 2.0, 2.0), GOAL) is None
    assert plan(grid, (3.0, 2.0, 2.0), GOAL) is not None
    cylinders = [((8.0, 8.0, 2.0), 0.5, 6.0)]
    assert not is_feasible(ARENA, [], cylinders, START, (8.0, 8.0, 2.0), clearance=0.3)


def test_start_and_goal_in_one_cell():
    grid = GroundTruthGrid(ARENA, 0.25, 0.3)
    assert plan(grid, (5.01, 5.01, 2.01), (5.2, 5.2, 2.2)) == [(5.01, 5.01, 2.01), (5.2, 5.2, 2.2)]


def single_layer(blocked_cells, shape=(3, 3)):
    """A one-cell-high world at 1 m with small boxes filling ``blocked_cells``."""
    bounds = AABB((0, 0, 0), (shape[0], shape[1], 1))
    boxes = [((i + 0.5, j + 0.5, 0.5), (0.2, 0.2, 0.2)) for i, j in blocked_cells]
    return GroundTruthGrid(bounds, 1.0, 0.1, boxes)


def test_diagonal_moves_do_not_cut_corners():
    corner = (0.5, 0.5, 0.5)
    far = (2.5, 2.5, 0.5)
    # (0, 0) touches (1, 1) only across the corner of two blocked cells.
    assert plan(single_layer([(1, 0), (0, 1)]), corner, far) is None
    path = plan(single_layer([(1, 0)]), corner, far)
    assert path == [corner, (0.5, 1.5, 0.5), (1.5, 2.5, 0.5), far]
    assert plan(single_layer([]), corner, far) == [corner, (1.5, 1.5, 0.5), far]


def cubes(cells):
    """Small boxes that block exactly these cells of a 1 m grid with 0.1 m clearance."""
    return [((i + 0.5, j + 0.5, k + 0.5), (0.2, 0.2, 0.2)) for i, j, k in cells]


def test_corner_moves_need_the_whole_cube_free():
    bounds = AABB((0, 0, 0), (2, 2, 2))
    start, goal = (0.5, 0.5, 0.5), (1.5, 1.5, 1.5)
    open_grid = GroundTruthGrid(bounds, 1.0, 0.1)
    assert plan(open_grid, start, goal) == [start, goal]
    assert path_length([start, goal]) == pytest.approx(math.sqrt(3))
    others = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, 0, 1), (0, 1, 1)]
    # Whichever single one of the other six cells is left free, every route needs a move
    # whose swept cells are blocked.
    for keep in others:
        grid = GroundTruthGrid(bounds, 1.0, 0.1, cubes([c for c in others if c != keep]))
        assert plan(grid, start, goal) is None
    # One of them blocked: no corner move, but a face and an edge move cost 1 + sqrt(2).
    path = plan(GroundTruthGrid(bounds, 1.0, 0.1, cubes([(1, 0, 0)])), start, goal)
    assert path is not None and len(path) == 3
    assert path_length(path) == pytest.approx(1 + math.sqrt(2))
    # Only (1, 0, 0) and (1, 0, 1) free: the route is three face moves.
    boxes = cubes([(0, 1, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1)])
    path = plan(GroundTruthGrid(bounds, 1.0, 0.1, boxes), start, goal)
    assert path == [start, (1.5, 0.5, 0.5), (1.5, 0.5, 1.5), goal]


def test_plans_are_deterministic():
    boxes = [*wall_with_gap(1.5), ((7.0, 3.0, 1.0), (0.5, 0.5, 1.5))]
    cylinders = [((3.0, 7.0, 2.0), 0.6, 6.0)]
    first = plan(GroundTruthGrid(ARENA, 0.25, 0.3, boxes, cylinders), START, GOAL)
    grid = GroundTruthGrid(ARENA, 0.25, 0.3, boxes, cylinders)
    assert first is not None
    assert plan(grid, START, GOAL) == first
    assert plan(grid, START, GOAL) == first


def random_boxes(rng: np.random.Generator, count: int):
    boxes = []
    for _ in range(count):
        half = rng.uniform([0.25, 0.25, 0.5], [2.0, 2.0, 4.0])
        xy = rng.uniform(5.0, 35.0, size=2)
        boxes.append(((float(xy[0]), float(xy[1]), float(half[2])), tuple(half.tolist())))
    return boxes


@pytest.mark.parametrize("seed", [0, 1])
def test_large_random_world_plans(seed):
    bounds = AABB((0.0, 0.0, 0.0), (40.0, 40.0, 8.0))
    boxes = random_boxes(np.random.default_rng(seed), 30)
    grid = GroundTruthGrid(bounds, 0.25, 0.4, boxes)
    assert grid.shape == (160, 160, 32)
    start, goal = (1.0, 1.0, 1.5), (39.0, 39.0, 1.5)
    path = plan(grid, start, goal)
    assert path is not None
    assert_valid(grid, path, start, goal)
    assert math.dist(start, goal) <= path_length(path) <= 1.2 * math.dist(start, goal)
    for p in path:
        assert all(AABB.from_center(c, h).distance(p) > 0.4 for c, h in boxes)


def test_path_length():
    assert path_length([]) == 0.0
    assert path_length([(1, 2, 3)]) == 0.0
    assert path_length([(0, 0, 0), (3, 4, 0), (3, 4, 12)]) == 17.0
    with pytest.raises(ValueError, match="path"):
        path_length([(0, 0), (1, 1)])


@pytest.mark.parametrize("value", [0.0, -0.25, math.nan, math.inf, "a"])
def test_bad_resolution_and_clearance(value):
    with pytest.raises(ValueError, match="resolution"):
        GroundTruthGrid(ARENA, value, 0.3)
    with pytest.raises(ValueError, match="clearance"):
        GroundTruthGrid(ARENA, 0.25, value)


@pytest.mark.parametrize(
    ("box", "match"),
    [
        (((1, 1), (1, 1, 1)), r"boxes\[0\] center"),
        (((1, 1, math.nan), (1, 1, 1)), r"boxes\[0\] center"),
        (((1, 1, 1), (1, 0, 1)), r"boxes\[0\] half_extents"),
        (((1, 1, 1), (1, -1, 1)), r"boxes\[0\] half_extents"),
        (((1, 1, 1), (1, 1, math.nan)), r"boxes\[0\] half_extents"),
        (((1, 1, 1),), r"boxes\[0\]"),
        (5.0, r"boxes\[0\]"),
    ],
)
def test_malformed_boxes(box, match):
    with pytest.raises(ValueError, match=match):
        GroundTruthGrid(ARENA, 0.25, 0.3, [box])


@pytest.mark.parametrize(
    ("cylinder", "match"),
    [
        (((1, 1, 1, 1), 0.5, 1.0), r"cylinders\[0\] center"),
        (((1, math.inf, 1), 0.5, 1.0), r"cylinders\[0\] center"),
        (((1, 1, 1), 0.0, 1.0), r"cylinders\[0\] radius"),
        (((1, 1, 1), math.nan, 1.0), r"cylinders\[0\] radius"),
        (((1, 1, 1), 0.5, -2.0), r"cylinders\[0\] height"),
        (((1, 1, 1), 0.5), r"cylinders\[0\]"),
    ],
)
def test_malformed_cylinders(cylinder, match):
    with pytest.raises(ValueError, match=match):
        GroundTruthGrid(ARENA, 0.25, 0.3, cylinders=[((1, 1, 1), 0.5, 1.0), cylinder][1:])


def test_bad_points():
    grid = GroundTruthGrid(ARENA, 0.25, 0.3)
    with pytest.raises(ValueError, match="start"):
        plan(grid, (1.0, math.nan, 2.0), GOAL)
    with pytest.raises(ValueError, match="goal"):
        plan(grid, START, (1.0, 2.0))
    with pytest.raises(ValueError, match="index"):
        grid.center((40, 0, 0))
