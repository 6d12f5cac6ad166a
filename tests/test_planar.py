"""Planar restricted-area geometry: rectangles, segment crossings and their kinds, corners, and
shortest paths around zones."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from uav_nav_env.geometry import (
    SIDES,
    Crossing,
    Rect,
    segment_intersects_rect,
    segment_rect_crossing,
    shared_corner,
    shortest_path_around,
    side_corners,
)

MARGIN = 2.0


def assert_path_is_clear(path, rects):
    """Every leg stays out of every open interior (midpoint and quarter points included)."""
    for a, b in itertools.pairwise(path):
        for r in rects:
            assert segment_rect_crossing(a, b, r) is None, (a, b, r)
            for f in (0.25, 0.5, 0.75):
                x, y = a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])
                assert not r.contains(x, y, strict=True), (a, b, r)


def path_length(path):
    return sum(math.dist(a, b) for a, b in itertools.pairwise(path))


# --- Rect -----------------------------------------------------------------------------------


def test_rect_stores_floats_and_lists_corners_counter_clockwise():
    r = Rect(10, 15, -4, 4)
    assert (r.xmin, r.xmax, r.ymin, r.ymax) == (10.0, 15.0, -4.0, 4.0)
    assert all(type(v) is float for v in (r.xmin, r.xmax, r.ymin, r.ymax))
    assert r.corners == ((10.0, -4.0), (15.0, -4.0), (15.0, 4.0), (10.0, 4.0))


@pytest.mark.parametrize(
    ("bounds", "match"),
    [
        ((1, 1, 0, 1), r"xmin < xmax.*xmin=1\.0 xmax=1\.0 ymin=0\.0 ymax=1\.0"),
        ((2, 1, 0, 1), r"xmin=2\.0 xmax=1\.0"),
        ((0, 1, 3, -3), r"ymin=3\.0 ymax=-3\.0"),
        ((0, math.inf, 0, 1), r"finite.*xmax=inf"),
        ((0, 1, math.nan, 1), r"finite.*ymin=nan"),
        (("a", 1, 0, 1), r"numbers.*xmin='a'"),
    ],
)
def test_rect_rejects_bad_bounds_naming_them(bounds, match):
    with pytest.raises(ValueError, match=match):
        Rect(*bounds)


def test_rect_is_frozen():
    r = Rect(0, 1, 0, 1)
    with pytest.raises(AttributeError):
        r.xmin = -1.0  # type: ignore[misc]


def test_inflate_grows_every_side_and_can_shrink():
    assert Rect(10, 15, -4, 4).inflate(MARGIN) == Rect(8, 17, -6, 6)
    assert Rect(5, 15, -4, 0).inflate(MARGIN) == Rect(3, 17, -6, 2)
    assert Rect(0, 4, 0, 2).inflate(-0.5) == Rect(0.5, 3.5, 0.5, 1.5)
    with pytest.raises(ValueError, match="ymin < ymax"):
        Rect(0, 4, 0, 2).inflate(-1.0)
    with pytest.raises(ValueError, match="margin must be finite"):
        Rect(0, 4, 0, 2).inflate(math.nan)


def test_contains_closed_and_strict():
    r = Rect(8, 17, -6, 6)
    assert r.contains(12, 0) and r.contains(12, 0, strict=True)
    assert r.contains(8, 0) and not r.contains(8, 0, strict=True)
    assert r.contains(17, 6) and not r.contains(17, 6, strict=True)
    assert not r.contains(7.999, 0)
    assert not r.contains(12, 6.001)


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ((0, 0), 10.0),  # left of the zone, level with it
        ((12, 0), -2.0),  # inside: nearest edge is x = 10
        ((12.5, 0), -2.5),  # centre: both x edges 2.5 away
        ((12, 3.5), -0.5),  # inside, nearest edge is the top
        ((17, 7), math.sqrt(4 + 9)),  # corner region off (15, 4)
        ((7, -8), 5.0),  # corner region off (10, -4): 3-4-5
        ((12, -9), 5.0),  # below
        ((10, 0), 0.0),  # on the left edge
        ((15, 4), 0.0),  # on a corner
    ],
)
def test_signed_distance(point, expected):
    r = Rect(10, 15, -4, 4)
    assert r.signed_distance(*point) == pytest.approx(expected, abs=1e-12)
    assert r.distance(*point) == pytest.approx(max(expected, 0.0), abs=1e-12)


# --- segment crossings on the restricted-area cases ------------------------------------------


def test_straight_through_is_a_parallel_crossing():
    zone = Rect(10, 15, -4, 4).inflate(MARGIN)
    assert zone == Rect(8, 17, -6, 6)
    c = segment_rect_crossing((0, 0), (30, 0), zone)
    assert c is not None
    assert (c.enter_side, c.exit_side, c.kind) == ("left", "right", "parallel")
    assert c.t_enter == pytest.approx(8 / 30)
    assert c.t_exit == pytest.approx(17 / 30)
    assert segment_intersects_rect((0, 0), (30, 0), zone)


def test_reversed_segment_swaps_sides():
    c = segment_rect_crossing((30, 0), (0, 0), Rect(8, 17, -6, 6))
    assert c is not None
    assert (c.enter_side, c.exit_side, c.kind) == ("right", "left", "parallel")
    assert (c.t_enter, c.t_exit) == pytest.approx((13 / 30, 22 / 30))


def test_vertical_crossing_is_bottom_to_top():
    c = segment_rect_crossing((12, -10), (12, 10), Rect(8, 17, -6, 6))
    assert c is not None
    assert (c.enter_side, c.exit_side, c.kind) == ("bottom", "top", "parallel")
    assert (c.t_enter, c.t_exit) == pytest.approx((0.2, 0.8))


def test_cutting_a_corner_is_an_adjacent_crossing():
    zone = Rect(5, 15, -4, 0).inflate(MARGIN)
    assert zone == Rect(3, 17, -6, 2)
    c = segment_rect_crossing((0, 0), (10, 3), zone)
    assert c is not None
    assert (c.enter_side, c.exit_side, c.kind) == ("left", "top", "adjacent")
    # Enters at x = 3 (t = 0.3), leaves at y = 2 (t = 2/3).
    assert (c.t_enter, c.t_exit) == pytest.approx((0.3, 2 / 3))
    assert c.enter_side is not None and c.exit_side is not None
    assert shared_corner(c.enter_side, c.exit_side, zone) == (3.0, 2.0)


def test_running_along_an_edge_is_not_a_crossing():
    zone = Rect(8, 17, -6, 6)
    assert segment_rect_crossing((8, 6), (17, 6), zone) is None
    assert segment_rect_crossing((0, 6), (30, 6), zone) is None  # beyond both corners
    assert segment_rect_crossing((8, -10), (8, 10), zone) is None
    assert not segment_intersects_rect((8, 6), (17, 6), zone)


def test_touching_a_corner_or_an_edge_only_is_not_a_crossing():
    zone = Rect(8, 17, -6, 6)
    # The line y = x - 2 meets the zone only at its corner (8, 6).
    assert segment_rect_crossing((0, -2), (16, 14), zone) is None
    # Segments that end on a corner or an edge from outside.
    assert segment_rect_crossing((0, 0), (8, 6), zone) is None
    assert segment_rect_crossing((0, 0), (8, 0), zone) is None
    # Starting on the edge and leaving.
    assert segment_rect_crossing((8, 0), (0, 0), zone) is None


def test_segment_from_inside_has_no_entry_side():
    c = segment_rect_crossing((12, 0), (30, 0), Rect(8, 17, -6, 6))
    assert c is not None
    assert (c.t_enter, c.enter_side, c.exit_side, c.kind) == (0.0, None, "right", None)
    assert c.t_exit == pytest.approx(5 / 18)


def test_segment_into_the_inside_has_no_exit_side():
    c = segment_rect_crossing((0, 0), (12, 1), Rect(8, 17, -6, 6))
    assert c is not None
    assert (c.enter_side, c.exit_side, c.t_exit, c.kind) == ("left", None, 1.0, None)
    assert c.t_enter == pytest.approx(8 / 12)


def test_segment_wholly_inside():
    c = segment_rect_crossing((10, 0), (12, 1), Rect(8, 17, -6, 6))
    assert c == Crossing(0.0, 1.0, None, None)


def test_segment_starting_on_the_boundary_going_in_names_that_side():
    c = segment_rect_crossing((8, 0), (20, 0), Rect(8, 17, -6, 6))
    assert c is not None
    assert (c.t_enter, c.enter_side, c.exit_side) == (0.0, "left", "right")


def test_entering_through_a_corner_takes_the_last_slab_x_first_on_a_tie():
    zone = Rect(8, 17, -6, 6)
    # Through corner (8, -6) along y = x - 14: both slabs entered at t = 0.5.
    c = segment_rect_crossing((0, -14), (16, 2), zone)
    assert c is not None
    assert (c.t_enter, c.enter_side, c.exit_side) == (0.5, "left", None)
    # Through corner (17, 6) from the upper right: again a tie, so the x side.
    c = segment_rect_crossing((20, 9), (14, 3), zone)
    assert c is not None
    assert (c.t_enter, c.enter_side) == (0.5, "right")
    # Just right of the corner the y slab is entered last: the bottom.
    c = segment_rect_crossing((2, -14), (18, 2), zone)
    assert c is not None
    assert (c.t_enter, c.enter_side) == (0.5, "bottom")


def test_corner_to_corner_diagonal_is_a_crossing():
    c = segment_rect_crossing((8, -6), (17, 6), Rect(8, 17, -6, 6))
    assert c is not None
    assert (c.t_enter, c.t_exit, c.enter_side, c.exit_side) == (0.0, 1.0, "left", "right")


def test_eps_ignores_rounding_along_an_edge():
    zone = Rect(8, 17, -6, 6)
    assert segment_rect_crossing((8, 6 - 1e-12), (17, 6 - 1e-12), zone) is None
    assert segment_rect_crossing((8, 6 - 1e-12), (17, 6 - 1e-12), zone, eps=0.0) is not None
    with pytest.raises(ValueError, match="eps"):
        segment_rect_crossing((0, 0), (1, 1), zone, eps=-1.0)


def test_missing_segments():
    zone = Rect(8, 17, -6, 6)
    assert segment_rect_crossing((0, 0), (7, 0), zone) is None  # stops short
    assert segment_rect_crossing((0, 7), (30, 7), zone) is None  # passes above
    assert segment_rect_crossing((0, 0), (0, 0), zone) is None  # a point outside
    assert segment_rect_crossing((0, 20), (20, 0), Rect(0, 1, 0, 1)) is None


def test_crossing_rejects_unknown_sides_and_reports_kind():
    with pytest.raises(ValueError, match="side must be one of"):
        Crossing(0.0, 1.0, "north", None)
    assert Crossing(0.1, 0.9, "bottom", "left").kind == "adjacent"
    assert Crossing(0.1, 0.9, "top", "bottom").kind == "parallel"
    assert Crossing(0.0, 0.9, None, "bottom").kind is None


def test_crossings_agree_with_sampling():
    """Random segments: a reported crossing has its middle inside and its ends on named sides;
    a miss never has a sample strictly inside."""
    rng = np.random.default_rng(7)
    zone = Rect(-1.0, 2.0, -0.5, 1.5)
    on_side = {
        "left": lambda x, y: x == pytest.approx(zone.xmin),
        "right": lambda x, y: x == pytest.approx(zone.xmax),
        "bottom": lambda x, y: y == pytest.approx(zone.ymin),
        "top": lambda x, y: y == pytest.approx(zone.ymax),
    }
    ts = np.linspace(0.0, 1.0, 401)
    hits = 0
    for _ in range(500):
        p = tuple(rng.uniform(-4, 4, 2).tolist())
        q = tuple(rng.uniform(-4, 4, 2).tolist())
        c = segment_rect_crossing(p, q, zone)

        def at(t, p=p, q=q):
            return (p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]))

        if c is None:
            assert all(zone.signed_distance(*at(t)) >= -1e-9 for t in ts)
            continue
        hits += 1
        assert 0.0 <= c.t_enter < c.t_exit <= 1.0
        assert zone.contains(*at(0.5 * (c.t_enter + c.t_exit)), strict=True)
        if c.enter_side is None:
            assert zone.contains(*p, strict=True)
        else:
            assert on_side[c.enter_side](*at(c.t_enter))
        if c.exit_side is None:
            assert zone.contains(*q, strict=True)
        else:
            assert on_side[c.exit_side](*at(c.t_exit))
    assert hits > 50


# --- corners -----------------------------------------------------------------------------------


def test_shared_corner_of_each_adjacent_pair():
    r = Rect(3, 17, -6, 2)
    assert shared_corner("left", "bottom", r) == (3.0, -6.0)
    assert shared_corner("bottom", "right", r) == (17.0, -6.0)
    assert shared_corner("right", "top", r) == (17.0, 2.0)
    assert shared_corner("top", "left", r) == (3.0, 2.0)


@pytest.mark.parametrize(
    ("a", "b", "match"),
    [
        ("left", "right", "parallel"),
        ("top", "bottom", "parallel"),
        ("top", "top", "parallel"),
        ("left", "north", "side must be one of"),
    ],
)
def test_shared_corner_rejects_parallel_or_unknown_sides(a, b, match):
    with pytest.raises(ValueError, match=match):
        shared_corner(a, b, Rect(0, 1, 0, 1))


def test_side_corners():
    r = Rect(8, 17, -6, 6)
    assert side_corners("left", r) == ((8.0, -6.0), (8.0, 6.0))
    assert side_corners("right", r) == ((17.0, -6.0), (17.0, 6.0))
    assert side_corners("bottom", r) == ((8.0, -6.0), (17.0, -6.0))
    assert side_corners("top", r) == ((8.0, 6.0), (17.0, 6.0))
    assert set(SIDES) == {"left", "right", "bottom", "top"}
    with pytest.raises(ValueError, match="side must be one of"):
        side_corners("up", r)


# --- shortest paths ------------------------------------------------------------------------


def test_shortest_path_around_an_inflated_zone():
    zone = Rect(10, 15, -4, 4).inflate(MARGIN)
    length, path = shortest_path_around((0, 0), (30, 0), [zone])
    assert length == pytest.approx(10 + 9 + math.sqrt(13**2 + 6**2))
    assert length == pytest.approx(33.3178, abs=1e-4)
    assert path in (
        [(0.0, 0.0), (8.0, 6.0), (17.0, 6.0), (30.0, 0.0)],
        [(0.0, 0.0), (8.0, -6.0), (17.0, -6.0), (30.0, 0.0)],
    )
    assert path_length(path) == pytest.approx(length)


def test_no_obstacle_gives_the_straight_line():
    assert shortest_path_around((0, 0), (3, 4), []) == (5.0, [(0.0, 0.0), (3.0, 4.0)])
    # A zone off to the side does not bend the path, nor does one it runs along.
    assert shortest_path_around((0, 0), (30, 0), [Rect(8, 17, 2, 6)])[0] == 30.0
    assert shortest_path_around((0, 6), (30, 6), [Rect(8, 17, -6, 6)])[0] == 30.0


def test_start_equal_to_goal():
    assert shortest_path_around((1, 2), (1, 2), [Rect(8, 17, -6, 6)]) == (
        0.0,
        [(1.0, 2.0), (1.0, 2.0)],
    )


def test_start_or_goal_inside_raises():
    zone = Rect(8, 17, -6, 6)
    with pytest.raises(ValueError, match="start"):
        shortest_path_around((12, 0), (30, 0), [zone])
    with pytest.raises(ValueError, match="goal"):
        shortest_path_around((0, 0), (12, 0), [zone])
    with pytest.raises(ValueError, match="finite"):
        shortest_path_around((0, math.nan), (12, 0), [zone])


def test_endpoints_on_the_boundary_are_allowed():
    zone = Rect(8, 17, -6, 6)
    length, path = shortest_path_around((8, 0), (17, 0), [zone])
    assert length == pytest.approx(6 + 9 + 6)
    assert len(path) == 4
    length, path = shortest_path_around((0, 0), (17, 6), [zone])
    assert length == pytest.approx(10 + 9)
    assert path == [(0.0, 0.0), (8.0, 6.0), (17.0, 6.0)]


def test_two_rects_side_by_side():
    rects = [Rect(0, 4, -2, 2), Rect(6, 10, -3, 3)]
    length, path = shortest_path_around((-2, 0), (12, 0), rects)
    # Over (or under) both: up to (0, 2), straight over the first to (6, 3), along the top of
    # the second, then down to the goal.
    expected = math.sqrt(8) + math.sqrt(37) + 4 + math.sqrt(13)
    assert length == pytest.approx(expected)
    assert path in (
        [(-2.0, 0.0), (0.0, 2.0), (6.0, 3.0), (10.0, 3.0), (12.0, 0.0)],
        [(-2.0, 0.0), (0.0, -2.0), (6.0, -3.0), (10.0, -3.0), (12.0, 0.0)],
    )
    assert_path_is_clear(path, rects)


def test_overlapping_rects_are_avoided_as_one_shape():
    # A bar and a taller post overlapping its right end; the bar's right corners lie inside
    # the post and are not waypoints. Going over is shorter than going under.
    rects = [Rect(0, 10, 0, 4), Rect(8, 12, -10, 10)]
    length, path = shortest_path_around((-2, 2), (14, 2), rects)
    assert path == [(-2.0, 2.0), (0.0, 4.0), (8.0, 10.0), (12.0, 10.0), (14.0, 2.0)]
    assert length == pytest.approx(math.sqrt(8) + 10 + 4 + math.sqrt(68))
    assert_path_is_clear(path, rects)
    # Around the free end of the bar instead.
    length, path = shortest_path_around((2, -2), (2, 6), rects)
    assert path == [(2.0, -2.0), (0.0, 0.0), (0.0, 4.0), (2.0, 6.0)]
    assert length == pytest.approx(4 + 4 * math.sqrt(2))


def test_enclosed_start_has_no_path():
    ring = [Rect(-5, 5, 3, 5), Rect(-5, 5, -5, -3), Rect(-5, -3, -5, 5), Rect(3, 5, -5, 5)]
    assert shortest_path_around((0, 0), (10, 0), ring) == (math.inf, [])
    assert shortest_path_around((10, 0), (0, 0), ring) == (math.inf, [])
    # Outside the ring the goal is still reachable around it.
    length, path = shortest_path_around((-10, 0), (10, 0), ring)
    assert length == pytest.approx(2 * math.sqrt(25 + 25) + 10)
    assert_path_is_clear(path, ring)


def test_random_scenes_give_clear_paths_no_longer_than_a_known_detour():
    """Random, possibly overlapping zones: the path avoids every interior, its length is the sum
    of its legs, and it is never longer than the detour over the top of the whole scene."""
    rng = np.random.default_rng(3)
    for _ in range(40):
        rects = []
        for _ in range(4):
            x, y = rng.uniform(2, 18, 2)
            w, h = rng.uniform(0.5, 3, 2)
            rects.append(Rect(x, x + w, y, y + h))
        start, goal = (0.0, 10.0), (22.0, 10.0)
        length, path = shortest_path_around(start, goal, rects)
        assert path[0] == start and path[-1] == goal
        assert length == pytest.approx(path_length(path))
        assert length >= 22.0
        assert_path_is_clear(path, rects)
        # Straight up at x = 0, across above every zone, straight down at x = 22.
        top = max(10.0, *(r.ymax for r in rects))
        assert length <= 2 * (top - 10) + 22 + 1e-9
