"""Multirotor parameters as data, with the RotorS presets the paper's simulator used.

Every field carries its unit. Rotor positions are given as RotorS gives them: an angle in the
body x-y plane (from body x toward body y), an arm length, and a height of the rotor plane above
the centre of gravity. Spin directions follow RotorS: +1 is counter-clockwise seen from above
(its drag torque acts about -z), -1 is clockwise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from uav_nav_env._validate import _as_float, finite_number, is_real, is_sequence, sequence_of

__all__ = [
    "AIRFRAME_DRAG",
    "FIREFLY",
    "HUMMINGBIRD",
    "PRESETS",
    "VehicleParams",
    "get_vehicle",
]

GRAVITY = 9.81
"""Standard gravity used by the presets' hover figures, m/s^2 (RotorS uses 9.81)."""


@dataclass(frozen=True)
class VehicleParams:
    """Physical parameters of a multirotor with coplanar, vertical rotors.

    Attributes:
        name: Preset name, for logs and plots.
        mass: Total mass, kg.
        inertia: Principal moments of inertia (Ixx, Iyy, Izz) about the body axes, kg m^2.
        arm_length: Distance from the centre of gravity to each rotor axis, m.
        rotor_angles: Angle of each rotor arm in the body x-y plane, rad, counter-clockwise from +x.
        rotor_directions: Spin direction of each rotor, +1 counter-clockwise, -1 clockwise.
        rotor_height: Height of the rotor plane above the centre of gravity, m.
        rotor_radius: Propeller radius, m (sets the collision footprint).
        body_height: Height of the airframe's collision volume, m.
        motor_constant: Thrust per squared rotor speed k_f, N/(rad/s)^2.
        moment_constant: Drag torque per thrust k_m, m (torque = k_m * thrust).
        time_constant_up: Motor time constant while speeding up, s.
        time_constant_down: Motor time constant while slowing down, s.
        max_rotor_speed: Rotor speed limit, rad/s.
        rotor_drag_coefficient: Rotor drag per rotor speed and in-plane airspeed c_d, N s/(m rad).
        rolling_moment_coefficient: Rolling moment per rotor speed and in-plane airspeed c_r,
            N m s/(m rad).
        airframe_drag: Parasitic drag of the airframe per body axis (x, y, z), N/(m/s)^2: the
            force is ``-|v_a| (c_x v_ax, c_y v_ay, c_z v_az)`` in the body frame for the
            air-relative velocity ``v_a`` (body frame), at the centre of gravity. Zero (the
            default, and RotorS's: its airframe has no drag) leaves the rotor drag as the only
            aerodynamic force; ``AIRFRAME_DRAG`` has estimates for the presets.
    """

    name: str
    mass: float
    inertia: tuple[float, float, float]
    arm_length: float
    rotor_angles: tuple[float, ...]
    rotor_directions: tuple[int, ...]
    rotor_height: float = 0.0
    rotor_radius: float = 0.1
    body_height: float = 0.12
    motor_constant: float = 8.54858e-6
    moment_constant: float = 0.016
    time_constant_up: float = 0.0125
    time_constant_down: float = 0.025
    max_rotor_speed: float = 838.0
    rotor_drag_coefficient: float = 8.06428e-5
    rolling_moment_coefficient: float = 1e-6
    airframe_drag: tuple[float, float, float] = (0.0, 0.0, 0.0)
    _positions: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # Checked, not converted (but for the rotor layout and airframe_drag): the values are
        # kept as given. The layout is stored as tuples of floats (the directions of ints), so
        # that two vehicles of one layout compare equal whether given as lists, tuples or arrays.
        _check_positive(self, "mass", "arm_length", "rotor_radius", "body_height")
        _check_positive(self, "motor_constant", "moment_constant", "max_rotor_speed")
        _check_positive(self, "time_constant_up", "time_constant_down")
        _check_non_negative(self, "rotor_drag_coefficient", "rolling_moment_coefficient")
        inertia = self.inertia
        if not (
            is_sequence(inertia)
            and len(inertia) == 3
            and all(_finite("inertia", i) and i > 0 for i in inertia)
        ):
            raise ValueError(f"inertia must be three positive moments (kg m^2), got {inertia!r}")
        angles = tuple(
            sequence_of("rotor_angles", self.rotor_angles, finite_number, "angles (rad)")
        )
        n = len(angles)
        if n < 4:
            raise ValueError(f"a multirotor needs at least 4 rotors, got {n} rotor_angles")
        if not is_sequence(self.rotor_directions):
            raise ValueError(
                f"rotor_directions must be a list of +1 or -1, one per rotor, "
                f"got {self.rotor_directions!r}"
            )
        if len(self.rotor_directions) != n:
            raise ValueError(
                f"rotor_directions has {len(self.rotor_directions)} entries, rotor_angles has {n}"
            )
        if any(not is_real(d) or d not in (-1, 1) for d in self.rotor_directions):
            raise ValueError(f"rotor_directions must be +1 or -1, got {self.rotor_directions}")
        directions = tuple(int(d) for d in self.rotor_directions)
        if sum(directions) != 0:
            raise ValueError(
                f"rotor_directions {directions} do not cancel: the vehicle could not hold its yaw"
            )
        _check_layout(angles, directions)
        object.__setattr__(self, "rotor_angles", angles)
        object.__setattr__(self, "rotor_directions", directions)
        drag = tuple(self.airframe_drag) if isinstance(self.airframe_drag, tuple | list) else ()
        if len(drag) != 3 or not all(_finite("airframe_drag", c) and c >= 0 for c in drag):
            raise ValueError(
                "airframe_drag must be three finite numbers >= 0 (body x, y, z), N/(m/s)^2, "
                f"got {self.airframe_drag!r}"
            )
        object.__setattr__(self, "airframe_drag", tuple(float(c) for c in drag))
        if not _finite("rotor_height", self.rotor_height):
            raise ValueError(f"rotor_height must be a finite number (m), got {self.rotor_height!r}")
        a = np.asarray(angles, dtype=float)
        pos = np.stack(
            [
                self.arm_length * np.cos(a),
                self.arm_length * np.sin(a),
                np.full(n, self.rotor_height),
            ],
            axis=1,
        )
        pos.setflags(write=False)
        object.__setattr__(self, "_positions", pos)

    @property
    def num_rotors(self) -> int:
        """Number of rotors."""
        return len(self.rotor_angles)

    @property
    def rotor_positions(self) -> np.ndarray:
        """Rotor hub positions in the body frame, shape (n, 3), m (read-only)."""
        return self._positions

    @property
    def max_thrust(self) -> float:
        """Total thrust with every rotor at its speed limit, N."""
        return self.num_rotors * self.motor_constant * self.max_rotor_speed**2

    @property
    def hover_rotor_speed(self) -> float:
        """Rotor speed at which the rotors together carry the weight, rad/s."""
        return math.sqrt(self.mass * GRAVITY / (self.num_rotors * self.motor_constant))

    @property
    def radius(self) -> float:
        """Radius of the vehicle's footprint (arm plus propeller), m."""
        return self.arm_length + self.rotor_radius

    @property
    def rest_height(self) -> float:
        """Height of the centre of gravity above the ground when the vehicle stands on it, m."""
        return 0.5 * self.body_height

    def with_changes(self, **changes: object) -> VehicleParams:
        """Return a copy with some fields replaced (validated like a new instance)."""
        return replace(self, **changes)  # type: ignore[arg-type]


