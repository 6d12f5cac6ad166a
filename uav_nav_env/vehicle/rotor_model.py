"""The RotorS rotor model: thrust, drag torque, motor lag, rotor drag and rolling moment.

Per rotor i with speed w_i >= 0 (RotorS ``gazebo_motor_model``):

* reference speed clamped to [0, max_rotor_speed];
* motor lag ``w <- a w + (1 - a) w_ref`` with ``a = exp(-dt / tau)``, ``tau`` the up time
  constant while speeding up and the down one while slowing down;
* thrust ``k_f w^2`` along body z at the rotor hub;
* drag torque ``-dir k_m thrust`` about body z;
* rotor drag ``-|w| c_d v_perp`` at the hub and rolling moment ``-|w| c_r v_perp``, where
  ``v_perp`` is the hub's velocity relative to the air with its component along the rotor axis
  removed (the body's velocity less the wind, plus the hub's motion about the centre of
  gravity; in calm air, the ground velocity).

The speeds are updated first and the forces come from the updated speeds. The result is one
force and one torque about the centre of gravity, both in the body frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uav_nav_env._jit import kernel
from uav_nav_env._validate import _as_float, is_real, is_sequence, positive_number, scalar
from uav_nav_env.geometry.rotations import rotate_to_body_kernel
from uav_nav_env.vehicle.params import VehicleParams, get_vehicle

__all__ = ["RotorModel", "Wrench"]

_FLOAT64 = np.dtype(np.float64)

Wrench = tuple[float, float, float, float, float, float]
"""(fx, fy, fz, tx, ty, tz): force (N) and torque (N m) about the centre of gravity, body frame."""


@kernel
def motor_lag_kernel(
    speeds: np.ndarray,
    refs: np.ndarray,
    alpha_up: float,
    alpha_down: float,
    max_speed: float,
) -> None:
    """Advance every motor's speed one step toward its clamped reference, in place."""
    for i in range(speeds.shape[0]):
        ref = min(max(refs[i], 0.0), max_speed)
        w = speeds[i]
        a = alpha_up if ref > w else alpha_down
        speeds[i] = a * w + (1.0 - a) * ref


@kernel
def rotor_wrench_kernel(
    speeds: np.ndarray,
    positions: np.ndarray,
    directions: np.ndarray,
    k_f: float,
    k_m: float,
    c_d: float,
    c_r: float,
    qx: float,
    qy: float,
    qz: float,
    qw: float,
    vx: float,
    vy: float,
    vz: float,
    wx: float,
    wy: float,
    wz: float,
) -> tuple[float, float, float, float, float, float]:
    """Body-frame wrench of all rotors for world velocity v and world angular velocity w.

    ``v`` is the velocity relative to the air: the ground velocity less the wind.
    """
    vbx, vby, _ = rotate_to_body_kernel(qx, qy, qz, qw, vx, vy, vz)
    pbx, pby, pbz = rotate_to_body_kernel(qx, qy, qz, qw, wx, wy, wz)
    fx = 0.0
    fy = 0.0
    fz = 0.0
    tx = 0.0
    ty = 0.0
    tz = 0.0
    for i in range(speeds.shape[0]):
        w = speeds[i]
        rx = positions[i, 0]
        ry = positions[i, 1]
        rz = positions[i, 2]
        # In-plane velocity of the hub (rotor axis = body z): v + omega x r, z dropped.
        ux = vbx + (pby * rz - pbz * ry)
        uy = vby + (pbz * rx - pbx * rz)
        thrust = k_f * w * w
        dx = -w * c_d * ux
        dy = -w * c_d * uy
        fx += dx
        fy += dy
        fz += thrust
        tx += ry * thrust - rz * dy - w * c_r * ux
        ty += rz * dx - rx * thrust - w * c_r * uy
        tz += rx * dy - ry * dx - directions[i] * k_m * thrust
    return fx, fy, fz, tx, ty, tz


