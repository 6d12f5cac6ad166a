"""Crossing rules 2 (``UavDynamicObstacle-v2``, ``UavNavigation-v2``) and rule 1 kept as it was.

Rule 2 fixes two defects of the random conflicts. A "from below" obstacle had its run-up cut
to its climb's room above 0.6 m, so it reached the conflict point seconds before the UAV and
hovered there: flown straight (the UAV at its nominal 1.3 m/s, the obstacle at its speed,
both from t = 0), the two came no closer than a median 3 m. And two obstacles of a layout
could fly through each other. The checks here are on the idealised straight flights the
generators are timed with, sampled independently of ``mover_gap``'s closed form; rule 1 (the
v0 and v1 ids) must draw the old layouts bit for bit: the digests below were recorded from
the generators before rule 2 existed.
"""

from __future__ import annotations

import hashlib
import json
import math

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from uav_nav_env.envs.registration import ENV_KWARGS, ENVS, LATEST
from uav_nav_env.scenarios.dynamic_obstacle import (
    CROSSING_KINDS,
    CROSSING_RULES,
    MOVER_RADIUS,
    MOVER_SEPARATION,
    UAV_NOMINAL_SPEED,
    ObstaclePath,
    mover_gap,
    random_crossing,
)
from uav_nav_env.scenarios.navigation import random_navigation

SEEDS = range(200)
DT = 0.005  # s, the sampling of the idealised flights
FIREFLY_RADIUS = 0.315
NAV_CLEARANCE = 0.565  # the firefly's radius plus FEASIBILITY_MARGIN, as the env proves

# sha256 over the concatenated sha256 of json.dumps(scenario.to_dict()) for seeds 0-199
# (np.random.default_rng(seed)), recorded from the generators before crossing_rules existed.
V1_CROSSINGS = {
    # (kind, obstacles, obstacle_speed): digest
    (None, 1, 1.0): "401f812589790836b9569e4f89fd3d3acec23b232f21031b8af1191409634356",
    (None, 2, 1.0): "2a11b99740be0e919a2b0bb4d88d8718f8605569744761e918cd0bc2abc39116",
    (None, 3, 1.0): "d3933f47c37be83882f782dd558e414a219c6c1ca8324ee1904b9a84d283c957",
    (None, 4, 1.0): "3c711c378737d930c93120228e61aeeb66a8aaf6c7f657daba04dd2887bf63c5",
    (None, 4, 2.0): "8d89805f53ec9d94b345053a6a4588fe852255535ef9e63ee3fed56de38a8373",
    ("from below", 1, 1.0): "62d4d095ef3eb5823b9a615ced37a451f82fc30a3779092cffd10f5853de636d",
    ("head-on", 4, 1.0): "b31635c9c7c39b025f0c13e4994736c424640a13274a5353600fbe02880c5cb5",
}
# The same for random_navigation(default_rng(seed), difficulty, movers=movers,
# clearance=0.565), seeds 0-19, with the seeds whose rule-1 movers came within
# MOVER_SEPARATION of each other (the v1 defect).
NAV_CONFIGS = [(1.0, None), (0.5, 3), (0.5, 4)]
V1_NAVIGATION = {
    (1.0, None): ("6cefaa4eabcec38b899f202cd60ca9e25278a14bfa723ba99eb2b88ca675f1ca", [2]),
    (0.5, 3): ("cc6061c6cb71d2ebfe95a6d2f29dda58b0525bb6e3e08ad6fa31505ec0dcfa78", [15, 16, 18]),
    (0.5, 4): ("315d90c028dde3cf0e11da912344d23e9e80caa5cd6abdbb4c661b5c60506229", [9, 14, 17]),
}
NAV_SEEDS = range(20)


def _digest(scenarios):
    each = (hashlib.sha256(json.dumps(s.to_dict()).encode()).hexdigest() for s in scenarios)
    return hashlib.sha256("".join(each).encode()).hexdigest()


def _flight(start, target, speed, t):
    """Positions at times ``t`` flying ``start`` -> ``target`` at ``speed``, then hovering."""
    a, b = np.asarray(start, dtype=np.float64), np.asarray(target, dtype=np.float64)
    length = float(np.linalg.norm(b - a))
    return a + (b - a) / length * np.minimum(speed * t, length)[:, None]


def _sampled_gap(paths, speed):
    """Least sampled distance between any two obstacles' idealised flights (and hovers)."""
    longest = max(p.length for p in paths) / speed
    t = np.append(np.arange(0.0, longest + DT, DT), longest + 1.0)
    flights = [_flight(p.start, p.target, speed, t) for p in paths]
    return min(
        float(np.linalg.norm(flights[i] - flights[j], axis=1).min())
        for i in range(len(paths))
        for j in range(i + 1, len(paths))
    )


