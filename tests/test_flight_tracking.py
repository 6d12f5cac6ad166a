"""Closed-loop tracking on PyBullet with the RotorS gains: the flight core's acceptance numbers.

Every test flies both presets (firefly hexacopter, hummingbird quadrotor) with the controller
at the physics rate (240 Hz).
"""

import math

import numpy as np
import pytest

from uav_nav_env.control import LeeController
from uav_nav_env.control.reference import CircleReference, MinimumJerkMove
from uav_nav_env.flight import FlightSim
from uav_nav_env.state import Setpoint

HOVER = (0.0, 0.0, 2.0)
DEG = math.pi / 180.0


def test_takeoff_step_from_ground(vehicle):
    with FlightSim(vehicle) as sim:
        start = sim.uav.true_state().position
        assert start == pytest.approx((0.0, 0.0, sim.uav.vehicle.rest_height))
        log = sim.run(Setpoint.hold_position(HOVER), duration=9.0)
    err = log.error_to(HOVER)
    settle = log.settle_time(HOVER, 0.03)
    assert settle < 4.0, f"error >= 3 cm until t = {settle:.2f} s"
    assert err[log.time >= 4.0].max() < 0.03  # and for the 5 s after
    assert log.position[:, 2].max() - 2.0 < 0.15


def test_takeoff_smooth_reference_does_better(vehicle):
    with FlightSim(vehicle) as sim:
        z0 = sim.uav.vehicle.rest_height
        log = sim.run(MinimumJerkMove((0, 0, z0), HOVER, duration=3.0), duration=9.0)
    assert log.settle_time(HOVER, 0.03) < 3.0
    assert log.position[:, 2].max() - 2.0 < 0.01


def test_five_metre_step_in_x(vehicle):
    goal = (5.0, 0.0, 2.0)
    with FlightSim.hovering(vehicle, HOVER) as sim:
        tilt_limit = sim.uav.controller.limits.max_tilt
        log = sim.run(Setpoint.hold_position(goal), duration=10.0)
    overshoot = (log.position[:, 0].max() - 5.0) / 5.0
    assert overshoot < 0.10
    assert log.error_to(goal)[log.time >= 5.0].max() < 0.05
    assert log.tilt.max() < tilt_limit + 5 * DEG
    # The tilt limit is actually reached: the step saturates.
    assert log.tilt.max() > tilt_limit - 2 * DEG


def _circle_rms_lap2(vehicle: str, **controller_options) -> float:
    circle = CircleReference(radius=2.0, speed=1.0, center=HOVER)
    start = circle.position(0.0)
    with FlightSim.hovering(vehicle, start) as sim:
        if controller_options:
            sim.uav.controller = LeeController(sim.uav.vehicle, **controller_options)
        sim.uav.reset(start, rotor_speed=None, velocity=(0.0, circle.speed, 0.0))
        log = sim.run(circle, duration=2 * circle.period).after(circle.period)
    ref = np.array([circle.position(t) for t in log.time])
    err = np.linalg.norm(log.position - ref, axis=1)
    return float(np.sqrt(np.mean(err**2)))


def test_circle_with_feedforward(vehicle):
    assert _circle_rms_lap2(vehicle) < 0.05


def test_circle_without_drag_feedforward_is_worse_but_within_spec(vehicle):
    """RotorS's plain law (no rotor-drag feed-forward) lags by about the drag force / k_p."""
    with_ff = _circle_rms_lap2(vehicle)
    without = _circle_rms_lap2(vehicle, rotor_drag_feedforward=False)
    assert with_ff < 0.01
    assert 3 * with_ff < without < 0.05


def test_yaw_ninety_degrees(vehicle):
    with FlightSim.hovering(vehicle, HOVER) as sim:
        move = MinimumJerkMove(HOVER, HOVER, duration=2.0, start_yaw=0.0, goal_yaw=math.pi / 2)
        log = sim.run(move, duration=6.0)
    assert np.degrees(log.yaw_error(math.pi / 2))[log.time >= 3.0].max() < 2.0
    assert log.error_to(HOVER).max() < 0.05


def test_raw_yaw_step_converges_without_drifting(vehicle):
    """RotorS's yaw gains are soft: a raw 90 deg step settles, more slowly, in place."""
    with FlightSim.hovering(vehicle, HOVER) as sim:
        log = sim.run(Setpoint.hold_position(HOVER, yaw=math.pi / 2), duration=8.0)
    assert np.degrees(log.yaw_error(math.pi / 2))[log.time >= 7.0].max() < 2.0
    assert log.error_to(HOVER).max() < 0.05


def test_far_setpoint_is_safe_and_arrives(vehicle):
    goal = (100.0, 0.0, 2.0)
    with FlightSim.hovering(vehicle, HOVER) as sim:
        tilt_limit = sim.uav.controller.limits.max_tilt
        cruise = sim.uav.controller.limits.max_speed_xy
        log = sim.run(Setpoint.hold_position(goal), duration=35.0)
    assert np.isfinite(log.position).all() and np.isfinite(log.orientation).all()
    assert log.tilt.max() <= tilt_limit + 2 * DEG
    assert np.abs(log.position[:, 2] - 2.0).max() < 0.5
    speed = np.linalg.norm(log.velocity[:, :2], axis=1)
    assert speed.max() < 1.1 * cruise
    err = log.error_to(goal)
    assert err[-1] < 0.05
    assert log.position[:, 0].max() < 100.5  # no large overshoot on arrival


