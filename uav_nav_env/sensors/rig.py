"""Sensor rigs: the depth cameras a vehicle carries, and the named presets.

Presets:
    ``front``: one forward camera, the scaled-down VI-sensor depth stream (64 x 48, 90 deg).
    ``surround``: a cube map of six 48 x 48 cameras with 90 x 90 deg fields of view, looking
    forward, left, back, right, up and down from the centre of gravity. Together they see the
    whole sphere around the vehicle, so a planner that treats unknown space as blocked (the
    paper's rule) learns free space above, below, beside and behind the UAV, not only ahead.
    It costs six renders and 13 824 rays per capture, 4.5 times the ``front`` rig.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uav_nav_env.sensors.depth_camera import DepthCamera, DepthCameraConfig, DepthRenderer
from uav_nav_env.sensors.pointcloud import PointCloud

__all__ = ["RIG_PRESETS", "SensorRig", "rig_configs"]

_CUBE_FACE = DepthCameraConfig(width=48, height=48, hfov_deg=90.0)

RIG_PRESETS: dict[str, tuple[DepthCameraConfig, ...]] = {
    "front": (DepthCameraConfig(),),
    "surround": (
        _CUBE_FACE.with_changes(name="front"),
        _CUBE_FACE.with_changes(name="left", azimuth_deg=90.0),
        _CUBE_FACE.with_changes(name="back", azimuth_deg=180.0),
        _CUBE_FACE.with_changes(name="right", azimuth_deg=-90.0),
        _CUBE_FACE.with_changes(name="up", elevation_deg=90.0),
        _CUBE_FACE.with_changes(name="down", elevation_deg=-90.0),
    ),
}


def rig_configs(name: str) -> tuple[DepthCameraConfig, ...]:
    """The camera configs of a named rig preset."""
    try:
        return RIG_PRESETS[name]
    except KeyError:
        choices = sorted(RIG_PRESETS)
        raise ValueError(f"unknown sensor rig {name!r}; choose from {choices}") from None


class SensorRig:
    """The depth cameras carried by one body; one capture gives one point cloud per camera.

    Args:
        cameras: A preset name (see ``RIG_PRESETS``) or camera configs.

    >>> SensorRig("surround").num_rays
    13824
    """

    def __init__(self, cameras: str | Sequence[DepthCameraConfig] = "front") -> None:
        configs = rig_configs(cameras) if isinstance(cameras, str) else tuple(cameras)
        if not configs or not all(isinstance(c, DepthCameraConfig) for c in configs):
            raise ValueError(f"a rig needs at least one DepthCameraConfig, got {cameras!r}")
        self.cameras = tuple(DepthCamera(c) for c in configs)

    @property
    def configs(self) -> tuple[DepthCameraConfig, ...]:
        """The configs of the cameras, in capture order."""
        return tuple(c.config for c in self.cameras)

    @property
    def num_rays(self) -> int:
        """Rays per capture over all cameras."""
        return sum(c.config.num_pixels for c in self.cameras)

    @property
    def max_range(self) -> float:
        """Longest maximum range of the rig's cameras, m."""
        return max(c.config.max_range for c in self.cameras)

    def capture(
        self,
        world: DepthRenderer,
        position: Sequence[float],
        orientation: Sequence[float],
        exclude: Sequence[int] = (),
        rng: np.random.Generator | None = None,
    ) -> list[PointCloud]:
        """One point cloud per camera from the carrier's pose (see ``DepthCamera.capture``)."""
        return [c.capture(world, position, orientation, exclude, rng) for c in self.cameras]
