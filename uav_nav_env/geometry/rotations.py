"""Rotations in the project's conventions.

Quaternions are ordered (x, y, z, w) as PyBullet orders them; rotation matrices map body (FLU)
vectors into the world (ENU) frame.

The ``*_kernel`` functions work on plain floats and compile to machine code; they are the ones
the per-substep hot path calls. The NumPy functions are for everything else.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uav_nav_env._jit import kernel

__all__ = [
    "quat_from_rotation_matrix",
    "quat_from_yaw",
    "quat_to_rotation_matrix",
    "rotate_to_body_kernel",
    "rotation_matrix_kernel",
    "tilt_angle",
    "wrap_angle",
    "yaw_from_quat",
]


@kernel
def rotation_matrix_kernel(
    qx: float, qy: float, qz: float, qw: float
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """Row-major entries of the body-to-world rotation of a unit quaternion (x, y, z, w)."""
    return (
        1.0 - 2.0 * (qy * qy + qz * qz),
        2.0 * (qx * qy - qz * qw),
        2.0 * (qx * qz + qy * qw),
        2.0 * (qx * qy + qz * qw),
        1.0 - 2.0 * (qx * qx + qz * qz),
        2.0 * (qy * qz - qx * qw),
        2.0 * (qx * qz - qy * qw),
        2.0 * (qy * qz + qx * qw),
        1.0 - 2.0 * (qx * qx + qy * qy),
    )


@kernel
def rotate_to_body_kernel(
    qx: float, qy: float, qz: float, qw: float, x: float, y: float, z: float
) -> tuple[float, float, float]:
    """Express the world vector (x, y, z) in the body frame of unit quaternion q: R(q)^T v."""
    # Rotation by the conjugate (-u, w): t = -2 u x v, v' = v + w t - u x t.
    tx = 2.0 * (qz * y - qy * z)
    ty = 2.0 * (qx * z - qz * x)
    tz = 2.0 * (qy * x - qx * y)
    return (
        x + qw * tx + (qz * ty - qy * tz),
        y + qw * ty + (qx * tz - qz * tx),
        z + qw * tz + (qy * tx - qx * ty),
    )


def _rescaled(x: float, y: float, z: float, w: float) -> tuple[float, float, float, float, float]:
    """A finite non-zero quaternion whose squared norm over- or underflows, scaled to about 1.

    Returns the scaled components and their squared norm.

    Raises:
        ValueError: The quaternion has a component that is not finite, or is zero.
    """
    q = (x, y, z, w)
    if not all(math.isfinite(v) for v in q):
        raise ValueError(f"quaternion must be finite, got {q}")
    big = max(abs(v) for v in q)
    if big == 0.0:
        raise ValueError(f"quaternion must be non-zero, got {q}")
    x, y, z, w = x / big, y / big, z / big, w / big
    return x, y, z, w, x * x + y * y + z * z + w * w


def quat_to_rotation_matrix(q: Sequence[float]) -> np.ndarray:
    """Rotation matrix (body to world) of the quaternion (x, y, z, w); it need not be unit.

    Raises:
        ValueError: The quaternion is not finite or is zero (no rotation).
    """
    x, y, z, w = (float(v) for v in q)
    n = x * x + y * y + z * z + w * w
    if not (n > 0.0 and math.isfinite(n)):  # also a finite one whose square overflows
        x, y, z, w, n = _rescaled(x, y, z, w)
    s = 2.0 / n
    return np.array(
        [
            [1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
            [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
            [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)],
        ]
    )


def quat_from_rotation_matrix(r: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) with w >= 0 of a proper rotation matrix (Shepperd's method)."""
    m = np.asarray(r, dtype=float)
    if m.shape != (3, 3):
        raise ValueError(f"rotation matrix must be 3x3, got shape {m.shape}")
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = (
            (m[2, 1] - m[1, 2]) / s,
            (m[0, 2] - m[2, 0]) / s,
            (m[1, 0] - m[0, 1]) / s,
            0.25 * s,
        )
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    sign = -1.0 if q[3] < 0 else 1.0
    return (sign * q[0], sign * q[1], sign * q[2], sign * q[3])


def quat_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a pure rotation by ``yaw`` rad about world z.

    >>> quat_from_yaw(0.0)
    (0.0, 0.0, 0.0, 1.0)
    """
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


UNIT_TOLERANCE = 1e-12
"""A quaternion whose squared norm is within this of 1 is taken as a unit one."""


def yaw_from_quat(q: Sequence[float]) -> float:
    """Heading of the body x axis in the world x-y plane, rad in (-pi, pi].

    The quaternion need not be unit: the heading is that of its rotation matrix.

    Raises:
        ValueError: The quaternion is not finite or is zero (no rotation).
    """
    x, y, z, w = (float(v) for v in q)
    n = x * x + y * y + z * z + w * w
    if abs(n - 1.0) <= UNIT_TOLERANCE:  # a unit quaternion: the unit formula, as always
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    if not (n > 0.0 and math.isfinite(n)):
        x, y, z, w, n = _rescaled(x, y, z, w)
    # Free of the norm: both arguments are the unit formula's times |q|^2.
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def tilt_angle(q: Sequence[float]) -> float:
    """Angle between the body z axis and the world z axis, rad in [0, pi].

    The quaternion need not be unit. One with a component that is not finite (a state that
    blew up) has no tilt: NaN, so that a NaN attitude never reads as upright.

    Raises:
        ValueError: The quaternion is zero (no rotation).
    """
    x, y, z, w = (float(v) for v in q)
    n = x * x + y * y + z * z + w * w
    if not (n > 0.0 and math.isfinite(n)):
        if not all(math.isfinite(v) for v in (x, y, z, w)):
            return math.nan
        x, y, z, w, n = _rescaled(x, y, z, w)
    cos_tilt = 1.0 - 2.0 * (x * x + y * y) / n
    return math.acos(max(-1.0, min(1.0, cos_tilt)))


def wrap_angle(angle: float) -> float:
    """Wrap an angle to (-pi, pi], rad.

    >>> round(wrap_angle(3 * math.pi / 2), 6)
    -1.570796
    """
    a = math.fmod(angle + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi
