"""Bad values at the flight stack's and the sensors' public entries are refused by name.

Each case used to slip through (flying NaN, a silently wrong value) or fail deep inside with
another error (TypeError, OverflowError, LinAlgError); valid values behave exactly as before.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from uav_nav_env.control import ControllerLimits, LeeController, LeeGains
from uav_nav_env.flight import FlightSim
from uav_nav_env.geometry.primitives import Primitives
from uav_nav_env.sensors import DepthCamera, Odometry
from uav_nav_env.sensors.pointcloud import PointCloud
from uav_nav_env.sensors.raycast import cast_depth
from uav_nav_env.sim import SimWorld
from uav_nav_env.state import Setpoint
from uav_nav_env.vehicle import FIREFLY, HUMMINGBIRD
from uav_nav_env.vehicle.randomize import VehicleRandomization, check_factors

HUGE = 10**400  # a JSON integer beyond a float's range
ONES = (1.0, 1.0, 1.0)


# -- a subclass of Odometry is flown on what it measures --------------------------------------


class _BiasedOdometry(Odometry):
    """Zero noise, but reports x one metre too far."""

    def measure_raw(self, position, orientation, velocity, angular_velocity):
        p, v, q, w = super().measure_raw(position, orientation, velocity, angular_velocity)
        return (p[0] + 1.0, p[1], p[2]), v, q, w


def test_a_zero_noise_odometry_subclass_is_what_the_controller_flies_on():
    with FlightSim.hovering("hummingbird", (0.0, 0.0, 2.0), odometry=_BiasedOdometry()) as sim:
        log = sim.run(Setpoint.hold_position((0.0, 0.0, 2.0)), duration=6.0)
    # It believes itself at the setpoint when it is one metre short of it.
    assert log.position[-1, 0] == pytest.approx(-1.0, abs=0.05)
    assert log.position[-1, 2] == pytest.approx(2.0, abs=0.05)


def test_plain_ideal_odometry_still_takes_the_one_call_path_with_the_same_flight():
    # The long way (odometry, controller and rotors one by one) gives the same bits.
    class _Plain(Odometry):
        pass

    logs = []
    for odometry in (None, _Plain()):
        with FlightSim.hovering("hummingbird", (0.0, 0.0, 1.0), odometry=odometry) as sim:
            logs.append(sim.run(Setpoint.hold_position((0.5, 0.0, 1.5)), duration=1.0))
    assert np.array_equal(logs[0].position, logs[1].position)
    assert np.array_equal(logs[0].rotor_speeds, logs[1].rotor_speeds)


# -- the cameras' pose ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def walled_world():
    with SimWorld() as world:
        world.add_box((5.1, 0.0, 1.0), (0.1, 3.0, 1.0))
        yield world


@pytest.mark.parametrize("method", ["raycast", "render"])
@pytest.mark.parametrize(
    ("position", "orientation", "message"),
    [
        ((math.nan, 0.0, 1.0), (0, 0, 0, 1), r"position must be finite, got \(nan, 0.0, 1.0\)"),
        ((0.0, math.inf, 1.0), (0, 0, 0, 1), r"position must be finite"),
        ("abc", (0, 0, 0, 1), r"position must be 3 numbers \(x, y, z\), got 'abc'"),
        ((0.0, 0.0, 1.0), (0, 0, 0, 0), r"orientation must be a non-zero quaternion"),
        ((0.0, 0.0, 1.0), (0, 0, math.nan, 1), r"orientation must be finite"),
        ((0.0, 0.0, 1.0), (0, 0, 0, 1, 0), r"orientation must be a quaternion of 4 numbers"),
        ((0.0, 0.0, 1.0), ("0", "0", "0", "1"), r"orientation must be a quaternion of 4"),
    ],
)
def test_a_capture_refuses_a_bad_pose_on_either_path(
    walled_world, method, position, orientation, message
):
    with pytest.raises(ValueError, match=message):
        DepthCamera().capture(walled_world, position, orientation, method=method)


def test_a_good_pose_still_senses_the_wall_on_both_paths(walled_world):
    camera = DepthCamera()
    centre = 24 * 64 + 32
    for method in ("raycast", "render"):
        cloud = camera.capture(
            walled_world, np.array([0.0, 0.0, 1.0]), (0.0, 0.0, 0.0, 1.0), method=method
        )
        assert cloud.hit[centre]
        assert float(cloud.points[centre, 0]) == pytest.approx(5.0, abs=2e-3)


def test_cast_depth_refuses_a_non_finite_eye_or_rotation():
    scene = Primitives.empty(ground=True)
    rays = np.array([[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"eye must be 3 finite numbers"):
        cast_depth(scene, np.array([np.nan, 0.0, 1.0]), np.eye(3), rays, 0.1, 10.0)
    with pytest.raises(ValueError, match=r"rot_wc must be a finite 3 x 3"):
        cast_depth(scene, np.zeros(3), np.full((3, 3), np.nan), rays, 0.1, 10.0)


# -- vehicle parameters -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (
            {"rotor_angles": (math.nan, *FIREFLY.rotor_angles[1:])},
            r"rotor_angles\[0\] must be finite",
        ),
        ({"rotor_angles": (0.0,) * 6}, r"rotor layout .* allocation matrix has rank 2, not 4"),
        ({"rotor_angles": (0.0, 0.0, math.pi, math.pi, 0.0, math.pi)}, r"has rank 3, not 4"),
        ({"rotor_angles": "abcdef"}, r"rotor_angles must be a list of angles"),
        ({"mass": True}, r"mass must be a positive finite number, got True"),
        ({"mass": HUGE}, r"mass must be finite, got an integer of 1329 bits"),
        ({"inertia": 5}, r"inertia must be three positive moments \(kg m\^2\), got 5"),
        ({"inertia": (1.0, 1.0, HUGE)}, r"inertia must be finite, got an integer"),
        ({"rotor_directions": (True, -1, 1, -1, 1, -1)}, r"rotor_directions must be \+1 or -1"),
        ({"rotor_directions": 6}, r"rotor_directions must be a list of \+1 or -1"),
        ({"rotor_height": True}, r"rotor_height must be a finite number \(m\), got True"),
        ({"airframe_drag": (0.0, 0.0, HUGE)}, r"airframe_drag must be finite, got an integer"),
        ({"max_rotor_speed": "838"}, r"max_rotor_speed must be a positive finite number"),
    ],
)
def test_bad_vehicle_parameters_are_refused_by_name(changes, message):
    with pytest.raises(ValueError, match=message):
        FIREFLY.with_changes(**changes)


def test_valid_vehicle_parameters_are_kept_as_given():
    v = HUMMINGBIRD.with_changes(mass=1, inertia=[0.007, 0.007, 0.012], rotor_height=0)
    assert v.mass == 1 and type(v.mass) is int
    assert v.inertia == [0.007, 0.007, 0.012]
    assert np.array_equal(v.rotor_positions, HUMMINGBIRD.with_changes(rotor_height=0.0)._positions)
    LeeController(v, gains=LeeGains((4, 4, 4), (2.2, 2.2, 2.2), (0.7, 0.7, 0.035), ONES))


# -- integers beyond a float's range ----------------------------------------------------------


def test_huge_integers_are_value_errors_not_overflow_errors():
    with pytest.raises(ValueError, match=r"randomize\['mass'\] must be finite, got an integer"):
        VehicleRandomization.of({"mass": HUGE})
    with pytest.raises(ValueError, match=r"randomize\['depth_noise'\] must be finite"):
        VehicleRandomization.of({"depth_noise": (0.0, HUGE)})
    with pytest.raises(ValueError, match=r"vehicle\['mass'\] must be finite, got an integer"):
        check_factors({"mass": HUGE})
    with pytest.raises(ValueError, match=r"vehicle\['inertia'\] must be finite"):
        check_factors({"inertia": [1.0, HUGE, 1.0]})
    with pytest.raises(ValueError, match=r"max_range must be finite, got an integer of 1329"):
        PointCloud.from_points((0, 0, 1), [[1.0, 0.0, 0.0]], max_range=HUGE)
    # What was valid still is, with the same values.
    assert VehicleRandomization.of({"mass": 0.1}).spreads == (("mass", 0.1),)
    assert check_factors({"mass": 1})["mass"] == 1.0
    assert PointCloud.from_points((0, 0, 1), [[1.0, 0.0, 0.0]], max_range=5).max_range == 5.0


def test_gym_make_refuses_a_huge_randomize_value_by_name():
    import gymnasium as gym

    import uav_nav_env  # noqa: F401  (registers the envs)

    with pytest.raises(ValueError, match=r"randomize\['mass'\] must be finite"):
        gym.make("UavRestrictedArea-v1", randomize={"mass": HUGE})


# -- the world's quaternions ------------------------------------------------------------------


def test_the_world_refuses_a_zero_quaternion_by_name():
    with SimWorld() as world:
        zero = (0.0, 0.0, 0.0, 0.0)
        with pytest.raises(ValueError, match=r"orientation must be a non-zero quaternion"):
            world.add_multirotor(FIREFLY, (0.0, 0.0, 1.0), zero)
        body = world.add_multirotor(FIREFLY, (0.0, 0.0, 1.0))
        with pytest.raises(ValueError, match=r"orientation must be a non-zero quaternion"):
            world.set_pose(body, (0.0, 0.0, 1.0), (0.0, 0.0, 1e-12, 0.0))
        deco = world.add_decoration("box", (0.0, 0.0, 1.0), (1.0, 0.0, 0.0, 1.0))
        with pytest.raises(ValueError, match=r"orientation must be a non-zero quaternion"):
            world.move_decoration(deco, (1.0, 0.0, 1.0), zero)
        with pytest.raises(ValueError, match=r"position must be 3 numbers, got '123'"):
            world.set_pose(body, "123")
        with pytest.raises(ValueError, match=r"orientation must be 4 numbers"):
            world.set_pose(body, (0.0, 0.0, 1.0), (False, False, False, True))
        with pytest.raises(ValueError, match=r"velocity must be 3 finite numbers, got an integer"):
            world.set_pose(body, (0.0, 0.0, 1.0), velocity=(0, 0, HUGE))
        # A valid pose, unit or not, is passed as it was: the state stays finite.
        world.set_pose(body, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 2.0))
        world.step()
        pos, orn = world.pose(body)
        assert all(math.isfinite(v) for v in (*pos, *orn))
        assert orn == pytest.approx((0.0, 0.0, 0.0, 1.0))


# -- gains, limits and setpoints --------------------------------------------------------------


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: LeeGains(6.0, ONES, ONES, ONES), r"position gains must be 3 numbers.*got 6.0"),
        (lambda: LeeGains("666", ONES, ONES, ONES), r"position gains must be 3 numbers.*'666'"),
        (lambda: LeeGains(ONES, (1, True, 1), ONES, ONES), r"velocity gains must be 3 numbers"),
        (lambda: LeeGains(ONES, ONES, ONES, ONES, "000"), r"integral gains must be 3 numbers"),
        (lambda: LeeGains(ONES, ONES, (1, 1, HUGE), ONES), r"attitude gains must be finite"),
        (lambda: ControllerLimits(max_tilt="0.5"), r"max_tilt must be a number of radians"),
        (lambda: ControllerLimits(max_tilt=None), r"max_tilt must be a number of radians"),
        (lambda: ControllerLimits(thrust_margin=True), r"thrust_margin must be a number in"),
        (lambda: ControllerLimits(max_speed_xy="5"), r"max_speed_xy must be a positive finite"),
        (lambda: ControllerLimits(max_speed_z=HUGE), r"max_speed_z must be finite, got an int"),
        (lambda: Setpoint.hold_position("123"), r"position must be a sequence of 3 numbers"),
        (lambda: Setpoint.hold_position((1, True, 3)), r"position must be a sequence of 3"),
        (lambda: Setpoint.hold_position((0, 0, HUGE)), r"position must be finite, got an int"),
        (lambda: Setpoint.hold_position((0, 0, 2), yaw=True), r"yaw must be a number, got True"),
        (lambda: Setpoint.hold_position((0, 0, 2), yaw="1"), r"yaw must be a number, got '1'"),
        (lambda: Setpoint.track_rates((0, 0, 0), HUGE), r"thrust must be finite, got an int"),
        (lambda: Setpoint.track_attitude("0001", 1.0), r"attitude must be a sequence of 4"),
        (lambda: Setpoint.track_velocity(np.zeros((3, 1))), r"velocity must be a sequence of 3"),
    ],
)
def test_bad_gains_limits_and_setpoints_are_refused(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_valid_setpoints_pack_the_same_values_whatever_their_type():
    want = Setpoint.hold_position((1.0, 2.0, 3.0), yaw=0.5).packed
    for position, yaw in [
        ((1, 2, 3), 0.5),
        ([1.0, 2.0, 3.0], np.float64(0.5)),
        (np.array([1.0, 2.0, 3.0]), 0.5),
        (tuple(np.array([1.0, 2.0, 3.0])), np.float32(0.5)),
        (np.array([1, 2, 3]), 0.5),
    ]:
        sp = Setpoint.hold_position(position, yaw=yaw)
        assert sp.position == (1.0, 2.0, 3.0)
        assert all(type(v) is float for v in sp.position)
        assert np.array_equal(sp.packed, want)
    assert LeeGains([6, 6, 6], ONES, ONES, ONES).position == (6.0, 6.0, 6.0)
    assert ControllerLimits(max_tilt=1, thrust_margin=1).max_tilt == 1


def test_a_randomization_made_directly_is_checked_as_its_mapping():
    from uav_nav_env.vehicle.randomize import VehicleRandomization

    with pytest.raises(ValueError, match=r"randomize\['mass'\] must be a relative half-width"):
        VehicleRandomization.of(VehicleRandomization((("mass", 5.0),)))
    with pytest.raises(ValueError, match=r"randomize\['mass'\]"):
        gym.make("UavNavigation-v1", randomize=VehicleRandomization((("mass", 5.0),)))
    ok = VehicleRandomization((("mass", 0.1),), (("depth_noise", 0.0, 0.01),))
    assert VehicleRandomization.of(ok) == ok


def test_a_bool_is_no_control_mode():
    from uav_nav_env.state import ControlMode, Setpoint

    with pytest.raises(ValueError, match=r"unknown control mode True"):
        Setpoint(mode=True)
    assert Setpoint(mode=ControlMode.VELOCITY).mode is ControlMode.VELOCITY


def test_sensing_into_a_map_refuses_a_pose_no_camera_senses_from():
    from uav_nav_env.mapping import make_map
    from uav_nav_env.mapping.sensing import sense_into
    from uav_nav_env.sensors.rig import SensorRig
    from uav_nav_env.sim import SimWorld

    with SimWorld() as world:
        world.add_box((5.0, 0.0, 1.0), (0.3, 2.0, 1.0))
        occupancy = make_map(((-1, -4, -0.5), (8, 4, 3)), resolution=0.2)
        rig = SensorRig("front")
        for method in ("raycast", "render"):
            with pytest.raises(ValueError, match=r"position"):
                sense_into(occupancy, rig, world, (math.nan, 0, 1), (0, 0, 0, 1), method=method)
            with pytest.raises(ValueError, match=r"orientation"):
                rig.capture(world, (0, 0, 1), (0, 0, 0, 0), method=method)
        sense_into(occupancy, rig, world, (0, 0, 1), (0, 0, 0, 1))
        assert occupancy.known_cells()[0].size > 0
