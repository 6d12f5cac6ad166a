"""On-board sensors: odometry (this module's only sensor so far)."""

from uav_nav_env.sensors.odometry import Odometry, OdometryNoise

__all__ = ["Odometry", "OdometryNoise"]
