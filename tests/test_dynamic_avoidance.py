"""The baseline's dynamic avoidance on hand-made obstacle tracks, and on the paper's Table III."""

from __future__ import annotations

import numpy as np
import pytest
from obstacle_tracks import tracks

import uav_nav_env  # noqa: F401
from policies.dynamic_avoidance import DynamicAvoidance, estimate_obstacles, segment_hits_box
from uav_nav_env.scenarios.dynamic_obstacle import TABLE_III


def test_velocity_from_the_displacement_over_the_window():
    est = estimate_obstacles(tracks((3.0, 1.0, 2.0), (-1.0, 0.5, 0.0)), window=0.04)
    assert len(est) == 1
    np.testing.assert_allclose(est[0].velocity, (-1.0, 0.5, 0.0), atol=1e-9)
    np.testing.assert_allclose(est[0].position, (3.0, 1.0, 2.0), atol=1e-9)
    assert estimate_obstacles(np.zeros((2, 51, 4))) == []


def test_segment_box_test_agrees_with_dense_sampling():
    rng = np.random.default_rng(0)
    disagree = 0
    for _ in range(3000):
        lo = rng.uniform(-2, 1, 3)
        hi = lo + rng.uniform(0.1, 2, 3)
        a, b = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        pts = a + np.linspace(0, 1, 2001)[:, None] * (b - a)
        gap = np.max(np.maximum(lo - pts, pts - hi), axis=1).min()  # < 0: a point inside
        hit = segment_hits_box(a, b, lo, hi)
        if gap < -1e-3:
            assert hit
        elif gap > 1e-2:
            assert not hit
        else:
            disagree += 1  # grazing: sampling cannot tell
    assert disagree < 30


def test_a_clear_leg_is_kept_and_a_crossing_one_is_replaced():
    da = DynamicAvoidance()
    leg, target = np.array([1.0, 0.0, 0.0]), np.array([10.0, 0.0, 0.0])
    far = tracks((0.0, 6.0, 0.0), (0.0, 0.5, 0.0))  # moving away, off to the side
    np.testing.assert_allclose(da.choose(far, leg, 1.0, target), leg)
    crossing = tracks((1.5, -3.0, 0.0), (0.0, 1.5, 0.0))  # will cross just ahead
    out = da.choose(crossing, leg, 1.0, target)
    assert not np.allclose(out, leg)
    # Of the two facing corners, the one against its motion: behind it, in -y.
    assert out[1] < -0.9 and np.hypot(out[0], out[1]) <= 1.0 + 1e-9


def test_the_waypoint_moves_against_the_obstacles_vertical_motion():
    da = DynamicAvoidance()
    descending = tracks((1.5, 0.0, 1.0), (0.0, 0.0, -0.8))
    out = da.choose(descending, np.array([1.0, 0.0, 0.0]), 1.0, np.array([10.0, 0.0, 0.0]))
    assert out[2] == pytest.approx(1.0)


def test_a_hovering_obstacle_is_passed_on_the_side_nearer_the_target():
    """No motion to oppose: of the two facing corners, the one on the shorter way round."""
    da = DynamicAvoidance()
    hovering = tracks((1.8, 0.4, 0.0), (0.0, 0.0, 0.0))
    out = da.choose(hovering, np.array([1.0, 0.0, 0.0]), 1.0, np.array([10.0, 0.0, 0.0]))
    assert out[1] < 0.0  # the obstacle sits left of the line: go right


@pytest.fixture(scope="module")
def table_iii():
    from experiments.evaluate import evaluate

    return {
        r.label: r for r in evaluate("UavDynamicObstacle-v0", "baseline", cases=tuple(TABLE_III))
    }


@pytest.mark.parametrize("case", sorted(TABLE_III))
def test_table_iii_case_reaches_the_target_with_room_to_spare(table_iii, case):
    r = table_iii[case]
    assert r.success and not r.collision, r.end
    assert r.min_separation_m >= 2 * 0.315 + 0.3, r.min_separation_m


def test_a_malformed_obstacle_block_is_a_clear_error():
    import gymnasium as gym

    from policies import CognitionPolicy

    env = gym.make("UavDynamicObstacle-v0", case="4.1")
    try:
        obs, _ = env.reset(seed=0)
        policy = CognitionPolicy.for_env(env, seed=0)
        obs = dict(obs, obstacles=np.zeros(20, dtype=np.float32))
        with pytest.raises(ValueError, match="obstacles'\\] has 20 values, expected 2 x 51 x 4"):
            policy.predict(obs)
    finally:
        env.close()


def test_a_corner_leg_that_meets_a_second_obstacle_gives_way_to_the_next_corner():
    da = DynamicAvoidance()
    leg, target = np.array([1.0, 0.0, 0.0]), np.array([10.0, 0.0, 0.0])
    first = tracks((1.8, 0.4, 0.0), (0.0, 0.0, 0.0))  # hovering ahead: the paper goes right
    alone = da.choose(first, leg, 1.0, target)
    assert alone[1] < 0.0
    both = first.copy()
    both[1] = tracks((0.5, -2.0, 0.0), (0.0, 0.0, 0.0))[0]  # a second one on the right
    out = da.choose(both, leg, 1.0, target)
    assert out[1] > 0.0  # round the other side


def test_two_obstacle_crossings_without_a_collision():
    """Seed 16 with two obstacles collided while only the nearest box was checked."""
    from experiments.episodes import summary
    from experiments.evaluate import evaluate

    s = summary(
        evaluate("UavDynamicObstacle-v0", "baseline", seeds=3, seed_start=15, num_obstacles=2)
    )
    assert s["success_rate"] == 1.0 and s["collisions"] == 0, s["failures"]
    assert s["min_separation_m"] >= 2 * 0.315 + 0.3


def test_a_dodge_away_from_a_climbing_obstacle_stops_at_the_floor():
    # From below, a climbing obstacle's dodge steps down, away from its motion (the paper's
    # rule); from 0.9 m up a full 1 m step took the UAV into the ground (UavDynamicObstacle-v2
    # seed 3 dived from 1.85 m to 0.08 m). With the UAV's height the step stops at 0.6 m.
    tracks_ = tracks((1.5, 0.0, -0.8), (0.0, 0.0, 1.0))
    avoid = DynamicAvoidance()
    proposed, target = np.array([1.0, 0.0, 0.0]), np.array([10.0, 0.0, 1.1])
    free = avoid.choose(tracks_, proposed, 1.0, target)
    assert free[2] == pytest.approx(-1.0)  # without the height: the paper's full step down
    leg = avoid.choose(tracks_, proposed, 1.0, target, height=0.9)
    assert leg[2] == pytest.approx(-0.3)
    np.testing.assert_allclose(leg[:2], free[:2])
    # Below the floor already: no step down at all; high up: the full step.
    assert avoid.choose(tracks_, proposed, 1.0, target, height=0.5)[2] == 0.0
    assert avoid.choose(tracks_, proposed, 1.0, target, height=3.0)[2] == pytest.approx(-1.0)
    # A target lower than the floor lowers it.
    low = avoid.choose(tracks_, proposed, 1.0, np.array([10.0, 0.0, -0.5]), height=0.9)
    assert low[2] == pytest.approx(-0.5)
