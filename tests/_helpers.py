"""Helpers shared by the flight tests."""

from __future__ import annotations

import math

import numpy as np

from uav_nav_env.flight import FlightSim


def hovering_sim(vehicle: str, position=(0.0, 0.0, 2.0), **kwargs) -> FlightSim:
    """A FlightSim already hovering at ``position`` with rotors at hover speed."""
    sim = FlightSim(vehicle, start=position, **kwargs)
    sim.uav.reset(position, rotor_speed=None)
    return sim


def position_error(log, target) -> np.ndarray:
    return np.linalg.norm(log.position - np.asarray(target, dtype=float), axis=1)


def last_time_outside(log, err: np.ndarray, tol: float) -> float:
    """Time of the last sample whose error is at least ``tol`` (0 if none)."""
    bad = np.flatnonzero(err >= tol)
    return float(log.time[bad[-1]]) if bad.size else 0.0


def yaw_error_deg(log, yaw: float) -> np.ndarray:
    d = np.angle(np.exp(1j * (log.yaw - yaw)))
    return np.degrees(np.abs(d))


DEG = math.pi / 180.0
