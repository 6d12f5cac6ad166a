"""The envs' 3-D views: pinhole cameras, and a frame built from PyBullet's tiny renderer.

A frame is one tiny-renderer picture of the world (the obstacles, the UAV and the moving UAVs,
the target marker) with its depth buffer, finished in NumPy: a chequered ground (lighter inside
the arena), a sky, the restricted zones as translucent red volumes (each pixel tinted by how
much of its ray runs through a zone in front of the surface it shows), and the zones' edges and
the UAV's trail drawn as lines that hide behind nearer surfaces. The tiny renderer draws every
surface opaque, so the zones' translucency is computed here rather than drawn as bodies.

:class:`Camera` holds a view: its OpenGL matrices for PyBullet, and :meth:`Camera.project`,
which puts a world point at its pixel.

>>> cam = Camera(eye=(0.0, -10.0, 0.0), target=(0.0, 0.0, 0.0), width=101, height=101)
>>> cam.project([(0.0, 0.0, 0.0)]).round(6).tolist()
[[50.5, 49.5, 10.0]]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from PIL import Image, ImageDraw

from uav_nav_env._validate import finite_number, finite_triple, integer, positive_number
from uav_nav_env.geometry import AABB
from uav_nav_env.geometry.planar import Rect

__all__ = [
    "CHASE_CLEARANCE",
    "CHASE_MIN",
    "MAX_RENDER_SIZE",
    "MIN_RENDER_SIZE",
    "SKY",
    "TRAIL_RGB",
    "VIEWS",
    "ZONE_RGB",
    "Camera",
    "RayWorld",
    "chase_camera",
    "compose",
    "overview_camera",
    "world_points",
]

VIEWS = ("chase", "overview", "top")
"""What ``render()`` shows: behind the UAV, the whole layout from above one side, or the
top-down map."""
MIN_RENDER_SIZE = 16
"""Smallest frame width or height, pixels."""
MAX_RENDER_SIZE = 4096
"""Largest frame width or height, pixels."""
ZONE_RGB = (220, 30, 30)
"""The tint of the restricted zones' volumes."""
TRAIL_RGB = (30, 90, 200)
"""The UAV's trail (and its body in the top view)."""
SKY = ((120, 165, 225), (205, 222, 240))
"""The sky's colour overhead and at the horizon."""
CHASE_BACK, CHASE_UP, CHASE_AHEAD = 4.0, 1.6, 2.0
"""The chase camera: this far behind the UAV and above it, m, looking at a point this far
ahead of it."""
CHASE_CLEARANCE, CHASE_MIN = 0.25, 1.0
"""A solid between the UAV and the chase camera's eye brings the eye in front of it, this far
short of it along the line of sight, m, but never nearer the UAV than the second, m."""
OVERVIEW_DIRECTION = (-0.35, -1.0, 0.85)
"""Where the overview camera stands, seen from the middle of the layout (south, a little west,
about 40 degrees up)."""
_OVERVIEW_STEPS = 1000
"""At most this many 5 % steps back for the overview camera (1.05 ** 1000 is about 1e21)."""


