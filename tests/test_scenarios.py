"""Restricted-area scenarios: the paper's Table I as data, random layouts, JSON replay."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from experiments.episodes import shortest_safe_path
from uav_nav_env.geometry.planar import Rect, shortest_path_around
from uav_nav_env.scenarios import TABLE_I, RestrictedAreaScenario, Zone, random_restricted_area
from uav_nav_env.scenarios.restricted_area import SAFETY_MARGIN, as_zone


def test_table_i_is_the_papers():
    rows = {c: (s.target, s.zones[0].as_tuple()) for c, s in TABLE_I.items()}
    assert rows == {
        "1.1": ((30.0, 0.0, 2.0), (10.0, 15.0, -4.0, 4.0)),
        "1.2": ((10.0, 3.0, 2.0), (5.0, 15.0, -4.0, 0.0)),
        "1.3": ((20.0, 8.0, 2.0), (10.0, 25.0, -4.0, 4.0)),
        "1.4": ((25.0, 3.0, 2.0), (10.0, 15.0, -4.0, 4.0)),
    }
    assert all(s.start == (0.0, 0.0, 0.0) for s in TABLE_I.values())


@pytest.mark.parametrize("seed", range(40))
def test_random_layouts_are_feasible(seed):
    """The evaluator's shortest safe path exists, detours by no more than going round each
    extended zone, and keeps the margin from every zone along its whole length."""
    s = random_restricted_area(np.random.default_rng(seed))
    distance = math.hypot(s.target[0], s.target[1])
    assert 15.0 <= distance <= 40.0 and 1.0 <= s.target[2] <= 4.0
    assert 1 <= len(s.zones) <= 4
    for z in s.zones:
        assert z.signed_distance(0, 0) > SAFETY_MARGIN + 1.0
        assert z.signed_distance(*s.target[:2]) > SAFETY_MARGIN + 1.0
    arena = s.arena()
    assert arena.contains(s.target) and arena.lo[2] < 0.0
    length = shortest_safe_path(s.to_dict(), s.start)
    extended = [Rect(*z.as_tuple()).inflate(SAFETY_MARGIN) for z in s.zones]
    flat, waypoints = shortest_path_around(s.start[:2], s.target[:2], extended)
    assert length == math.hypot(flat, s.target[2] - s.start[2])  # the evaluator's path
    # An extended zone blocks the straight line; the path goes round half of each at most
    # (they stay apart, so no such detour meets another).
    detours = sum((r.xmax - r.xmin) + (r.ymax - r.ymin) for r in extended)
    assert distance < flat <= distance + detours
    assert waypoints[0] == s.start[:2] and waypoints[-1] == s.target[:2]
    for p, q in itertools.pairwise(waypoints):
        for t in np.linspace(0.0, 1.0, 101):
            x, y = p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])
            assert arena.lo[0] <= x <= arena.hi[0] and arena.lo[1] <= y <= arena.hi[1]
            for z in s.zones:
                assert z.signed_distance(x, y) >= SAFETY_MARGIN - 1e-9, (p, q, z)


def test_same_seed_same_layout_and_json_round_trip():
    a = random_restricted_area(np.random.default_rng(5))
    b = random_restricted_area(np.random.default_rng(5))
    assert a == b
    assert RestrictedAreaScenario.from_dict(json.loads(json.dumps(a.to_dict()))) == a


def test_zone_geometry():
    z = Zone(10, 15, -4, 4)
    assert z.signed_distance(0, 0) == 10.0 and z.signed_distance(12, 0) == -2.0
    assert z.signed_distance(17, 7) == pytest.approx(math.hypot(2, 3))
    assert z.inflate(2).as_tuple() == (8, 17, -6, 6)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Zone(5, 5, 0, 1), "xmin < xmax"),
        (lambda: Zone(0, 1, 2, -2), "ymin < ymax"),
        (lambda: Zone(0, float("nan"), 0, 1), "finite"),
        (lambda: as_zone("zone", (1, 2, 3)), "xmin, xmax, ymin, ymax"),
        (lambda: RestrictedAreaScenario((0, 0, 0), (5, 0, -1), ()), "below the ground"),
        (lambda: RestrictedAreaScenario((0, 0), (5, 0, 1), ()), "start must be 3"),
        (lambda: RestrictedAreaScenario.from_dict({"start": [0, 0, 0]}), "missing"),
        (lambda: RestrictedAreaScenario.from_dict([1, 2]), "mapping"),
        (lambda: random_restricted_area(np.random.default_rng(0), max_zones=0), "max_zones"),
    ],
)
def test_bad_scenarios_raise(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize("margin", [-5.0, "2", 1e6, float("nan")])
def test_random_restricted_area_names_a_bad_margin(margin):
    # -5 raised Rect's own error without naming the margin, "2" a TypeError, 1e6 spun for
    # 1000 draws and said no layout could be drawn.
    with pytest.raises(ValueError, match=r"^margin must be a number in \[0, 5\] m, got "):
        random_restricted_area(np.random.default_rng(0), margin=margin)


def test_at_difficulty_zero_the_targets_kept_are_nine_to_fifteen_metres_away():
    # The docs said 8-15 m: below about 9 m no zone keeps its clearance from both ends.
    distances = [
        float(
            np.hypot(*random_restricted_area(np.random.default_rng(s), difficulty=0.0).target[:2])
        )
        for s in range(150)
    ]
    assert 9.0 < min(distances) < 9.6
    assert max(distances) <= 15.0