def _uav_gap(scenario, speed):
    """Least distance between the UAV flown straight at its nominal speed and the obstacle."""
    (o,) = scenario.obstacles
    end = max(math.dist(scenario.start, scenario.target) / UAV_NOMINAL_SPEED, o.length / speed)
    t = np.arange(0.0, end + DT, DT)
    uav = _flight(scenario.start, scenario.target, UAV_NOMINAL_SPEED, t)
    return float(np.linalg.norm(uav - _flight(o.start, o.target, speed, t), axis=1).min())


def test_the_rules_are_1_and_2_and_the_separation_is_two_fireflies_and_half_a_metre():
    assert CROSSING_RULES == (1, 2)
    assert MOVER_RADIUS == FIREFLY_RADIUS
    assert math.isclose(MOVER_SEPARATION, 2 * FIREFLY_RADIUS + 0.5)


@pytest.mark.parametrize("speed", [1.0, 0.5, 2.0])
def test_v2_from_below_obstacles_meet_the_uav_flown_straight(speed):
    gaps = [
        _uav_gap(random_crossing(np.random.default_rng(s), "from below", 1, speed), speed)
        for s in SEEDS
    ]
    assert max(gaps) < 0.1, (np.median(gaps), max(gaps))
    if speed == 1.0:  # rule 1 cut the run-up short: the obstacle waited ~3 m off the path
        old = [
            _uav_gap(
                random_crossing(np.random.default_rng(s), "from below", 1, 1.0, crossing_rules=1),
                1.0,
            )
            for s in range(50)
        ]
        assert np.median(old) > 2.5


def test_v2_from_below_starts_no_lower_than_0_6_m_and_climbs_through_the_meeting_point():
    for s in SEEDS:
        sc = random_crossing(np.random.default_rng(s), "from below", 1, 1.0)
        (o,) = sc.obstacles
        assert o.start[2] >= 0.6 - 1e-9 and o.target[2] > o.start[2]
        assert o.target[2] - sc.start[2] > 0.0  # it passes the UAV's height, climbing


@pytest.mark.parametrize("kind", [k for k in CROSSING_KINDS if k != "from below"])
def test_v2_draws_every_other_kind_as_v1(kind):
    for s in SEEDS:
        new = random_crossing(np.random.default_rng(s), kind, 1, 1.0)
        assert new == random_crossing(np.random.default_rng(s), kind, 1, 1.0, crossing_rules=1)


@pytest.mark.parametrize(
    ("kind", "n", "speed"),
    [(None, 2, 1.0), (None, 3, 1.0), (None, 4, 1.0), (None, 4, 2.0), (None, 3, 0.5),
     ("head-on", 4, 1.0), ("crossing", 4, 1.0), ("overtaking", 2, 1.0)],
)  # fmt: skip
def test_v2_obstacles_keep_apart_flying_and_hovering(kind, n, speed):
    too_close = 0
    for s in SEEDS:
        try:
            sc = random_crossing(np.random.default_rng(s), kind, n, speed)
        except RuntimeError:
            assert kind == "overtaking"  # rule 1's room for two overtaken: unchanged
            continue
        paths = sc.obstacles
        assert _sampled_gap(paths, speed) >= MOVER_SEPARATION
        assert mover_gap(paths, speed) >= MOVER_SEPARATION
        assert all(
            math.dist(a.target, b.target) >= MOVER_SEPARATION
            for i, a in enumerate(paths)
            for b in paths[i + 1 :]
        )
        if kind is None:
            old = random_crossing(np.random.default_rng(s), kind, n, speed, crossing_rules=1)
            too_close += _sampled_gap(old.obstacles, speed) < 2 * FIREFLY_RADIUS
    if kind is None and speed == 1.0:
        assert too_close > 0  # the v1 defect the rule removes: airframes that touch


def test_mover_gap_is_the_exact_least_distance():
    rng = np.random.default_rng(7)
    for _ in range(300):
        ends = rng.uniform((-5, -5, 0.5), (5, 5, 4), (4, 3))
        if min(math.dist(ends[0], ends[1]), math.dist(ends[2], ends[3])) < 0.5:
            continue
        a, b = ObstaclePath(ends[0], ends[1]), ObstaclePath(ends[2], ends[3])
        speed = float(rng.uniform(0.1, 2.0))
        exact, sampled = mover_gap([a, b], speed), _sampled_gap([a, b], speed)
        assert exact <= sampled + 1e-9 and sampled - exact < 2 * speed * DT
    assert mover_gap([a], 1.0) == math.inf
    # Hovering counts: the second passes through the first's target after it arrived.
    first = ObstaclePath((0.0, 0.0, 2.0), (1.0, 0.0, 2.0))
    second = ObstaclePath((-3.0, 0.0, 2.0), (4.0, 0.0, 2.0))
    assert mover_gap([first, second], 1.0) == pytest.approx(0.0)


