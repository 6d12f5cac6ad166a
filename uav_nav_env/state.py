"""Typed values passed between the parts of the flight stack.

``VehicleState`` is what odometry reports, ``Setpoint`` is what the controller tracks, and
``RotorCommand`` is what the controller asks of the motors. All are immutable; the hot path
works on their packed float arrays and builds these only at its boundary.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from uav_nav_env._validate import _as_float, is_real, is_sequence
from uav_nav_env.geometry.rotations import quat_to_rotation_matrix, tilt_angle, yaw_from_quat

__all__ = ["ControlMode", "RotorCommand", "Setpoint", "VehicleState"]

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


_FLOAT_TYPES = frozenset((float, np.float64))
"""Element types ``VehicleState`` keeps without converting them (PyBullet's and NumPy's)."""
_UNIT_TOLERANCE = 1e-9
"""How far a quaternion's squared norm may be from 1 for ``VehicleState`` to keep it as given;
one farther off is normalised (PyBullet's are unit to about 1e-16)."""


def _vector(name: str, value: Sequence[float], size: int) -> tuple[float, ...]:
    # The hot path (a setpoint per env step): a tuple or list of floats (NumPy's float64 is
    # one; a bool or a string is not), converted as before. Anything else is checked in full.
    if type(value) is tuple or type(value) is list:
        out = tuple([float(v) for v in value if isinstance(v, float)])
        if len(out) != len(value):
            out = _numbers(name, value, size)
    else:
        out = _numbers(name, value, size)
    if len(out) != size:
        raise ValueError(f"{name} must have {size} components, got {len(out)}: {value!r}")
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} must be finite, got {out}")
    return out


def _numbers(name: str, value: object, size: int) -> tuple[float, ...]:
    """``value`` as floats: a list, tuple or 1-d array of real numbers (no strings, no bools)."""
    if not (
        is_sequence(value)
        and not (isinstance(value, np.ndarray) and value.ndim != 1)
        and all(is_real(v) for v in value)
    ):
        raise ValueError(f"{name} must be a sequence of {size} numbers, got {value!r}")
    return tuple(_as_float(name, v) for v in value)


def _scalar(name: str, value: float) -> float:
    if isinstance(value, float):  # the hot path; NumPy's float64 is a float too
        out = float(value)
    elif is_real(value):
        out = _as_float(name, value)
    else:
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return out


@dataclass(frozen=True)
class VehicleState:
    """Kinematic state of a multirotor as odometry reports it.

    Attributes:
        position: Centre of gravity in the world (ENU) frame, m.
        velocity: Linear velocity in the world frame, m/s.
        orientation: Body-to-world rotation as a unit quaternion (x, y, z, w); one that is not
            unit is normalised, a zero one refused.
        body_rates: Angular velocity in the body (FLU) frame, rad/s.

    Raises:
        ValueError: A vector of the wrong length, a value that is not a finite number (a
            string, a bool, NaN), or a zero quaternion; the message names it.
    """

    position: Vec3
    velocity: Vec3
    orientation: Quat
    body_rates: Vec3

    def __post_init__(self) -> None:
        # The hot path (odometry builds one per decision, a FlightSim run one per physics
        # step): tuples of finite floats (NumPy's float64 is one) of the right lengths and a
        # unit quaternion are kept as given, after one sum and one norm. Anything else is
        # checked in full and converted to tuples of floats.
        p, v, q, w = self.position, self.velocity, self.orientation, self.body_rates
        if type(p) is tuple and type(v) is tuple and type(q) is tuple and type(w) is tuple:
            try:
                (x0, x1, x2), (x3, x4, x5), (qx, qy, qz, qw), (x6, x7, x8) = p, v, q, w
            except ValueError:  # a wrong length: the full check below says which
                pass
            else:
                if _FLOAT_TYPES.issuperset(map(type, p + v + q + w)):
                    n2 = qx * qx + qy * qy + qz * qz + qw * qw
                    total = x0 + x1 + x2 + x3 + x4 + x5 + x6 + x7 + x8 + n2
                    if math.isfinite(total) and abs(n2 - 1.0) <= _UNIT_TOLERANCE:
                        return
        for name in ("position", "velocity", "body_rates"):
            object.__setattr__(self, name, _vector(name, getattr(self, name), 3))
        quat = _vector("orientation", self.orientation, 4)
        n2 = quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3]
        if abs(n2 - 1.0) > _UNIT_TOLERANCE:
            norm = math.hypot(*quat)  # no overflow for huge components
            if norm < 1e-9:
                raise ValueError(
                    f"orientation must be a non-zero quaternion (x, y, z, w; norm at least "
                    f"1e-9), got {self.orientation!r}"
                )
            quat = tuple(c / norm for c in quat)
        object.__setattr__(self, "orientation", quat)

    @property
    def rotation(self) -> np.ndarray:
        """Body-to-world rotation matrix."""
        return quat_to_rotation_matrix(self.orientation)

    @property
    def yaw(self) -> float:
        """Heading, rad."""
        return yaw_from_quat(self.orientation)

    @property
    def tilt(self) -> float:
        """Angle between body z and world z, rad."""
        return tilt_angle(self.orientation)

    def as_array(self) -> np.ndarray:
        """The 13 values (position, velocity, quaternion, body rates) as one float64 vector."""
        return np.array(
            [*self.position, *self.velocity, *self.orientation, *self.body_rates], dtype=float
        )


