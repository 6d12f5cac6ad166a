"""The baseline in a learner's action space: velocity actions in the task frame.

``CognitionPolicy.for_env`` reads the env's ``action_mode``, ``action_frame`` and ``max_speed``;
in waypoint mode in the world frame (every env's default) it acts as it always did.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from policies import CognitionPolicy

LEARNER = {"observation": "both", "action_mode": "velocity", "action_frame": "task",
           "yaw_mode": "fixed"}  # fmt: skip


def _fly(env_id, seed, steps=None, policy_kwargs=None, **kwargs):
    env = gym.make(env_id, **kwargs)
    try:
        policy = CognitionPolicy.for_env(env, seed=seed, **(policy_kwargs or {}))
        obs, info = env.reset(seed=seed)
        actions, done, n = [], False, 0
        while not done and (steps is None or n < steps):
            action, _ = policy.predict(obs, episode_start=np.array([n == 0]))
            actions.append(action)
            obs, _, terminated, truncated, info = env.step(action)
            done, n = terminated or truncated, n + 1
    finally:
        env.close()
    return np.array(actions), info, policy


def test_the_default_is_the_waypoint_baseline_unchanged():
    """Built for a default env, the options change nothing: the same actions, step for step,
    as the baseline with its waypoint options spelt out."""
    a, _, policy = _fly("UavRestrictedArea-v1", 3, steps=60)
    b, _, _ = _fly("UavRestrictedArea-v1", 3, steps=60,
                   policy_kwargs={"action_mode": "waypoint", "action_frame": "world"})  # fmt: skip
    assert policy.action_mode == "waypoint" and policy.action_frame == "world"
    np.testing.assert_array_equal(a, b)
    assert np.abs(a).max() <= 1.0 and len(a) == 60


def test_a_velocity_action_is_the_waypoint_step_by_the_gain_clipped_to_max_speed():
    env = gym.make("UavRestrictedArea-v1", case="1.2", action_mode="velocity", max_speed=2.0)
    try:
        obs, _ = env.reset(seed=0)
        waypoint = CognitionPolicy.for_env(env, seed=0, action_mode="waypoint")
        velocity = CognitionPolicy.for_env(env, seed=0, speed_gain=1.0)
        assert velocity.action_mode == "velocity" and velocity.max_speed == 2.0
        step = waypoint.predict(obs)[0] * env.unwrapped.max_offset  # the 1 m step per axis
        v = velocity.predict(obs)[0] * 2.0
        # (1, 1, 1) m at 1/s is 1.73 m/s, within max_speed: the step itself.
        np.testing.assert_allclose(v, step * 1.0, atol=1e-6)
        fast = CognitionPolicy.for_env(env, seed=0, speed_gain=3.0).predict(obs)[0] * 2.0
        assert np.linalg.norm(fast) == pytest.approx(2.0, abs=1e-5)  # clipped to max_speed
        np.testing.assert_allclose(fast / np.linalg.norm(fast), step / np.linalg.norm(step),
                                   atol=1e-6)  # fmt: skip
    finally:
        env.close()


def test_task_frame_actions_are_the_world_frame_ones_turned_by_the_start_bearing():
    kwargs = {"action_mode": "velocity", "yaw_mode": "fixed"}
    world, _, _ = _fly("UavRestrictedArea-v1", 5, steps=30, **kwargs)
    task, _, _ = _fly("UavRestrictedArea-v1", 5, steps=30, action_frame="task", **kwargs)
    env = gym.make("UavRestrictedArea-v1", **kwargs)
    try:
        env.reset(seed=5)
        yaw = env.unwrapped._task_yaw
    finally:
        env.close()
    c, s = math.cos(yaw), math.sin(yaw)
    turned = task.copy()
    turned[:, 0], turned[:, 1] = c * task[:, 0] - s * task[:, 1], s * task[:, 0] + c * task[:, 1]
    # The same flight (the env turns the task frame's action back to the world's).
    np.testing.assert_allclose(turned, world, atol=1e-5)
    assert np.abs(task - world).max() > 0.1


def test_task_frame_waypoints_keep_the_direction_the_baseline_checked():
    """Turned into the task frame a diagonal step can pass the action's range on one axis; it
    is shortened as a whole, not clipped axis by axis (which turned it off the checked path)."""
    env = gym.make("UavRestrictedArea-v1", case="1.2", yaw_mode="fixed")
    task_env = gym.make("UavRestrictedArea-v1", case="1.2", yaw_mode="fixed", action_frame="task")
    try:
        world_policy = CognitionPolicy.for_env(env, seed=0)
        task_policy = CognitionPolicy.for_env(task_env, seed=0)
        obs, _ = env.reset(seed=0)
        task_env.reset(seed=0)
        yaw = task_env.unwrapped._task_yaw
        c, s = math.cos(yaw), math.sin(yaw)
        shortened = 0
        for n in range(60):
            start = np.array([n == 0])
            w = world_policy.predict(obs, episode_start=start)[0].astype(np.float64)
            t = task_policy.predict(obs, episode_start=start)[0].astype(np.float64)
            turned = np.array([c * t[0] - s * t[1], s * t[0] + c * t[1], t[2]])
            assert np.abs(t).max() <= 1.0
            assert np.linalg.norm(np.cross(turned, w)) < 1e-5 and turned @ w >= 0  # parallel
            shortened += np.linalg.norm(turned) < np.linalg.norm(w) - 1e-6
            obs, _, terminated, truncated, _ = env.step(w.astype(np.float32))
            if terminated or truncated:
                break
    finally:
        env.close()
        task_env.close()
    assert shortened > 5  # the diagonal legs were shortened, not turned


@pytest.mark.parametrize("env_id", ["UavRestrictedArea-v1", "UavStaticObstacles-v1",
                                    "UavDynamicObstacle-v1"])  # fmt: skip
def test_in_the_learners_env_the_baseline_reaches_the_target(env_id):
    _, info, policy = _fly(env_id, 1000, **LEARNER)
    assert policy.action_mode == "velocity" and policy.action_frame == "task"
    assert info["is_success"] and not info["collision"] and not info["intrusion"]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"action_mode": "teleport"}, r"action_mode must be one of \['waypoint', 'velocity'\], "
                                      r"got 'teleport'"),
        ({"action_frame": "body"}, r"action_frame must be one of \['world', 'task'\], got 'body'"),
        ({"action_mode": "velocity", "max_speed": None},
         "cannot read max_speed from the observation space"),
        ({"action_mode": "velocity", "max_speed": -1.0},
         "max_speed must be a positive number of m/s, got -1.0"),
        ({"action_mode": "velocity", "speed_gain": "2"},
         "speed_gain must be a positive number of 1/s, got '2'"),
    ],
)  # fmt: skip
def test_bad_velocity_options_are_named(kwargs, message):
    env = gym.make("UavRestrictedArea-v1")
    try:
        with pytest.raises(ValueError, match=message):
            CognitionPolicy.for_env(env, seed=0, **kwargs)
    finally:
        env.close()
