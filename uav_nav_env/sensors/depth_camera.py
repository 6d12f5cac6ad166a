"""A pinhole depth camera rendered by PyBullet's tiny renderer, producing world-frame point clouds.

Geometry. The camera looks along its optical axis; its mount on the body is a position and an
(azimuth, elevation) of that axis in the body frame (FLU). Square pixels: the vertical field of
view follows from the horizontal one and the aspect ratio. The tiny renderer samples pixel
``(row r, column u)`` of an ``H x W`` image at the image-plane point
``((u - W/2) / f, (H/2 - 1 - r) / f)`` (pixel corners, measured against PyBullet 3.2), so the
ray of each pixel is known exactly.

Depth. The OpenGL depth buffer ``b`` converts to depth along the optical axis by
``z = far * near / (far - (far - near) * b)``, then to the point ``z * d`` along the pixel's ray
``d`` (forward component 1), whose range is ``z * |d|``. The far plane is the maximum range, so
every surface within range is rendered. A pixel with no surface within ``max_range`` is a
*no-return* ray: its end point is placed at ``max_range`` and marked as not a hit, so the map
clears the free space up to the maximum range (OctoMap's max-range rule) without marking an
obstacle.

Noise. Hit or no-return is decided on the true depth; the noise then moves a hit along its
ray only, and never turns it into a no-return (which would clear free space through the
surface) nor a no-return into a hit. The noisy depth is clipped to ``[min_range, range
limit]``: never behind the camera or inside its near plane, and never beyond ``max_range``,
where a mapper would cut the ray and take it for free space only (OctoMap's rule again).
A hit the noise pushed past the range is kept just inside it (``HIT_RANGE_MARGIN``), as
a real sensor reports a surface it saw at the edge of its range.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from uav_nav_env._jit import kernel
from uav_nav_env._validate import finite_number, finite_triple, integer, quaternion
from uav_nav_env.geometry.primitives import Primitives
from uav_nav_env.geometry.rotations import quat_to_rotation_matrix
from uav_nav_env.sensors.pointcloud import PointCloud
from uav_nav_env.sensors.raycast import _cast, check_camera_pose

__all__ = [
    "DEPTH_METHODS",
    "DepthCamera",
    "DepthCameraConfig",
    "DepthRenderer",
    "check_pose",
    "depth_method",
]

DEPTH_METHODS = ("auto", "raycast", "render")
"""How depth is sensed: exact ray casts, the tiny renderer, or the cast where it can."""

FAR_TOLERANCE = 1e-4
"""Depths within this fraction of the far plane are no-returns (the cleared buffer's value)."""
BUFFER_SLACK = 1e-6
"""How far above 1 a depth buffer value may lie: the tiny renderer's float32 buffer holds
``1 + 2**-23`` in places where nothing was drawn (a no-return, as 1 is)."""
SURFACE_DEPTH = 1e-4
"""How far beyond the surface an exact cast places its hit along the ray, m: just inside the
solid, so that a face lying on a map cell boundary (a grid-aligned box, the ground) marks
the solid's cell. On the boundary itself the hit would fall in the free cell beside a face
seen from the cells' upper side, and the next ray that grazes that face would clear it (the
renderer's float32 depth put such hits on either side at random). 0.1 mm survives the
mappers' float32 coordinates up to about a kilometre from the origin."""
HIT_RANGE_MARGIN = 1e-5
"""A noisy hit is kept at least this fraction of ``max_range`` inside it: mappers measure ray
lengths in float32, and a hit placed exactly at ``max_range`` could read as beyond it."""


def check_pose(position: object, orientation: object) -> None:
    """A carrier's pose a camera can sense from: 3 finite numbers and a non-zero quaternion.

    Raises:
        ValueError: Naming ``position`` or ``orientation``, the value and what is allowed.
    """
    finite_triple("position", position)
    quaternion("orientation", orientation)


class DepthRenderer(Protocol):
    """What cameras and rigs need from the world (``SimWorld``)."""

    def render_depth(
        self,
        view_matrix: Sequence[float],
        projection_matrix: Sequence[float],
        width: int,
        height: int,
        exclude: Sequence[int] = (),
    ) -> np.ndarray:
        """``(height, width)`` OpenGL depth buffer in [0, 1]."""
        ...

    def hidden(self, bodies: Iterable[int]) -> AbstractContextManager[None]:
        """Leave bodies out of every render inside the block."""
        ...

    def bodies_beyond(self, point: Sequence[float], distance: float) -> list[int]:
        """Bodies that lie wholly farther than ``distance`` from ``point``."""
        ...


@dataclass(frozen=True)
class DepthCameraConfig:
    """Intrinsics, range, mount and noise of a depth camera.

    The default is the depth stream of RotorS's VI-sensor scaled down: forward-looking,
    90 deg horizontal field of view, 64 x 48 pixels, 0.1-10 m.

    Attributes:
        width: Image width, pixels.
        height: Image height, pixels.
        hfov_deg: Horizontal field of view, deg, in (0, 170).
        min_range: Near clipping plane (depth along the optical axis), m.
        max_range: Maximum range along each ray, m; also the far clipping plane.
        mount_position: Optical centre in the body frame (FLU), m.
        azimuth_deg: Optical axis angle from body +x towards +y (left), deg.
        elevation_deg: Optical axis angle above the body x-y plane, deg, in [-90, 90]
            (90 looks straight up).
        noise_std: Standard deviation of the depth noise at zero depth, m.
        noise_quadratic: Growth of the depth noise std with depth squared, 1/m
            (std = noise_std + noise_quadratic * z^2, the usual stereo/structured-light model).
            The noise moves hits only, and the noisy depth is clipped to the near plane and
            the maximum range (see the module docstring).
        name: Label for logs and rigs.
    """

    width: int = 64
    height: int = 48
    hfov_deg: float = 90.0
    min_range: float = 0.1
    max_range: float = 10.0
    mount_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0
    noise_std: float = 0.0
    noise_quadratic: float = 0.0
    name: str = field(default="front")

    def __post_init__(self) -> None:
        for n in ("width", "height"):
            v = getattr(self, n)
            try:  # any integer, NumPy's too, kept as a Python int
                object.__setattr__(self, n, integer(n, v, 1, 4096))
            except ValueError:
                raise ValueError(f"{n} must be an int in [1, 4096] pixels, got {v!r}") from None
        hfov = finite_number("hfov_deg", self.hfov_deg)
        if not 0.0 < hfov < 170.0:
            raise ValueError(f"hfov_deg must lie in (0, 170) deg, got {self.hfov_deg!r}")
        near, far = (
            finite_number("min_range", self.min_range),
            finite_number("max_range", self.max_range),
        )
        if not 0.0 < near < far:
            raise ValueError(
                f"need 0 < min_range < max_range, got min_range={near!r} max_range={far!r}"
            )
        object.__setattr__(
            self, "mount_position", finite_triple("mount_position", self.mount_position)
        )
        finite_number("azimuth_deg", self.azimuth_deg)
        if not -90.0 <= finite_number("elevation_deg", self.elevation_deg) <= 90.0:
            raise ValueError(f"elevation_deg must lie in [-90, 90], got {self.elevation_deg!r}")
        for n in ("noise_std", "noise_quadratic"):
            if finite_number(n, getattr(self, n)) < 0:
                raise ValueError(f"{n} must be >= 0, got {getattr(self, n)!r}")

    @property
    def focal_px(self) -> float:
        """Focal length, pixels."""
        return 0.5 * self.width / math.tan(math.radians(self.hfov_deg) / 2.0)

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view, deg (square pixels)."""
        return math.degrees(2.0 * math.atan(0.5 * self.height / self.focal_px))

    @property
    def num_pixels(self) -> int:
        """Rays per image."""
        return self.width * self.height

    def mount_rotation(self) -> np.ndarray:
        """Rotation from the camera frame (x along the optical axis, y left, z up) to the body."""
        az, el = math.radians(self.azimuth_deg), math.radians(self.elevation_deg)
        forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
        left = np.cross(up, forward)
        return np.column_stack([forward, left, up])

    def with_changes(self, **changes: object) -> DepthCameraConfig:
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)  # type: ignore[arg-type]


def _projection_matrix(cfg: DepthCameraConfig) -> tuple[float, ...]:
    """Column-major OpenGL perspective projection for this camera."""
    near, far = cfg.min_range, cfg.max_range
    t = math.tan(math.radians(cfg.vfov_deg) / 2.0)
    aspect = cfg.width / cfg.height
    m = np.zeros((4, 4))
    m[0, 0] = 1.0 / (aspect * t)
    m[1, 1] = 1.0 / t
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return tuple(m.T.reshape(-1).tolist())


def _view_matrix(eye: np.ndarray, rot_wc: np.ndarray) -> tuple[float, ...]:
    """Column-major OpenGL view matrix of a camera at ``eye`` with camera-to-world ``rot_wc``.

    OpenGL's camera looks along its -z with y up and x right; ours looks along x with z up
    and y left.
    """
    right, up, back = -rot_wc[:, 1], rot_wc[:, 2], -rot_wc[:, 0]
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, up, back
    m[0, 3], m[1, 3], m[2, 3] = -right @ eye, -up @ eye, -back @ eye
    return tuple(m.T.reshape(-1).tolist())


@kernel
def _end_points(
    depth: np.ndarray, is_hit: np.ndarray, rays: np.ndarray, ray_norm: np.ndarray,
    rot: np.ndarray, eye: np.ndarray, near: float, max_range: float, noise: np.ndarray,
    noise_std: float, noise_quadratic: float, points: np.ndarray, hit: np.ndarray,
) -> None:  # fmt: skip
    """End points and hit flags from the rays' depths and hits (see the module docstring)."""
    noisy = noise.shape[0] > 0
    for n in range(depth.shape[0]):
        z = depth[n]
        if is_hit[n] and noisy:
            z += noise[n] * (noise_std + noise_quadratic * z * z)
            z_max = max_range * (1.0 - HIT_RANGE_MARGIN) / ray_norm[n]
            z = min(max(z, near), z_max)
        hit[n] = is_hit[n]
        scale = z if is_hit[n] else max_range / ray_norm[n]
        rx, ry, rz = rays[n, 0] * scale, rays[n, 1] * scale, rays[n, 2] * scale
        for a in range(3):
            points[n, a] = eye[a] + rot[a, 0] * rx + rot[a, 1] * ry + rot[a, 2] * rz


@kernel
def _buffer_depths(
    b: np.ndarray, ray_norm: np.ndarray, near: float, far: float, max_range: float,
    depth: np.ndarray, is_hit: np.ndarray,
) -> None:  # fmt: skip
    """Depth along the axis and hit flag of each pixel of an OpenGL depth buffer."""
    # The cleared depth buffer is not always exactly 1: for some far planes the tiny renderer
    # leaves 1 - 2**-24 (measured at far = 3 and 5 m), a "surface" a few tenths of a
    # millimetre before the far plane. Depths that close to it are no-returns.
    far_cut = far * (1.0 - FAR_TOLERANCE)
    for n in range(b.shape[0]):
        z = far * near / (far - (far - near) * b[n])
        depth[n] = z
        is_hit[n] = b[n] < 1.0 and 0.0 < z < far_cut and z * ray_norm[n] <= max_range


@kernel
def _exact_depths(
    exact: np.ndarray, ray_norm: np.ndarray, near: float, far: float, max_range: float,
    depth: np.ndarray, is_hit: np.ndarray,
) -> None:  # fmt: skip
    """The same for exact depths (inf: no surface), by the buffer's rules.

    A hit is then placed ``SURFACE_DEPTH`` beyond the surface along its ray (within the range).
    The buffer's far-plane tolerance (``FAR_TOLERANCE``) is the renderer's, not the cast's: a
    surface cast just inside the range is a hit (``far`` is unused, kept for the same
    signature as ``_buffer_depths``).
    """
    for n in range(exact.shape[0]):
        z = exact[n]
        hit = near <= z and z * ray_norm[n] <= max_range
        if hit:
            z = min(
                z + SURFACE_DEPTH / ray_norm[n], max_range * (1.0 - HIT_RANGE_MARGIN) / ray_norm[n]
            )
        depth[n] = z
        is_hit[n] = hit


class DepthCamera:
    """Renders depth images from a body's pose and turns them into world-frame point clouds.

    Args:
        config: Intrinsics, range, mount and noise.

    >>> from uav_nav_env.sim import SimWorld
    >>> with SimWorld() as world:
    ...     wall = world.add_box((5.1, 0.0, 1.0), (0.1, 3.0, 1.0))
    ...     cloud = DepthCamera().capture(world, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    >>> centre = 23 * 64 + 32  # the pixel whose ray is the optical axis, (1, 0, 0)
    >>> len(cloud), bool(cloud.hit[centre]), round(float(cloud.points[centre, 0]), 3)
    (3072, True, 5.0)
    """

    def __init__(self, config: DepthCameraConfig | None = None) -> None:
        self.config = config if config is not None else DepthCameraConfig()
        cfg = self.config
        f = cfg.focal_px
        cols = (np.arange(cfg.width) - 0.5 * cfg.width) / f
        rows = (0.5 * cfg.height - 1.0 - np.arange(cfg.height)) / f
        # Ray of every pixel in the camera frame, forward component 1, row-major like the image.
        rays = np.empty((cfg.height, cfg.width, 3))
        rays[..., 0] = 1.0
        rays[..., 1] = -cols[None, :]
        rays[..., 2] = rows[:, None]
        self._rays = rays.reshape(-1, 3)
        self._ray_norm = np.linalg.norm(self._rays, axis=1)
        self._rot_bc = cfg.mount_rotation()
        self._mount = np.asarray(cfg.mount_position)
        self._proj = _projection_matrix(cfg)

    def pose(
        self, position: Sequence[float], orientation: Sequence[float]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Optical centre (3,) and camera-to-world rotation (3, 3) for a body pose.

        Raises:
            ValueError: ``position`` is not 3 finite numbers, or ``orientation`` not 4 finite
                numbers of non-zero norm (x, y, z, w).
        """
        check_pose(position, orientation)
        rot_wb = quat_to_rotation_matrix(orientation)
        eye = np.asarray(position, dtype=np.float64) + rot_wb @ self._mount
        return eye, rot_wb @ self._rot_bc

    def matrices(
        self, position: Sequence[float], orientation: Sequence[float]
    ) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Column-major OpenGL view and projection matrices for a body pose."""
        eye, rot_wc = self.pose(position, orientation)
        return _view_matrix(eye, rot_wc), self._proj

    def _noise(self, rng: np.random.Generator | None) -> np.ndarray:
        """One standard normal draw per pixel for a noisy camera, none for an ideal one."""
        cfg = self.config
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise ValueError(_rng_message(rng))
        if cfg.noise_std > 0 or cfg.noise_quadratic > 0:
            if rng is None:
                raise ValueError("a noisy camera needs an rng (numpy Generator)")
            return rng.standard_normal(cfg.num_pixels)
        return np.zeros(0)

    def depth_to_cloud(
        self,
        depth_buffer: np.ndarray,
        eye: np.ndarray,
        rot_wc: np.ndarray,
        rng: np.random.Generator | None = None,
    ) -> PointCloud:
        """Convert an OpenGL depth buffer rendered from ``(eye, rot_wc)`` into a point cloud.

        Args:
            depth_buffer: The ``(height, width)`` buffer ``DepthRenderer.render_depth``
                gives, or its ``height * width`` pixels row by row; values in [0, 1]
                (up to ``BUFFER_SLACK`` above 1, float32 rounding of the cleared value).
            eye: (3,) optical centre, m.
            rot_wc: (3, 3) camera-to-world rotation (``pose``): orthonormal, determinant +1.
            rng: Random generator for the depth noise (required when the noise is on).

        Raises:
            ValueError: Naming the argument that is not as above and its value.
        """
        eye, rot_wc = check_camera_pose(eye, rot_wc)
        b = np.asarray(depth_buffer)
        if b.dtype.kind not in "fiu":
            raise ValueError(f"depth buffer must be an array of numbers, got {b.dtype} values")
        cfg = self.config
        if b.shape not in ((cfg.height, cfg.width), (cfg.num_pixels,)):
            raise ValueError(
                f"depth buffer must have shape (height, width) = ({cfg.height}, {cfg.width}) "
                f"or ({cfg.num_pixels},), got shape {b.shape}"
            )
        b = b.astype(np.float64, copy=False).reshape(-1)
        top = 1.0 + BUFFER_SLACK
        if not (b.min() >= 0.0 and b.max() <= top):  # NaN fails both
            bad = float(b[~((b >= 0.0) & (b <= top))][0])
            raise ValueError(f"depth buffer values must lie in [0, 1], got {bad!r}")
        return self._cloud(_buffer_depths, b, eye, rot_wc, rng)

    def _cloud(
        self, to_depth: Any, values: np.ndarray, eye: np.ndarray, rot_wc: np.ndarray,
        rng: np.random.Generator | None,
    ) -> PointCloud:  # fmt: skip
        cfg = self.config
        noise = self._noise(rng)
        # A copy: the cloud freezes its origin, which must not be the caller's array.
        eye = np.array(eye, dtype=np.float64)
        n = cfg.num_pixels
        depth, is_hit = np.empty(n), np.empty(n, dtype=np.bool_)
        to_depth(values, self._ray_norm, cfg.min_range, cfg.max_range, cfg.max_range, depth,
                 is_hit)  # fmt: skip
        points, hit = np.empty((n, 3)), np.empty(n, dtype=np.bool_)
        _end_points(
            depth, is_hit, self._rays, self._ray_norm, np.ascontiguousarray(rot_wc), eye,
            cfg.min_range, cfg.max_range, noise, cfg.noise_std, cfg.noise_quadratic, points,
            hit,
        )  # fmt: skip
        return PointCloud.trusted(eye, points, hit, cfg.max_range)

    def cast(
        self,
        scene: Primitives,
        position: Sequence[float],
        orientation: Sequence[float],
        rng: np.random.Generator | None = None,
    ) -> PointCloud:
        """The point cloud of an exact ray cast against primitive solids (``raycast``).

        The same rays, ranges and noise as ``capture``'s render; the depths are exact.
        """
        eye, rot_wc = self.pose(position, orientation)
        cfg = self.config
        depth, _ = _cast(scene, eye, rot_wc, self._rays, cfg.min_range, cfg.max_range)
        return self._cloud(_exact_depths, depth, eye, rot_wc, rng)

    def capture(
        self,
        world: DepthRenderer,
        position: Sequence[float],
        orientation: Sequence[float],
        exclude: Sequence[int] = (),
        rng: np.random.Generator | None = None,
        method: str = "auto",
    ) -> PointCloud:
        """Sense from the pose of the carrying body and return the world-frame point cloud.

        Args:
            world: The simulation to sense (``SimWorld``).
            position: Body position, m.
            orientation: Body orientation (x, y, z, w).
            exclude: Bodies the camera must not see (its carrier, tracked moving obstacles).
            rng: Random generator for the depth noise (required when the noise is on).
            method: ``"raycast"`` (exact casts against the world's primitives), ``"render"``
                (PyBullet's tiny renderer, for any shape) or ``"auto"`` (the cast when every
                visible body is a primitive, see ``depth_method``).
        """
        if depth_method(world, method) == "raycast":
            return self.cast(world.primitives(exclude), position, orientation, rng)  # type: ignore[attr-defined]
        eye, rot_wc = self.pose(position, orientation)
        cfg = self.config
        buffer = world.render_depth(
            _view_matrix(eye, rot_wc), self._proj, cfg.width, cfg.height, exclude
        )
        # The camera's own pose and the world's buffer: depth_to_cloud without its checks of
        # values the camera made (the renderer's buffer may hold 1 + 2**-23 for 1).
        b = np.asarray(buffer, dtype=np.float64).reshape(-1)
        if b.shape[0] != cfg.num_pixels:
            raise ValueError(
                f"the world rendered a depth buffer of {b.shape[0]} pixels, "
                f"expected {cfg.num_pixels}"
            )
        return self._cloud(_buffer_depths, b, eye, rot_wc, rng)


def _rng_message(rng: object) -> str:
    return f"rng must be a numpy Generator (or None for cameras without noise), got {rng!r}"


def depth_method(world: object, method: str) -> str:
    """``"raycast"`` or ``"render"``: how a capture of ``world`` with ``method`` is made.

    ``"auto"`` casts rays when the world knows every visible body as a primitive
    (``SimWorld.all_primitives``) and renders otherwise. ``"raycast"`` on a world that cannot
    list its solids is refused.
    """
    if method not in DEPTH_METHODS:
        raise ValueError(f"unknown depth method {method!r}; choose from {list(DEPTH_METHODS)}")
    can_cast = hasattr(world, "primitives") and bool(getattr(world, "all_primitives", False))
    if method == "auto":
        return "raycast" if can_cast else "render"
    if method == "raycast" and not can_cast:
        raise ValueError(
            "depth method 'raycast' needs a world whose visible bodies are all primitives "
            "(boxes, cylinders, spheres: SimWorld.all_primitives); use 'render' or 'auto'"
        )
    return method