def test_v2_navigation_movers_keep_apart_and_v1_draws_as_before():
    for difficulty, movers in NAV_CONFIGS:
        digest, defects = V1_NAVIGATION[difficulty, movers]
        old = [
            random_navigation(
                np.random.default_rng(s), difficulty, movers=movers, clearance=NAV_CLEARANCE,
                crossing_rules=1,
            )
            for s in NAV_SEEDS
        ]  # fmt: skip
        assert _digest(old) == digest
        close = [
            s for s, o in zip(NAV_SEEDS, old, strict=True) if mover_gap(o.obstacles, 1.0) < 1.13
        ]
        assert close == defects
        for s in NAV_SEEDS:
            new = random_navigation(
                np.random.default_rng(s), difficulty, movers=movers, clearance=NAV_CLEARANCE
            )
            assert len(new.obstacles) == (2 if movers is None else movers)
            assert _sampled_gap(new.obstacles, 1.0) >= MOVER_SEPARATION, (difficulty, movers, s)


@pytest.mark.parametrize(("kind", "n", "speed"), sorted(V1_CROSSINGS, key=str))
def test_v1_crossings_draw_as_before(kind, n, speed):
    scenarios = [
        random_crossing(np.random.default_rng(s), kind, n, speed, crossing_rules=1) for s in SEEDS
    ]
    assert _digest(scenarios) == V1_CROSSINGS[kind, n, speed]


@pytest.mark.parametrize("bad", [0, 3, -1, 2.0, 1.5, True, "2", None, np.array([2])])
def test_crossing_rules_other_than_1_or_2_are_refused(bad):
    match = r"crossing_rules must be an int in \[1, 2\]"
    with pytest.raises(ValueError, match=match):
        random_crossing(np.random.default_rng(0), crossing_rules=bad)
    with pytest.raises(ValueError, match=match):
        random_navigation(np.random.default_rng(0), 0.0, crossing_rules=bad)
    for env_id in ("UavDynamicObstacle-v2", "UavNavigation-v2"):
        with pytest.raises(ValueError, match=match):
            gym.make(env_id, crossing_rules=bad)


def test_crossing_rules_take_numpy_ints_and_0_d_arrays():
    for value in (np.int64(1), np.array(2)):
        env = gym.make("UavDynamicObstacle-v2", crossing_rules=value)
        assert env.unwrapped.crossing_rules == int(value)
        env.close()


def test_registry_pins_rule_1_on_the_old_ids_and_latest_is_v2():
    assert LATEST["UavDynamicObstacle"] == "UavDynamicObstacle-v2"
    assert LATEST["UavNavigation"] == "UavNavigation-v2"
    for old in ("UavDynamicObstacle-v0", "UavDynamicObstacle-v1", "UavNavigation-v1"):
        assert ENV_KWARGS[old]["crossing_rules"] == 1
        assert gym.spec(old).kwargs["crossing_rules"] == 1
    for env_id, old in (
        ("UavDynamicObstacle-v2", "UavDynamicObstacle-v1"),
        ("UavNavigation-v2", "UavNavigation-v1"),
    ):
        assert env_id not in ENV_KWARGS and ENVS[env_id] == ENVS[old]
        spec = gym.spec(env_id)
        assert spec.entry_point == gym.spec(old).entry_point
        assert spec.max_episode_steps == gym.spec(old).max_episode_steps
        env = gym.make(env_id)
        assert env.unwrapped.crossing_rules == 2
        env.close()
    assert ENV_KWARGS["UavDynamicObstacle-v0"]["sensor_every"] == 3  # v0's pins kept


def test_the_envs_draw_their_rules_layouts_and_the_named_cases_are_unchanged():
    # Seed 3 draws a "from below" crossing: the two versions' layouts differ there only.
    expected = {
        rules: random_crossing(np.random.default_rng(3), crossing_rules=rules).to_dict()
        for rules in (1, 2)
    }
    assert expected[1] != expected[2]
    for env_id, rules in (("UavDynamicObstacle-v1", 1), ("UavDynamicObstacle-v2", 2)):
        env = gym.make(env_id)
        try:
            _, info = env.reset(seed=3)
            got = {k: info["scenario"][k] for k in ("start", "target", "obstacles")}
            assert got == {k: expected[rules][k] for k in ("start", "target", "obstacles")}
            _, info = env.reset(seed=3, options={"scenario": expected[3 - rules]})
            assert info["scenario"]["obstacles"] == expected[3 - rules]["obstacles"]
        finally:
            env.close()
    for env_id, case in (("UavDynamicObstacle", "4.3"), ("UavNavigation", "corridor-crossing")):
        scenarios = []
        for version in ("v1", "v2"):
            env = gym.make(f"{env_id}-{version}", case=case)
            try:
                scenarios.append(env.reset(seed=0)[1]["scenario"])
            finally:
                env.close()
        assert scenarios[0] == scenarios[1]


@pytest.mark.parametrize("rules", [1, 2])
def test_two_overtaken_obstacles_are_drawn_for_every_seed(rules):
    # 100 draws ran out on 28 of these 300 seeds (RuntimeError in reset); a layout kept within
    # fewer draws is the same whatever the limit, so no other seed's layout moves.
    for seed in range(300):
        scenario = random_crossing(
            np.random.default_rng(seed), "overtaking", 2, crossing_rules=rules
        )
        assert len(scenario.obstacles) == 2
