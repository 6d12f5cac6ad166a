"""UavRestrictedArea-v0 with the paper's cases and random layouts, flown by the baseline."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from experiments.episodes import run_episode, summary
from experiments.evaluate import evaluate
from policies import CognitionPolicy
from uav_nav_env.scenarios import TABLE_I

ENV = "UavRestrictedArea-v0"


@pytest.fixture(scope="module")
def table_i():
    return {r.label: r for r in evaluate(ENV, "baseline", cases=list(TABLE_I))}


@pytest.mark.parametrize("case", sorted(TABLE_I))
def test_table_i_case_reaches_the_target_without_intrusion(table_i, case):
    r = table_i[case]
    assert r.success, r.end
    assert r.min_zone_m >= 0.0 and r.in_zone_s == 0.0
    assert r.ratio <= 1.15
    assert not r.collision and r.max_tilt_deg < 35.0


def test_case_1_2_takes_the_adjacent_corner(table_i):
    """The path crosses the extended box's left and top sides: the UAV rounds their corner."""
    path = table_i["1.2"].path
    corner = np.array([3.0, 2.0])
    assert np.min(np.linalg.norm(path[:, :2] - corner, axis=1)) < 1.0
    assert np.all(path[:, 1] > -0.2)  # never on the zone's side


def test_case_1_4_takes_the_shorter_side(table_i):
    path = table_i["1.4"].path
    assert path[:, 1].max() > 5.5 and path[:, 1].min() > -0.5


def test_case_1_1_breaks_the_tie_by_the_policy_seed():
    sides = set()
    for seed in range(6):
        env = gym.make(ENV, case="1.1")
        try:
            r = run_episode(env, CognitionPolicy.for_env(env, seed=seed), 0, "1.1")
        finally:
            env.close()
        assert r.success and r.min_zone_m >= 0.0
        sides.add(int(np.sign(r.path[np.argmax(np.abs(r.path[:, 1])), 1])))
    assert sides == {-1, 1}


def test_random_layouts():
    results = evaluate(ENV, "baseline", seeds=20, seed_start=100)
    s = summary(results)
    assert s["success_rate"] >= 0.95, s["failures"]
    assert s["intrusions"] == 0 and s["collisions"] == 0


def test_scenario_replays_from_info():
    env = gym.make(ENV)
    try:
        obs, info = env.reset(seed=11)
        scenario = json.loads(json.dumps(info["scenario"]))
        again, info2 = env.reset(seed=99, options={"scenario": scenario})
        assert info2["scenario"] == info["scenario"]
        for key in ("target", "zones"):
            np.testing.assert_array_equal(obs[key], again[key])
    finally:
        env.close()


def test_info_carries_the_safety_metrics():
    env = gym.make(ENV, case="1.3")
    try:
        _, info = env.reset(seed=0)
        _, reward, *_, info = env.step(np.zeros(3, dtype=np.float32))
        keys = ["sim_time", "distance_to_target", "zone_distance", "intrusion", "collision"]
        keys += ["min_clearance", "is_success", "reward_progress", "reward_goal"]
        keys += ["reward_intrusion", "reward_collision", "reward_out_of_arena", "reward_time"]
        keys += ["reward_smoothness"]
        assert set(keys) <= set(info)
        terms = sum(v for k, v in info.items() if k.startswith("reward_"))
        assert reward == pytest.approx(terms)
        assert info["zone_distance"] == pytest.approx(10.0 - 0.315, abs=0.05)  # to x = 10
        assert info["min_clearance"] == math.inf  # no solid obstacles here
    finally:
        env.close()


def test_an_intrusion_terminates_and_is_penalised():
    env = gym.make(ENV, target=(12.0, 0.0, 2.0), zones=[(4.0, 8.0, -3.0, 3.0)])
    try:
        env.reset(seed=0)
        for _ in range(200):
            _, _, terminated, _, info = env.step(np.array([1.0, 0, 1.0], np.float32))
            if terminated:
                break
        assert terminated and info["intrusion"] and info["reward_intrusion"] < 0
    finally:
        env.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"case": "2.1"}, "unknown case '2.1'"),
        ({"target": (5, 0, 2), "zones": [(10, 5, -1, 1)]}, "xmin < xmax"),
        ({"target": (5, 0, 2), "zones": [(4, 6, -1, 1)]}, "target .* inside restricted zone"),
        ({"target": (20, 0, 2), "zones": [(-1, 1, -1, 1)]}, "start .* inside restricted zone"),
        ({"target": (20, 0, 2), "zones": [(5, 6, -1, 1)] * 5}, "max_zones"),
        ({"target": (np.nan, 0, 2), "zones": []}, "finite"),
        ({"target": (20, 0, 2)}, r"needs target and zones; missing \[.zones.\]"),
        ({"case": "1.1", "target": (1, 1, 1), "zones": []}, "either case"),
        ({"action_mode": "teleport"}, "action_mode"),
        ({"max_offset": -1.0}, "max_offset"),
        ({"map_backend": "voxblox"}, "unknown map backend"),
    ],
)
def test_bad_kwargs_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kwargs)


