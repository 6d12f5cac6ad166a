"""On-board sensors: odometry and depth cameras (alone or in rigs), and their point clouds."""

from uav_nav_env.sensors.depth_camera import DepthCamera, DepthCameraConfig
from uav_nav_env.sensors.odometry import Odometry, OdometryNoise
from uav_nav_env.sensors.pointcloud import PointCloud
from uav_nav_env.sensors.rig import (
    RIG_PRESETS,
    SensorRig,
    rig_configs,
    surround_rig,
    surround_rig_for_map,
)
from uav_nav_env.sensors.tracker import ObstacleTracker, TrackerConfig

__all__ = [
    "RIG_PRESETS",
    "DepthCamera",
    "DepthCameraConfig",
    "ObstacleTracker",
    "Odometry",
    "OdometryNoise",
    "PointCloud",
    "SensorRig",
    "TrackerConfig",
    "rig_configs",
    "surround_rig",
    "surround_rig_for_map",
]
