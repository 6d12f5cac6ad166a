"""Smooth references for the controller: minimum-jerk moves in position and yaw.

A raw step asks the controller for an instant change; real autopilots shape it. A minimum-jerk
move (quintic, zero velocity and acceleration at both ends) gives position, velocity and
acceleration, and yaw, yaw rate and yaw acceleration, so the controller's feed-forward terms do
the work and the feedback only corrects.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from uav_nav_env._validate import finite_number, finite_triple, positive_number, scalar
from uav_nav_env.geometry.rotations import wrap_angle
from uav_nav_env.state import Setpoint

__all__ = ["CircleReference", "MinimumJerkMove", "minimum_jerk_profile"]


def _positive(name: str, value: object) -> float:
    """``value`` as a positive finite float (no string, no bool; a 0-d array is its number)."""
    return positive_number(name, scalar(value))


def minimum_jerk_profile(t: float, duration: float) -> tuple[float, float, float]:
    """Progress s(t) in [0, 1] of a minimum-jerk move and its first two time derivatives.

    >>> minimum_jerk_profile(1.0, 2.0)
    (0.5, 0.9375, 0.0)
    """
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t >= duration:
        return 1.0, 0.0, 0.0
    u = t / duration
    s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * u * u * (1.0 - u) ** 2 / duration
    dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / duration**2
    return s, ds, dds


@dataclass(frozen=True)
class MinimumJerkMove:
    """A position and yaw move from rest to rest, as a reference callable ``t -> Setpoint``.

    Yaw moves the short way round.

    Attributes:
        start: Start position, m.
        goal: Goal position, m.
        duration: Time the move takes, s.
        start_yaw: Start heading, rad.
        goal_yaw: Goal heading, rad.
        t0: Time the move starts, s.

    Raises:
        ValueError: A value that is not a finite number (a string, a bool, NaN), a position
            that is not 3 of them, or a duration that is not positive; the message names it.
    """

    start: Sequence[float]
    goal: Sequence[float]
    duration: float
    start_yaw: float = 0.0
    goal_yaw: float = 0.0
    t0: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", _positive("duration", self.duration))
        for name in ("start", "goal"):
            object.__setattr__(self, name, finite_triple(name, getattr(self, name)))
        for name in ("start_yaw", "goal_yaw", "t0"):
            object.__setattr__(self, name, finite_number(name, scalar(getattr(self, name))))

    def __call__(self, t: float) -> Setpoint:
        """The setpoint at time ``t``, s."""
        s, ds, dds = minimum_jerk_profile(t - self.t0, self.duration)
        d = [g - a for a, g in zip(self.start, self.goal, strict=True)]
        dyaw = wrap_angle(self.goal_yaw - self.start_yaw)
        return Setpoint.hold_position(
            [a + s * e for a, e in zip(self.start, d, strict=True)],
            yaw=self.start_yaw + s * dyaw,
            velocity=[ds * e for e in d],
            acceleration=[dds * e for e in d],
            yaw_rate=ds * dyaw,
            yaw_acceleration=dds * dyaw,
        )


@dataclass(frozen=True)
class CircleReference:
    """Constant-speed horizontal circle, counter-clockwise, as a reference ``t -> Setpoint``.

    Carries velocity and centripetal acceleration feed-forward; at ``t = 0`` it is at
    ``center + (radius, 0, 0)`` moving along +y.

    Attributes:
        radius: Circle radius, m.
        speed: Speed along the circle, m/s.
        center: Centre of the circle (its z is the altitude), m.
        yaw: Constant heading, rad.

    Raises:
        ValueError: A value that is not a finite number (a string, a bool, NaN), a centre
            that is not 3 of them, or a radius or speed that is not positive.
    """

    radius: float
    speed: float
    center: tuple[float, float, float] = (0.0, 0.0, 2.0)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("radius", "speed"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        object.__setattr__(self, "center", finite_triple("center", self.center))
        object.__setattr__(self, "yaw", finite_number("yaw", scalar(self.yaw)))

    @property
    def period(self) -> float:
        """Time for one lap, s."""
        return 2.0 * math.pi * self.radius / self.speed

    def position(self, t: float) -> tuple[float, float, float]:
        """Reference position at time ``t``, m."""
        a = self.speed / self.radius * t
        cx, cy, cz = self.center
        return (cx + self.radius * math.cos(a), cy + self.radius * math.sin(a), cz)

    def __call__(self, t: float) -> Setpoint:
        """The setpoint at time ``t``, s."""
        v, w = self.speed, self.speed / self.radius
        c, s = math.cos(w * t), math.sin(w * t)
        return Setpoint.hold_position(
            self.position(t),
            yaw=self.yaw,
            velocity=(-v * s, v * c, 0.0),
            acceleration=(-v * w * c, -v * w * s, 0.0),
        )
