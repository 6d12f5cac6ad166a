"""The baseline's space awareness on hand-made observations (no env, no simulator)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from policies import CognitionPolicy
from policies.observation import decode
from policies.space_awareness import SpaceAwareness, SpaceAwarenessMemory
from policies.waypoints import axis_step
from uav_nav_env.geometry.planar import Rect


@pytest.fixture(scope="module")
def env_():
    env = gym.make("UavRestrictedArea-v0")
    yield env
    env.close()


@pytest.fixture(scope="module")
def spaces_(env_):
    return env_.observation_space, env_.action_space


def observation(position, target, zones=(), max_zones=4):
    """An observation as the env builds it, for a UAV at rest at ``position``."""
    p = np.asarray(position, dtype=np.float32)
    z = np.zeros((max_zones, 5), dtype=np.float32)
    for n, (xmin, xmax, ymin, ymax) in enumerate(zones):
        z[n] = (xmin - p[0], xmax - p[0], ymin - p[1], ymax - p[1], 1.0)
    state = np.zeros(13, dtype=np.float32)
    state[:3], state[9] = p, 1.0
    return {
        "state": state,
        "target": np.asarray(target, dtype=np.float32) - p,
        "local_map": np.zeros(4851, dtype=np.float32),
        "zones": z.reshape(-1),
        "obstacles": np.zeros(2 * 51 * 4, dtype=np.float32),
    }


def goal_of(position, target, zones, seed=0, memory=None):
    sa = SpaceAwareness()
    rects = tuple(Rect(*z) for z in zones)
    mem = memory if memory is not None else SpaceAwarenessMemory()
    return sa.goal(np.asarray(position, float), np.asarray(target, float), rects, mem,
                   np.random.default_rng(seed))  # fmt: skip


def test_decoding_recovers_absolute_zones():
    seen = decode(observation((3.0, -1.0, 2.0), (30, 0, 2), [(10, 15, -4, 4)]))
    assert seen.zones == (Rect(10, 15, -4, 4),)
    np.testing.assert_allclose(seen.target, (30, 0, 2))


def test_far_from_every_zone_the_goal_is_the_target():
    np.testing.assert_allclose(goal_of((0, 0, 2), (30, 0, 2), [(40, 45, -4, 4)]), (30, 0, 2))


def test_same_side_needs_no_check():
    # Both below the extended box (y <= -6): no intrusion possible, even when close.
    np.testing.assert_allclose(goal_of((9, -7, 2), (16, -8, 2), [(10, 15, -4, 4)]), (16, -8, 2))


def test_adjacent_boundaries_head_for_their_corner():
    """Case 1.2: the path crosses the extended box's left and top sides."""
    goal = goal_of((0, 0, 0), (10, 3, 2), [(5, 15, -4, 0)])
    np.testing.assert_allclose(goal, (3.0, 2.0, 2.0))


def test_parallel_boundaries_take_the_closer_corner():
    """Case 1.4 from near the box: the top corner (8, 6) is closer than (8, -6)."""
    goal = goal_of((4, 0.5, 2), (25, 3, 2), [(10, 15, -4, 4)])
    np.testing.assert_allclose(goal, (8.0, 6.0, 2.0))


def test_equal_corners_are_chosen_by_the_seed_and_remembered():
    """Case 1.1: a tie. Each seed gives one side and keeps it."""
    corners = set()
    for seed in range(8):
        memory = SpaceAwarenessMemory()
        first = goal_of((4, 0, 2), (30, 0, 2), [(10, 15, -4, 4)], seed, memory)
        corners.add(tuple(first[:2]))
        # A little noise later does not flip the choice.
        again = goal_of((4.5, 0.02 * (-1) ** seed, 2), (30, 0, 2), [(10, 15, -4, 4)], 99, memory)
        np.testing.assert_allclose(again, first)
        assert goal_of((4, 0, 2), (30, 0, 2), [(10, 15, -4, 4)], seed)[1] == first[1]
    assert corners == {(8.0, 6.0), (8.0, -6.0)}


