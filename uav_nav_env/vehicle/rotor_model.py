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
from uav_nav_env.geometry.rotations import rotate_to_body_kernel
from uav_nav_env.vehicle.params import VehicleParams

__all__ = ["RotorModel", "Wrench"]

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
        vehicle: Vehicle parameters (rotor geometry, constants, limits).
        dt: Physics step the model is advanced by, s.

    >>> from uav_nav_env.vehicle import FIREFLY
    >>> rotors = RotorModel(FIREFLY, dt=1 / 240)
    >>> rotors.reset(FIREFLY.hover_rotor_speed)
    >>> fz = rotors.wrench((0, 0, 0, 1), (0, 0, 0), (0, 0, 0))[2]
    >>> round(fz / (FIREFLY.mass * 9.81), 6)
    1.0
    """

    def __init__(self, vehicle: VehicleParams, dt: float) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        self.vehicle = vehicle
        self.dt = float(dt)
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
        values = np.broadcast_to(np.asarray(speeds, dtype=float), self._speeds.shape)
        if not np.all(np.isfinite(values)) or np.any(values < 0) or np.any(values > self._max):
            raise ValueError(
                f"rotor speeds must lie in [0, {self._max}] rad/s, got {np.asarray(speeds)}"
            )
        self._speeds[:] = values

    def advance(self, refs: np.ndarray) -> None:
        """Advance the motors one step toward the reference speeds ``refs`` (rad/s)."""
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
        """Advance the motors toward ``refs`` and return the wrench at the new speeds."""
        motor_lag_kernel(self._speeds, refs, self.alpha_up, self.alpha_down, self._max)
        return self.wrench(orientation, velocity, angular_velocity)
