"""UavDynamicObstacle-v0: the scenarios, the moving obstacle, the tracker, collisions, sensing."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from uav_nav_env.scenarios.dynamic_obstacle import (
    CROSSING_KINDS,
    TABLE_III,
    DynamicObstacleScenario,
    random_crossing,
)
from uav_nav_env.sensors.tracker import ObstacleTracker, TrackerConfig

ENV = "UavDynamicObstacle-v0"
HOVER = np.zeros(3, dtype=np.float32)


def test_table_iii_is_the_papers():
    rows = {
        "4.1": ((0, -6, 2), (0, 4, 2), (-6, 0, 2), (6, 0, 2)),
        "4.2": ((0, -6, 2), (0, 10, 2), (0, 0, 2), (0, 6, 2)),
        "4.3": ((0, -6, 2), (0, 10, 2), (0, 6, 2), (0, 0, 2)),
        "4.4": ((0, -10, 2), (0, 10, 2), (-3, -3, 2), (3, 3, 2)),
        "4.5": ((0, -10, 2), (0, 10, 2), (3, 3, 2), (-3, -3, 2)),
    }
    assert sorted(TABLE_III) == sorted(rows)
    for case, (s, t, os_, ot) in rows.items():
        sc = TABLE_III[case]
        assert (sc.start, sc.target) == (s, t)
        assert (sc.obstacles[0].start, sc.obstacles[0].target) == (os_, ot)


def _flight(env, steps):
    """Hover for ``steps`` decisions; the obstacle's true positions and the last obs."""
    track, obs, info = [], None, {}
    for _ in range(steps):
        obs, _, terminated, _, info = env.step(HOVER)
        track.append(env.unwrapped.obstacles[0].position())
        if terminated:
            break
    return np.asarray(track), obs, info


def test_the_obstacle_flies_its_path_under_its_own_controller():
    """Case 4.1's obstacle: (-6, 0, 2) to (6, 0, 2) at up to 1 m/s, speeding up and slowing
    down, holding its height, then hovering at its target."""
    env = gym.make(ENV, case="4.1", start=(0, -6, 2))
    try:
        env.reset(seed=0)
        track, _, _ = _flight(env, 170)
    finally:
        env.close()
    speed = np.linalg.norm(np.diff(track, axis=0), axis=1) * 10.0
    assert speed.max() < 1.15 and speed[:5].mean() < 0.6  # capped, and it accelerates first
    assert np.abs(track[:, 2] - 2.0).max() < 0.1 and np.abs(track[:, 1]).max() < 0.1
    np.testing.assert_allclose(track[-1], (6.0, 0.0, 2.0), atol=0.15)
    assert speed[-10:].max() < 0.05  # hovering at the end


def test_the_tracker_reports_true_positions_at_its_rate():
    env = gym.make(ENV, case="4.1")
    try:
        env.reset(seed=0)
        _, obs, _ = _flight(env, 5)
        u = env.unwrapped
        rows = obs["obstacles"].reshape(u.max_obstacles, u.obstacle_history, 4)
        times = [t for t, _ in u.tracker.samples]
        uav = np.asarray(obs["state"][:3], dtype=np.float64)
        latest = u.tracker.samples[-1][1][0]
    finally:
        env.close()
    gaps = np.diff(times)
    # 100 Hz on 240 Hz physics steps: each sample on the first step at or after its tick.
    assert np.all(np.abs(gaps - 0.01) <= 1 / 240 + 1e-9)
    assert np.mean(gaps) == pytest.approx(0.01, abs=0.0005)
    ages = rows[0, :40, 3]  # 0.5 s of flight: 50 samples released so far
    assert ages[0] <= 0.01 + 1e-9 and np.all(np.diff(ages) > 0.008)
    np.testing.assert_allclose(rows[0, 0, :3], latest - uav, atol=1e-4)
    assert not rows[1].any()  # one obstacle: the second block stays zero