def test_from_a_corner_the_rule_goes_round_the_box():
    goal = goal_of((8, 6, 2), (30, 0, 2), [(10, 15, -4, 4)])
    np.testing.assert_allclose(goal, (17.0, 6.0, 2.0))
    beyond = goal_of((17, 6, 2), (30, 0, 2), [(10, 15, -4, 4)])
    np.testing.assert_allclose(beyond, (30, 0, 2))


def test_a_reached_corner_is_passed_not_revisited():
    """Standing on the near corner of a side both rules point back to, the UAV moves on."""
    memory = SpaceAwarenessMemory()
    zones = [(9.04, 12.72, 6.66, 13.95)]
    target = (24.5, 26.9, 1.4)
    at_corner = goal_of((7.04, 4.66, 1.4), target, zones, memory=memory)
    options = np.array([(7.04, 15.95), (14.72, 4.66)])  # the two neighbouring corners
    assert np.min(np.linalg.norm(options - at_corner[:2], axis=1)) < 1e-9
    # A metre on, the first corner is out of reach but must not become the goal again.
    step = at_corner[:2] - (7.04, 4.66)
    later = (7.04, 4.66) + step / np.linalg.norm(step) * 1.3
    np.testing.assert_allclose(goal_of((*later, 1.4), target, zones, memory=memory), at_corner)


def test_inside_the_extended_box_back_out_first():
    """Case 1.3-like: 1 m from the zone's side, the UAV first restores the 2 m margin."""
    goal = goal_of((12, 5, 2), (30, 8, 2), [(10, 25, -4, 4)])
    np.testing.assert_allclose(goal, (12, 6, 2))


def test_axis_step_is_the_papers_rule():
    np.testing.assert_allclose(
        axis_step(np.zeros(3), np.array([3.0, -0.5, 2.0]), 1.0), (1, -0.5, 1)
    )


def test_predict_single_and_batched(env_, spaces_):
    act_space = spaces_[1]
    policy = CognitionPolicy.for_env(env_, seed=0)
    one = observation((0, 0, 0), (10, 3, 2), [(5, 15, -4, 0)])
    action, state = policy.predict(one)
    assert state is None and action.dtype == np.float32
    np.testing.assert_allclose(action, (1, 1, 1))  # towards the corner (3, 2) and up
    assert act_space.contains(action)
    batch = {k: np.stack([one[k], observation((29, 0, 2), (30, 0, 2))[k]]) for k in one}
    actions, _ = policy.predict(batch, episode_start=np.array([True, True]))
    assert actions.shape == (2, 3)
    np.testing.assert_allclose(actions[1], (1, 0, 0))


def test_episode_start_resets_the_memory(env_):
    picks = []
    for start in (True, False, True):
        policy = CognitionPolicy.for_env(env_, seed=3)
        policy.predict(observation((4, 0, 2), (30, 0, 2), [(10, 15, -4, 4)]))
        memory = policy._memories[0]
        policy.predict(observation((4, 0, 2), (30, 0, 2), [(10, 15, -4, 4)]),
                       episode_start=np.array([start]))  # fmt: skip
        picks.append(policy._memories[0] is memory)
    assert picks == [False, True, False]


def test_bad_policy_arguments(env_, spaces_):
    act_space = spaces_[1]
    with pytest.raises(ValueError, match="Dict observation space"):
        CognitionPolicy(act_space, act_space)
    with pytest.raises(ValueError, match="step"):
        CognitionPolicy.for_env(env_, step=2.0)
    with pytest.raises(ValueError, match="episode_start"):
        CognitionPolicy.for_env(env_).predict(
            observation((0, 0, 0), (5, 0, 2)), episode_start=np.array([True, False])
        )
    with pytest.raises(ValueError, match="state"):
        decode({"state": np.full(13, np.nan), "target": np.zeros(3), "zones": np.zeros(20)})
