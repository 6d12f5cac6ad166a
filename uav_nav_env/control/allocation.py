"""Control allocation: from collective thrust and body moments to squared rotor speeds."""

from __future__ import annotations

import numpy as np

from uav_nav_env.vehicle.params import VehicleParams

__all__ = ["allocation_matrix", "allocation_pseudo_inverse"]


def allocation_matrix(vehicle: VehicleParams) -> np.ndarray:
    """RotorS's allocation matrix A (4 x n): [Mx, My, Mz, T] = A @ w^2.

    Rotor i at angle a_i on an arm of length l adds ``k_f w^2`` of thrust, the moments
    ``l sin(a_i) k_f w^2`` about x and ``-l cos(a_i) k_f w^2`` about y, and the drag torque
    ``-dir_i k_m k_f w^2`` about z.
    """
    a = np.asarray(vehicle.rotor_angles, dtype=float)
    d = np.asarray(vehicle.rotor_directions, dtype=float)
    k_f, k_m, arm = vehicle.motor_constant, vehicle.moment_constant, vehicle.arm_length
    return np.stack(
        [
            np.sin(a) * arm * k_f,
            -np.cos(a) * arm * k_f,
            -d * k_f * k_m,
            np.full_like(a, k_f),
        ]
    )


def allocation_pseudo_inverse(vehicle: VehicleParams) -> np.ndarray:
    """Moore-Penrose pseudo-inverse A^T (A A^T)^-1 (n x 4), as RotorS computes it."""
    a = allocation_matrix(vehicle)
    return np.ascontiguousarray(a.T @ np.linalg.inv(a @ a.T))
