"""The baseline's static avoidance on hand-made map windows (no env, no simulator)."""

from __future__ import annotations

import numpy as np
import pytest

from policies.static_avoidance import MapWindow, StaticAvoidance, StaticAvoidanceMemory

RES = 0.2
SHAPE = (21, 21, 21)


def window(position, fill=0, blocks=()):
    """A window around ``position`` (all ``fill``) with boxes of labels set: (lo, hi, label)."""
    labels = np.full(SHAPE, fill, dtype=np.int8)
    w = MapWindow(labels, np.asarray(position, float), RES)
    center = np.floor(np.asarray(position) / RES).astype(int)
    half = np.asarray(SHAPE) // 2
    for lo, hi, label in blocks:
        a = np.floor(np.asarray(lo) / RES).astype(int) - center + half
        b = np.ceil(np.asarray(hi) / RES).astype(int) - 1 - center + half
        a, b = np.clip(a, 0, np.asarray(SHAPE) - 1), np.clip(b, 0, np.asarray(SHAPE) - 1)
        labels[a[0] : b[0] + 1, a[1] : b[1] + 1, a[2] : b[2] + 1] = label
    return w


P = np.array([5.1, 5.1, 2.1])
TARGET = np.array([15.0, 5.1, 2.1])
AHEAD = np.array([1.0, 0.0, 0.0])


def choose(w, proposed=AHEAD, memory=None, velocity=None):
    return StaticAvoidance().choose(
        w, P, TARGET, proposed, 1.0, memory or StaticAvoidanceMemory(), velocity
    )


def test_a_clear_path_is_taken():
    np.testing.assert_allclose(choose(window(P)), AHEAD)


def test_unknown_space_blocks_like_an_obstacle():
    for label in (1, -1):
        w = window(P, blocks=[((6.5, 3.0, 0.0), (7.0, 7.0, 4.5), label)])
        assert StaticAvoidance().box_blocked(w, P, AHEAD, np.zeros(3))
        np.testing.assert_allclose(choose(w), (0.0, 0.0, 1.0))  # the paper: up first


def test_when_up_is_blocked_the_side_closest_to_the_target_wins():
    w = window(
        P, blocks=[((6.5, 3.0, 0.0), (7.0, 7.0, 4.5), 1), ((3.0, 3.0, 2.9), (7.0, 7.0, 4.5), 1)]
    )
    offset = choose(w)
    assert offset[2] == 0.0 and abs(offset[1]) == pytest.approx(1.0)  # left or right, not back


def test_beyond_the_window_nothing_is_known():
    w = window(P)
    assert StaticAvoidance().box_blocked(w, P, np.array([2.0, 0.0, 0.0]), np.zeros(3))


def test_the_drift_of_the_current_velocity_is_checked():
    """Flying at 1.5 m/s towards a wall 1.4 m away, a sideways step is not clear either."""
    w = window(P, blocks=[((6.5, 3.0, 0.0), (7.0, 7.0, 4.5), 1)])
    side = np.array([0.0, 1.0, 0.0])
    sa = StaticAvoidance()
    assert not sa.box_blocked(w, P, side, np.zeros(3))
    assert sa.box_blocked(w, P, side, np.array([1.5, 0.0, 0.0]))


def test_boxed_in_it_brakes_against_its_velocity():
    w = window(P, fill=-1, blocks=[((4.9, 4.9, 1.9), (5.3, 5.3, 2.3), 0)])
    offset = choose(w, velocity=np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(offset, (-0.6, 0.0, 0.0))


def test_revisits_reorder_the_search():
    w = window(
        P, blocks=[((6.5, 3.0, 0.0), (7.0, 7.0, 4.5), 1), ((3.0, 3.0, 2.9), (7.0, 7.0, 4.5), 1)]
    )
    memory = StaticAvoidanceMemory()
    first = choose(w, memory=memory)
    for _ in range(3):
        memory.visits[tuple(int(v) for v in np.floor(P + first))] += 1
    second = choose(w, memory=memory)
    assert not np.allclose(first, second)


def test_dwelling_in_a_cell_is_one_visit_and_the_final_approach_is_kept():
    """Slowing down inside one cell on the way to the target is not a loop: the step that
    lands on the target stays chosen however many decisions the approach takes."""
    memory = StaticAvoidanceMemory()
    near = P + np.array([0.3, 0.0, 0.0])  # target in the UAV's own 1 m cell
    for _ in range(20):
        offset = StaticAvoidance().choose(window(P), P, near, near - P, 1.0, memory, np.zeros(3))
        np.testing.assert_allclose(offset, near - P)
    assert memory.visits[(5, 5, 2)] == 1
    memory.enter((6, 5, 2))
    memory.enter((5, 5, 2))
    assert memory.visits[(5, 5, 2)] == 2  # coming back is a visit


def test_a_stall_takes_a_held_detour_to_the_side():
    """No progress for stall_decisions: even with the way ahead clear, the UAV steps aside into
    the least visited clear cell and holds that course for detour_decisions."""
    sa = StaticAvoidance(stall_decisions=5, detour_decisions=3)
    memory = StaticAvoidanceMemory()
    # Up is blocked (an overhang) and so is the right-hand side: the detour goes left.
    w = window(
        P, blocks=[((3.0, 3.0, 2.9), (7.0, 7.0, 4.5), 1), ((3.0, 3.5, 0.0), (7.0, 4.0, 2.8), 1)]
    )
    offsets = [sa.choose(w, P, TARGET, AHEAD, 1.0, memory, np.zeros(3)) for _ in range(9)]
    for o in offsets[:5]:
        np.testing.assert_allclose(o, AHEAD)  # the first decision set the best distance
    for o in offsets[5:8]:
        np.testing.assert_allclose(o, (0.0, 1.0, 0.0))  # left of the heading (+x) is +y
    np.testing.assert_allclose(offsets[8], AHEAD)  # the detour is over
    with pytest.raises(ValueError, match="stall_decisions"):
        StaticAvoidance(stall_decisions=0)


def test_boxed_in_at_the_full_step_a_shorter_step_is_tried():
    """Known free space reaches only 1.3 m: no 1 m box with its 0.6 m margin fits, a 0.5 m one
    does, towards the target."""
    w = window(P, fill=-1, blocks=[((3.7, 3.7, 0.7), (6.5, 6.5, 3.5), 0)])
    np.testing.assert_allclose(choose(w), (0.5, 0.0, 0.0))
    sa = StaticAvoidance(shorter_steps=0)
    braked = sa.choose(w, P, TARGET, AHEAD, 1.0, StaticAvoidanceMemory(), np.zeros(3))
    np.testing.assert_allclose(braked, 0.0)


def test_take_off_goes_straight_up_to_the_floor_height():
    ground = np.array([5.1, 5.1, 0.08])
    offset = StaticAvoidance().choose(
        window(ground), ground, TARGET, np.array([1.0, 1.0, 1.0]), 1.0, StaticAvoidanceMemory()
    )
    np.testing.assert_allclose(offset, (0.0, 0.0, 0.52))


def test_window_shape_must_match():
    with pytest.raises(ValueError, match="window shape"):
        MapWindow.from_observation(np.zeros(100), P, SHAPE, RES)
