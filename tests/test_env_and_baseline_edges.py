"""Reviewed defects of the envs and the baseline, each pinned by the flight or call that showed it.

1. In ``UavNavigation-v1`` the static avoidance refused every leg that met a mover's predicted
   box; inside the box every leg does, so the UAV braked and hovered until it was hit.
2. In velocity mode ``info["tracking_error"]`` was NaN at every step, and gymnasium's
   ``check_env`` failed (NaN != NaN) on every env.
3. Space awareness keyed its memory by zone edges rounded to centimetres; edges decoded from
   float32 observations wobble, and at x.xx5 the rounding flipped, so the memory was lost.
4. ``CognitionPolicy.for_env`` took map windows too small for its checked boxes, and refused
   envs whose ``max_offset`` is below its default step.
5. ``step`` with an integer beyond a float's range raised ``OverflowError``.
6. ``UavNavigation-v1`` ignored ``crossing`` when ``num_obstacles=0``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from obstacle_tracks import tracks

import uav_nav_env  # noqa: F401  (registers the envs)
from policies.cognition import CognitionPolicy
from policies.dynamic_avoidance import DynamicAvoidance
from policies.space_awareness import KEY_TOLERANCE, SpaceAwarenessMemory
from uav_nav_env.geometry.planar import Rect

ENV_IDS = sorted(k for k in gym.registry if k.startswith("Uav"))


def fly(env, policy, seed=0):
    """One episode: the steps, the last info and the closest approach to a mover (centres)."""
    obs, info = env.reset(seed=seed)
    closest = info.get("obstacle_distance", np.inf)
    steps = 0
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        closest = min(closest, info.get("obstacle_distance", np.inf))
        if terminated or truncated:
            return steps, info, closest


# -- 1. the combined env dodges a mover as the dynamic env does --------------------------------

HEAD_ON = {"start": (0, 0, 2), "target": (14, 0, 2), "obstacle_paths": [((14, 0, 2), (0, 0, 2))]}


@pytest.mark.parametrize("env_id", ["UavDynamicObstacle-v1", "UavNavigation-v1"])
def test_the_baseline_dodges_a_head_on_mover_in_the_dynamic_and_the_combined_env(env_id):
    """The mover flies the UAV's own line towards it. In the combined env the UAV, once in
    the mover's predicted box, used to brake and hover until hit (step 90, 0.64 m)."""
    env = gym.make(env_id, **HEAD_ON)
    try:
        steps, info, closest = fly(env, CognitionPolicy.for_env(env, seed=0))
    finally:
        env.close()
    assert info["is_success"] and not info["collision"], (steps, info["position"])
    assert closest > 1.0
    assert steps < 200  # the dynamic env's flight: 145 steps


def test_inside_a_movers_box_only_the_legs_that_do_not_lead_away_from_its_path_conflict():
    # Head-on, 2 m away, closing at 2 m/s: the UAV (the origin) is inside the predicted box,
    # 0.3 m from the mover's predicted path (x from 2 to -2 m, y = 0.3 m).
    test = DynamicAvoidance().conflict_test(tracks((2.0, 0.3, 0.0), (-2.0, 0.0, 0.0)))
    assert test is not None
    assert not test(np.array([0.0, -1.0, 0.0]))  # aside, away from the path
    assert not test(np.array([0.0, 0.0, 1.0]))  # up
    assert not test(np.array([0.7, -0.7, 0.0]))  # a corner dodge, forward and aside
    assert test(np.array([1.0, 0.0, 0.0]))  # along the path, at the mover
    assert test(np.array([-1.0, 0.0, 0.0]))  # along the path, away: still in its way
    assert test(np.array([0.0, 0.5, 0.0]))  # towards the path


def test_outside_a_movers_box_a_leg_conflicts_when_it_meets_the_box():
    # The same mover 3.5 m away at 1 m/s: the box begins 0.37 m ahead; a step ahead meets it.
    test = DynamicAvoidance().conflict_test(tracks((3.5, 0.0, 0.0), (-1.0, 0.0, 0.0)))
    assert test is not None
    assert test(np.array([1.0, 0.0, 0.0]))
    assert not test(np.array([-1.0, 0.0, 0.0]))
    assert not test(np.array([0.0, 1.0, 0.0]))
    assert DynamicAvoidance().conflict_test(np.zeros((2, 51, 4))) is None


# -- 2. check_env passes in velocity mode --------------------------------------------------------


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_check_env_passes_in_velocity_mode(env_id):
    env = gym.make(env_id, action_mode="velocity")
    try:
        check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


@pytest.mark.parametrize(("mode", "tracked"), [("velocity", False), ("waypoint", True)])
def test_the_tracking_errors_are_reported_only_where_waypoints_are_tracked(mode, tracked):
    env = gym.make("UavRestrictedArea-v1", action_mode=mode)
    try:
        _, info = env.reset(seed=0)
        assert ("tracking_error" in info) is tracked
        for _ in range(3):
            _, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
            assert ("tracking_error" in info) is tracked
            assert ("tracking_error_z" in info) is tracked
            if tracked:
                assert np.isfinite(info["tracking_error"]) and np.isfinite(info["tracking_error_z"])
    finally:
        env.close()


# -- 3. space awareness remembers a zone whose edges lie at x.xx5 --------------------------------


def fly_round(zone):
    env = gym.make("UavRestrictedArea-v1", zones=[zone], target=(30, 0, 2))
    try:
        policy = CognitionPolicy.for_env(env, seed=0)
        steps, info, _ = fly(env, policy)
    finally:
        env.close()
    return steps, info, policy._memories[0]


@pytest.fixture(scope="module")
def integer_flight():
    return fly_round((10, 15, -4, 4))


