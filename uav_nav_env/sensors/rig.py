"""Sensor rigs: the depth cameras a vehicle carries, and the named presets.

Presets:
    ``front``: one forward camera, the scaled-down VI-sensor depth stream (64 x 48, 90 deg).
    ``surround``: a cube map of six 48 x 48 cameras with 90 x 90 deg fields of view, looking
    forward, left, back, right, up and down from the centre of gravity. Together they see the
    whole sphere around the vehicle, so a planner that treats unknown space as blocked (the
    paper's rule) learns free space above, below, beside and behind the UAV, not only ahead.
    It costs six renders and 13 824 rays per capture, 4.5 times the ``front`` rig.
    ``surround_rig`` builds the same cube map with other face sizes and ranges, and
    ``surround_rig_for_map`` sizes the faces to a map resolution (the static-obstacle env's
    default).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uav_nav_env._validate import integer, positive_number
from uav_nav_env.sensors.depth_camera import (
    DepthCamera,
    DepthCameraConfig,
    DepthRenderer,
    check_pose,
    depth_method,
)
from uav_nav_env.sensors.pointcloud import PointCloud

__all__ = ["RIG_PRESETS", "SensorRig", "rig_configs", "surround_rig", "surround_rig_for_map"]

_FACES = (  # (name, azimuth, elevation) of the six cube-map faces
    ("front", 0.0, 0.0),
    ("left", 90.0, 0.0),
    ("back", 180.0, 0.0),
    ("right", -90.0, 0.0),
    ("up", 0.0, 90.0),
    ("down", 0.0, -90.0),
)


def surround_rig(face_pixels: int = 48, max_range: float = 10.0) -> tuple[DepthCameraConfig, ...]:
    """The six cameras of a cube map around the centre of gravity (the ``surround`` preset).

    Args:
        face_pixels: Width and height of each face, pixels.
        max_range: Maximum range of every face, m.

    Raises:
        ValueError: ``face_pixels`` is not an int in [1, 4096] (NumPy's count), or
            ``max_range`` not a valid camera range (``DepthCameraConfig``).
    """
    pixels = integer("face_pixels", face_pixels, 1, 4096)
    face = DepthCameraConfig(width=pixels, height=pixels, hfov_deg=90.0, max_range=max_range)
    return tuple(
        face.with_changes(name=name, azimuth_deg=az, elevation_deg=el) for name, az, el in _FACES
    )


def surround_rig_for_map(
    resolution: float, spacing_range: float = 2.5, max_range: float = 5.0
) -> tuple[DepthCameraConfig, ...]:
    """A ``surround`` rig whose rays are at most one map cell apart up to ``spacing_range``.

    Neighbouring rays of a face diverge. A pinhole face of ``n`` pixels over 90 deg has a pixel
    pitch of ``2 / n`` on its image plane at unit depth, so its rays are ``2 r / n`` apart at
    range ``r`` at the face centre (closer towards the edges). Beyond the range where that
    spacing exceeds the cell size, one capture leaves unknown cells between its rays, and a
    planner that treats unknown space as blocked sees phantom walls there. Sizing the faces so
    the spacing is one cell at ``spacing_range`` keeps a capture gap-free up to that range while
    costing no more rays than the map can use: 25 pixels per face at 0.2 m, 50 at 0.1 m and 100
    at 0.05 m with the defaults (the static env's 2 m window plus half a metre).

    Args:
        resolution: Map cell size, m (positive).
        spacing_range: Range up to which neighbouring rays are at most one cell apart, m.
        max_range: Maximum range of every face, m.
    """
    res = positive_number("resolution", resolution)
    reach = positive_number("spacing_range", spacing_range)
    pixels = math.ceil(2.0 * reach / res - 1e-9)
    if pixels > 4096:
        raise ValueError(
            f"resolution {resolution!r} m with spacing_range {spacing_range!r} m needs "
            f"{pixels} pixels per face; at most 4096 are allowed"
        )
    return surround_rig(face_pixels=pixels, max_range=max_range)


def _fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` unit vectors spread evenly over the sphere (a Fibonacci lattice), shape (n, 3)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = math.pi * (3.0 - math.sqrt(5.0)) * i
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


_SPHERE = _fibonacci_sphere(2000)


RIG_PRESETS: dict[str, tuple[DepthCameraConfig, ...]] = {
    "front": (DepthCameraConfig(),),
    "surround": surround_rig(),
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
        if isinstance(cameras, str):
            configs = rig_configs(cameras)
        elif isinstance(cameras, Sequence) and not isinstance(cameras, bytes):
            configs = tuple(cameras)  # type: ignore[arg-type]  # str is handled above
        else:
            configs = ()
        if not configs or not all(isinstance(c, DepthCameraConfig) for c in configs):
            raise ValueError(
                f"a rig is a preset name ({sorted(RIG_PRESETS)}) or a list of at least one "
                f"DepthCameraConfig, got {cameras!r}"
            )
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
    def sees_all_round(self) -> bool:
        """Whether the cameras' fields of view together cover every direction from the body.

        A planner that treats unknown space as blocked (the paper's static rule) needs this:
        with a blind side, the space there stays unknown and blocks every move into it. The
        test is on directions only (mounting offsets of centimetres do not matter at the
        ranges mapped): 2000 directions spread evenly over the sphere, each inside some
        camera's pinhole frustum.
        """
        seen = np.zeros(len(_SPHERE), dtype=bool)
        for camera in self.cameras:
            cfg = camera.config
            local = _SPHERE @ cfg.mount_rotation()  # body -> camera frame (x along the axis)
            x = local[:, 0]
            th = math.tan(math.radians(cfg.hfov_deg) / 2.0) + 1e-9
            tv = math.tan(math.radians(cfg.vfov_deg) / 2.0) + 1e-9
            ahead = x > 1e-12
            seen |= ahead & (np.abs(local[:, 1]) <= th * x) & (np.abs(local[:, 2]) <= tv * x)
        return bool(seen.all())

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
        method: str = "auto",
    ) -> list[PointCloud]:
        """One point cloud per camera from the carrier's pose (see ``DepthCamera.capture``).

        ``method`` is the cameras' (``"auto"``, ``"raycast"`` or ``"render"``). A cast reads
        the world's solids once for the whole capture. A render hides the carrier
        (``exclude``) and every body beyond the reach of all cameras once for the whole
        capture: the clouds are the same as the cameras' own renders, bit for bit, but the
        renderer skips the far bodies' triangles.

        Raises:
            ValueError: A pose no camera can sense from (see ``DepthCamera.capture``).
        """
        check_pose(position, orientation)
        if depth_method(world, method) == "raycast":
            scene = world.primitives(exclude)  # type: ignore[attr-defined]
            return [c.cast(scene, position, orientation, rng) for c in self.cameras]
        reach = max(
            float(np.linalg.norm(c.config.mount_position)) + c.config.max_range
            for c in self.cameras
        )
        with world.hidden([*exclude, *world.bodies_beyond(position, reach)]):
            return [
                c.capture(world, position, orientation, (), rng, method="render")
                for c in self.cameras
            ]