@dataclass(frozen=True)
class Camera:
    """A pinhole camera looking from ``eye`` at ``target``, z up.

    Attributes:
        eye: Its centre, m (3 finite numbers).
        target: The point it looks at, m (3 finite numbers, not ``eye``; looking straight
            down or up, +y is up the picture).
        width: Image width, pixels, an int >= 1.
        height: Image height, pixels, an int >= 1.
        fov_deg: Vertical field of view, degrees, in ``(0, 180)``.
        near: Near clipping plane, m, ``> 0``.
        far: Far clipping plane, m, finite and ``> near``.

    Raises:
        ValueError: A field is out of its range (naming it, its value and what is allowed).

    >>> Camera(eye=(0.0, 0.0, 1.0), target=(0.0, 0.0, 1.0), width=8, height=8)
    Traceback (most recent call last):
    ...
    ValueError: target must differ from eye, got both (0.0, 0.0, 1.0)
    """

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    width: int
    height: int
    fov_deg: float = 60.0
    near: float = 0.05
    far: float = 200.0

    def __post_init__(self) -> None:
        eye, target = finite_triple("eye", self.eye), finite_triple("target", self.target)
        if eye == target:
            raise ValueError(f"target must differ from eye, got both {eye}")
        integer("width", self.width, 1)
        integer("height", self.height, 1)
        fov = finite_number("fov_deg", self.fov_deg)
        if not 0.0 < fov < 180.0:
            raise ValueError(f"fov_deg must be in (0, 180) degrees, got {self.fov_deg!r}")
        near, far = positive_number("near", self.near), positive_number("far", self.far)
        if not near < far:
            raise ValueError(f"far must be > near, got near={self.near!r} and far={self.far!r}")

    def axes(self) -> np.ndarray:
        """(3, 3) rotation whose columns are the camera's right, up and forward, world frame."""
        forward = np.subtract(self.target, self.eye).astype(np.float64)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, (0.0, 0.0, 1.0))
        if np.linalg.norm(right) < 1e-9:  # looking straight down or up: +y is up the picture
            right = np.cross(forward, (0.0, 1.0, 0.0))
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return np.stack([right, up, forward], axis=1)

    @property
    def focal(self) -> float:
        """Focal length, pixels."""
        return 0.5 * self.height / math.tan(math.radians(self.fov_deg) / 2.0)

    def view_matrix(self) -> tuple[float, ...]:
        """16 floats, column-major OpenGL view matrix (world to camera)."""
        r = self.axes()
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = r[:, 0], r[:, 1], -r[:, 2]
        m[:3, 3] = -m[:3, :3] @ np.asarray(self.eye, dtype=np.float64)
        return tuple(m.T.reshape(-1).tolist())

    def projection_matrix(self) -> tuple[float, ...]:
        """16 floats, column-major OpenGL perspective projection."""
        f = 1.0 / math.tan(math.radians(self.fov_deg) / 2.0)
        n, fa = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0] = f * self.height / self.width
        m[1, 1] = f
        m[2, 2] = -(fa + n) / (fa - n)
        m[2, 3] = -2.0 * fa * n / (fa - n)
        m[3, 2] = -1.0
        return tuple(m.T.reshape(-1).tolist())

    def project(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(N, 3): each world point's pixel ``(column, row)`` and its depth along the view, m.

        Pixel ``(c, r)`` of a render shows what lies at ``(c, r)`` here (the tiny renderer
        samples each pixel at this point); a depth <= 0 is behind the camera (its column and
        row are then meaningless).

        Raises:
            ValueError: ``points`` is not a finite ``(N, 3)`` array.
        """
        p = world_points(points) - np.asarray(self.eye)
        local = p @ self.axes()
        z = local[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            col = self.width / 2.0 + self.focal * local[:, 0] / z
            row = self.height / 2.0 - 1.0 - self.focal * local[:, 1] / z
        return np.stack([col, row, z], axis=1)

    def ray_lengths(self) -> np.ndarray:
        """(H, W) float32 lengths of ``rays()`` (they do not depend on the camera's pose)."""
        cols = ((np.arange(self.width) - self.width / 2.0) / self.focal).astype(np.float32)
        rows = ((self.height / 2.0 - 1.0 - np.arange(self.height)) / self.focal).astype(np.float32)
        return np.sqrt(1.0 + rows[:, None] ** 2 + cols[None, :] ** 2)

    def rays(self) -> np.ndarray:
        """(H, W, 3) float32 world directions through the pixels, forward component 1."""
        # The tiny renderer's sampling (as ``uav_nav_env.sensors.depth_camera`` measured it).
        cols = ((np.arange(self.width) - self.width / 2.0) / self.focal).astype(np.float32)
        rows = ((self.height / 2.0 - 1.0 - np.arange(self.height)) / self.focal).astype(np.float32)
        r = self.axes().astype(np.float32)
        out = np.empty((self.height, self.width, 3), dtype=np.float32)
        for a in range(3):
            out[:, :, a] = rows[:, None] * r[a, 1] + (cols[None, :] * r[a, 0] + r[a, 2])
        return out


def world_points(points: object) -> np.ndarray:
    """``points`` as a finite ``(N, 3)`` float64 array of world points, m (N may be 0).

    Raises:
        ValueError: ``points`` is not a finite ``(N, 3)`` array (an ``(N, 2)`` one is not
            read as fewer points of 3), naming its shape.
    """
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"points must be an (N, 3) array of world points x, y, z in m, got {points!r}"
        ) from None
    if p.size == 0 and p.ndim == 1:
        p = p.reshape(0, 3)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(
            f"points must be an (N, 3) array of world points x, y, z in m, got shape {p.shape}"
        )
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite")
    return p


class RayWorld(Protocol):
    """What the chase camera's line of sight is tested against (``SimWorld`` is one)."""

    def ray_test(
        self, starts: Sequence[Sequence[float]], ends: Sequence[Sequence[float]]
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(fraction, body)`` of each segment's first hit (1 and -1 where none)."""
        ...


def chase_camera(
    position: Sequence[float], yaw: float, width: int, height: int, far: float = 200.0, *,
    world: RayWorld | None = None, exclude: Sequence[int] = (),
) -> Camera:  # fmt: skip
    """The camera behind and above a vehicle at ``position`` heading ``yaw`` (rad).

    Its eye stands ``CHASE_BACK`` behind and ``CHASE_UP`` above the vehicle (at least 0.3 m
    above the ground). With ``world``, the line from the vehicle to that eye is ray-tested
    against the world's solids (PyBullet's ray test: decorations are not met, and the bodies
    in ``exclude``, the vehicle's own, are passed through): at a hit the eye comes in front
    of it, ``CHASE_CLEARANCE`` short of it, but no nearer the vehicle than ``CHASE_MIN``, so
    no obstacle behind the vehicle hides it. Ray tests read the world and change nothing in
    it.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    x, y, z = (float(v) for v in position)
    eye = (x - CHASE_BACK * c, y - CHASE_BACK * s, max(z + CHASE_UP, 0.3))
    target = (x + CHASE_AHEAD * c, y + CHASE_AHEAD * s, z)
    if world is not None:
        eye = _unblocked_eye((x, y, z), eye, world, frozenset(int(b) for b in exclude))
    return Camera(eye, target, width, height, fov_deg=60.0, near=0.05, far=far)


def _unblocked_eye(
    position: tuple[float, float, float], eye: tuple[float, float, float],
    world: RayWorld, exclude: frozenset[int],
) -> tuple[float, float, float]:  # fmt: skip
    """``eye``, or the point on the line from ``position`` to it in front of the first solid."""
    p, e = np.asarray(position, dtype=np.float64), np.asarray(eye, dtype=np.float64)
    length = float(np.linalg.norm(e - p))
    if length <= CHASE_MIN:
        return eye
    unit = (e - p) / length
    start = 0.0  # along the line, m: past the excluded bodies met so far
    for _ in range(8):  # an excluded body is crossed at most a few times
        fraction, body = world.ray_test([(p + unit * start).tolist()], [e.tolist()])
        if int(body[0]) < 0:
            return eye
        hit = start + float(fraction[0]) * (length - start)
        if int(body[0]) not in exclude:
            keep = max(hit - CHASE_CLEARANCE, CHASE_MIN)
            if keep >= length:
                return eye
            x, y, z = (float(v) for v in p + unit * keep)
            return (x, y, z)
        start = hit + 1e-3
        if start >= length:
            return eye
    return eye


def overview_camera(region: AABB, width: int, height: int) -> Camera:
    """A camera from above the south side of ``region`` that sees all of it.

    It stands as near as it can (in 5 % steps) with every corner of ``region`` inside the
    middle 94 % of the frame, however narrow the frame: the corners close in on the frame's
    centre as the camera backs away.

    Raises:
        ValueError: ``width`` or ``height`` is not an int in ``[16, 4096]``.
    """
    width = integer("width", width, MIN_RENDER_SIZE, MAX_RENDER_SIZE)
    height = integer("height", height, MIN_RENDER_SIZE, MAX_RENDER_SIZE)
    lo, hi = np.asarray(region.lo, dtype=np.float64), np.asarray(region.hi, dtype=np.float64)
    centre = (lo + hi) / 2.0
    centre[2] = lo[2] + 0.3 * (hi[2] - lo[2])
    direction = np.asarray(OVERVIEW_DIRECTION) / np.linalg.norm(OVERVIEW_DIRECTION)
    corners = np.array([[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1])
                        for c in (lo[2], hi[2])])  # fmt: skip
    size = float(np.linalg.norm(hi - lo))
    distance = max(0.3 * size, 1.0)
    # The nearest distance (5 % steps) that frames every corner. The steps needed grow with
    # the frame's aspect ratio: a square frame needs tens, 16 x 4096 pixels under 200; the
    # bound only guards against a bug.
    for _ in range(_OVERVIEW_STEPS):
        eye = centre + direction * distance
        cam = Camera(tuple(eye), tuple(centre), width, height, fov_deg=45.0,
                     near=0.1, far=3.0 * distance + size)  # fmt: skip
        uv = cam.project(corners)
        if np.all(uv[:, 2] > 0) and np.all(
            (uv[:, 0] > 0.03 * width) & (uv[:, 0] < 0.97 * width)
            & (uv[:, 1] > 0.03 * height) & (uv[:, 1] < 0.97 * height)
        ):  # fmt: skip
            return cam
        distance *= 1.05
    raise RuntimeError(f"no overview camera frames {region} at {width} x {height} pixels")


def compose(
    rgb: np.ndarray,
    depth: np.ndarray,
    camera: Camera,
    arena: AABB,
    zones: Sequence[Rect] = (),
    zone_top: float = 5.0,
    trail: np.ndarray | None = None,
    lines: Sequence[tuple[np.ndarray, tuple[int, int, int]]] = (),
) -> np.ndarray:
    """Finish a tiny-renderer picture into a frame (see the module docstring).

    Args:
        rgb: ``(H, W, 3)`` uint8 picture.
        depth: ``(H, W)`` depth buffer in [0, 1] of the same render.
        camera: The camera it was rendered with.
        arena: The arena (the ground inside it is lighter).
        zones: Restricted zones, drawn from the ground up to ``zone_top`` (m).
        zone_top: Height of the zones' volumes, m.
        trail: ``(N, 3)`` points of the UAV's path, m, or ``None``.
        lines: More depth-tested polylines: ``((N, 3) points, RGB)`` each.

    Returns:
        The ``(H, W, 3)`` uint8 frame.
    """
    w = depth.shape[1]
    near, far = camera.near, camera.far
    eye = np.asarray(camera.eye, dtype=np.float32)
    rays = camera.rays()
    b = depth.astype(np.float64)
    z = (far * near / (far - (far - near) * b)).astype(np.float32)  # along the view axis
    empty = b >= 1.0 - 1e-6
    z[empty] = np.inf
    out = rgb.astype(np.float32)
    # The ground: where the ray meets z = 0 before any other surface (whole-frame arithmetic
    # is faster here than gathering the masked pixels).
    rx, ry, dz = rays[:, :, 0], rays[:, :, 1], rays[:, :, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t_ground = np.where(dz < -1e-9, -eye[2] / dz, np.float32(np.inf))
        ground = (t_ground <= z * (1.0 + 1e-3) + 1e-3) & (t_ground < far)
        gx = eye[0] + t_ground * rx
        gy = eye[1] + t_ground * ry
    gx, gy = np.where(ground, gx, np.float32(0.0)), np.where(ground, gy, np.float32(0.0))
    cells = np.floor(gx) + np.floor(gy)  # (a remainder of inf or NaN is slow: none here)
    checker = cells == 2.0 * np.floor(0.5 * cells)
    inside = (gx >= arena.lo[0]) & (gx <= arena.hi[0]) & (gy >= arena.lo[1]) & (gy <= arena.hi[1])
    shade = np.where(inside, np.float32(206.0), np.float32(160.0))
    shade += np.where(checker, np.float32(10.0), np.float32(-10.0))
    # Far ground fades into the horizon's haze.
    haze = np.sqrt(np.clip(t_ground * np.float32(1.0 / far), 0.0, 1.0))[:, :, None]
    tone = shade[:, :, None] + np.array([-4.0, 4.0, -10.0], np.float32)
    horizon = np.asarray(SKY[1], np.float32)
    tone += (horizon - tone) * haze
    z = np.where(ground, np.minimum(z, t_ground), z)
    sky = ~ground & empty
    # The sky's colour by the ray's elevation (its sine is dz over the ray's length).
    norm = camera.ray_lengths()
    k = np.sqrt(np.clip(dz / norm, 0.0, 1.0))[:, :, None]
    sky_tone = horizon + (np.asarray(SKY[0], np.float32) - horizon) * k
    out = np.where(ground[:, :, None], tone, np.where(sky[:, :, None], sky_tone, out))
    for zone in zones:
        lo = np.array([zone.xmin, zone.ymin, 0.0])
        hi = np.array([zone.xmax, zone.ymax, zone_top])
        r0, r1, c0, c1 = _screen_box(camera, lo, hi)
        if r0 >= r1 or c0 >= c1:
            continue
        ray = rays[r0:r1, c0:c1]
        t_in = np.full(ray.shape[:2], -np.inf, dtype=np.float32)
        t_out = np.full(ray.shape[:2], np.inf, dtype=np.float32)
        with np.errstate(divide="ignore", invalid="ignore"):
            for a in range(3):
                d = ray[:, :, a]
                ta, tb = (lo[a] - eye[a]) / d, (hi[a] - eye[a]) / d
                parallel = d == 0.0
                outside = parallel & ((eye[a] < lo[a]) | (eye[a] > hi[a]))
                t_in = np.maximum(t_in, np.where(parallel, -np.inf, np.minimum(ta, tb)))
                t_out = np.minimum(t_out, np.where(parallel, np.inf, np.maximum(ta, tb)))
                t_out[outside] = -np.inf
        seen = (np.minimum(t_out, z[r0:r1, c0:c1]) - np.maximum(t_in, near)) * norm[r0:r1, c0:c1]
        tinted = seen > 0.0  # metres of the ray inside the zone, in front of the surface
        if tinted.any():
            alpha = (0.3 + 0.3 * (1.0 - np.exp(-seen[tinted] / 6.0)))[:, None]
            part = out[r0:r1, c0:c1]
            part[tinted] = part[tinted] * (1.0 - alpha) + np.asarray(ZONE_RGB, np.float32) * alpha
    frame = np.clip(out, 0.0, 255.0).astype(np.uint8)
    polylines = list(lines)
    for zone in zones:
        x0, x1, y0, y1 = zone.xmin, zone.xmax, zone.ymin, zone.ymax
        for zz in (0.0, zone_top):
            ring = np.array([[x0, y0, zz], [x1, y0, zz], [x1, y1, zz], [x0, y1, zz], [x0, y0, zz]])
            polylines.append((ring, (150, 20, 20)))
        for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
            polylines.append((np.array([[x, y, 0.0], [x, y, zone_top]]), (150, 20, 20)))
    if trail is not None and len(trail) > 1:
        polylines.append((np.asarray(trail, dtype=np.float64), TRAIL_RGB))
    if polylines:
        frame = _draw_lines(frame, camera, z, polylines, max(1, round(w / 240)))
    return frame


def _screen_box(camera: Camera, lo: np.ndarray, hi: np.ndarray) -> tuple[int, int, int, int]:
    """Rows and columns ``(r0, r1, c0, c1)`` (half-open) that the box ``lo``-``hi`` may cover.

    The whole picture when a corner lies behind the camera (the projection then bounds
    nothing).
    """
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])  # fmt: skip
    uvz = camera.project(corners)
    if np.any(uvz[:, 2] <= camera.near):
        return 0, camera.height, 0, camera.width
    c0 = max(int(np.floor(uvz[:, 0].min())) - 1, 0)
    c1 = min(int(np.ceil(uvz[:, 0].max())) + 2, camera.width)
    r0 = max(int(np.floor(uvz[:, 1].min())) - 1, 0)
    r1 = min(int(np.ceil(uvz[:, 1].max())) + 2, camera.height)
    return r0, r1, c0, c1


def _draw_lines(
    frame: np.ndarray, camera: Camera, z: np.ndarray,
    polylines: Sequence[tuple[np.ndarray, tuple[int, int, int]]], width: int,
) -> np.ndarray:  # fmt: skip
    """Draw world polylines on ``frame``, each part only where no nearer surface hides it."""
    h, w = z.shape
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    for points, colour in polylines:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if len(p) < 2:
            continue
        # Samples about every 5 cm, so occlusion is judged along the line, not at its ends.
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        n = np.maximum(np.ceil(seg / 0.05).astype(np.int64), 1)
        total = int(n.sum())
        if total > 20000:  # a very long path: coarser samples
            n = np.maximum((n * (20000 / total)).astype(np.int64), 1)
        parts = [p[i] + np.outer(np.arange(k) / k, p[i + 1] - p[i]) for i, k in enumerate(n)]
        dense = np.concatenate([*parts, p[-1:]])
        uv = camera.project(dense)
        col, row, depth = uv[:, 0], uv[:, 1], uv[:, 2]
        ic, ir = np.round(col).astype(np.int64), np.round(row).astype(np.int64)
        on = (depth > camera.near) & (ic >= 0) & (ic < w) & (ir >= 0) & (ir < h)
        visible = np.zeros(len(dense), dtype=bool)
        idx = np.nonzero(on)[0]
        surface = z[ir[idx], ic[idx]]
        visible[idx] = depth[idx] <= surface * 1.002 + 0.03
        # Runs of visible samples become strokes.
        edges = np.diff(np.concatenate([[0], visible.astype(np.int8), [0]]))
        starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
        # Drawn through the samples' pixels, those their depth was tested at (Pillow would
        # truncate fractional coordinates, up to a pixel off where ``project()`` puts them).
        for a, e in zip(starts.tolist(), ends.tolist(), strict=True):
            pts = list(zip(ic[a:e].tolist(), ir[a:e].tolist(), strict=True))
            if len(pts) == 1:
                pts = pts * 2
            draw.line(pts, fill=colour, width=width)
    return np.asarray(image, dtype=np.uint8).copy()
