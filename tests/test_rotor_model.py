"""The motor model alone: time constants, limits, thrust, moments and rotor drag."""

import math

import numpy as np
import pytest

from uav_nav_env.vehicle import FIREFLY, HUMMINGBIRD, RotorModel

DT = 1.0 / 240.0
LEVEL = (0.0, 0.0, 0.0, 1.0)
ZERO = (0.0, 0.0, 0.0)


@pytest.mark.parametrize("v", [FIREFLY, HUMMINGBIRD])
def test_speed_up_follows_time_constant_up(v):
    rotors = RotorModel(v, DT)
    rotors.reset(0.0)
    ref = np.full(v.num_rotors, 600.0)
    steps = round(v.time_constant_up / DT)  # about one time constant
    for _ in range(steps):
        rotors.advance(ref)
    expected = 600.0 * (1.0 - math.exp(-steps * DT / v.time_constant_up))
    assert rotors.speeds == pytest.approx(np.full(v.num_rotors, expected), rel=1e-12)
    # After one time constant the speed is within a few percent of 63.2 % of the step.
    assert rotors.speeds[0] / 600.0 == pytest.approx(1 - math.exp(-1), abs=0.05)


@pytest.mark.parametrize("v", [FIREFLY, HUMMINGBIRD])
def test_slow_down_follows_time_constant_down(v):
    rotors = RotorModel(v, DT)
    rotors.reset(800.0)
    ref = np.full(v.num_rotors, 200.0)
    for k in range(1, 25):
        rotors.advance(ref)
        expected = 200.0 + 600.0 * math.exp(-k * DT / v.time_constant_down)
        assert rotors.speeds[0] == pytest.approx(expected, rel=1e-12)
    # Slowing down takes twice as long as speeding up (25 ms against 12.5 ms).
    assert v.time_constant_down == 2 * v.time_constant_up


def test_up_and_down_constants_apply_per_rotor():
    rotors = RotorModel(FIREFLY, DT)
    rotors.reset([400.0] * 6)
    rotors.advance(np.array([800.0, 0.0, 800.0, 0.0, 800.0, 0.0]))
    a_up = math.exp(-DT / FIREFLY.time_constant_up)
    a_down = math.exp(-DT / FIREFLY.time_constant_down)
    s = rotors.speeds
    assert s[0] == pytest.approx(a_up * 400 + (1 - a_up) * 800)
    assert s[1] == pytest.approx(a_down * 400)


def test_reference_is_clamped_to_limits():
    rotors = RotorModel(FIREFLY, DT)
    rotors.reset(0.0)
    for _ in range(2000):
        rotors.advance(np.full(6, 5000.0))
        assert rotors.speeds.max() <= FIREFLY.max_rotor_speed
    assert rotors.speeds == pytest.approx(np.full(6, FIREFLY.max_rotor_speed))
    for _ in range(2000):
        rotors.advance(np.full(6, -300.0))
        assert rotors.speeds.min() >= 0.0
    assert rotors.speeds.max() < 1e-6


def test_hover_speed_gives_weight_and_no_moment():
    rotors = RotorModel(FIREFLY, DT)
    rotors.reset(FIREFLY.hover_rotor_speed)
    fx, fy, fz, tx, ty, tz = rotors.wrench(LEVEL, ZERO, ZERO)
    assert fz == pytest.approx(FIREFLY.mass * 9.81, rel=1e-12)
    assert max(abs(fx), abs(fy), abs(tx), abs(ty), abs(tz)) < 1e-12


def test_single_rotor_thrust_and_moments():
    v = HUMMINGBIRD
    rotors = RotorModel(v, DT)
    rotors.reset([500.0, 0.0, 0.0, 0.0])  # the front rotor (+x, clockwise) alone
    _, _, fz, tx, ty, tz = rotors.wrench(LEVEL, ZERO, ZERO)
    thrust = v.motor_constant * 500.0**2
    assert fz == pytest.approx(thrust)
    assert ty == pytest.approx(-v.arm_length * thrust)  # nose-up thrust pitches nose up (-y)
    assert tx == pytest.approx(0.0, abs=1e-15)
    # Clockwise rotor (dir -1): drag torque -dir k_m T = +k_m T about z.
    assert tz == pytest.approx(v.moment_constant * thrust)


def test_rotor_drag_opposes_in_plane_airspeed():
    v = FIREFLY
    rotors = RotorModel(v, DT)
    w = v.hover_rotor_speed
    rotors.reset(w)
    fx, fy, _, tx, ty, _ = rotors.wrench(LEVEL, (2.0, 0.0, 5.0), ZERO)
    # Drag -|w| c_d v_perp summed over rotors; the axial 5 m/s adds nothing.
    assert fx == pytest.approx(-v.num_rotors * w * v.rotor_drag_coefficient * 2.0)
    assert fy == pytest.approx(0.0, abs=1e-12)
    # Hubs sit above the centre of gravity, so drag pitches the nose up (torque about -y)...
    drag = -v.num_rotors * w * v.rotor_drag_coefficient * 2.0
    rolling = -v.num_rotors * w * v.rolling_moment_coefficient * 2.0
    assert ty == pytest.approx(v.rotor_height * drag)
    # ...and the rolling moment acts about the airspeed's axis.
    assert tx == pytest.approx(rolling)
    # A yawed vehicle feels the same drag in its own frame.
    yawed = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    fxb, fyb, *_ = rotors.wrench(yawed, (2.0, 0.0, 0.0), ZERO)
    assert (fxb, fyb) == pytest.approx((0.0, -drag), abs=1e-12)


def test_yaw_rotation_is_damped_by_rotor_drag():
    rotors = RotorModel(FIREFLY, DT)
    rotors.reset(FIREFLY.hover_rotor_speed)
    *_, tz = rotors.wrench(LEVEL, ZERO, (0.0, 0.0, 1.0))
    expected = -FIREFLY.hover_rotor_speed * FIREFLY.rotor_drag_coefficient * 6 * 0.215**2
    assert tz == pytest.approx(expected)


def test_bad_inputs():
    with pytest.raises(ValueError, match="dt must be a positive"):
        RotorModel(FIREFLY, 0.0)
    rotors = RotorModel(FIREFLY, DT)
    with pytest.raises(ValueError, match=r"rotor speeds must lie in \[0, 838"):
        rotors.reset(900.0)
    with pytest.raises(ValueError, match="rotor speeds"):
        rotors.reset(math.nan)
