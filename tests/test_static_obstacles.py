"""UavStaticObstacles-v0: scenarios, named layouts, random feasible worlds, and a map that starts
unknown and learns only from the sensor."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from uav_nav_env.mapping import make_map
from uav_nav_env.scenarios.static_obstacles import (
    STATIC_CASES,
    BoxObstacle,
    StaticObstacleScenario,
    random_static_obstacles,
)

ENV = "UavStaticObstacles-v0"


@pytest.mark.parametrize("case", sorted(STATIC_CASES))
def test_named_layouts_build_and_render(case):
    env = gym.make(ENV, case=case, render_mode="rgb_array")
    try:
        _, info = env.reset(seed=0)
        assert info["scenario"]["name"] == case
        assert env.unwrapped.world is not None
        n_bodies = len(env.unwrapped.world.bodies)
        s = STATIC_CASES[case]
        assert n_bodies == 2 + len(s.boxes) + len(s.cylinders)  # ground, UAV, obstacles
        assert env.render().dtype == np.uint8
    finally:
        env.close()


@pytest.mark.parametrize("seed", range(6))
def test_random_worlds_are_feasible_and_replayable(seed):
    from uav_nav_env.scenarios.feasibility import GroundTruthGrid, plan

    s = random_static_obstacles(np.random.default_rng(seed))
    assert 10.0 <= np.hypot(*s.target[:2]) <= 30.0 and 1.0 <= s.target[2] <= 4.0
    assert len(s.boxes) + len(s.cylinders) > 0
    grid = GroundTruthGrid(
        s.arena(), 0.25, 0.55, [(b.center, b.half_extents) for b in s.boxes],
        [(c.center, c.radius, c.height) for c in s.cylinders],
    )  # fmt: skip
    assert plan(grid, (0.0, 0.0, 1.0), s.target) is not None
    assert StaticObstacleScenario.from_dict(json.loads(json.dumps(s.to_dict()))) == s
    assert random_static_obstacles(np.random.default_rng(seed)) == s


def test_the_map_starts_unknown_and_holds_only_the_first_capture():
    """After reset the env's map is exactly a new map plus one capture from the start pose."""
    env = gym.make(ENV, case="wall").unwrapped
    try:
        env.reset(seed=0)
        world, body = env.world, env.uav.body
        fresh = make_map(env.arena, env.map_resolution)
        assert np.all(np.isnan(fresh.log_odds))
        pos, orn = world.pose(body)
        for cloud in env.rig.capture(world, pos, orn, exclude=(body,), method=env.depth_method):
            fresh.insert(cloud)
        np.testing.assert_array_equal(env.map.log_odds, fresh.log_odds)
        # A second reset starts over: nothing carries from the previous episode.
        for _ in range(10):
            env.step(np.array([1.0, 0.0, 1.0], np.float32))
        env.reset(seed=0)
        np.testing.assert_array_equal(env.map.log_odds, fresh.log_odds)
    finally:
        env.close()


def test_crashing_into_the_wall_is_a_collision():
    env = gym.make(ENV, obstacles=[((4.0, 0.0, 2.0), (0.2, 5.0, 2.0))], target=(8.0, 0.0, 2.0))
    try:
        env.reset(seed=0)
        for _ in range(200):
            *_, terminated, _, info = env.step(np.array([1.0, 0.0, 0.5], np.float32))
            if terminated:
                break
        assert terminated and info["collision"] and not info["is_success"]
        assert info["min_clearance"] == 0.0
    finally:
        env.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"case": "maze"}, "unknown case 'maze'"),
        ({"density": "crowded"}, "unknown density 'crowded'"),
        ({"density": 0.9}, "fraction"),
        ({"obstacles": [((4, 0, 2), (0.2, 5, 2))]}, r"needs target; missing \[.target.\]"),
        ({"obstacles": [((4, 0, 2), (0.0, 5, 2))], "target": (8, 0, 2)}, "positive"),
        (
            {"obstacles": [((8, 0, 2), (1, 1, 2))], "target": (8, 0, 2)},
            "target .* from an obstacle",
        ),
        ({"obstacles": [((0, 0, 1), (1, 1, 1))], "target": (8, 0, 2)}, "start .* from an obstacle"),
        ({"obstacles": [((4, np.nan, 2), (1, 1, 1))], "target": (8, 0, 2)}, "finite"),
        ({"case": "wall", "target": (8, 0, 2)}, "either case"),
    ],
)
def test_bad_kwargs_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kwargs)


