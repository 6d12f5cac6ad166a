"""The combined env ``UavNavigation-v1``: zones, unseen obstacles and moving UAVs at once.

Its scenario joins the three scenarios' rules and adds its own (movers clear of the static
obstacles, a safe path that keeps the zones' margin); random layouts are feasible and drawn
the same from the same seed; the env observes every part (zones, the map, the tracks) and
replays its episodes; the baseline composes its three behaviours and reaches the named cases.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from bad_input import Bad, check

import uav_nav_env  # noqa: F401
from policies import CognitionPolicy
from uav_nav_env.scenarios.navigation import (
    MOVER_CLEARANCE,
    NAVIGATION_CASES,
    ZONE_OBSTACLE_GAP,
    NavigationScenario,
    navigation_mix,
    random_navigation,
)
from uav_nav_env.scenarios.restricted_area import SAFETY_MARGIN

ENV = "UavNavigation-v1"


def _clearance_of_segment(scenario, a, b):
    static = scenario.static
    return min(
        static.clearance(tuple(np.asarray(a) + u * (np.asarray(b) - np.asarray(a))))
        for u in np.linspace(0.0, 1.0, 400)
    )


@pytest.mark.parametrize("difficulty", [0.0, 0.5, 1.0])
def test_random_layouts_are_feasible_and_keep_their_rules(difficulty):
    _, movers = navigation_mix(difficulty)
    for seed in range(4):
        s = random_navigation(np.random.default_rng(seed), difficulty)
        assert s == random_navigation(np.random.default_rng(seed), difficulty)  # seeded
        assert NavigationScenario.from_dict(s.to_dict()) == s
        assert len(s.obstacles) == movers
        assert len(s.zones) >= 1 and len(s.boxes) + len(s.cylinders) > 0
        path = s.safe_path(0.565)
        assert path is not None
        # The proven path keeps the zones' margin and the obstacles' clearance.
        for p in path[1:]:
            assert all(z.signed_distance(p[0], p[1]) >= SAFETY_MARGIN for z in s.zones)
            assert s.static.clearance(p) >= 0.565 - 0.25 * math.sqrt(3) / 2
        for o in s.obstacles:
            assert _clearance_of_segment(s, o.start, o.target) >= MOVER_CLEARANCE - 0.03
        for b in s.boxes:
            (cx, cy, _), (hx, hy, _) = b.center, b.half_extents
            for z in s.zones:
                g = z.inflate(ZONE_OBSTACLE_GAP)
                assert (
                    cx + hx <= g.xmin
                    or cx - hx >= g.xmax
                    or cy + hy <= g.ymin
                    or (cy - hy >= g.ymax)
                )


def test_explicit_parts_override_the_difficulty():
    rng = np.random.default_rng(3)
    s = random_navigation(rng, 0.0, density="dense", movers=3, crossing="head-on")
    assert len(s.obstacles) == 3
    assert sum(4 * b.half_extents[0] * b.half_extents[1] for b in s.boxes) > 0
    assert s.name == "random"


def test_a_mover_through_a_box_is_refused():
    with pytest.raises(ValueError, match=r"obstacles\[0\] flies .* from boxes\[0\]"):
        NavigationScenario(
            (0, 0, 0), (20, 0, 2), boxes=[((10, 0, 1), (0.5, 0.5, 1))],
            obstacles=[((10, -6, 1.5), (10, 6, 1.5))],
        )  # fmt: skip


def test_a_target_within_a_zones_margin_is_infeasible():
    # Outside the zone, but 1 m from it: no safe path ends there.
    near = NavigationScenario((0, 0, 0), (13, 0, 2), ((8, 12, -3, 3),))
    with pytest.raises(
        ValueError, match=r"keeps 0.565 m .* 2.56 m \(SAFETY_MARGIN, 2 m, plus that clearance\)"
    ):
        near.check_feasible(0.565)
    NavigationScenario((0, 0, 0), (15, 0, 2), ((8, 12, -3, 3),)).check_feasible(0.565)


@pytest.mark.parametrize(("gap", "feasible"), [(2.4, False), (2.75, True)])
def test_the_zones_margin_is_the_papers_plus_the_clearance(gap, feasible):
    # The goal ``gap`` m past a zone's face: the airframe with its margin (0.565 m from the
    # centre) must keep SAFETY_MARGIN, so the centre keeps 2.565 m, as the message says.
    s = NavigationScenario((0, 0, 0), (12 + gap, 0, 2), ((8, 12, -3, 3),))
    assert (s.safe_path(0.565) is not None) is feasible
    assert s.safe_path(0.01) is not None  # a point body needs 2 m only


def test_a_safe_path_is_the_callers_own_list():
    s = NavigationScenario((0, 0, 0), (10, 0, 2), ((4, 6, -1, 1),))
    path = s.safe_path(0.565)
    assert path is not None and len(path) > 2
    n = len(path)
    path.clear()
    again = NavigationScenario((0, 0, 0), (10, 0, 2), ((4, 6, -1, 1),)).safe_path(0.565)
    assert again is not None and len(again) == n


def test_overtaking_beyond_two_movers_is_refused_up_front():
    with pytest.raises(ValueError, match=r"crossing='overtaking' takes at most 2 obstacles, got 3"):
        gym.make(ENV, crossing="overtaking", num_obstacles=3, max_obstacles=4)
    with pytest.raises(ValueError, match=r"takes at most 2 obstacles, got 4"):
        random_navigation(np.random.default_rng(0), movers=4, crossing="overtaking")
    gym.make(ENV, crossing="overtaking", num_obstacles=2).close()


def test_a_layout_too_large_to_prove_names_its_parts():
    with pytest.raises(ValueError, match=r"too large to prove a path .* bring the start, target, "
                       r"zones, obstacles and movers closer together"):  # fmt: skip
        gym.make(ENV, target=(10, 0, 2), zones=[(-499, -498, -499, -498)])


def test_env_observes_every_part_and_replays():
    env = gym.make(ENV)
    try:
        obs, info = env.reset(seed=4)
        s = info["scenario"]
        assert s["zones"] and s["boxes"] and len(s["obstacles"]) == 1
        zones = obs["zones"].reshape(-1, 5)
        assert zones[: len(s["zones"]), 4].tolist() == [1.0] * len(s["zones"])
        for _ in range(20):
            obs, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        assert not (terminated or truncated)
        tracks = obs["obstacles"].reshape(2, 51, 4)
        assert np.abs(tracks[0, :, :3]).sum() > 0 and not tracks[1].any()  # one mover
        assert (obs["local_map"] != -1).mean() > 0.3  # the map knows the space around it
        assert math.isfinite(info["obstacle_distance"]) and info["zone_distance"] > 0
        first = [obs]
        _, info2 = env.reset(seed=9, options={"scenario": s})
        assert info2["scenario"] == s
    finally:
        env.close()
    # The same seed gives the same episode, bit for bit.
    again = gym.make(ENV)
    try:
        obs, _ = again.reset(seed=4)
        for _ in range(20):
            obs, *_ = again.step(np.zeros(3, dtype=np.float32))
        assert all(np.array_equal(obs[k], first[0][k]) for k in obs)
    finally:
        again.close()


@pytest.mark.parametrize("case", sorted(NAVIGATION_CASES))
def test_the_baseline_reaches_the_named_cases(case):
    env = gym.make(ENV, case=case)
    policy = CognitionPolicy.for_env(env, seed=0)
    try:
        obs, info = env.reset(seed=0)
        min_zone, min_sep = info["zone_distance"], info["obstacle_distance"]
        terminated = truncated = False
        while not (terminated or truncated):
            action, _ = policy.predict(obs)
            obs, _, terminated, truncated, info = env.step(action)
            min_zone = min(min_zone, info["zone_distance"])
            min_sep = min(min_sep, info["obstacle_distance"])
    finally:
        env.close()
    assert info["is_success"] and not info["collision"]
    assert min_zone > 0  # never in a zone
    radius = env.unwrapped.vehicle.radius
    assert min_sep > 2 * radius  # never touched a mover
    assert info["sim_time"] < 60.0


BAD = [
    Bad("unknown case", "make('UavNavigation-v1', case='wall')",
        r"unknown case 'wall'; NAVIGATION_CASES has \['corridor-crossing', 'zone-wall'\]"),
    Bad("case with a random part", "make('UavNavigation-v1', case='zone-wall', density='dense')",
        r"density set random layouts only; a named case or a custom layout has its own"),
    Bad("custom layout without a target", "make('UavNavigation-v1', zones=[[4, 8, -3, 3]])",
        r"a custom layout needs target; missing \['target'\]"),
    Bad("custom zone around the target",
        "make('UavNavigation-v1', target=(6, 0, 2), zones=[[4, 8, -3, 3]])",
        r"target \(6.0, 0.0, 2.0\) lies inside restricted zone 0"),
    Bad("too many movers", "make('UavNavigation-v1', num_obstacles=3)",
        r"num_obstacles \(moving UAVs, at most max_obstacles=2 and 4\)"),
    Bad("bad crossing", "make('UavNavigation-v1', crossing='sideways')",
        r"unknown crossing 'sideways'; choose from \['head-on'"),
    Bad("difficulty out of range", "make('UavNavigation-v1', difficulty=1.5)",
        r"difficulty must be .*\[0, 1\]"),
    Bad("bad density", "make('UavNavigation-v1', density='packed')",
        r"unknown density 'packed'"),
    Bad("replayed scenario with an unknown key",
        "env = gym.make('UavNavigation-v1')\n"
        "env.reset(seed=0, options={'scenario': {'start': [0, 0, 0], 'target': [9, 0, 2], "
        "'walls': []}})",
        r"options\['scenario'\]: .*walls"),
    Bad("replayed mover through a box",
        "env = gym.make('UavNavigation-v1')\n"
        "env.reset(seed=0, options={'scenario': {'start': [0, 0, 0], 'target': [20, 0, 2], "
        "'boxes': [[[10, 0, 1], [0.5, 0.5, 1]]], 'obstacles': [[[10, -6, 1.5], [10, 6, 1.5]]]}})",
        r"options\['scenario'\]: obstacles\[0\] flies"),
]  # fmt: skip


@pytest.mark.parametrize("row", [b.param() for b in BAD])
def test_bad_input(row):
    check(row)


def test_the_difficultys_movers_are_capped_by_what_the_observation_holds():
    """At difficulty 1 the mix has two moving UAVs; with max_obstacles=1 a layout gets one."""
    env = gym.make("UavNavigation-v1", max_obstacles=1, difficulty=1.0)
    try:
        counts = [len(env.reset(seed=seed)[1]["scenario"]["obstacles"]) for seed in range(3)]
    finally:
        env.close()
    assert counts == [1, 1, 1]


def test_a_crowded_random_layout_is_found_where_fifty_draws_were_not_enough():
    """Seed 16, dense with 4 movers, needed more than 50 whole-layout draws; the default
    leaves room for such draws."""
    layout = random_navigation(np.random.default_rng(16), difficulty=0.5, movers=4, density="dense")
    assert len(layout.obstacles) == 4 and layout.safe_path(0.55) is not None
