"""The geometric controller on hand-made states: allocation, hover, errors, saturation, modes."""

import math

import numpy as np
import pytest

from uav_nav_env.control import (
    ControllerLimits,
    LeeController,
    LeeGains,
    allocation_matrix,
    allocation_pseudo_inverse,
)
from uav_nav_env.state import ControlMode, Setpoint, VehicleState
from uav_nav_env.vehicle import FIREFLY, HUMMINGBIRD, get_vehicle

LEVEL = (0.0, 0.0, 0.0, 1.0)


def state(p=(0.0, 0.0, 2.0), v=(0.0, 0.0, 0.0), q=LEVEL, w=(0.0, 0.0, 0.0)) -> VehicleState:
    return VehicleState(tuple(p), tuple(v), tuple(q), tuple(w))


def wrench_of(vehicle, speeds) -> np.ndarray:
    return allocation_matrix(vehicle) @ (np.asarray(speeds) ** 2)


@pytest.mark.parametrize("v", [FIREFLY, HUMMINGBIRD])
def test_allocation_pseudo_inverse_inverts(v):
    a = allocation_matrix(v)
    assert a.shape == (4, v.num_rotors)
    assert np.allclose(a @ allocation_pseudo_inverse(v), np.eye(4), atol=1e-9)


def test_hummingbird_allocation_signs():
    a = allocation_matrix(HUMMINGBIRD)
    k_f, arm = HUMMINGBIRD.motor_constant, HUMMINGBIRD.arm_length
    # Front rotor (+x): pitches about -y; left rotor (+y): rolls about +x.
    assert a[1, 0] == pytest.approx(-arm * k_f)
    assert a[0, 1] == pytest.approx(arm * k_f)


@pytest.mark.parametrize("name", ["firefly", "hummingbird"])
def test_hover_command_is_weight_with_no_moment(name):
    v = get_vehicle(name)
    cmd = LeeController(v).compute(state(), Setpoint.hold_position((0, 0, 2)))
    assert cmd.thrust == pytest.approx(v.mass * 9.81, rel=1e-12)
    assert np.allclose(cmd.moments, 0.0, atol=1e-12)
    assert np.allclose(cmd.rotor_speeds, v.hover_rotor_speed, rtol=1e-9)


def test_position_error_is_rotors_law():
    """Small errors (no saturation): thrust = m (g + (k_p e_z... )) as RotorS computes it."""
    v = FIREFLY
    ctrl = LeeController(v)
    cmd = ctrl.compute(state(p=(0, 0, 1.9), v=(0, 0, -0.1)), Setpoint.hold_position((0, 0, 2)))
    expected = v.mass * 9.81 + 6.0 * 0.1 + 4.7 * 0.1
    assert cmd.thrust == pytest.approx(expected, rel=1e-12)


def test_attitude_error_gives_restoring_moment():
    ctrl = LeeController(FIREFLY)
    roll = 0.1
    q = (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2))
    cmd = ctrl.compute(state(q=q), Setpoint.hold_position((0, 0, 2)))
    # e_R = sin(roll) about x (vee of the skew part); M = -k_R e_R.
    mx_expected = -3.0 * math.sin(roll)
    assert cmd.moments[0] == pytest.approx(mx_expected, rel=1e-9)
    assert abs(cmd.moments[1]) < 1e-12


def test_rate_error_gives_damping_and_gyroscopic_term():
    ctrl = LeeController(HUMMINGBIRD)
    w = (0.5, 0.2, 0.0)
    cmd = ctrl.compute(state(w=w), Setpoint.hold_position((0, 0, 2)))
    gyro = np.cross(w, np.multiply(HUMMINGBIRD.inertia, w))
    expected = -np.multiply((0.1, 0.1, 0.025), w) + gyro
    assert np.allclose(cmd.moments, expected, atol=1e-12)


@pytest.mark.parametrize("direction", [(1, 0), (0, 1), (-1, 0), (0, -1)])
def test_far_setpoint_saturates_tilt_and_keeps_altitude(direction):
    v = FIREFLY
    limits = ControllerLimits()
    ctrl = LeeController(v, limits=limits)
    target = Setpoint.hold_position((100 * direction[0], 100 * direction[1], 2.0))
    thrust, mx, my, _ = ctrl.update(target, (0, 0, 2), (0, 0, 0), LEVEL, (0, 0, 0))
    # Altitude first: the thrust's vertical part (level body) is exactly the weight.
    assert thrust == pytest.approx(v.mass * 9.81, rel=1e-9)
    # A moment about +y tilts body z toward +x, about -x toward +y.
    tilt_direction = np.array([my, -mx]) / math.hypot(mx, my)
    assert np.allclose(tilt_direction, direction, atol=1e-9)
    # For a level vehicle |e_R| = sin(tilt of R_d) and M = -k_R e_R with k_R = 3 about x and y.
    assert math.asin(math.hypot(mx, my) / 3.0) == pytest.approx(limits.max_tilt, rel=1e-9)