def test_unsupported_render_mode_raises():
    from uav_nav_env.envs.restricted_area import UavRestrictedAreaEnv

    with pytest.raises(ValueError, match="render_mode must be None or one of"):
        UavRestrictedAreaEnv(render_mode="ansi")


def test_bad_replayed_scenario_raises():
    env = gym.make(ENV)
    try:
        with pytest.raises(ValueError, match="unknown scenario keys"):
            env.reset(
                options={
                    "scenario": {"start": [0, 0, 0], "target": [5, 0, 2], "zones": [], "gale": 3}
                }
            )
    finally:
        env.close()


def test_velocity_mode_and_fixed_yaw():
    env = gym.make(ENV, case="1.1", action_mode="velocity", yaw_mode="fixed", max_speed=1.5)
    try:
        env.reset(seed=0)
        for _ in range(40):
            _, _, terminated, _, _ = env.step(np.array([1.0, 0.0, 0.5], np.float32))
            assert not terminated
        obs, *_ = env.step(np.array([1.0, 0.0, 0.5], np.float32))
        velocity = obs["state"][3:6]
        assert velocity[0] == pytest.approx(1.5, abs=0.1)  # the commanded 1.5 m/s
        assert velocity[2] == pytest.approx(0.75, abs=0.1)
        quat = obs["state"][6:10]
        assert abs(quat[2]) < 0.01  # still facing +x, the initial heading
    finally:
        env.close()


def test_many_resets_and_remakes_keep_memory_flat():
    import subprocess
    import sys

    code = (
        "import resource, gymnasium as gym, uav_nav_env\n"
        "def rss():\n"
        "    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "env = gym.make('UavRestrictedArea-v0')\n"
        "for s in range(5): env.reset(seed=s)\n"
        "env.close()\n"
        "base = rss()\n"
        "for s in range(40):\n"
        "    env = gym.make('UavRestrictedArea-v0')\n"
        "    env.reset(seed=s); env.step(env.action_space.sample())\n"
        "    env.close()\n"
        "print(rss() - base)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.strip().splitlines()[-1]) < 60_000  # KiB over 40 make/close cycles


def test_intrusion_can_be_flown_through_when_not_terminating():
    env = gym.make(
        ENV, target=(12.0, 0.0, 2.0), zones=[(4.0, 8.0, -3.0, 3.0)], terminate_on_intrusion=False
    )
    try:
        obs, _ = env.reset(seed=0)
        inside = 0
        for _ in range(300):
            # Straight at the target, zone or not.
            obs, _, terminated, _, info = env.step(np.clip(obs["target"], -1, 1))
            inside += info["intrusion"]
            assert info["reward_intrusion"] == (-10.0 if info["intrusion"] else 0.0)
            if terminated:
                break
        assert inside > 10 and info["is_success"]  # straight through the zone to the target
    finally:
        env.close()


def test_leaving_the_arena_ends_the_episode_with_a_penalty():
    """Leaving is an episode end like a collision, and costs as much, so it is no way out of
    the time penalty."""
    env = gym.make(ENV, case="1.2")
    try:
        env.reset(seed=0)
        away = np.array([-1.0, -1.0, 1.0], dtype=np.float32)  # away from the target, upwards
        for _ in range(600):
            _, reward, terminated, _, info = env.step(away)
            if terminated:
                break
        assert terminated and info["out_of_arena"] and not info["collision"]
        assert info["reward_out_of_arena"] == -10.0 and reward < -9.0
    finally:
        env.close()


def test_random_layouts_take_a_numpy_count_of_zones_and_refuse_a_bool():
    from uav_nav_env.scenarios.restricted_area import random_restricted_area

    scenario = random_restricted_area(np.random.default_rng(0), max_zones=np.int64(2))
    assert 1 <= len(scenario.zones) <= 2
    with pytest.raises(ValueError, match=r"max_zones must be a positive int, got True"):
        random_restricted_area(np.random.default_rng(0), max_zones=True)
