"""The baseline's construction and inputs: a configuration it cannot fly, and values no
parameter takes, are refused by name instead of flying wrongly or failing deep inside."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from policies import CognitionPolicy


def test_the_baseline_refuses_waypoints_anchored_at_the_setpoint():
    env = gym.make("UavRestrictedArea-v1", case="1.2", anchor="setpoint")
    try:
        # Its offsets are from the measured position: added to the last waypoint they piled
        # up, and case 1.2 ended in the ground.
        with pytest.raises(ValueError, match=r"this env's anchor is 'setpoint'"):
            CognitionPolicy.for_env(env)
    finally:
        env.close()
    # An anchor has no waypoint to place in velocity mode: the env refuses it.
    with pytest.raises(ValueError, match=r"anchor='setpoint' needs action_mode='waypoint'"):
        gym.make("UavRestrictedArea-v1", anchor="setpoint", action_mode="velocity")


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"seed": "a"}, r"seed must be None or an int >= 0, got 'a'"),
        ({"seed": 1.5}, r"seed must be None or an int >= 0, got 1.5"),
        ({"seed": -1}, r"seed must be None or an int >= 0, got -1"),
        ({"seed": True}, r"seed must be None or an int >= 0, got True"),
        ({"static_avoidance": "no"}, r"static_avoidance must be True, False or None, got 'no'"),
        ({"dynamic_avoidance": "off"}, r"dynamic_avoidance must be True or False, got 'off'"),
        ({"obstacle_margin": -0.1}, r"obstacle_margin must be a finite number of metres >= 0"),
    ],
)
def test_the_baseline_names_a_bad_parameter(params, message):
    env = gym.make("UavStaticObstacles-v1", case="wall")
    try:
        seed = params.pop("seed", None)
        with pytest.raises(ValueError, match=message):
            CognitionPolicy.for_env(env, **({"seed": seed} if seed is not None else {}), **params)
    finally:
        env.close()


def test_episode_start_and_the_map_window_take_only_what_they_mean():
    env = gym.make("UavStaticObstacles-v1", case="wall")
    try:
        policy = CognitionPolicy.for_env(env, seed=0)
        obs, _ = env.reset(seed=0)
        with pytest.raises(ValueError, match=r"episode_start must be booleans"):
            policy.predict(obs, episode_start=["no"])
        policy.predict(obs, episode_start=np.array([1]))
        bad = {**obs, "local_map": np.full_like(obs["local_map"], 256.0)}
        with pytest.raises(ValueError, match=r"local_map holds labels -1 .* cell 0 is 256"):
            policy.predict(bad, episode_start=[True])
    finally:
        env.close()


def test_the_map_features_name_a_missing_map_window():
    pytest.importorskip("torch")
    from policies.sb3_features import UavFeatures

    env = gym.make("UavRestrictedArea-v1", observation="learning")
    try:
        with pytest.raises(ValueError, match=r"need an observation space with local_map"):
            UavFeatures(env.observation_space)
    finally:
        env.close()