@pytest.mark.parametrize("hz", [10.0, 100.0])
def test_the_observation_holds_the_sample_due_at_the_decision(hz):
    """Decisions fall on the tracker's ticks here: the newest sample in each observation is
    the obstacle where it is now (age 0), not the one before (a tick or two older)."""
    env = gym.make(ENV, case="4.1", track_hz=hz)
    try:
        env.reset(seed=0)
        u = env.unwrapped
        for _ in range(30):
            obs, _, _, _, info = env.step(HOVER)
            newest = obs["obstacles"].reshape(u.max_obstacles, u.obstacle_history, 4)[0, 0]
            true = np.subtract(info["obstacle_positions"][0], info["position"])
            assert newest[3] == pytest.approx(0.0, abs=1e-6)
            np.testing.assert_allclose(newest[:3], true, atol=1e-5)
    finally:
        env.close()


def test_tracker_latency_and_noise():
    cfg = TrackerConfig(rate_hz=100.0, noise_std=0.05, latency=0.1, history=5)
    tracker = ObstacleTracker(1, cfg, np.random.default_rng(0))
    taken = []
    for n in range(2400):
        if tracker.observe(n / 240, [(0.0, 0.0, 2.0)]):
            taken.append(tracker.samples[-1][1][0])
    assert len(taken) == 1000  # 10 s at 100 Hz
    now = 2399 / 240
    w = tracker.window(now, (0.0, 0.0, 0.0))
    assert w[0, 0, 3] >= 0.1 and w[0, 0, 3] < 0.1 + 0.011  # held back by the latency
    np.testing.assert_allclose(np.std(taken, axis=0), 0.05, rtol=0.1)
    with pytest.raises(ValueError, match="rng"):
        ObstacleTracker(1, cfg)
    with pytest.raises(ValueError, match="latency"):
        TrackerConfig(latency=-1.0)
    with pytest.raises(ValueError, match="history"):
        TrackerConfig(history=0)


def test_an_obstacle_flying_into_a_hovering_uav_is_a_collision():
    env = gym.make(ENV, start=(0, 0, 2), target=(0, 8, 2), obstacle_paths=[((-5, 0, 2), (5, 0, 2))])
    try:
        env.reset(seed=0)
        _, _, info = _flight(env, 200)
    finally:
        env.close()
    assert info["collision"] and not info["is_success"]
    assert info["obstacle_distance"] < 2 * 0.315 + 0.05


def test_the_obstacle_flies_and_is_tracked_on_fresh_positions_through_a_collision_step():
    """The substeps after the contact still read where the obstacle is: its controller and
    the tracker (here sampling every physics step) see it move until the step ends."""
    env = gym.make(
        ENV, start=(0, 0, 2), target=(0, 8, 2), obstacle_paths=[((-4.5, 0, 2), (5, 0, 2))],
        track_hz=240.0,
    )  # fmt: skip
    try:
        env.reset(seed=0)
        _, _, info = _flight(env, 200)
        u = env.unwrapped
        last_step = [p[0] for t, p in u.tracker.samples if t > u.world.time - 0.1 + 1e-9]
    finally:
        env.close()
    assert info["collision"]
    assert len(last_step) == 24  # the terminal step's 24 substeps, each sampled
    moves = np.linalg.norm(np.diff(np.asarray(last_step), axis=0), axis=1)
    assert moves.min() > 5e-4  # moving at 0.4 m/s or more: never the same sample twice


def test_moving_obstacles_are_tracked_not_mapped():
    """The obstacle crosses right in front of the camera: the map holds no occupied cell
    above the ground anywhere near its path."""
    env = gym.make(
        ENV, start=(0, -3, 2), target=(0, 8, 2), obstacle_paths=[((-4, 0, 2), (4, 0, 2))]
    )
    try:
        env.reset(seed=0)
        _flight(env, 90)
        m = env.unwrapped.map
        idx, values = m.known_cells()
        centres = m.cell_centers(idx[values >= m.model.log_occupancy])
        assert len(idx) > 1000  # the camera did map the space in front of it
    finally:
        env.close()
    assert not np.any(centres[:, 2] > 0.5)


