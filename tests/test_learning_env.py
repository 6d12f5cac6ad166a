"""The envs for learning: features in the task frame, actions that hold, potential shaping, and
difficulty.

Features are checked on hand-made states; actions and rewards in flight.
"""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from uav_nav_env.envs import learning_obs as lo
from uav_nav_env.envs.base import BASELINE_KEYS, LEARNING_KEYS, RewardWeights
from uav_nav_env.geometry import AABB
from uav_nav_env.geometry.planar import Rect
from uav_nav_env.scenarios.restricted_area import difficulty_ranges, random_restricted_area

ENVS = ["UavRestrictedArea-v0", "UavStaticObstacles-v0", "UavDynamicObstacle-v0"]

LEARNING_WEIGHTS = RewardWeights(
    progress=2.0, goal=50.0, intrusion=20.0, collision=20.0, out_of_arena=20.0, time=0.05,
    proximity=0.05, proximity_margin=2.0, shaping_gamma=0.995, potential="log",
)  # fmt: skip
"""The restricted-area recipe's weights (experiments/hyperparams)."""


# -- features on hand-made states -------------------------------------------------------------


def test_the_goal_is_seen_in_the_task_frame():
    # Target 10 m away along +y in the world; the task frame's x axis points along +y.
    g = lo.goal_features((0.0, 10.0, 0.0), yaw=math.pi / 2)
    np.testing.assert_allclose(g[:3], (1.0, 0.0, 0.0), atol=1e-12)
    assert g[3] == pytest.approx(math.log1p(10) / math.log1p(100)) and g[4] == 1.0
    # The same offset seen from a frame along +x: the target is to the left.
    np.testing.assert_allclose(lo.goal_features((0.0, 10.0, 0.0), 0.0)[:3], (0, 1, 0), atol=1e-12)
    near = lo.goal_features((0.0, 0.0, 0.5), 0.0)
    assert near[2] == 1.0 and near[4] == pytest.approx(0.05)
    assert not np.any(lo.goal_features((0.0, 0.0, 0.0), 0.0)[:3])  # at the target: no direction


def test_arena_ranges_read_the_walls_floor_and_ceiling():
    arena = AABB((-5.0, -2.0, -0.5), (15.0, 2.0, 8.0))
    r = lo.arena_ranges((0.0, 0.0, 2.0), arena, yaw=0.0) * lo.RANGE_REACH
    assert r[0] == pytest.approx(15.0)  # ahead (+x)
    assert r[2] == pytest.approx(2.0)  # left (+y) is the third of eight rays (90 deg)
    assert r[4] == pytest.approx(5.0)  # behind
    assert r[1] == pytest.approx(2.0 * math.sqrt(2))  # 45 deg: the +y wall first
    assert r[lo.WALL_RAYS] == pytest.approx(2.5) and r[lo.WALL_RAYS + 1] == pytest.approx(6.0)
    turned = lo.arena_ranges((0.0, 0.0, 2.0), arena, yaw=math.pi) * lo.RANGE_REACH
    assert turned[0] == pytest.approx(5.0)  # the frame looks along -x
    assert lo.arena_ranges((30.0, 0.0, 2.0), arena, 0.0)[0] == 0.0  # outside: no room