def _finite(name: str, value: object) -> bool:
    """Whether ``value`` is a finite real number (no string, no bool).

    An integer beyond a float's range is a ``ValueError`` naming ``name``.
    """
    return is_real(value) and math.isfinite(_as_float(name, value))


def _check_positive(obj: VehicleParams, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (_finite(name, value) and value > 0):
            raise ValueError(f"{name} must be a positive finite number, got {value!r}")


def _check_non_negative(obj: VehicleParams, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (_finite(name, value) and value >= 0):
            raise ValueError(f"{name} must be a non-negative finite number, got {value!r}")


def _check_layout(angles: Sequence[float], directions: Sequence[int]) -> None:
    """The rotors can hover and control the attitude about it.

    Two conditions on the allocation matrix, whose rows (roll and pitch moments, yaw torque,
    thrust) are ``sin(a)``, ``cos(a)``, the spin directions and ones, each scaled by a
    constant (the arm length, ``k_f``, ``k_m``) that changes neither:

    * it has rank 4: thrust and the three body moments can be changed independently near
      hover (not that any thrust and moments can be made: the squared speeds are >= 0 and
      bounded);
    * its pseudo-inverse (the controller's mixer) applied to the hover wrench, no moments and
      the weight as thrust, gives every rotor a positive squared speed: otherwise the mixer
      asks some rotor for a negative one, which is clipped to zero, and the vehicle cannot
      even hold level (it flips). The shares do not depend on the mass or the constants.
    """
    a = np.asarray(angles, dtype=float)
    rows = np.stack([np.sin(a), np.cos(a), np.asarray(directions, dtype=float), np.ones_like(a)])
    layout = (
        f"the rotor layout (rotor_angles {tuple(angles)}, rotor_directions {tuple(directions)})"
    )
    rank = int(np.linalg.matrix_rank(rows))
    if rank < 4:
        raise ValueError(
            f"{layout} cannot make independent thrust and roll, pitch and yaw moments: its "
            f"allocation matrix has rank {rank}, not 4"
        )
    # Each rotor's share of the hover thrust (they sum to 1); a symmetric layout gives 1 / n.
    shares = np.linalg.pinv(rows) @ np.array([0.0, 0.0, 0.0, 1.0])
    if not np.all(shares > 1e-9):
        listed = ", ".join(f"{s:.3g}" for s in shares)
        raise ValueError(
            f"{layout} cannot hover: its allocation gives the rotors the shares ({listed}) of "
            "the hover thrust at zero moments, and a share <= 0 asks a rotor for a squared "
            "speed <= 0 (the vehicle would flip); spread the rotors around the centre of "
            "gravity"
        )


_DEG = math.pi / 180.0

FIREFLY = VehicleParams(
    name="firefly",
    mass=1.56779,
    inertia=(0.0347563, 0.0458929, 0.0977),
    arm_length=0.215,
    rotor_angles=tuple(a * _DEG for a in (30.0, 90.0, 150.0, -150.0, -90.0, -30.0)),
    rotor_directions=(1, -1, 1, -1, 1, -1),
    rotor_height=0.037,
    rotor_radius=0.1,
    body_height=0.16,
)
"""AscTec Firefly hexacopter as RotorS models it (the airframe of its standard examples)."""

HUMMINGBIRD = VehicleParams(
    name="hummingbird",
    mass=0.716,
    inertia=(0.007, 0.007, 0.012),
    arm_length=0.17,
    rotor_angles=tuple(a * _DEG for a in (0.0, 90.0, 180.0, -90.0)),
    rotor_directions=(-1, 1, -1, 1),
    rotor_height=0.01,
    rotor_radius=0.1,
    body_height=0.12,
)
"""AscTec Hummingbird quadrotor in "+" layout as RotorS models it."""

PRESETS: dict[str, VehicleParams] = {"firefly": FIREFLY, "hummingbird": HUMMINGBIRD}

AIRFRAME_DRAG: dict[str, tuple[float, float, float]] = {
    "hummingbird": (0.005, 0.005, 0.01),
    "firefly": (0.0085, 0.0085, 0.017),
}
"""Estimates of the presets' parasitic airframe drag (``VehicleParams.airframe_drag``),
N/(m/s)^2, body x, y, z; the presets themselves keep RotorS's zero.

The hummingbird's are RotorPy's for the same airframe (``hummingbird_params.py``: c_Dx = c_Dy =
0.5e-2, c_Dz = 1e-2, the quadratic form used here). RotorS and the AscTec documentation give
none for the firefly; its are the hummingbird's scaled by the frontal area, taken to grow as
the mass to the power 2/3 (1.568 kg against 0.716 kg: 1.69 times), an estimate only. At 5 m/s
they add 0.21 N (firefly) and 0.125 N (hummingbird) to the rotor drag's 1.32 N and 0.73 N
at hover.
"""


def get_vehicle(name: str | VehicleParams) -> VehicleParams:
    """Return a preset by name (``"firefly"`` or ``"hummingbird"``), or pass parameters through.

    >>> get_vehicle("hummingbird").num_rotors
    4
    """
    if isinstance(name, VehicleParams):
        return name
    try:
        return PRESETS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown vehicle {name!r}; choose one of {sorted(PRESETS)} or pass VehicleParams"
        ) from None
