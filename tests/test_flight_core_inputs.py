"""Reviewed defects of the flight stack and the world: each input below once crashed deep
inside NumPy, Numba or PyBullet, was silently misread, or was accepted where it must be
refused. Each is now a ``ValueError`` naming the value, or works as documented."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401  (registers the envs)
from uav_nav_env._validate import finite_triple, is_sequence, quaternion
from uav_nav_env.control import LeeController
from uav_nav_env.control.reference import CircleReference, MinimumJerkMove
from uav_nav_env.flight import FlightSim, Multirotor
from uav_nav_env.sim.wind import Wind, WindConfig
from uav_nav_env.sim.world import SimWorld
from uav_nav_env.state import Setpoint, VehicleState
from uav_nav_env.vehicle import FIREFLY, HUMMINGBIRD, PRESETS, RotorModel, VehicleParams
from uav_nav_env.vehicle.randomize import VehicleRandomization, apply_factors

DT = 1 / 240
LEVEL = (0.0, 0.0, 0.0, 1.0)
ZERO = (0.0, 0.0, 0.0)


@pytest.fixture
def world():
    with SimWorld() as w:
        yield w


# -- 1. the rotor layout is stored as tuples, and compared robustly ---------------------------


@pytest.mark.parametrize("kind", [list, np.array])
def test_a_rotor_layout_given_as_a_list_or_array_is_stored_as_tuples(kind):
    v = FIREFLY.with_changes(
        rotor_angles=kind(FIREFLY.rotor_angles),
        rotor_directions=kind([float(d) for d in FIREFLY.rotor_directions]),
    )
    assert type(v.rotor_angles) is tuple and v.rotor_angles == FIREFLY.rotor_angles
    assert all(type(a) is float for a in v.rotor_angles)
    assert type(v.rotor_directions) is tuple and v.rotor_directions == (1, -1, 1, -1, 1, -1)
    assert all(type(d) is int for d in v.rotor_directions)
    assert v == FIREFLY  # dataclass equality no longer compares arrays


@pytest.mark.parametrize("kind", [list, np.array])
def test_a_heavier_flown_vehicle_of_the_same_layout_flies_under_the_nominal_controller(world, kind):
    flown = FIREFLY.with_changes(rotor_angles=kind(FIREFLY.rotor_angles), mass=1.7)
    uav = Multirotor(world, flown, (0, 0, 1), controller=LeeController(FIREFLY))
    uav.act(Setpoint.hold_position((0, 0, 1)))
    world.step()
    # Another layout is still refused.
    turned = FIREFLY.with_changes(rotor_angles=[a + 0.1 for a in FIREFLY.rotor_angles])
    with pytest.raises(ValueError, match=r"controller was built for a vehicle with another rotor"):
        Multirotor(world, turned, (2, 0, 1), controller=LeeController(FIREFLY))


def test_an_env_randomises_a_vehicle_whose_layout_is_an_array():
    vehicle = FIREFLY.with_changes(rotor_angles=np.array(FIREFLY.rotor_angles))
    env = gym.make("UavNavigation-v1", vehicle=vehicle, randomize={"mass": 0.1})
    try:
        _, info = env.reset(seed=0)
        env.step(np.zeros(3))
        assert info["scenario"]["vehicle"]["mass"] != 1.0
    finally:
        env.close()


# -- 2. rotor references are one finite number per rotor ---------------------------------------


@pytest.mark.parametrize(
    ("refs", "message"),
    [
        (np.zeros(3), r"refs must be 6 finite rotor speed references .*got \(3,\) array"),
        (np.zeros(7), r"refs must be 6 finite .*got \(7,\) array"),
        (np.full(6, np.nan), r"refs must be 6 finite .*nan"),
        (np.array([400.0, 400, 400, 400, 400, np.inf]), r"refs must be 6 finite .*inf"),
        (np.zeros((6, 1)), r"refs must be 6 finite .*got \(6, 1\) array"),
        (["400"] * 6, r"refs must be 6 finite .*'400'"),
    ],
)
def test_rotor_references_of_the_wrong_shape_or_not_finite_are_refused(refs, message):
    rotors = RotorModel(FIREFLY, DT)
    rotors.reset(400.0)
    with pytest.raises(ValueError, match=message):
        rotors.advance(refs)
    with pytest.raises(ValueError, match=message):
        rotors.step(refs, LEVEL, ZERO, ZERO)
    assert np.all(rotors.speeds == 400.0)  # untouched


def test_rotor_references_as_a_list_or_an_int_array_are_read_per_rotor():
    a, b = RotorModel(FIREFLY, DT), RotorModel(FIREFLY, DT)
    a.advance([500.0] * 6)
    b.advance(np.full(6, 500))
    assert np.array_equal(a.speeds, b.speeds) and np.all(a.speeds > 0)
    with pytest.raises(ValueError, match=r"refs must be 6"):
        a.advance([500.0] * 5)


# -- 3. a layout that cannot hover is refused ------------------------------------------------


def test_a_rotor_layout_whose_hover_allocation_needs_negative_speeds_is_refused():
    angles = [math.radians(a) for a in (0, 20, 40, 60)]
    with pytest.raises(
        ValueError, match=r"rotor layout \(rotor_angles \(0\.0, 0\.349.*cannot hover"
    ):
        HUMMINGBIRD.with_changes(rotor_angles=angles)
    # The presets, an "x" quadrotor and randomised vehicles still pass.
    for preset in PRESETS.values():
        assert preset.with_changes() == preset
    HUMMINGBIRD.with_changes(rotor_angles=[math.radians(a) for a in (45, 135, 225, 315)])
    randomize = VehicleRandomization.of({"mass": 0.5, "inertia": 0.5, "motor_constant": 0.5})
    rng = np.random.default_rng(0)
    for _ in range(20):
        assert isinstance(apply_factors(FIREFLY, randomize.draw(rng)), VehicleParams)


# -- 4. a vehicle state is checked ------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"position": (math.nan, 0.0, 0.0)}, r"position must be finite, got \(nan"),
        ({"position": (0, 0)}, r"position must have 3 components, got 2: \(0, 0\)"),
        ({"velocity": (0.0, 0.0, math.inf)}, r"velocity must be finite, got \(0\.0, 0\.0, inf\)"),
        ({"body_rates": (True, 0, 0)}, r"body_rates must be a sequence of 3 numbers, got \(True"),
        ({"position": ("1", 0, 0)}, r"position must be a sequence of 3 numbers, got \('1'"),
        ({"orientation": (0.0, 0.0, 0.0, 0.0)}, r"orientation must be a non-zero quaternion"),
        ({"orientation": (0.0, 0.0, 1.0)}, r"orientation must have 4 components, got 3"),
        ({"orientation": (0.0, 0.0, math.nan, 1.0)}, r"orientation must be finite"),
    ],
)
def test_a_bad_vehicle_state_is_refused(kwargs, message):
    fields = {"position": ZERO, "velocity": ZERO, "orientation": LEVEL, "body_rates": ZERO}
    with pytest.raises(ValueError, match=message):
        VehicleState(**{**fields, **kwargs})


def test_a_vehicle_states_quaternion_is_normalised():
    state = VehicleState((0, 0, 1), ZERO, (0, 0, 1, 1), ZERO)
    assert state.yaw == pytest.approx(math.pi / 2, abs=1e-12)
    assert math.hypot(*state.orientation) == pytest.approx(1.0, abs=1e-15)
    assert state.position == (0.0, 0.0, 1.0) and type(state.position[0]) is float
    # Unit quaternions and tuples of floats, odometry's, are kept as given (the same objects).
    p, q = (1.0, 2.0, 3.0), (0.0, 0.0, math.sin(0.3), math.cos(0.3))
    kept = VehicleState(p, ZERO, q, ZERO)
    assert kept.position is p and kept.orientation is q


# -- 5. the wind runs at the world's step ----------------------------------------------------


def test_a_wind_of_another_step_than_the_worlds_is_refused(world):
    wind = Wind(WindConfig(steady=(3.0, 0.0, 0.0)), seed=0, dt=0.1)
    with pytest.raises(
        ValueError, match=r"wind's step dt = 0\.1 s is not the world's .*0\.00416667 s"
    ):
        Multirotor(world, FIREFLY, (0, 0, 1), wind=wind)
    Multirotor(world, FIREFLY, (0, 0, 1), wind=Wind(WindConfig(), 0, world.dt))


# -- 6. a 0-d array is a number, not a sequence ---------------------------------------------


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: WindConfig(steady=np.array(5.0)), r"wind steady must be 3 numbers .*array\(5\.\)"),
        (lambda: finite_triple("start", np.array(1.0)), r"start must be 3 numbers .*array\(1\.\)"),
        (lambda: quaternion("attitude", np.array(1.0)), r"attitude must be a quaternion of 4"),
        (
            lambda: FIREFLY.with_changes(rotor_angles=np.array(1.0)),
            r"rotor_angles must be a list of angles \(rad\), got array\(1\.\)",
        ),
        (
            lambda: FIREFLY.with_changes(inertia=np.array(0.1)),
            r"inertia must be three positive moments \(kg m\^2\), got array\(0\.1\)",
        ),
    ],
)
def test_a_zero_dimensional_array_is_no_sequence(make, message):
    assert not is_sequence(np.array(5.0))
    assert is_sequence(np.zeros(3)) and is_sequence(np.zeros((2, 3)))  # rows of points
    with pytest.raises(ValueError, match=message):
        make()


# -- 7. a randomisation made directly is checked ---------------------------------------------


@pytest.mark.parametrize(
    ("spreads", "noises", "message"),
    [
        ((("mass", 0.9),), (), r"randomize\['mass'\] must be a relative half-width in \[0, 0\.5\]"),
        ((("mass", -0.1),), (), r"randomize\['mass'\] must be a relative half-width .*-0\.1"),
        ((("mass", "0.1"),), (), r"randomize\['mass'\] must be a relative half-width .*'0\.1'"),
        ((("speed", 0.1),), (), r"unknown randomize parameter\(s\) \['speed'\]"),
        ((("mass", 0.1), ("mass", 0.2)), (), r"randomize names 'mass' twice"),
        ((("mass",),), (), r"randomize spreads entries must be \(name, half-width\).*\('mass',\)"),
        ((), (("depth_noise", 0.3, 0.1),), r"randomize\['depth_noise'\] must be a range .*0\.3"),
        ((), (("depth_noise", -0.3, 0.1),), r"randomize\['depth_noise'\] must be .*-0\.3"),
        ((), (("mass", 0.1, 0.2),), r"randomize noises cannot hold 'mass'"),
        ((), (("depth_noise", 0.1),), r"randomize noises entries must be \(name, lo, hi\)"),
        (5, (), r"randomize spreads must be a tuple of \(name, half-width\) entries, got 5"),
    ],
)
def test_a_randomization_made_directly_is_refused_when_of_would_refuse_it(spreads, noises, message):
    with pytest.raises(ValueError, match=message):
        VehicleRandomization(spreads, noises)


def test_a_randomization_made_directly_is_kept_in_the_fixed_order():
    made = VehicleRandomization((("inertia", 0.1), ("mass", 0.2)))
    assert made.spreads == (("mass", 0.2), ("inertia", 0.1))
    assert made == VehicleRandomization.of({"inertia": 0.1, "mass": 0.2})


@pytest.mark.parametrize(
    ("factors", "message"),
    [
        ({"inertia": [1, 1]}, r"factors\['inertia'\] must be three positive factors .*\[1, 1\]"),
        ({"inertia": [1, 1, "1"]}, r"factors\['inertia'\]\[2\] must be a positive number, got '1'"),
        ({"mass": "1"}, r"factors\['mass'\] must be a positive number, got '1'"),
        ({"mass": True}, r"factors\['mass'\] must be a positive number, got True"),
        ({"motor_constant": -1.0}, r"factors\['motor_constant'\] must be a positive number"),
        ({"weight": 1.0}, r"unknown factors \['weight'\]"),
    ],
)
def test_bad_factors_are_refused_by_name(factors, message):
    with pytest.raises(ValueError, match=message):
        apply_factors(FIREFLY, factors)


# -- 8. the world's inputs ----------------------------------------------------------------------


def test_rays_must_be_n_by_3(world):
    with pytest.raises(ValueError, match=r"starts must be an \(N, 3\) array .*\(3, 2\) array"):
        world.ray_test(np.zeros((3, 2)), np.ones((3, 2)))
    with pytest.raises(ValueError, match=r"ends must be an \(N, 3\) array .*\(6,\) array"):
        world.ray_test([(0, 0, 1), (0, 0, 1)], np.ones(6))
    with pytest.raises(ValueError, match=r"starts must be an \(N, 3\) array .*<U"):
        world.ray_test([("0", "0", "1")], [(1, 0, 1)])
    fraction, body = world.ray_test((0, 0, 1), (0, 0, -1))  # one ray as (3,)
    assert fraction.shape == (1,) and body[0] == world.ground_id


@pytest.mark.parametrize("method", ["render_depth", "render_image"])
def test_render_matrices_must_be_16_numbers(world, method):
    render = getattr(world, method)
    good = tuple(float(v) for v in np.eye(4).ravel())
    with pytest.raises(ValueError, match=r"view_matrix must be 16 finite numbers, got \(1, 2, 3\)"):
        render((1, 2, 3), good, 8, 8)
    with pytest.raises(ValueError, match=r"projection_matrix must be 16 finite numbers"):
        render(good, (0.0,) * 5, 8, 8)
    with pytest.raises(ValueError, match=r"image size must be positive ints, got True x 8"):
        render(good, good, True, 8)


@pytest.mark.parametrize(
    ("add", "message"),
    [
        (lambda w: w.add_cylinder((3, 3, 1), "0.5", 2), r"radius must be a positive .*'0\.5'"),
        (lambda w: w.add_cylinder((3, 3, 1), 0.5, "2"), r"height must be a positive .*'2'"),
        (lambda w: w.add_sphere((3, 3, 1), True), r"radius must be a positive .*True"),
        (
            lambda w: w.add_sphere((3, 3, 1), 0.5, rgba=("1", "0", "0", "1")),
            r"rgba must be 4 numbers in \[0, 1\] .*\('1', '0', '0', '1'\)",
        ),
        (
            lambda w: w.add_box((3, 3, 1), (1, 1, 1), rgba=(True, False, False, True)),
            r"rgba must be 4 numbers in \[0, 1\] .*\(True, False",
        ),
    ],
)
def test_sizes_and_colours_are_numbers_not_strings_or_bools(world, add, message):
    with pytest.raises(ValueError, match=message):
        add(world)


def test_a_wrench_must_be_finite_and_on_a_body_of_the_world(world):
    uav = world.add_multirotor(FIREFLY, (0, 0, 1))
    with pytest.raises(ValueError, match=r"force must be 3 finite numbers, got \(nan, 0, 0\)"):
        world.apply_body_wrench(uav, (math.nan, 0, 0), ZERO)
    with pytest.raises(ValueError, match=r"torque must be 3 finite numbers, got \(0, 0, inf\)"):
        world.apply_body_wrench(uav, ZERO, (0, 0, math.inf))
    with pytest.raises(ValueError, match=r"torque must be 3 numbers, got \('1', '2', '3'\)"):
        world.apply_body_wrench(uav, ZERO, ("1", "2", "3"))
    with pytest.raises(ValueError, match=r"force must be 3 finite numbers, got \(1, 2, 3, 4\)"):
        world.apply_body_wrench(uav, (1, 2, 3, 4), ZERO)
    with pytest.raises(
        ValueError, match=r"no body with id 999 in this world; it has bodies \[0, 1\]"
    ):
        world.apply_body_wrench(999, ZERO, ZERO)
    world.apply_body_wrench(uav, (0, 0, 20.0), ZERO)  # a good one still acts
    world.step()
    assert world.kinematics(uav).velocity[2] > 0


@pytest.mark.parametrize("distance", [-1.0, math.nan, "5", True])
def test_clearance_needs_a_distance_of_zero_or_more(world, distance):
    uav = world.add_multirotor(FIREFLY, (0, 0, 1))
    with pytest.raises(ValueError, match=r"max_distance must be a number >= 0 .*got"):
        world.clearance(uav, distance)


def test_the_pose_of_an_unknown_body_names_it_and_the_bodies(world):
    uav = world.add_multirotor(FIREFLY, (0, 0, 1))
    for read in (world.pose, world.velocity):
        with pytest.raises(
            ValueError, match=r"no body with id 999 in this world; it has bodies \[0, 1\]"
        ):
            read(999)
    assert world.pose(uav)[0] == pytest.approx((0, 0, 1))


# -- 9. numbers are never bools or strings -----------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"control_every": True}, r"control_every must be a positive int, got True"),
        ({"yaw": True}, r"yaw must be a finite number, got True"),
        ({"yaw": "0"}, r"yaw must be a finite number, got '0'"),
        ({"yaw": math.inf}, r"yaw must be finite, got inf"),
    ],
)
def test_a_multirotors_numbers_are_numbers(world, kwargs, message):
    with pytest.raises(ValueError, match=message):
        Multirotor(world, FIREFLY, (0, 0, 1), **kwargs)


def test_a_numpy_int_control_period_is_an_int(world):
    uav = Multirotor(world, FIREFLY, (0, 0, 1), control_every=np.int64(2))
    assert uav.control_every == 2 and type(uav.control_every) is int
    with FlightSim("hummingbird", control_every=np.int64(2)) as sim:
        assert sim.uav.control_every == 2


def test_a_multirotor_reset_checks_its_numbers(world):
    uav = Multirotor(world, FIREFLY, (0, 0, 1))
    with pytest.raises(
        ValueError, match=r"rotor_speed must be None or a number of rad/s, got True"
    ):
        uav.reset((0, 0, 1), rotor_speed=True)
    with pytest.raises(ValueError, match=r"rotor_speed must be None or a number .*'100'"):
        uav.reset((0, 0, 1), rotor_speed="100")
    with pytest.raises(ValueError, match=r"yaw must be finite, got inf"):
        uav.reset((0, 0, 1), yaw=math.inf)
    with pytest.raises(ValueError, match=r"yaw must be a finite number, got True"):
        uav.reset((0, 0, 1), yaw=True)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gravity": True}, r"gravity must be a positive number of m/s\^2, got True"),
        ({"gravity": "9.81"}, r"gravity must be a positive number of m/s\^2, got '9\.81'"),
        ({"period": True}, r"period must be None or a positive number of seconds .*True"),
        ({"period": -0.01}, r"period must be None or a positive number .*-0\.01"),
        ({"gains": "rotors"}, r"gains must be LeeGains or None .*'rotors'"),
        ({"limits": {}}, r"limits must be ControllerLimits or None, got \{\}"),
        ({"rotor_drag_feedforward": "no"}, r"rotor_drag_feedforward must be True or False"),
    ],
)
def test_a_controllers_numbers_are_numbers(kwargs, message):
    with pytest.raises(ValueError, match=message):
        LeeController(FIREFLY, **kwargs)


def test_a_controller_takes_a_preset_name():
    assert LeeController("firefly").vehicle is FIREFLY
    with pytest.raises(ValueError, match=r"unknown vehicle 'wasp'; choose one of"):
        LeeController("wasp")


def test_a_rotor_models_numbers_are_numbers():
    with pytest.raises(ValueError, match=r"dt must be a positive number, got True"):
        RotorModel(FIREFLY, True)
    with pytest.raises(ValueError, match=r"dt must be a positive number, got '0\.01'"):
        RotorModel(FIREFLY, "0.01")
    rotors = RotorModel("firefly", DT)
    for bad in ("100", True, [100.0] * 5, ["100"] * 6):
        with pytest.raises(ValueError, match=r"rotor speeds must be a number or 6 numbers"):
            rotors.reset(bad)
    rotors.reset(np.array(100.0))  # a 0-d array is its number
    assert np.all(rotors.speeds == 100.0)


def test_a_flight_runs_for_a_number_of_seconds():
    with FlightSim("hummingbird") as sim:
        for bad in (True, "1", -1.0, math.nan):
            with pytest.raises(ValueError, match=r"duration must be a finite number >= 0"):
                sim.run(Setpoint.hold_position((0, 0, 1)), bad)
        assert len(sim.run(Setpoint.hold_position((0, 0, 1)), np.float64(0.05)).time) == 12


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"duration": True}, r"duration must be a positive number, got True"),
        ({"duration": "2"}, r"duration must be a positive number, got '2'"),
        ({"start": ("0", "0", "0")}, r"start must be 3 numbers \(x, y, z\), got \('0', '0', '0'\)"),
        ({"start": (True, False, False)}, r"start must be 3 numbers .*\(True, False, False\)"),
        ({"goal": (1, 1)}, r"goal must be 3 numbers .*\(1, 1\)"),
        ({"start_yaw": "1"}, r"start_yaw must be a finite number, got '1'"),
        ({"goal_yaw": math.nan}, r"goal_yaw must be finite, got nan"),
        ({"t0": True}, r"t0 must be a finite number, got True"),
    ],
)
def test_a_minimum_jerk_moves_numbers_are_numbers(kwargs, message):
    args = {"start": (0, 0, 1), "goal": (1, 0, 1), "duration": 2.0, **kwargs}
    with pytest.raises(ValueError, match=message):
        MinimumJerkMove(**args)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"center": (0, 0)}, r"center must be 3 numbers \(x, y, z\), got \(0, 0\)"),
        ({"center": (0, 0, math.nan)}, r"center must be finite"),
        ({"yaw": "0"}, r"yaw must be a finite number, got '0'"),
        ({"radius": True}, r"radius must be a positive number, got True"),
        ({"speed": "1"}, r"speed must be a positive number, got '1'"),
    ],
)
def test_a_circles_numbers_are_numbers(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CircleReference(**{"radius": 1.0, "speed": 1.0, **kwargs})