@pytest.mark.parametrize("kind", CROSSING_KINDS)
def test_random_crossings_meet_on_the_straight_path(kind):
    """Each kind's obstacle path runs through the UAV's straight path, and replays."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        sc = random_crossing(rng, kind)
        s, t = np.asarray(sc.start), np.asarray(sc.target)
        o = sc.obstacles[0]
        a, b = np.asarray(o.start), np.asarray(o.target)
        # Closest approach of the two segments, sampled finely.
        u = s + np.linspace(0, 1, 400)[:, None] * (t - s)
        v = a + np.linspace(0, 1, 400)[:, None] * (b - a)
        gap = np.min(np.linalg.norm(u[:, None] - v[None], axis=2))
        assert gap < 0.1, (kind, sc)
        assert all(np.linalg.norm(np.asarray(p.target) - t) >= 3.0 for p in sc.obstacles)
        assert DynamicObstacleScenario.from_dict(sc.to_dict()) == sc
    several = random_crossing(rng, None, obstacles=2)
    assert len(several.obstacles) == 2


def test_two_obstacles_fly_and_are_tracked():
    env = gym.make(ENV, num_obstacles=2)
    try:
        obs, info = env.reset(seed=4)
        assert len(info["scenario"]["obstacles"]) == 2
        obs, *_ = env.step(HOVER)
        rows = obs["obstacles"].reshape(2, 51, 4)
        assert np.all(rows[:, 0, 3] < 0.01) and np.all(np.linalg.norm(rows[:, 0, :3], axis=1) > 1)
    finally:
        env.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"case": "4.9"}, "unknown case '4.9'"),
        ({"crossing": "sideways"}, "unknown crossing"),
        ({"num_obstacles": 3}, "num_obstacles"),
        ({"obstacle_speed": 0.0}, "obstacle_speed"),
        ({"target": (0, 5, 2)}, "needs target and obstacle_paths; missing"),
        ({"target": (0, 5, 2), "obstacle_paths": [((0, 0.5, 2), (3, 0, 2))]}, "apart"),
        ({"target": (0, 5, 2), "obstacle_paths": [((5, 0, 2), (5, 0, 2.1))]}, "at least 0.5 m"),
        ({"target": (0, 5, math.nan), "obstacle_paths": [((5, 0, 2), (6, 0, 2))]}, "target"),
        ({"target": (0, 5, 2), "obstacle_paths": [((5, 0, 2), (6, 0, 0.1))]}, "above the ground"),
        ({"target": (0, 5, 2), "obstacle_paths": []}, "at least one obstacle"),
        ({"target": (0, 5, 2), "obstacle_paths": [((5, 0, 2), (0, 4, 2))]}, "would block it"),
        ({"case": "4.1", "track_hz": 0.0}, "rate_hz"),
        ({"case": "4.1", "track_latency": -0.1}, "latency"),
        ({"case": "4.1", "track_noise": math.nan}, "noise_std"),
    ],
)
def test_bad_kwargs_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kwargs)


def test_scenario_replays_from_info():
    env = gym.make(ENV)
    try:
        _, info = env.reset(seed=11)
        first = [env.step(HOVER)[0]["obstacles"] for _ in range(5)]
        _, again = env.reset(seed=99, options={"scenario": info["scenario"]})
        assert again["scenario"] == info["scenario"]
        second = [env.step(HOVER)[0]["obstacles"] for _ in range(5)]
    finally:
        env.close()
    np.testing.assert_array_equal(first, second)


def test_the_envs_tracker_settings_reach_the_observation():
    """A late tracker's newest sample is at least its latency old; a noisy one scatters."""
    late = gym.make(ENV, case="4.1", track_latency=0.1)
    noisy = gym.make(ENV, case="4.1", track_noise=0.05)
    try:
        late.reset(seed=0)
        noisy.reset(seed=0)
        for _ in range(5):
            obs_late = late.step(HOVER)[0]
            obs_noisy = noisy.step(HOVER)[0]
        rows = obs_late["obstacles"].reshape(2, 51, 4)
        assert 0.1 <= rows[0, 0, 3] <= 0.1 + 0.011
        z = obs_noisy["obstacles"].reshape(2, 51, 4)[0, :40, 2]  # the obstacle flies level
        assert 0.02 < np.std(z) < 0.08
    finally:
        late.close()
        noisy.close()