class RotorModel:
    """Motor states of one vehicle and the wrench its rotors produce.

    Args:
        vehicle: Vehicle parameters (rotor geometry, constants, limits) or a preset name.
        dt: Physics step the model is advanced by, s (a positive number).

    >>> from uav_nav_env.vehicle import FIREFLY
    >>> rotors = RotorModel(FIREFLY, dt=1 / 240)
    >>> rotors.reset(FIREFLY.hover_rotor_speed)
    >>> fz = rotors.wrench((0, 0, 0, 1), (0, 0, 0), (0, 0, 0))[2]
    >>> round(fz / (FIREFLY.mass * 9.81), 6)
    1.0
    """

    def __init__(self, vehicle: VehicleParams | str, dt: float) -> None:
        vehicle = get_vehicle(vehicle)
        self.dt = positive_number("dt", dt)  # seconds; no bool (True is not 1 s), no string
        self.vehicle = vehicle
        self.alpha_up = math.exp(-self.dt / vehicle.time_constant_up)
        self.alpha_down = math.exp(-self.dt / vehicle.time_constant_down)
        self._positions = np.ascontiguousarray(vehicle.rotor_positions, dtype=float)
        self._directions = np.asarray(vehicle.rotor_directions, dtype=float)
        self._speeds = np.zeros(vehicle.num_rotors)
        self._k_f = vehicle.motor_constant
        self._k_m = vehicle.moment_constant
        self._c_d = vehicle.rotor_drag_coefficient
        self._c_r = vehicle.rolling_moment_coefficient
        self._max = vehicle.max_rotor_speed

    @property
    def speeds(self) -> np.ndarray:
        """Current rotor speeds, rad/s (a copy)."""
        return self._speeds.copy()

    def reset(self, speeds: float | Sequence[float] = 0.0) -> None:
        """Set every rotor's speed (one value for all, or one per rotor), rad/s."""
        n = self._speeds.shape[0]
        speeds = scalar(speeds)  # a 0-d array is its number
        if is_real(speeds):
            values = np.full(n, _as_float("rotor speeds", speeds))
        elif is_sequence(speeds) and len(speeds) == n and all(is_real(v) for v in speeds):
            values = np.array([_as_float("rotor speeds", v) for v in speeds])
        else:
            raise ValueError(
                f"rotor speeds must be a number or {n} numbers (one per rotor), rad/s, got "
                f"{speeds!r}"
            )
        if not np.all(np.isfinite(values)) or np.any(values < 0) or np.any(values > self._max):
            raise ValueError(f"rotor speeds must lie in [0, {self._max}] rad/s, got {speeds!r}")
        self._speeds[:] = values

    def _refs(self, refs: object) -> np.ndarray:
        """``refs`` as the (num_rotors,) float64 array the kernel reads, checked.

        Negative or too fast references are allowed (the model clamps them), NaN and
        infinities are not. A float64 array of the right shape costs one dot product to check
        (its squares' sum is finite; one too large to be is checked in full).
        """
        n = self._speeds.shape[0]
        if (
            type(refs) is np.ndarray
            and refs.dtype is _FLOAT64
            and refs.shape == self._speeds.shape
            and math.isfinite(refs.dot(refs))
        ):
            return refs
        allowed = f"{n} finite rotor speed references (rad/s), one per rotor"
        if isinstance(refs, np.ndarray):
            array = refs
        elif is_sequence(refs) and all(is_real(v) for v in refs):
            array = np.array([float(v) for v in refs])
        else:
            raise ValueError(f"refs must be {allowed}, got {refs!r}")
        if array.dtype.kind not in "fiu" or array.shape != (n,):
            raise ValueError(
                f"refs must be {allowed}, got {array.shape} array of {array.dtype}: {refs!r}"
            )
        array = np.ascontiguousarray(array, dtype=np.float64)
        if not np.all(np.isfinite(array)):
            raise ValueError(f"refs must be {allowed}, got {refs!r}")
        return array

    def advance(self, refs: np.ndarray) -> None:
        """Advance the motors one step toward the reference speeds ``refs`` (rad/s).

        Raises:
            ValueError: ``refs`` is not one finite number per rotor.
        """
        refs = self._refs(refs)
        motor_lag_kernel(self._speeds, refs, self.alpha_up, self.alpha_down, self._max)

    def wrench(
        self,
        orientation: Sequence[float],
        velocity: Sequence[float],
        angular_velocity: Sequence[float],
    ) -> Wrench:
        """Body-frame wrench at the current speeds, for the body's world-frame velocities.

        ``velocity`` is relative to the air: the ground velocity less the wind (in calm air,
        the ground velocity).
        """
        q, v, w = orientation, velocity, angular_velocity
        return rotor_wrench_kernel(
            self._speeds, self._positions, self._directions,
            self._k_f, self._k_m, self._c_d, self._c_r,
            q[0], q[1], q[2], q[3], v[0], v[1], v[2], w[0], w[1], w[2],
        )  # fmt: skip

    def step(
        self,
        refs: np.ndarray,
        orientation: Sequence[float],
        velocity: Sequence[float],
        angular_velocity: Sequence[float],
    ) -> Wrench:
        """Advance the motors toward ``refs`` and return the wrench at the new speeds.

        Raises:
            ValueError: ``refs`` is not one finite number per rotor.
        """
        refs = self._refs(refs)
        motor_lag_kernel(self._speeds, refs, self.alpha_up, self.alpha_down, self._max)
        return self.wrench(orientation, velocity, angular_velocity)
