"""The ``local_map`` window in the task frame: the map sampled on a grid turned with the frame.

At a task yaw of 0 it is the world window cell for cell; at 90 deg it is the world window
turned a quarter round; it needs the map's own cells, and the baseline (which reads world
windows) refuses it.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from policies import CognitionPolicy


def _flown(**kwargs):
    env = gym.make("UavStaticObstacles-v1", case="wall", observation="both", **kwargs)
    env.reset(seed=0)
    for _ in range(30):
        obs, *_ = env.step(np.zeros(3, dtype=np.float32))
    return env, obs


def test_task_window_turns_with_the_frame():
    env, obs = _flown(map_frame="task")
    u = env.unwrapped
    try:
        assert u._task_yaw == 0.0  # the wall case's target lies along +x
        shape = u.window_shape
        p = np.asarray(u.world.pose(u.uav.body)[0])
        world = u.map.window(p, shape, 0)
        task = obs["local_map"].reshape(shape)
        assert np.array_equal(task, world)
        assert (world == 1).sum() > 50 and (world == 0).sum() > 1000  # the wall and free space
        u._task_yaw = math.pi / 2  # the frame's x axis along world +y
        turned = u._observation(u._state)["local_map"].reshape(shape)
        # The cell ahead in the frame (+x) is the world cell at +y: a quarter turn.
        assert np.array_equal(turned, np.rot90(world, k=-1, axes=(0, 1)))
    finally:
        env.close()


def test_task_window_needs_the_maps_cells_and_the_baseline_refuses_it():
    with pytest.raises(ValueError, match=r"map_window_cell must be the map resolution \(0.2 m\)"):
        gym.make("UavStaticObstacles-v1", map_frame="task", map_window_cell=0.4)
    with pytest.raises(ValueError, match=r"unknown map_frame 'body'|map_frame must be one of"):
        gym.make("UavStaticObstacles-v1", map_frame="body")
    env = gym.make("UavStaticObstacles-v1", map_frame="task")
    with pytest.raises(ValueError, match=r"the baseline reads world-aligned map windows"):
        CognitionPolicy.for_env(env)
    env.close()
