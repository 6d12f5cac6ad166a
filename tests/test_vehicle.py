"""Vehicle presets hold RotorS's values and reject malformed parameters."""

import math

import numpy as np
import pytest

from uav_nav_env.vehicle import FIREFLY, HUMMINGBIRD, VehicleParams, get_vehicle


def test_firefly_preset_matches_rotors():
    v = FIREFLY
    assert v.mass == 1.56779
    assert v.inertia == (0.0347563, 0.0458929, 0.0977)
    assert v.arm_length == 0.215
    assert np.allclose(np.degrees(v.rotor_angles), [30, 90, 150, -150, -90, -30])
    assert v.rotor_directions == (1, -1, 1, -1, 1, -1)


def test_hummingbird_preset_matches_rotors():
    v = HUMMINGBIRD
    assert v.mass == 0.716
    assert v.inertia == (0.007, 0.007, 0.012)
    assert v.arm_length == 0.17
    assert np.allclose(np.degrees(v.rotor_angles), [0, 90, 180, -90])
    assert v.rotor_directions == (-1, 1, -1, 1)


@pytest.mark.parametrize("v", [FIREFLY, HUMMINGBIRD])
def test_shared_rotor_constants(v):
    assert v.motor_constant == 8.54858e-6
    assert v.moment_constant == 0.016
    assert v.time_constant_up == 0.0125
    assert v.time_constant_down == 0.025
    assert v.max_rotor_speed == 838.0
    assert v.rotor_drag_coefficient == 8.06428e-5
    assert v.rolling_moment_coefficient == 1e-6


@pytest.mark.parametrize("v", [FIREFLY, HUMMINGBIRD])
def test_derived_quantities(v):
    hover = v.hover_rotor_speed
    assert v.num_rotors * v.motor_constant * hover**2 == pytest.approx(v.mass * 9.81)
    assert v.max_thrust > 2 * v.mass * 9.81  # thrust-to-weight above 2 for both presets
    arms = np.linalg.norm(v.rotor_positions[:, :2], axis=1)
    assert np.allclose(arms, v.arm_length)
    with pytest.raises(ValueError):
        v.rotor_positions[0, 0] = 1.0  # read-only


def test_get_vehicle_names_and_errors():
    assert get_vehicle("firefly") is FIREFLY
    assert get_vehicle(HUMMINGBIRD) is HUMMINGBIRD
    with pytest.raises(ValueError, match=r"unknown vehicle 'pelican'.*firefly"):
        get_vehicle("pelican")


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"mass": -1.0}, "mass must be a positive"),
        ({"mass": math.nan}, "mass must be a positive"),
        ({"inertia": (1.0, 0.0, 1.0)}, "inertia"),
        ({"rotor_directions": (1, 1, 1, -1, 1, -1)}, "do not cancel"),
        ({"rotor_directions": (1, -1)}, "rotor_directions has 2 entries"),
        ({"rotor_directions": (2, -2, 1, -1, 1, -1)}, r"\+1 or -1"),
        ({"max_rotor_speed": 0.0}, "max_rotor_speed"),
        ({"rotor_drag_coefficient": -1e-5}, "rotor_drag_coefficient"),
    ],
)
def test_malformed_parameters_raise(changes, message):
    with pytest.raises(ValueError, match=message):
        FIREFLY.with_changes(**changes)


def test_too_few_rotors():
    with pytest.raises(ValueError, match="at least 4 rotors"):
        VehicleParams("tri", 1.0, (0.01, 0.01, 0.02), 0.2, (0.0, 2.0, 4.0), (1, -1, 1))


def test_presets_are_frozen():
    with pytest.raises(AttributeError):
        FIREFLY.mass = 2.0  # type: ignore[misc]