def test_box_geometry():
    b = BoxObstacle((0, 0, 1), (1, 2, 1))
    assert b.distance((3, 0, 1)) == 2.0 and b.distance((0, 0, 1)) == 0.0 and b.top == 2.0


@pytest.mark.parametrize("case", sorted(STATIC_CASES))
def test_the_baseline_gets_through_every_named_layout(case):
    from experiments.episodes import run_episode
    from policies import CognitionPolicy

    env = gym.make(ENV, case=case)
    try:
        r = run_episode(env, CognitionPolicy.for_env(env, seed=0), 0, case)
    finally:
        env.close()
    assert r.success and not r.collision, r.end


@pytest.mark.parametrize("seed", [20, 29, 36, 65])
def test_the_baseline_in_random_medium_worlds(seed):
    """Seeds 29, 36 and 65 once timed out hovering around the target: the loop memory took
    the slow final approach inside one cell for a loop."""
    from experiments.episodes import run_episode
    from policies import CognitionPolicy

    env = gym.make(ENV)
    try:
        r = run_episode(env, CognitionPolicy.for_env(env, seed=seed), seed, f"seed {seed}")
    finally:
        env.close()
    assert r.success and not r.collision, r.end
    assert r.time_s < 40.0  # the hovering failures ran to the 120 s limit


def test_decisions_depend_only_on_the_observation():
    """Replayed to a policy made for another world, a whole episode's observations give the
    same actions step by step; with the map window blanked (all free) they do not, so the
    map the policy observes, not the world the env hides, is what turns it."""
    from policies import CognitionPolicy

    envs = [gym.make(ENV, case="wall"), gym.make(ENV, case="pillars")]
    try:
        flown = CognitionPolicy.for_env(envs[0], seed=0)
        observations, actions = [], []
        obs, _ = envs[0].reset(seed=0)
        done, start = False, True
        while not done:
            action, _ = flown.predict(obs, episode_start=np.array([start]))
            observations.append(obs)
            actions.append(action)
            obs, _, terminated, truncated, info = envs[0].step(action)
            done, start = terminated or truncated, False
        assert info["is_success"]
        replayed = _replay(CognitionPolicy.for_env(envs[1], seed=0), observations)
        np.testing.assert_array_equal(replayed, actions)
        blank = [{**o, "local_map": np.zeros_like(o["local_map"])} for o in observations]
        assert not np.array_equal(_replay(CognitionPolicy.for_env(envs[1], seed=0), blank),
                                  actions)  # fmt: skip
    finally:
        for e in envs:
            e.close()


def test_the_policys_reset_forgets_the_static_memory_too():
    """After ``reset()`` (not an episode start), an episode replays as to a new policy."""
    from policies import CognitionPolicy

    env = gym.make(ENV, case="wall")
    try:
        policy = CognitionPolicy.for_env(env, seed=0)
        observations = []
        obs, _ = env.reset(seed=0)
        for n in range(80):
            action, _ = policy.predict(obs, episode_start=np.array([n == 0]))
            observations.append(obs)
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
        fresh = _replay(CognitionPolicy.for_env(env, seed=0), observations)
        used = CognitionPolicy.for_env(env, seed=0)
        _replay(used, observations)  # its memory now holds an episode's visits and progress
        used.reset()
        again = [used.predict(o)[0] for o in observations]
    finally:
        env.close()
    np.testing.assert_array_equal(again, fresh)


def _replay(policy, observations):
    return [
        policy.predict(o, episode_start=np.array([i == 0]))[0] for i, o in enumerate(observations)
    ]


def test_a_finer_map_behind_a_coarse_window():
    """A 0.1 m map seen through a 0.2 m window: the observation keeps its size."""
    from experiments.episodes import run_episode
    from policies import CognitionPolicy

    fine = gym.make(ENV, case="wall", map_resolution=0.1, map_window_cell=0.2)
    coarse = gym.make(ENV, case="wall")
    try:
        assert fine.observation_space == coarse.observation_space
        r = run_episode(fine, CognitionPolicy.for_env(fine, seed=0), 0, "wall")
        assert r.success and not r.collision
    finally:
        fine.close()
        coarse.close()
    with pytest.raises(ValueError, match="map_window_cell"):
        gym.make(ENV, map_resolution=0.1, map_window_cell=0.3)