def test_zone_ranges_stop_at_the_airframe_s_edge():
    zone = Rect(5.0, 7.0, -1.0, 1.0)
    r = lo.zone_ranges((0.0, 0.0, 2.0), [zone], yaw=0.0, radius=0.3) * lo.RANGE_REACH
    assert r[0] == pytest.approx(4.7)  # 5 m to the face, less the radius
    assert r[lo.ZONE_RAYS // 2] == lo.RANGE_REACH  # behind: nothing within reach
    assert lo.zone_ranges((6.0, 0.0, 2.0), [zone], 0.0, 0.3).max() == 0.0  # inside
    assert (lo.zone_ranges((0.0, 0.0, 2.0), [], 0.0, 0.3) == 1.0).all()


def test_nearest_zones_are_sorted_with_closest_points_in_the_frame():
    zones = [Rect(20.0, 22.0, -1.0, 1.0), Rect(-1.0, 1.0, 3.0, 5.0)]
    rows = lo.nearest_zones((0.0, 0.0, 2.0), zones, yaw=0.0, radius=0.3, count=3)
    np.testing.assert_allclose(rows[0], (0.0, 0.3, 0.27, 1.0))  # the zone 3 m to the left
    np.testing.assert_allclose(rows[1], (2.0, 0.0, 1.97, 1.0))  # 20 m ahead
    assert not rows[2].any()  # padding
    turned = lo.nearest_zones((0.0, 0.0, 2.0), zones, yaw=math.pi / 2, radius=0.3, count=1)
    np.testing.assert_allclose(turned[0, :2], (0.3, 0.0), atol=1e-12)  # now straight ahead
    inside = lo.nearest_zones((0.0, 4.0, 2.0), zones, 0.0, 0.3, 1)
    assert inside[0, 2] == pytest.approx(-0.13)  # 1 m inside, and the radius: intruding


def test_movers_give_relative_position_and_estimated_velocity():
    track = np.zeros((2, 10, 4))
    for k in range(10):  # newest first, 0.01 s apart, moving +x at 1.5 m/s
        track[0, k] = (4.0 - 1.5 * 0.01 * k, 1.0, 0.0, 0.01 * k)
    rows = lo.obstacle_features(track, yaw=0.0, max_speed=2.0)
    np.testing.assert_allclose(rows[0, :3], (0.4, 0.1, 0.0))
    np.testing.assert_allclose(rows[0, 3:6], (0.75, 0.0, 0.0), atol=1e-9)
    assert rows[0, 6] == 1.0 and not rows[1].any()
    turned = lo.obstacle_features(track, yaw=math.pi / 2, max_speed=2.0)
    np.testing.assert_allclose(turned[0, 3:5], (0.0, -0.75), atol=1e-9)


def test_map_ranges_stop_at_the_first_cell_not_known_free():
    offsets, distances = lo.map_ray_offsets(yaw=0.0, resolution=0.2)
    n = distances.size
    assert offsets.shape == (lo.MAP_RAYS * n, 3) and distances[-1] == pytest.approx(lo.MAP_REACH)
    np.testing.assert_allclose(np.diff(distances), 0.1)  # half a 0.2 m cell
    dirs = lo.map_ray_directions(math.pi / 2)
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=1), 1.0)
    np.testing.assert_allclose(dirs[0], (0.0, 1.0, 0.0), atol=1e-12)  # the frame's x axis
    np.testing.assert_allclose(dirs[lo.MAP_RING, 2], math.sin(lo.MAP_TILT))  # tilted up
    np.testing.assert_allclose(dirs[-2:], [(0, 0, 1), (0, 0, -1)])
    labels = np.zeros((lo.MAP_RAYS, n), dtype=np.int8)  # all free
    labels[0, 14:] = 1  # occupied from 1.5 m
    labels[1, 4:] = -1  # unknown from 0.5 m: blocked too
    labels[2, 0] = 1  # the first sample
    r = lo.map_ranges(labels.reshape(-1), distances)
    assert r[0] == pytest.approx(1.5 / lo.MAP_REACH) and r[1] == pytest.approx(0.5 / lo.MAP_REACH)
    assert r[2] == pytest.approx(0.1 / lo.MAP_REACH) and (r[3:] == 1.0).all()