@pytest.mark.parametrize("direction", [(0.0, 1.0), (-0.6, -0.8)])
def test_far_setpoint_other_directions(direction):
    goal = (60.0 * direction[0], 60.0 * direction[1], 3.0)
    with FlightSim.hovering("firefly", HOVER) as sim:
        log = sim.run(Setpoint.hold_position(goal), duration=25.0)
    assert log.tilt.max() <= sim.uav.controller.limits.max_tilt + 2 * DEG
    assert log.error_to(goal)[-1] < 0.05


def test_lower_control_rate_still_tracks():
    with FlightSim("firefly", start=HOVER, control_every=2) as sim:
        sim.uav.reset(HOVER, rotor_speed=None)
        log = sim.run(Setpoint.hold_position((1.0, 1.0, 2.5)), duration=6.0)
    assert log.error_to((1.0, 1.0, 2.5))[-1] < 0.02


def test_two_vehicles_share_a_world_without_interfering():
    """The dynamic-obstacle scenario flies a second multirotor under its own controller."""
    from uav_nav_env.flight import Multirotor

    with FlightSim.hovering("firefly", (0.0, 0.0, 2.0)) as sim:
        other = Multirotor(sim.world, "hummingbird", (5.0, 0.0, 2.0))
        other.reset((5.0, 0.0, 2.0), rotor_speed=None)
        a, b = Setpoint.hold_position((0.0, 3.0, 2.0)), Setpoint.hold_position((5.0, -3.0, 3.0))
        for _ in range(6 * 240):
            sim.uav.act(a)
            other.act(b)
            sim.world.step()
        assert np.linalg.norm(np.subtract(sim.uav.state().position, a.position)) < 0.02
        assert np.linalg.norm(np.subtract(other.state().position, b.position)) < 0.02


def test_bad_references_raise():
    with FlightSim.hovering("firefly") as sim:
        with pytest.raises(TypeError, match="reference must be a Setpoint"):
            sim.run((0, 0, 2), 1.0)  # type: ignore[arg-type]
        with pytest.raises(TypeError, match="not a Setpoint"):
            sim.run(lambda t: (0, 0, 2), 1.0)  # type: ignore[arg-type,return-value]
        with pytest.raises(ValueError, match="duration must be"):
            sim.run(Setpoint.hold_position(HOVER), -1.0)


class _SameLee(LeeController):
    """The library's controller under another type: ``Multirotor.act`` takes the call-by-call
    path for it, as for any user's controller."""


@pytest.mark.parametrize("control_every", [1, 3])
def test_one_call_substep_flies_the_same_bits(vehicle, control_every):
    """The fused substep (one compiled call for odometry, controller, motors and wrench) and
    the call-by-call path give the same flight, bit for bit."""
    logs = []
    for cls in (LeeController, _SameLee):
        with FlightSim.hovering(vehicle, control_every=control_every) as sim:
            sim.uav.controller = cls(sim.uav.vehicle)
            logs.append(sim.run(CircleReference(1.5, 1.0), duration=3.0))
    np.testing.assert_array_equal(logs[0].position, logs[1].position)
    np.testing.assert_array_equal(logs[0].rotor_speeds, logs[1].rotor_speeds)
    assert np.ptp(logs[0].position[:, 0]) > 0.5  # it flew


def test_a_commanded_yaw_rate_is_flown_in_rate_mode_with_the_drag_feedforward():
    """Rate mode adds the rotor drag torque at the commanded yaw rate, as the other modes do
    at the reference's: 1 rad/s settles at 1 rad/s (6 % low without the term)."""
    rates = {}
    for feedforward in (True, False):
        sim = FlightSim.hovering("firefly", (0, 0, 20))
        try:
            sim.uav.controller = LeeController(sim.uav.vehicle, rotor_drag_feedforward=feedforward)
            thrust = sim.uav.vehicle.mass * 9.81
            log = sim.run(Setpoint.track_rates((0, 0, 1.0), thrust), 6.0)
            rates[feedforward] = log.body_rates[-1, 2]
        finally:
            sim.close()
    assert rates[True] == pytest.approx(1.0, abs=0.01)
    assert rates[False] < 0.96


def test_the_default_controller_compensates_the_worlds_gravity():
    from uav_nav_env.flight import Multirotor
    from uav_nav_env.sim import SimConfig, SimWorld

    world = SimWorld(SimConfig(gravity=3.71))  # Mars
    try:
        uav = Multirotor(world, "firefly", (0, 0, 2))
        uav.reset((0, 0, 2), rotor_speed=None)
        for _ in range(240 * 5):
            uav.act(Setpoint.hold_position((0, 0, 2)))
            world.step()
        z = uav.true_state().position[2]
    finally:
        world.close()
    assert uav.controller.gravity == 3.71 and z == pytest.approx(2.0, abs=0.02)