def test_climb_command_is_limited_by_thrust_budget():
    v = HUMMINGBIRD
    ctrl = LeeController(v)
    thrust, *_ = ctrl.update(
        Setpoint.hold_position((0, 0, 100)), (0, 0, 0), (0, 0, -10), LEVEL, (0, 0, 0)
    )
    assert thrust == pytest.approx(0.9 * v.max_thrust, rel=1e-9)
    assert max(ctrl.rotor_speed_refs) <= v.max_rotor_speed


def test_descent_command_never_drops_below_min_vertical_accel():
    v = FIREFLY
    ctrl = LeeController(v)
    thrust, *_ = ctrl.update(Setpoint.hold_position((0, 0, -50)), (0, 0, 50), (0, 0, 0), LEVEL,
                             (0, 0, 0))  # fmt: skip
    assert thrust == pytest.approx(v.mass * 2.0, rel=1e-9)


def test_velocity_mode_ignores_position():
    ctrl = LeeController(FIREFLY)
    a = ctrl.compute(state(p=(5, 5, 5)), Setpoint.track_velocity((0, 0, 0)))
    b = ctrl.compute(state(p=(-3, 0, 1)), Setpoint.track_velocity((0, 0, 0)))
    assert a == b
    assert a.thrust == pytest.approx(FIREFLY.mass * 9.81)


def test_attitude_mode_tracks_given_quaternion_and_thrust():
    ctrl = LeeController(FIREFLY)
    pitch = 0.2
    qd = (0.0, math.sin(pitch / 2), 0.0, math.cos(pitch / 2))
    cmd = ctrl.compute(state(), Setpoint.track_attitude(qd, thrust=10.0))
    assert cmd.thrust == 10.0
    assert cmd.moments[1] == pytest.approx(3.0 * math.sin(pitch), rel=1e-9)


def test_rate_mode():
    ctrl = LeeController(FIREFLY)
    cmd = ctrl.compute(state(w=(0, 0, 0)), Setpoint.track_rates((1.0, 0.0, 0.0), thrust=12.0))
    assert cmd.thrust == 12.0
    assert cmd.moments[0] == pytest.approx(0.52, rel=1e-12)


def test_rotor_drag_feedforward_only_acts_on_moving_references():
    with_ff = LeeController(FIREFLY)
    without = LeeController(FIREFLY, rotor_drag_feedforward=False)
    hover = Setpoint.hold_position((0, 0, 2))
    assert with_ff.compute(state(), hover) == without.compute(state(), hover)
    moving = Setpoint.hold_position((0, 0, 2), velocity=(1.0, 0, 0))
    s = state(v=(1.0, 0, 0))
    assert with_ff.compute(s, moving).moments[1] > without.compute(s, moving).moments[1]


def test_bad_controller_inputs():
    with pytest.raises(ValueError, match="no default gains for vehicle 'custom'"):
        LeeController(FIREFLY.with_changes(name="custom"))
    with pytest.raises(ValueError, match="max_tilt"):
        ControllerLimits(max_tilt=2.0)
    with pytest.raises(ValueError, match="integral_error_band must be a positive finite"):
        ControllerLimits(integral_error_band=0.0)
    with pytest.raises(ValueError, match="integral_speed_band must be a positive finite"):
        ControllerLimits(integral_speed_band=math.inf)
    with pytest.raises(ValueError, match="position gains"):
        LeeGains((1, 1, -1), (1, 1, 1), (1, 1, 1), (1, 1, 1))
    with pytest.raises(ValueError, match="cannot hover"):
        LeeController(FIREFLY.with_changes(max_rotor_speed=300.0))


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Setpoint.hold_position((0, math.nan, 2)), "position must be finite"),
        (lambda: Setpoint.hold_position((0, 2)), "position must have 3 components"),
        (lambda: Setpoint.hold_position((0, 0, 2), yaw=math.inf), "yaw must be finite"),
        (lambda: Setpoint.track_attitude((0, 0, 0, 0), 10.0), "non-zero"),
        (lambda: Setpoint.track_rates((0, 0, 0), -1.0), "thrust must be >= 0"),
        (lambda: Setpoint(7), "unknown control mode 7"),
        (lambda: Setpoint.hold_position("abc"), "position must"),
    ],
)
def test_bad_setpoints_raise(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_setpoint_modes_and_packing_are_immutable():
    sp = Setpoint.hold_position((1, 2, 3), yaw=0.5)
    assert sp.mode is ControlMode.POSITION
    with pytest.raises(ValueError):
        sp.packed[0] = 9.0