@pytest.mark.parametrize(
    "zone",
    [(10.125, 15.125, -4.125, 4.125), (10.005, 15.005, -4.005, 4.005),
     (10.375, 15.375, -3.875, 3.875)],
)  # fmt: skip
def test_a_zone_with_edges_between_centimetres_flies_as_an_integer_one(zone, integer_flight):
    """(10.125, 15.125, -4.125, 4.125) took 668 steps and swung to y = -9.5: its decoded edges
    rounded to two keys and back, and each new key forgot the side and corners chosen."""
    steps, info, memory = fly_round(zone)
    ref_steps, ref_info, ref_memory = integer_flight
    assert ref_info["is_success"] and info["is_success"]
    assert abs(steps - ref_steps) <= 0.1 * ref_steps, (steps, ref_steps)
    assert len(memory.zones) == 1 and len(memory.sides) == 1
    assert list(memory.sides.values()) == list(ref_memory.sides.values())
    assert list(memory.turns.values()) == list(ref_memory.turns.values())


def test_the_memory_matches_a_zone_within_a_centimetre():
    memory = SpaceAwarenessMemory()
    first = memory.key(Rect(10.125, 15.125, -4.125, 4.125))
    assert memory.key(Rect(10.1249999, 15.1250001, -4.1250001, 4.1249999)) == first
    assert memory.key(Rect(10.125 + 0.5 * KEY_TOLERANCE, 15.125, -4.125, 4.125)) == first
    other = memory.key(Rect(10.125 + 2 * KEY_TOLERANCE, 15.125, -4.125, 4.125))
    assert other != first and memory.zones == [first, other]


# -- 4. for_env: the map window and the step --------------------------------------------------


def test_for_env_refuses_a_map_window_too_small_for_its_boxes():
    """map_window=(0.5, 0.5, 0.5) in the wall case: every box was blocked, the UAV never took
    off (not one non-zero action)."""
    env = gym.make("UavStaticObstacles-v1", case="wall", map_window=(0.5, 0.5, 0.5))
    try:
        with pytest.raises(
            ValueError,
            match=r"map_window=\(0\.5, 0\.5, 0\.5\).*step \+ obstacle_margin = 1 \+ 0\.6 = 1\.6 m"
            r".*map_window=\(1\.6, 1\.6, 1\.6\) or larger",
        ):
            CognitionPolicy.for_env(env, seed=0)
        # A smaller step needs less: 0.5 + 0.6 = 1.1 m > the window's 0.6 m still.
        with pytest.raises(ValueError, match=r"need at least .* = 1\.1 m"):
            CognitionPolicy.for_env(env, seed=0, step=0.5)
        # Without static avoidance the window is not read.
        assert CognitionPolicy.for_env(env, seed=0, static_avoidance=False).static_avoidance is None
    finally:
        env.close()


def test_for_env_takes_a_window_that_reaches_the_boxes():
    # 1.5 m at 0.2 m cells is 8 cells, 1.6 m, each side: the full step's box fits.
    env = gym.make("UavStaticObstacles-v1", case="wall", map_window=(1.5, 1.5, 1.5))
    try:
        policy = CognitionPolicy.for_env(env, seed=0)
        assert policy.static_avoidance is not None
        obs, _ = env.reset(seed=0)
        moves = 0
        for _ in range(20):
            action, _ = policy.predict(obs)
            moves += bool(np.any(action != 0))
            obs, *_ = env.step(action)
        assert moves == 20
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ["UavRestrictedArea-v1", "UavStaticObstacles-v1"])
def test_for_env_steps_no_farther_than_the_envs_max_offset(env_id):
    env = gym.make(env_id, max_offset=0.5)
    try:
        policy = CognitionPolicy.for_env(env, seed=0)
        assert policy.step == 0.5
        obs, _ = env.reset(seed=0)
        action, _ = policy.predict(obs)
        assert np.all(np.abs(action) <= 1.0)
        # An explicit step beyond max_offset is still refused, by name.
        with pytest.raises(ValueError, match=r"step \(1\.0 m\) cannot exceed the env's max_offset"):
            CognitionPolicy.for_env(env, seed=0, step=1.0)
    finally:
        env.close()
    wide = gym.make(env_id, max_offset=2.0)
    try:
        assert CognitionPolicy.for_env(wide, seed=0).step == 1.0  # the default, as before
    finally:
        wide.close()


# -- 5. an action beyond a float's range --------------------------------------------------------


@pytest.mark.parametrize(
    ("action", "index"),
    [([10**400, 0, 0], 0), ([0.5, -(10**400), 0], 1), (np.array([0, 0, 10**400], dtype=object), 2)],
)
def test_an_action_beyond_a_floats_range_is_a_value_error(action, index):
    env = gym.make("UavRestrictedArea-v1")
    try:
        env.reset(seed=0)
        with pytest.raises(
            ValueError,
            match=rf"action must be finite, got an integer of 1329 bits at action\[{index}\], "
            r"beyond a float's range",
        ):
            env.step(action)
        env.step([2**70, 0, 0])  # beyond int64 but a float: clipped, as documented
    finally:
        env.close()


# -- 6. crossing without movers ------------------------------------------------------------------


def test_the_navigation_env_refuses_a_crossing_without_movers():
    with pytest.raises(
        ValueError,
        match=r"crossing='head-on' sets the moving UAVs' conflicts; with num_obstacles=0",
    ):
        gym.make("UavNavigation-v1", num_obstacles=0, crossing="head-on")
    for kwargs in ({"num_obstacles": 0}, {"num_obstacles": 1, "crossing": "head-on"},
                   {"crossing": "head-on"}):  # fmt: skip
        gym.make("UavNavigation-v1", **kwargs).close()
