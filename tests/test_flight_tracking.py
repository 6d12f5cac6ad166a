"""Closed-loop tracking on PyBullet with the RotorS gains: the flight core's acceptance numbers.

Every test flies both presets (firefly hexacopter, hummingbird quadrotor) with the controller
at the physics rate (240 Hz).
"""

import math

import numpy as np
import pytest
from _helpers import DEG, hovering_sim, last_time_outside, position_error, yaw_error_deg

from uav_nav_env.control.reference import MinimumJerkMove
from uav_nav_env.flight import FlightSim
from uav_nav_env.state import Setpoint

HOVER = (0.0, 0.0, 2.0)


def test_takeoff_step_from_ground(vehicle):
    with FlightSim(vehicle) as sim:
        start = sim.uav.true_state().position
        assert start == pytest.approx((0.0, 0.0, sim.uav.vehicle.rest_height))
        log = sim.run(Setpoint.hold_position(HOVER), duration=9.0)
    err = position_error(log, HOVER)
    settle = last_time_outside(log, err, 0.03)
    assert settle < 4.0, f"error >= 3 cm until t = {settle:.2f} s"
    assert err[log.time >= 4.0].max() < 0.03  # and for the 5 s after
    assert log.position[:, 2].max() - 2.0 < 0.15


def test_takeoff_smooth_reference_does_better(vehicle):
    with FlightSim(vehicle) as sim:
        z0 = sim.uav.vehicle.rest_height
        log = sim.run(MinimumJerkMove((0, 0, z0), HOVER, duration=3.0), duration=9.0)
    err = position_error(log, HOVER)
    assert last_time_outside(log, err, 0.03) < 3.0
    assert log.position[:, 2].max() - 2.0 < 0.01


def test_five_metre_step_in_x(vehicle):
    goal = (5.0, 0.0, 2.0)
    with hovering_sim(vehicle, HOVER) as sim:
        tilt_limit = sim.uav.controller.limits.max_tilt
        log = sim.run(Setpoint.hold_position(goal), duration=10.0)
    overshoot = (log.position[:, 0].max() - 5.0) / 5.0
    assert overshoot < 0.10
    assert position_error(log, goal)[log.time >= 5.0].max() < 0.05
    assert log.tilt.max() < tilt_limit + 5 * DEG
    # The tilt limit is actually reached: the step saturates.
    assert log.tilt.max() > tilt_limit - 2 * DEG


def test_circle_with_feedforward(vehicle):
    radius, speed = 2.0, 1.0
    omega = speed / radius
    period = 2 * math.pi / omega

    def circle(t: float) -> Setpoint:
        c, s = math.cos(omega * t), math.sin(omega * t)
        return Setpoint.hold_position(
            (radius * c, radius * s, 2.0),
            velocity=(-speed * s, speed * c, 0.0),
            acceleration=(-speed * omega * c, -speed * omega * s, 0.0),
        )

    with hovering_sim(vehicle, (radius, 0.0, 2.0)) as sim:
        sim.world.set_pose(sim.uav.body, (radius, 0.0, 2.0), velocity=(0.0, speed, 0.0))
        log = sim.run(circle, duration=2 * period)
    t = log.time
    ref = np.stack([radius * np.cos(omega * t), radius * np.sin(omega * t), np.full_like(t, 2)], 1)
    err = np.linalg.norm(log.position - ref, axis=1)[t >= period]
    assert float(np.sqrt(np.mean(err**2))) < 0.05


def test_circle_without_drag_feedforward_is_worse_but_within_spec(vehicle):
    """RotorS's plain law (no rotor-drag feed-forward) lags by the drag force / k_p."""
    from uav_nav_env.control import LeeController
    from uav_nav_env.vehicle import get_vehicle

    radius, speed = 2.0, 1.0
    omega = speed / radius

    def circle(t: float) -> Setpoint:
        c, s = math.cos(omega * t), math.sin(omega * t)
        return Setpoint.hold_position(
            (radius * c, radius * s, 2.0),
            velocity=(-speed * s, speed * c, 0.0),
            acceleration=(-speed * omega * c, -speed * omega * s, 0.0),
        )

    params = get_vehicle(vehicle)
    with hovering_sim(vehicle, (radius, 0.0, 2.0)) as sim:
        sim.uav.controller = LeeController(params, rotor_drag_feedforward=False)
        sim.world.set_pose(sim.uav.body, (radius, 0.0, 2.0), velocity=(0.0, speed, 0.0))
        log = sim.run(circle, duration=4 * math.pi / omega)
    t = log.time
    ref = np.stack([radius * np.cos(omega * t), radius * np.sin(omega * t), np.full_like(t, 2)], 1)
    err = np.linalg.norm(log.position - ref, axis=1)[t >= 2 * math.pi / omega]
    rms = float(np.sqrt(np.mean(err**2)))
    assert 0.01 < rms < 0.05


def test_yaw_ninety_degrees(vehicle):
    with hovering_sim(vehicle, HOVER) as sim:
        move = MinimumJerkMove(HOVER, HOVER, duration=2.0, start_yaw=0.0, goal_yaw=math.pi / 2)
        log = sim.run(move, duration=6.0)
    assert yaw_error_deg(log, math.pi / 2)[log.time >= 3.0].max() < 2.0
    assert position_error(log, HOVER).max() < 0.05


def test_raw_yaw_step_converges_without_drifting(vehicle):
    """RotorS's yaw gains are soft: a raw 90 deg step settles, more slowly, in place."""
    with hovering_sim(vehicle, HOVER) as sim:
        log = sim.run(Setpoint.hold_position(HOVER, yaw=math.pi / 2), duration=8.0)
    assert yaw_error_deg(log, math.pi / 2)[log.time >= 7.0].max() < 2.0
    assert position_error(log, HOVER).max() < 0.05


def test_far_setpoint_is_safe_and_arrives(vehicle):
    goal = (100.0, 0.0, 2.0)
    with hovering_sim(vehicle, HOVER) as sim:
        tilt_limit = sim.uav.controller.limits.max_tilt
        cruise = sim.uav.controller.limits.max_speed_xy
        log = sim.run(Setpoint.hold_position(goal), duration=35.0)
    assert np.isfinite(log.position).all() and np.isfinite(log.orientation).all()
    assert log.tilt.max() <= tilt_limit + 2 * DEG
    assert np.abs(log.position[:, 2] - 2.0).max() < 0.5
    speed = np.linalg.norm(log.velocity[:, :2], axis=1)
    assert speed.max() < 1.1 * cruise
    err = position_error(log, goal)
    assert err[-1] < 0.05
    assert log.position[:, 0].max() < 100.5  # no large overshoot on arrival


@pytest.mark.parametrize("direction", [(0.0, 1.0), (-0.6, -0.8)])
def test_far_setpoint_other_directions(direction):
    goal = (60.0 * direction[0], 60.0 * direction[1], 3.0)
    with hovering_sim("firefly", HOVER) as sim:
        log = sim.run(Setpoint.hold_position(goal), duration=25.0)
    assert log.tilt.max() <= sim.uav.controller.limits.max_tilt + 2 * DEG
    assert position_error(log, goal)[-1] < 0.05


def test_lower_control_rate_still_tracks():
    with FlightSim("firefly", start=HOVER, control_every=2) as sim:
        sim.uav.reset(HOVER, rotor_speed=None)
        log = sim.run(Setpoint.hold_position((1.0, 1.0, 2.5)), duration=6.0)
    assert position_error(log, (1.0, 1.0, 2.5))[-1] < 0.02