class ControlMode(enum.IntEnum):
    """What a ``Setpoint`` asks the geometric controller to track."""

    POSITION = 0
    VELOCITY = 1
    ATTITUDE = 2
    RATE = 3


# Layout of a packed setpoint (indices into ``Setpoint.packed``); the controller kernel reads it.
SP_POSITION = 0
SP_VELOCITY = 3
SP_ACCELERATION = 6
SP_YAW = 9
SP_YAW_RATE = 10
SP_ATTITUDE = 11
SP_THRUST = 15
SP_RATES = 16
SP_YAW_ACCELERATION = 19
SP_SIZE = 20


@dataclass(frozen=True)
class Setpoint:
    """A reference for the geometric controller; build one with the mode constructors.

    Attributes:
        mode: Which loop the reference closes.
        position: Desired position (POSITION mode), m.
        velocity: Desired or feed-forward velocity (POSITION, VELOCITY), m/s.
        acceleration: Feed-forward acceleration (POSITION, VELOCITY), m/s^2.
        yaw: Desired heading (POSITION, VELOCITY), rad.
        yaw_rate: Feed-forward yaw rate (POSITION, VELOCITY), rad/s.
        yaw_acceleration: Feed-forward yaw acceleration (POSITION, VELOCITY), rad/s^2.
        attitude: Desired orientation (ATTITUDE), quaternion (x, y, z, w).
        thrust: Collective thrust (ATTITUDE, RATE), N.
        body_rates: Desired body rates (RATE), rad/s.
    """

    mode: ControlMode
    position: Vec3 = (0.0, 0.0, 0.0)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    acceleration: Vec3 = (0.0, 0.0, 0.0)
    yaw: float = 0.0
    yaw_rate: float = 0.0
    yaw_acceleration: float = 0.0
    attitude: Quat = (0.0, 0.0, 0.0, 1.0)
    thrust: float = 0.0
    body_rates: Vec3 = (0.0, 0.0, 0.0)
    packed: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        try:
            if isinstance(self.mode, bool | np.bool_):  # True would read as mode 1
                raise ValueError
            mode = ControlMode(self.mode)
        except ValueError:
            raise ValueError(
                f"unknown control mode {self.mode!r}; choose one of {[m.name for m in ControlMode]}"
            ) from None
        object.__setattr__(self, "mode", mode)
        for name in ("position", "velocity", "acceleration", "body_rates"):
            object.__setattr__(self, name, _vector(name, getattr(self, name), 3))
        for name in ("yaw", "yaw_rate", "yaw_acceleration", "thrust"):
            object.__setattr__(self, name, _scalar(name, getattr(self, name)))
        q = _vector("attitude", self.attitude, 4)
        norm = math.sqrt(sum(v * v for v in q))
        if norm < 1e-9:
            raise ValueError(f"attitude quaternion must be non-zero, got {q}")
        object.__setattr__(self, "attitude", tuple(v / norm for v in q))
        if self.thrust < 0:
            raise ValueError(f"thrust must be >= 0 N (rotors cannot pull), got {self.thrust}")
        packed = np.zeros(SP_SIZE)
        packed[SP_POSITION : SP_POSITION + 3] = self.position
        packed[SP_VELOCITY : SP_VELOCITY + 3] = self.velocity
        packed[SP_ACCELERATION : SP_ACCELERATION + 3] = self.acceleration
        packed[SP_YAW] = self.yaw
        packed[SP_YAW_RATE] = self.yaw_rate
        packed[SP_ATTITUDE : SP_ATTITUDE + 4] = self.attitude
        packed[SP_THRUST] = self.thrust
        packed[SP_RATES : SP_RATES + 3] = self.body_rates
        packed[SP_YAW_ACCELERATION] = self.yaw_acceleration
        packed.setflags(write=False)
        object.__setattr__(self, "packed", packed)

    @classmethod
    def hold_position(
        cls,
        position: Sequence[float],
        yaw: float = 0.0,
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        acceleration: Sequence[float] = (0.0, 0.0, 0.0),
        yaw_rate: float = 0.0,
        yaw_acceleration: float = 0.0,
    ) -> Setpoint:
        """Track a position, with optional velocity, acceleration and yaw feed-forward.

        >>> Setpoint.hold_position((0, 0, 2)).position
        (0.0, 0.0, 2.0)
        """
        return cls(
            ControlMode.POSITION,
            position=position,  # type: ignore[arg-type]
            velocity=velocity,  # type: ignore[arg-type]
            acceleration=acceleration,  # type: ignore[arg-type]
            yaw=yaw,
            yaw_rate=yaw_rate,
            yaw_acceleration=yaw_acceleration,
        )

    @classmethod
    def track_velocity(
        cls,
        velocity: Sequence[float],
        yaw: float = 0.0,
        acceleration: Sequence[float] = (0.0, 0.0, 0.0),
        yaw_rate: float = 0.0,
        yaw_acceleration: float = 0.0,
    ) -> Setpoint:
        """Track a world-frame velocity and a heading."""
        return cls(
            ControlMode.VELOCITY,
            velocity=velocity,  # type: ignore[arg-type]
            acceleration=acceleration,  # type: ignore[arg-type]
            yaw=yaw,
            yaw_rate=yaw_rate,
            yaw_acceleration=yaw_acceleration,
        )

    @classmethod
    def track_attitude(cls, attitude: Sequence[float], thrust: float) -> Setpoint:
        """Track an orientation (quaternion x, y, z, w) with a collective thrust in N."""
        return cls(ControlMode.ATTITUDE, attitude=attitude, thrust=thrust)  # type: ignore[arg-type]

    @classmethod
    def track_rates(cls, body_rates: Sequence[float], thrust: float) -> Setpoint:
        """Track body rates in rad/s with a collective thrust in N."""
        return cls(ControlMode.RATE, body_rates=body_rates, thrust=thrust)  # type: ignore[arg-type]


@dataclass(frozen=True)
class RotorCommand:
    """What the controller asks of the motors, with the wrench it was computed for.

    Attributes:
        rotor_speeds: Reference speed of each rotor, rad/s, within [0, max_rotor_speed].
        thrust: Collective thrust the controller wanted, N.
        moments: Body moments the controller wanted, N m.
    """

    rotor_speeds: tuple[float, ...]
    thrust: float
    moments: Vec3
