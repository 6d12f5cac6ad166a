"""Copies of an env: refused while it holds a PyBullet client, independent otherwise; closing
one env never touches another."""

from __future__ import annotations

import copy
import gc
import pickle

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from uav_nav_env.envs.registration import ENVS

ENV_IDS = sorted(ENVS)
STEPS = 4


def _episode(env, seed=5, steps=STEPS):
    """Observations and rewards of a short seeded episode with seeded random actions."""
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [(obs, 0.0, info["scenario"])]
    for _ in range(steps):
        obs, reward, *_ = env.step(env.action_space.sample())
        out.append((obs, reward, None))
    return out


def _assert_same_episode(a, b):
    assert len(a) == len(b)
    for (oa, ra, sa), (ob, rb, sb) in zip(a, b, strict=True):
        assert ra == rb and sa == sb
        for key in oa:
            np.testing.assert_array_equal(oa[key], ob[key], err_msg=key)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("duplicate", [copy.deepcopy, pickle.dumps], ids=["deepcopy", "pickle"])
def test_a_reset_env_refuses_copies_by_name(env_id, duplicate):
    env = gym.make(env_id)
    try:
        env.reset(seed=0)
        for target in (env, env.unwrapped):  # through gym.make's wrappers and without
            with pytest.raises(TypeError) as error:
                duplicate(target)
            message = str(error.value)
            assert env_id in message and "live PyBullet client" in message
            assert "gym.make(env.spec)" in message
            assert "reset(options={'scenario': info['scenario']})" in message
        env.step(env.action_space.sample())  # the original is untouched
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_copies_before_reset_and_after_close_are_independent(env_id):
    """A copy made before the first reset runs the same episode as its original, on its own
    client: closing it leaves the original running, and a closed env copies again."""
    env = gym.make(env_id)
    deep = copy.deepcopy(env)
    unpickled = pickle.loads(pickle.dumps(env))
    try:
        episodes = [_episode(e) for e in (env, deep, unpickled)]
        _assert_same_episode(episodes[0], episodes[1])
        _assert_same_episode(episodes[0], episodes[2])
        assert deep.unwrapped.world is not env.unwrapped.world
        deep.close()
        del deep, unpickled  # garbage collection closes nothing of the original either
        gc.collect()
        env.step(env.action_space.sample())
        env.close()
        again = copy.deepcopy(env)
        _assert_same_episode(_episode(again), episodes[0])
        again.close()
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_closing_one_env_leaves_another_running(env_id):
    a, b = gym.make(env_id), gym.make(env_id)
    try:
        a.reset(seed=1)
        b.reset(seed=1)
        a.close()
        a.close()  # twice is fine
        for _ in range(2):
            b.step(b.action_space.sample())
        a.reset(seed=2)  # a closed env resets on a new client
        a.step(a.action_space.sample())
        b.step(b.action_space.sample())
    finally:
        a.close()
        b.close()
        b.close()