def test_map_ranges_read_a_sensed_wall_and_the_ground_in_flight():
    # A wall whose near face is 3 m ahead (x = 3), 4 m wide: the ranges see it once sensed.
    env = gym.make(
        "UavStaticObstacles-v1", obstacles=[((3.5, 0.0, 1.5), (0.5, 2.0, 1.5))],
        target=(8.0, 0.0, 1.5), observation="learning", learning_map="ranges",
        action_mode="velocity", action_frame="task",
    )  # fmt: skip
    try:
        obs, _ = env.reset(seed=0)
        assert set(obs) == set(LEARNING_KEYS) | {"map_ranges"}
        for _ in range(20):  # climb to about 1.5 m
            obs, _, terminated, _, info = env.step(np.array([0.0, 0.0, 0.5], dtype=np.float32))
            assert not terminated
        x, _, z = info["position"]
        r = obs["map_ranges"] * lo.MAP_REACH
        assert r[0] == pytest.approx(3.0 - x, abs=0.25)  # ahead: the wall's face
        assert r[lo.MAP_RING // 4] == lo.MAP_REACH  # left: seen free (the rig sees all round)
        assert r[-1] == pytest.approx(z, abs=0.25)  # down: the ground
    finally:
        env.close()


def test_learning_map_chooses_the_map_view_and_is_checked():
    keys = {}
    for choice in ("window", "ranges", "both"):
        env = gym.make("UavStaticObstacles-v1", observation="learning", learning_map=choice)
        keys[choice] = set(env.observation_space.spaces) - set(LEARNING_KEYS)
        if choice != "window":
            assert env.observation_space["map_ranges"].shape == (lo.MAP_RAYS,)
        env.close()
    assert keys == {"window": {"local_map"}, "ranges": {"map_ranges"},
                    "both": {"local_map", "map_ranges"}}  # fmt: skip
    # Where the map is not the view of the obstacles, no map key whatever the choice.
    env = gym.make("UavRestrictedArea-v1", observation="learning", learning_map="ranges")
    assert set(env.observation_space.spaces) == set(LEARNING_KEYS)
    env.close()
    with pytest.raises(ValueError, match=r"learning_map must be one of \['both', 'ranges', "
                                         r"'window'\], got 'cnn'"):  # fmt: skip
        gym.make("UavStaticObstacles-v1", learning_map="cnn")


# -- the observation modes -----------------------------------------------------------------


@pytest.mark.parametrize("env_id", ENVS)
@pytest.mark.parametrize("mode", ["baseline", "learning", "both"])
def test_observation_modes_hold_their_keys_inside_their_spaces(env_id, mode):
    env = gym.make(env_id, observation=mode)
    try:
        obs, _ = env.reset(seed=2)
        for _ in range(3):
            obs, *_ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
    finally:
        env.close()
    keys = set(obs)
    mapped = env_id == "UavStaticObstacles-v0"
    learning = set(LEARNING_KEYS) | ({"local_map", "map_ranges"} if mapped else set())
    expected = {"baseline": set(BASELINE_KEYS), "learning": learning}.get(
        mode, set(BASELINE_KEYS) | learning
    )
    assert keys == expected


def test_the_learning_features_agree_with_the_raw_blocks():
    env = gym.make("UavRestrictedArea-v0", case="1.1", observation="both")
    try:
        obs, _ = env.reset(seed=0)
        # Case 1.1: the target (30, 0, 2) lies along +x, so the task frame is the world's.
        assert obs["goal"][0] > 0.99 and abs(obs["goal"][1]) < 1e-6
        zone = obs["zones"][:4]  # (xmin - x, xmax - x, ymin - y, ymax - y)
        assert obs["nearest_zones"][0] * lo.DISTANCE_SCALE == pytest.approx(zone[0], abs=1e-5)
        ahead = obs["zone_ranges"][0] * lo.RANGE_REACH
        assert ahead == pytest.approx(zone[0] - env.unwrapped.vehicle.radius, abs=1e-4)
    finally:
        env.close()


# -- actions that hold ----------------------------------------------------------------------


def _fly(env, action, steps):
    positions = []
    for _ in range(steps):
        _, _, terminated, _, info = env.step(np.asarray(action, dtype=np.float32))
        assert not terminated, info
        positions.append(info["position"])
    return np.asarray(positions)


@pytest.mark.parametrize(
    "kwargs",
    [{"action_mode": "waypoint", "anchor": "setpoint"}, {"action_mode": "velocity"}],
    ids=["waypoint-anchored", "velocity"],
)
def test_a_zero_action_holds_position(kwargs):
    env = gym.make("UavRestrictedArea-v0", case="1.1", yaw_mode="fixed", **kwargs)
    try:
        env.reset(seed=0)
        up = (0.0, 0.0, 0.6) if kwargs["action_mode"] == "velocity" else (0.0, 0.0, 1.0)
        _fly(env, up, 15)  # climb off the ground
        settle = _fly(env, (0, 0, 0), 30)[-1]
        held = _fly(env, (0, 0, 0), 50)  # 5 s of zero actions
    finally:
        env.close()
    drift = np.linalg.norm(held - settle, axis=1).max()
    assert drift < 0.05, drift
    assert settle[2] > 1.0  # it climbed, and stays up


def test_setpoint_anchored_waypoints_add_up_where_position_anchored_ones_do_not():
    """Anchored at the setpoint, each action moves the waypoint by itself, so 40 steps of a
    2 cm climb command climb 0.8 m and then hold. The default re-anchors at the measured
    position every step: the controller's lag swallows most of each small offset, and what
    a policy commands is not what the UAV does (it climbs a tenth of it here)."""
    climbs = {}
    for anchor in ("position", "setpoint"):
        env = gym.make("UavRestrictedArea-v0", case="1.1", yaw_mode="fixed", anchor=anchor)
        try:
            env.reset(seed=0)
            _fly(env, (0, 0, 1.0), 15)
            before = _fly(env, (0, 0, 0), 30)[-1][2]
            _fly(env, (0, 0, 0.02), 40)
            after = _fly(env, (0, 0, 0), 30)[-1][2]
        finally:
            env.close()
        climbs[anchor] = after - before
    assert climbs["setpoint"] == pytest.approx(40 * 0.02, abs=0.05)
    assert climbs["position"] < 0.5 * climbs["setpoint"]


def test_a_constant_task_frame_velocity_flies_towards_the_target():
    env = gym.make("UavRestrictedArea-v0", case="1.4", action_mode="velocity",
                   action_frame="task", yaw_mode="fixed")  # fmt: skip
    try:
        env.reset(seed=0)
        target = np.asarray(env.unwrapped.target)
        _fly(env, (0.0, 0.0, 0.5), 10)
        path = _fly(env, (0.5, 0.0, 0.0), 40)  # 0.5 x max_speed (2 m/s) along the bearing
    finally:
        env.close()
    bearing = target[:2] / np.linalg.norm(target[:2])
    moved = path[-1, :2] - path[19, :2]
    speed = np.linalg.norm(moved) / 2.0
    assert speed == pytest.approx(1.0, abs=0.1)
    assert float(moved @ bearing) / np.linalg.norm(moved) > 0.99


# -- rewards ---------------------------------------------------------------------------------


def test_the_shaping_is_potential_based():
    """Summed with the shaping's discount, the progress terms telescope to
    gamma^T Phi(s_T) - Phi(s_0) over any flight, so a closed loop earns nothing but the
    discount's share."""
    w = LEARNING_WEIGHTS
    env = gym.make("UavRestrictedArea-v0", case="1.1", reward_weights=w, yaw_mode="fixed")
    try:
        _, info = env.reset(seed=0)
        d0 = info["distance_to_target"]
        total, discount = 0.0, 1.0
        rng = np.random.default_rng(0)
        for _ in range(60):
            _, _, terminated, _, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            total += discount * info["reward_progress"]
            discount *= w.shaping_gamma
            if terminated:
                break
    finally:
        env.close()
    phi = lambda d: -w.progress * w.potential_of(d)  # noqa: E731
    assert total == pytest.approx(discount * phi(info["distance_to_target"]) - phi(d0), abs=1e-9)


@pytest.mark.parametrize("distance", [0.3, 1.0, 5.0, 20.0, 45.0, 100.0])
def test_hovering_earns_a_negative_reward_at_every_distance(distance):
    w = LEARNING_WEIGHTS
    shaping = w.progress * (w.potential_of(distance) - w.shaping_gamma * w.potential_of(distance))
    assert shaping == pytest.approx(w.progress_hover_bound(distance))
    assert shaping - w.time < 0.0
    # The trap the linear potential falls into with the same discount: hovering pays.
    linear = RewardWeights(progress=2.0, time=0.05, shaping_gamma=0.995)
    assert linear.progress_hover_bound(100.0) > linear.time


def test_hovering_in_flight_is_penalised_every_step():
    env = gym.make("UavRestrictedArea-v0", case="1.1", reward_weights=LEARNING_WEIGHTS,
                   yaw_mode="fixed", anchor="setpoint")  # fmt: skip
    try:
        env.reset(seed=0)
        _fly(env, (0, 0, 1.0), 15)
        _fly(env, (0, 0, 0), 20)
        rewards = []
        for _ in range(30):
            _, r, *_ = env.step(np.zeros(3, dtype=np.float32))
            rewards.append(r)
    finally:
        env.close()
    assert max(rewards) < 0.0


def test_the_proximity_cost_grows_towards_a_zone():
    env = gym.make("UavRestrictedArea-v0", target=(10.0, 0.0, 2.0),
                   zones=[(4.0, 6.0, 1.0, 3.0)], reward_weights=LEARNING_WEIGHTS,
                   terminate_on_intrusion=False, yaw_mode="fixed",
                   action_mode="velocity")  # fmt: skip
    try:
        env.reset(seed=0)
        _fly(env, (0.0, 0.0, 0.5), 10)
        costs = []
        for _ in range(70):  # along y = 0 at 1 m/s, past a zone 1 m to the left
            _, _, terminated, _, info = env.step(np.array([0.5, 0.0, 0.0], dtype=np.float32))
            costs.append((info["zone_distance"], info["reward_proximity"]))
            assert not terminated
    finally:
        env.close()
    for d, c in costs:
        expected = -0.05 * max(0.0, 1.0 - max(d, 0.0) / 2.0)
        assert c == pytest.approx(expected)
    assert min(c for _, c in costs) < -0.01


# -- difficulty --------------------------------------------------------------------------------


def test_difficulty_scales_the_random_layouts():
    rng = np.random.default_rng(3)
    easy = [random_restricted_area(rng, 4, difficulty=0.0) for _ in range(30)]
    assert all(len(s.zones) == 1 for s in easy)
    assert all(8.0 <= math.hypot(*s.target[:2]) <= 15.0 for s in easy)
    assert all(max(z.xmax - z.xmin, z.ymax - z.ymin) <= 3.0 + 1e-9 for s in easy for z in s.zones)
    assert difficulty_ranges(1.0, 4) == ((15.0, 40.0), 4, (3.0, 12.0))
    hard = [random_restricted_area(np.random.default_rng(s)) for s in range(20)]
    default = [random_restricted_area(np.random.default_rng(s), difficulty=1.0) for s in range(20)]
    assert [h.to_dict() for h in hard] == [d.to_dict() for d in default]


def test_set_difficulty_reaches_the_next_reset_and_is_checked():
    env = gym.make("UavRestrictedArea-v0", difficulty=0.0)
    try:
        _, info = env.reset(seed=5)
        assert len(info["scenario"]["zones"]) == 1
        env.unwrapped.set_difficulty(1.0)
        counts = {len(env.reset(seed=s)[1]["scenario"]["zones"]) for s in range(12)}
        assert max(counts) > 1
        with pytest.raises(ValueError, match=r"difficulty must be a number in \[0, 1\]"):
            env.unwrapped.set_difficulty(1.5)
    finally:
        env.close()
    with pytest.raises(ValueError, match=r"difficulty \(0.5\) sets random layouts only"):
        gym.make("UavRestrictedArea-v0", case="1.1", difficulty=0.5)


def test_static_difficulty_sets_the_density_of_random_worlds():
    from uav_nav_env.envs.static_obstacles import EASIEST_DENSITY
    from uav_nav_env.scenarios.static_obstacles import DENSITIES

    env = gym.make("UavStaticObstacles-v1", difficulty=0.0)
    try:
        u = env.unwrapped
        assert u.density == EASIEST_DENSITY
        _, easy = env.reset(seed=3)
        u.set_difficulty(1.0)
        assert u.density == DENSITIES["medium"]
        _, hard = env.reset(seed=3)

        def footprint(s):
            boxes = sum(4 * b[1][0] * b[1][1] for b in s["boxes"])
            return boxes + sum(np.pi * c[1] ** 2 for c in s["cylinders"])

        assert footprint(hard["scenario"]) > 3 * footprint(easy["scenario"])
        with pytest.raises(ValueError, match=r"difficulty must be"):
            u.set_difficulty(2.0)
    finally:
        env.close()
    with pytest.raises(ValueError, match=r"difficulty \(0.5\) sets the density of random worlds"):
        gym.make("UavStaticObstacles-v1", difficulty=0.5, density="dense")


def test_the_clearance_cost_grows_towards_an_obstacle():
    """Past a box 0.3 m beside the path: the cost follows the true clearance (``info``),
    -clearance * (1 - d / margin) within the margin, 0 beyond it and with the weight at 0."""
    weights = dataclasses.replace(LEARNING_WEIGHTS, clearance=0.2, clearance_margin=0.8)
    runs = {}
    for name, w in (("on", weights), ("off", LEARNING_WEIGHTS)):
        env = gym.make("UavStaticObstacles-v1", target=(12.0, 0.0, 2.0),
                       obstacles=[((5.0, 0.75, 2.0), (0.5, 0.25, 2.0))], reward_weights=w,
                       yaw_mode="fixed", action_mode="velocity")  # fmt: skip
        try:
            env.reset(seed=0)
            _fly(env, (0.0, 0.0, 0.5), 10)
            rows = []
            for _ in range(60):  # along y = 0 at 1 m/s, 0.5 m from the box's face
                _, _, terminated, _, info = env.step(np.array([0.5, 0.0, 0.0], np.float32))
                rows.append((info["min_clearance"], info["reward_clearance"]))
                assert not terminated
        finally:
            env.close()
        runs[name] = rows
    for d, c in runs["on"]:
        assert c == pytest.approx(-0.2 * max(0.0, 1.0 - d / 0.8), abs=1e-9)
    assert min(c for _, c in runs["on"]) < -0.02  # it came within the margin
    assert all(c == 0.0 for _, c in runs["off"])


def test_braking_speeds_stop_within_the_room():
    """The capped speed covers exactly the room: the reaction's run plus the braking distance."""
    room = np.array([-0.5, 0.0, 0.3, 1.0, 3.0])
    v = lo.braking_speeds(room, 2.0, 0.9)
    assert v[0] == 0.0 and v[1] == 0.0
    np.testing.assert_allclose(v[2:] * 0.9 + v[2:] ** 2 / (2 * 2.0), room[2:], rtol=1e-12)
    assert np.all(np.diff(v) >= 0.0)


def test_brake_velocity_caps_the_way_in_and_keeps_the_rest():
    """Towards a wall (cap 0 along x): the x part goes, the part along the wall stays; away
    from it nothing changes; random commands end within every cap."""
    d = lo.map_ray_directions(0.0)
    caps = np.full(len(d), 10.0)
    caps[0] = 0.0  # the ray along +x
    np.testing.assert_allclose(lo.brake_velocity(np.array([1.0, 0.0, 0.0]), d, caps), 0.0,
                               atol=1e-12)  # fmt: skip
    slid = lo.brake_velocity(np.array([1.0, 1.0, 0.0]), d, caps)
    assert slid[0] <= 1e-9 and slid[1] == pytest.approx(1.0)
    away = np.array([-2.0, 0.5, 0.3])
    np.testing.assert_array_equal(lo.brake_velocity(away, d, caps), away)
    rng = np.random.default_rng(0)
    for _ in range(200):
        caps = rng.uniform(0.0, 2.0, len(d)) * (rng.random(len(d)) < 0.5) + 5.0 * (
            rng.random(len(d)) < 0.3
        )
        v = rng.uniform(-2.0, 2.0, 3)
        out = lo.brake_velocity(v, d, caps)
        assert np.all(d @ out <= caps + 1e-9)
        assert np.linalg.norm(out) <= np.linalg.norm(v) + 1e-9 or np.all(d @ v <= caps + 1e-9)


def test_braking_stops_a_full_speed_flight_short_of_a_sensed_wall():
    """Full speed at the wall case's wall: flown as given it hits the wall; with ``braking``
    (which reads only the map the rig wrote) it stops in front and stays there."""
    ends = {}
    for braking in (None, 2.0):
        env = gym.make("UavStaticObstacles-v1", case="wall", braking=braking,
                       observation="learning", learning_map="ranges", action_mode="velocity",
                       action_frame="task", yaw_mode="fixed")  # fmt: skip
        try:
            env.reset(seed=0)
            _fly(env, (0.0, 0.0, 1.0), 10)  # climb first: a forward command on the ground tips over
            closest, x = math.inf, []
            for _ in range(100):
                _, _, terminated, _, info = env.step(np.array([1.0, 0.0, 0.1], np.float32))
                closest = min(closest, info["min_clearance"])
                x.append(info["position"][0])
                if terminated:
                    break
            ends[braking] = (info["collision"], closest, x)
        finally:
            env.close()
    assert ends[None][0]  # the wall's face is at x = 5.8
    collided, closest, x = ends[2.0]
    assert not collided and len(x) == 100
    assert 0.05 < closest < 0.6  # in front of the wall, not far off
    assert max(x) - min(x[-20:]) < 0.05  # held there


def test_braking_holds_at_a_slow_decision_rate():
    """A command held for a whole slow decision still stops short: the reaction the caps
    allow grows by the longer hold (at 2 Hz the 0.9 s of 10 Hz let it reach the wall)."""
    decision_hz = 2.0
    env = gym.make("UavStaticObstacles-v1", case="wall", braking=2.0, decision_hz=decision_hz,
                   observation="learning", learning_map="ranges", action_mode="velocity",
                   action_frame="task", yaw_mode="fixed")  # fmt: skip
    try:
        env.reset(seed=0)
        _fly(env, (0.0, 0.0, 1.0), round(decision_hz))  # a second's climb
        closest = math.inf
        for _ in range(round(10 * decision_hz)):
            _, _, terminated, _, info = env.step(np.array([1.0, 0.0, 0.1], np.float32))
            closest = min(closest, info["min_clearance"])
            if terminated:
                break
    finally:
        env.close()
    assert not info["collision"] and closest > 0.01


def test_braking_meets_a_pillar_between_the_readings_rays():
    """A thin pillar 3 m off at 11.25 deg (the task frame is the world's here), half-way
    between two of the readings' horizontal rays, which pass it by about 0.5 m: braking also
    reads along the command and the velocity, so it stops for it too (on the rays alone it
    hits it)."""
    bearing = math.radians(11.25)
    pillar = ((3.0 * math.cos(bearing), 3.0 * math.sin(bearing), 3.0), (0.1, 0.1, 3.0))
    heading = np.array([math.cos(bearing), math.sin(bearing), 0.0], np.float32)
    ends = {}
    for braking in (None, 2.0):
        env = gym.make("UavStaticObstacles-v1", target=(12.0, 0.0, 2.0), obstacles=[pillar],
                       braking=braking, observation="learning", learning_map="ranges",
                       action_mode="velocity", yaw_mode="fixed")  # fmt: skip
        try:
            env.reset(seed=0)
            _fly(env, (0.0, 0.0, 1.0), 8)
            closest = math.inf
            for _ in range(60):
                _, _, terminated, _, info = env.step(heading)
                closest = min(closest, info["min_clearance"])
                if terminated:
                    break
            ends[braking] = (info["collision"], closest)
        finally:
            env.close()
    assert ends[None][0]
    assert not ends[2.0][0] and 0.05 < ends[2.0][1] < 0.6, ends


@pytest.mark.parametrize("bearing_deg", [0.0, 30.0, 45.0])
def test_a_setpoint_anchored_waypoint_is_kept_in_the_task_frame(bearing_deg):
    """With task-frame actions the waypoint is kept within max_offset per task axis: the
    same action from the same state gives the same task-frame step, whatever the bearing."""
    b = math.radians(bearing_deg)
    target = (15 * math.cos(b), 15 * math.sin(b), 2.0)
    env = gym.make("UavRestrictedArea-v1", target=target, zones=[], observation="learning",
                   action_frame="task", anchor="setpoint")  # fmt: skip
    try:
        env.reset(seed=0)
        u = env.unwrapped
        p = np.asarray(u._state.position)
        waypoint = u._setpoint(np.array([1.0, 1.0, 0.0], np.float32)).position
        step = lo.to_frame(np.asarray(waypoint) - p, u._task_yaw)
    finally:
        env.close()
    np.testing.assert_allclose(step, (1.0, 1.0, 0.0), atol=1e-9)
