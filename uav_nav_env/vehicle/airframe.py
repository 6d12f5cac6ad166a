"""The airframe's parasitic drag on its air-relative velocity.

``-|v_a| (c_x v_ax, c_y v_ay, c_z v_az)`` in the body frame, at the centre of gravity, for the
velocity ``v_a`` of the body relative to the air (the ground velocity less the wind) and the
coefficients ``VehicleParams.airframe_drag``: quadratic drag as RotorPy models a multirotor's
frame. The rotors' own drag, linear in the in-plane airspeed, is the rotor model's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from uav_nav_env._jit import kernel
from uav_nav_env.geometry.rotations import rotate_to_body_kernel
from uav_nav_env.vehicle.params import VehicleParams

__all__ = ["airframe_drag"]


@kernel
def airframe_drag_kernel(
    cx: float,
    cy: float,
    cz: float,
    qx: float,
    qy: float,
    qz: float,
    qw: float,
    ax: float,
    ay: float,
    az: float,
) -> tuple[float, float, float]:
    """Body-frame drag force for the world-frame air-relative velocity ``a``, N."""
    bx, by, bz = rotate_to_body_kernel(qx, qy, qz, qw, ax, ay, az)
    speed = math.sqrt(ax * ax + ay * ay + az * az)
    return -speed * cx * bx, -speed * cy * by, -speed * cz * bz


def airframe_drag(
    vehicle: VehicleParams, orientation: Sequence[float], air_velocity: Sequence[float]
) -> tuple[float, float, float]:
    """The airframe's drag force in the body frame, N.

    Args:
        vehicle: Its ``airframe_drag`` coefficients are used.
        orientation: Body orientation, quaternion (x, y, z, w).
        air_velocity: Velocity of the body relative to the air, world frame, m/s.

    >>> from uav_nav_env.vehicle import FIREFLY
    >>> v = FIREFLY.with_changes(airframe_drag=(0.01, 0.01, 0.02))
    >>> [round(f, 6) for f in airframe_drag(v, (0, 0, 0, 1), (-5.0, 0.0, 0.0))]
    [0.25, -0.0, -0.0]
    """
    cx, cy, cz = vehicle.airframe_drag
    q, a = orientation, air_velocity
    return airframe_drag_kernel(cx, cy, cz, q[0], q[1], q[2], q[3], a[0], a[1], a[2])
