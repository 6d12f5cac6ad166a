"""Controller gains and limits as data, with the RotorS gains for each vehicle preset."""

from __future__ import annotations

import math
from dataclasses import dataclass

from uav_nav_env._validate import _real, finite_triple
from uav_nav_env.vehicle.params import VehicleParams

__all__ = ["ROTORS_GAINS", "ControllerLimits", "LeeGains", "gains_for"]

Vec3 = tuple[float, float, float]


def _positive_triple(name: str, value: object) -> Vec3:
    out = finite_triple(f"{name} gains", value)
    if not all(v > 0 for v in out):
        raise ValueError(f"{name} gains must be three positive numbers, got {value!r}")
    return out


def _non_negative_triple(name: str, value: object) -> Vec3:
    out = finite_triple(f"{name} gains", value)
    if not all(v >= 0 for v in out):
        raise ValueError(f"{name} gains must be three numbers >= 0, got {value!r}")
    return out


@dataclass(frozen=True)
class LeeGains:
    """Gains of the geometric controller, per body or world axis, in RotorS's units.

    RotorS divides the position and velocity gains by the mass and scales the attitude and
    rate gains by the inverse inertia before multiplying by the inertia again, so in effect:

    Attributes:
        position: Force per metre of position error, N/m.
        velocity: Force per m/s of velocity error, N s/m.
        attitude: Moment per unit attitude error e_R, N m.
        angular_rate: Moment per rad/s of body-rate error, N m s/rad.
        integral: Force per metre-second of integrated position error, N/(m s), each >= 0
            (zero, the default and RotorS's, is no integral action; see ``LeeController``).
            With the position and velocity gains the loop is stable for ``integral <
            position * velocity / mass`` per axis (Routh-Hurwitz on the translational
            dynamics; 18 N/(m s) for the firefly, 12 for the hummingbird).
    """

    position: Vec3
    velocity: Vec3
    attitude: Vec3
    angular_rate: Vec3
    integral: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "attitude", "angular_rate"):
            object.__setattr__(self, name, _positive_triple(name, getattr(self, name)))
        object.__setattr__(self, "integral", _non_negative_triple("integral", self.integral))

    @property
    def has_integral(self) -> bool:
        """Whether any axis has integral action."""
        return any(k > 0.0 for k in self.integral)


ROTORS_GAINS: dict[str, LeeGains] = {
    "firefly": LeeGains(
        position=(6.0, 6.0, 6.0),
        velocity=(4.7, 4.7, 4.7),
        attitude=(3.0, 3.0, 0.15),
        angular_rate=(0.52, 0.52, 0.18),
    ),
    "hummingbird": LeeGains(
        position=(4.0, 4.0, 4.0),
        velocity=(2.2, 2.2, 2.2),
        attitude=(0.7, 0.7, 0.035),
        angular_rate=(0.1, 0.1, 0.025),
    ),
}
"""The gains RotorS ships for its Lee position controller, by vehicle preset name."""


def gains_for(vehicle: VehicleParams) -> LeeGains:
    """RotorS gains for a preset vehicle; other vehicles must bring their own gains."""
    try:
        return ROTORS_GAINS[vehicle.name]
    except KeyError:
        raise ValueError(
            f"no default gains for vehicle {vehicle.name!r} (presets: {sorted(ROTORS_GAINS)}); "
            "pass LeeGains explicitly"
        ) from None


@dataclass(frozen=True)
class ControllerLimits:
    """Limits the controller enforces on its own references (RotorS has none of these).

    Saturation, in this order, on the desired specific force ``f`` (the acceleration the rotors
    must produce, gravity included):

    1. Position mode only: the position error entering the law is clipped so that, far from the
       setpoint, the vehicle cruises at ``max_speed_xy`` horizontally and ``max_speed_z``
       vertically instead of accelerating without bound (``|e| <= k_v v_max / k_p``).
    2. Altitude first: the vertical part ``f_z`` is clipped to
       [``min_vertical_accel``, ``thrust_margin * max_thrust / mass``].
    3. Then tilt: the horizontal part is scaled down, keeping its direction, to at most
       ``f_z tan(max_tilt)`` and to what is left of the thrust budget after ``f_z``.

    So a far or impossible setpoint commands a tilt of at most ``max_tilt`` (the attitude loop
    overshoots it by about a degree in flight) and never trades altitude for horizontal
    acceleration.

    The integral action (``LeeGains.integral``) has its own anti-windup: its force is clamped
    to ``max_integral_accel`` times the mass per axis, it does not integrate while any of the
    three saturations above is active, and its horizontal (vertical) part integrates only
    while the horizontal (vertical) position error is within ``integral_error_band`` or the
    velocity error within ``integral_speed_band``: near the setpoint, or at rest off it, not
    while chasing a setpoint ahead.

    Attributes:
        max_tilt: Largest commanded tilt, rad.
        max_speed_xy: Horizontal cruise speed toward a far position setpoint, m/s.
        max_speed_z: Vertical cruise speed toward a far position setpoint, m/s.
        min_vertical_accel: Least upward specific force commanded, m/s^2 (limits descent).
        thrust_margin: Fraction of the maximum total thrust the position loop may use.
        max_integral_accel: Largest specific force the integral action may add per axis,
            m/s^2 (3 m/s^2 holds a vehicle against about 17 deg of steady lean).
        integral_error_band: Position error, m, within which the integral action integrates
            at any speed (horizontal norm, and vertical, each on its own).
        integral_speed_band: Velocity error, m/s, within which it integrates at any position
            error (a vehicle settled off its setpoint by a steady force).
    """

    max_tilt: float = math.radians(35.0)
    max_speed_xy: float = 5.0
    max_speed_z: float = 3.0
    min_vertical_accel: float = 2.0
    thrust_margin: float = 0.9
    max_integral_accel: float = 3.0
    integral_error_band: float = 0.5
    integral_speed_band: float = 0.5

    def __post_init__(self) -> None:
        # Checked, not converted: the values are kept as given.
        max_tilt = _real("max_tilt", self.max_tilt, "a number of radians in (0, 80 deg)")
        if not (0.0 < max_tilt < math.radians(80.0)):
            raise ValueError(f"max_tilt must lie in (0, 80 deg) as radians, got {self.max_tilt!r}")
        for name in (
            "max_speed_xy",
            "max_speed_z",
            "min_vertical_accel",
            "max_integral_accel",
            "integral_error_band",
            "integral_speed_band",
        ):
            value = getattr(self, name)
            v = _real(name, value, "a positive finite number")
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        thrust_margin = _real("thrust_margin", self.thrust_margin, "a number in (0, 1]")
        if not (0.0 < thrust_margin <= 1.0):
            raise ValueError(f"thrust_margin must lie in (0, 1], got {self.thrust_margin!r}")
