"""Odometry: the vehicle's position, world velocity, orientation and body rates, ideal or noisy.

The paper uses an ideal odometry sensor standing in for an on-board tracking system. Noise,
when asked for, is zero-mean Gaussian per component, drawn from a generator the caller owns, so
an env seeds it and episodes replay bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uav_nav_env._validate import is_real
from uav_nav_env.geometry.rotations import rotate_to_body_kernel
from uav_nav_env.sim.world import BodyKinematics
from uav_nav_env.state import VehicleState

__all__ = ["Odometry", "OdometryNoise"]

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True)
class OdometryNoise:
    """Standard deviations of the odometry's Gaussian noise.

    Attributes:
        position: Per position component, m.
        velocity: Per velocity component, m/s.
        attitude: Per component of a small rotation applied to the orientation, rad.
        body_rates: Per body-rate component, rad/s.
    """

    position: float = 0.0
    velocity: float = 0.0
    attitude: float = 0.0
    body_rates: float = 0.0

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "attitude", "body_rates"):
            value = getattr(self, name)
            # A NumPy scalar is a number too; strings, None and bools are not.
            if not (is_real(value) and math.isfinite(value) and value >= 0):
                raise ValueError(
                    f"noise {name} must be a non-negative std (a finite number >= 0), got {value!r}"
                )
            object.__setattr__(self, name, float(value))

    @property
    def is_zero(self) -> bool:
        """True when every standard deviation is zero."""
        return not (self.position or self.velocity or self.attitude or self.body_rates)


class Odometry:
    """Turns ground-truth kinematics into what the on-board estimator reports.

    Args:
        noise: Noise levels, an ``OdometryNoise``; ``None`` (the default) is the paper's
            ideal odometry.
        rng: Generator the noise is drawn from; required when there is noise.

    Raises:
        ValueError: ``noise`` is not an ``OdometryNoise`` or ``None``, ``rng`` is not a
            generator or ``None``, or there is noise and no generator.
    """

    def __init__(
        self, noise: OdometryNoise | None = None, rng: np.random.Generator | None = None
    ) -> None:
        if noise is not None and not isinstance(noise, OdometryNoise):
            raise ValueError(f"noise must be an OdometryNoise or None, got {noise!r}")
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a np.random.Generator or None, got {rng!r}")
        self.noise = noise if noise is not None else OdometryNoise()
        if not self.noise.is_zero and rng is None:
            raise ValueError("noisy odometry needs rng=np.random.Generator so runs can be replayed")
        self.rng = rng

    def measure_raw(
        self, position: Vec3, orientation: Quat, velocity: Vec3, angular_velocity: Vec3
    ) -> tuple[Vec3, Vec3, Quat, Vec3]:
        """Hot-path measurement from PyBullet's tuples.

        Args:
            position: World position, m.
            orientation: Quaternion (x, y, z, w).
            velocity: World velocity, m/s.
            angular_velocity: World-frame angular velocity, rad/s.

        Returns:
            (position, world velocity, orientation, body rates).
        """
        q = orientation
        rates = rotate_to_body_kernel(
            q[0], q[1], q[2], q[3], angular_velocity[0], angular_velocity[1], angular_velocity[2]
        )
        if self.noise.is_zero:
            return position, velocity, orientation, rates
        return self._noisy(position, orientation, velocity, rates)

    def _noisy(
        self, position: Vec3, orientation: Quat, velocity: Vec3, rates: Vec3
    ) -> tuple[Vec3, Vec3, Quat, Vec3]:
        n, rng = self.noise, self.rng
        assert rng is not None
        e = rng.standard_normal(12)
        p = (position[0] + n.position * e[0], position[1] + n.position * e[1],
             position[2] + n.position * e[2])  # fmt: skip
        v = (velocity[0] + n.velocity * e[3], velocity[1] + n.velocity * e[4],
             velocity[2] + n.velocity * e[5])  # fmt: skip
        w = (rates[0] + n.body_rates * e[9], rates[1] + n.body_rates * e[10],
             rates[2] + n.body_rates * e[11])  # fmt: skip
        # Perturb the orientation by a small body-frame rotation (first-order quaternion).
        hx, hy, hz = 0.5 * n.attitude * e[6], 0.5 * n.attitude * e[7], 0.5 * n.attitude * e[8]
        x, y, z, s = orientation
        qx = s * hx + x + (y * hz - z * hy)
        qy = s * hy + y + (z * hx - x * hz)
        qz = s * hz + z + (x * hy - y * hx)
        qw = s - (x * hx + y * hy + z * hz)
        norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        q = (qx / norm, qy / norm, qz / norm, qw / norm)
        return p, v, q, w

    def measure(self, truth: BodyKinematics) -> VehicleState:
        """Measurement of ground-truth kinematics as a ``VehicleState``."""
        p, v, q, w = self.measure_raw(
            truth.position, truth.orientation, truth.velocity, truth.angular_velocity
        )
        return VehicleState(tuple(p), tuple(v), tuple(q), tuple(w))  # type: ignore[arg-type]
