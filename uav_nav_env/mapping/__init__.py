"""Occupancy mapping on OctoMap's model: free / occupied / unknown, learned from sensor scans only.

Two backends share the ``OccupancyMap`` interface: ``"octree"`` (default), our compiled
sparse octree, its leaves in bricks allocated as scans observe them, and ``"octomap"``, the real
OctoMap library through ``octomap-python``, for paper-faithful runs and as the reference the
default is tested against.
"""

from uav_nav_env.mapping.base import BoxCounts, InsertStats, OccupancyMap
from uav_nav_env.mapping.factory import BACKENDS, make_map, map_size_error
from uav_nav_env.mapping.model import Label, SensorModel, logodds, probability
from uav_nav_env.mapping.octree import OctreeMap

__all__ = [
    "BACKENDS",
    "BoxCounts",
    "InsertStats",
    "Label",
    "OccupancyMap",
    "OctreeMap",
    "SensorModel",
    "logodds",
    "make_map",
    "map_size_error",
    "probability",
]
