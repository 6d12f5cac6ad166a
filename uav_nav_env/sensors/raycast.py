"""Exact depth images of primitive scenes: a compiled ray caster for the worlds we build.

Our scenes are a ground plane and boxes, capped cylinders and spheres (``Primitives``), so the
depth of each camera pixel is computed exactly, per ray, rather than read back from a
rasterised image. The rays are the cameras' own (``DepthCamera``: the pinhole model, pixel
corners as the tiny renderer samples them, forward component 1), so a ray's parameter at a
surface is the depth along the optical axis that the renderer's depth buffer encodes. From
there the rules are those of the rendered path (``uav_nav_env.sensors.depth_camera``): the near
plane clips, back faces are not seen (a camera inside a solid sees through it), a pixel with
no surface within ``max_range`` is a no-return, and the noise moves hits only.

Where the two paths differ, this one is the exact one: the renderer tessellates cylinders and
spheres (a flat facet lies up to ``r (1 - cos(pi / n))`` inside the true surface), stores depth
in float32, and decides silhouette pixels by its rasteriser's coverage rule; here a ray meets
the true surface, in float64. ``tests/test_raycast.py`` holds the two to within 1 cm on at
least 99.5 % of the pixels, with the same no-return pixels, over the named worlds and random
ones.

Only the solids that can reach a camera's range and its field of view are tested, per
capture (the cull is a sphere about each solid, against the range and the frustum's four
sides); the cost per ray grows with the solids in view, not with the world. In a scene of
``GRID_MIN_SOLIDS`` solids or more, the cull itself looks only at the solids filed near the
camera on a uniform grid over x and y, built once per scene (the world's cached static scene
keeps its grid from capture to capture): the same solids as a pass over all of them.
"""

from __future__ import annotations

import bisect
import math
import weakref

import numpy as np

from uav_nav_env._jit import inline_kernel, kernel
from uav_nav_env._validate import _as_float, finite_triple, is_real, positive_number
from uav_nav_env.geometry.primitives import BOX, CYLINDER, Primitives

__all__ = ["GROUND", "NOTHING", "ORTHONORMAL_TOL", "cast_depth", "check_camera_pose", "in_range"]

GROUND = -1
"""``cast_depth``'s solid for a ray that met the ground plane."""
NOTHING = -2
"""``cast_depth``'s solid for a ray that met nothing beyond the near plane."""

_PARALLEL = 1e-12
"""A ray direction component below this (in a solid's frame) counts as parallel to a face."""

GRID_MIN_SOLIDS = 400
"""Scenes with at least this many solids are culled through a grid (``_SolidGrid``); below,
one NumPy pass over all of them costs less."""
GRID_CELL = 4.0
"""Edge of the cull grid's cells, m."""


@inline_kernel
def _slab(o: float, d: float, h: float, lo: float, hi: float) -> tuple[float, float]:
    """The span ``[lo, hi]`` cut to where the ray lies between the planes at -h and h."""
    if abs(d) < _PARALLEL:
        if o < -h or o > h:
            return math.inf, -math.inf
        return lo, hi
    t0, t1 = (-h - o) / d, (h - o) / d
    if t0 > t1:
        t0, t1 = t1, t0
    return max(lo, t0), min(hi, t1)


@inline_kernel
def _solid_span(
    kind: int, ox: float, oy: float, oz: float, dx: float, dy: float, dz: float,
    a: float, b: float, c: float,
) -> tuple[float, float]:  # fmt: skip
    """Entry and exit parameters of the ray ``o + t d`` through one solid in its own frame.

    ``lo > hi`` when the ray misses it. ``a, b, c`` are the solid's ``dims``.
    """
    if kind == BOX:
        lo, hi = _slab(ox, dx, a, -math.inf, math.inf)
        lo, hi = _slab(oy, dy, b, lo, hi)
        return _slab(oz, dz, c, lo, hi)
    if kind == CYLINDER:
        qa = dx * dx + dy * dy
        qc = ox * ox + oy * oy - a * a
        if qa < _PARALLEL:
            if qc > 0.0:
                return math.inf, -math.inf
            lo, hi = -math.inf, math.inf
        else:
            qb = ox * dx + oy * dy
            disc = qb * qb - qa * qc
            if disc < 0.0:
                return math.inf, -math.inf
            root = math.sqrt(disc)
            lo, hi = (-qb - root) / qa, (-qb + root) / qa
        return _slab(oz, dz, b, lo, hi)
    # A sphere.
    qa = dx * dx + dy * dy + dz * dz
    qb = ox * dx + oy * dy + oz * dz
    qc = ox * ox + oy * oy + oz * oz - a * a
    disc = qb * qb - qa * qc
    if disc < 0.0:
        return math.inf, -math.inf
    root = math.sqrt(disc)
    return (-qb - root) / qa, (-qb + root) / qa


@kernel
def _cast_kernel(
    eye: np.ndarray, rot: np.ndarray, rays: np.ndarray, kinds: np.ndarray,
    centers: np.ndarray, rotations: np.ndarray, dims: np.ndarray, chosen: np.ndarray,
    ground: bool, near: float, depth: np.ndarray, solid: np.ndarray,
) -> None:  # fmt: skip
    """Depth (ray parameter) of the nearest surface at or beyond ``near`` on each ray.

    Inf where there is none. Only the faces a ray enters count, and only at or beyond the
    near plane, as the renderer draws them (it culls back faces and clips at the near plane):
    a ray from inside a solid, or one whose entry lies nearer than the near plane, passes
    through that solid.
    """
    m = chosen.shape[0]
    # Each chosen solid's frame: the eye in it, and the camera-to-solid rotation.
    local_eye = np.empty((m, 3))
    local_rot = np.empty((m, 3, 3))
    for s in range(m):
        q = chosen[s]
        for i in range(3):
            acc = 0.0
            for k in range(3):
                acc += rotations[q, k, i] * (eye[k] - centers[q, k])
            local_eye[s, i] = acc
            for j in range(3):
                acc = 0.0
                for k in range(3):
                    acc += rotations[q, k, i] * rot[k, j]
                local_rot[s, i, j] = acc
    ez = eye[2]
    for n in range(rays.shape[0]):
        rx, ry, rz = rays[n, 0], rays[n, 1], rays[n, 2]
        best = math.inf
        which = NOTHING
        if ground:
            dz = rot[2, 0] * rx + rot[2, 1] * ry + rot[2, 2] * rz
            # The plane's upper face, seen from above (the solid ground lies below z = 0).
            if ez > 0.0 and dz < 0.0:
                t = -ez / dz
                if t >= near:
                    best = t
                    which = GROUND
        for s in range(m):
            # Row-wise reads of the solid's rotation (no array views in the inner loop).
            dx = local_rot[s, 0, 0] * rx + local_rot[s, 0, 1] * ry + local_rot[s, 0, 2] * rz
            dy = local_rot[s, 1, 0] * rx + local_rot[s, 1, 1] * ry + local_rot[s, 1, 2] * rz
            dz = local_rot[s, 2, 0] * rx + local_rot[s, 2, 1] * ry + local_rot[s, 2, 2] * rz
            q = chosen[s]
            t0, t1 = _solid_span(
                kinds[q], local_eye[s, 0], local_eye[s, 1], local_eye[s, 2], dx, dy, dz,
                dims[q, 0], dims[q, 1], dims[q, 2],
            )  # fmt: skip
            if near <= t0 < best and t0 <= t1:
                best = t0
                which = q
        depth[n] = best
        solid[n] = which


class _SolidGrid:
    """A scene's solids filed by the cell of their centre on a uniform grid over x and y.

    Solids whose bounding radius exceeds a cell, or whose centre is not finite, are candidates
    for every query instead.
    """

    _OFFSET = 2**30  # cell indices are clipped to +-this, so keys stay within int64

    def __init__(self, scene: Primitives, cell: float = GRID_CELL) -> None:
        self.cell = cell
        centers = scene.centers
        filed = (scene.radii <= cell) & np.all(np.isfinite(centers[:, :2]), axis=1)
        self.always = np.flatnonzero(~filed)
        rows = np.flatnonzero(filed)
        # A filed solid's sphere that comes within reach of a point has its centre within
        # reach plus this of it on each of x and y.
        self.radius = float(scene.radii[rows].max()) if len(rows) else 0.0
        ix, iy = (
            np.clip(np.floor(centers[rows, a] / cell), -self._OFFSET, self._OFFSET).astype(np.int64)
            for a in (0, 1)
        )
        keys = (ix + self._OFFSET) * (2 * self._OFFSET + 1) + (iy + self._OFFSET)
        order = np.argsort(keys, kind="stable")
        self.keys: list[int] = keys[order].tolist()
        self.rows = rows[order]
        self._last: tuple[tuple[float, float, float] | None, np.ndarray] = (None, rows)

    def _cell(self, v: float) -> int:
        return min(max(math.floor(v / self.cell), -self._OFFSET), self._OFFSET)

    def _key(self, ix: int, iy: int) -> int:
        return (ix + self._OFFSET) * (2 * self._OFFSET + 1) + (iy + self._OFFSET)

    def near(self, eye: np.ndarray, reach: float) -> np.ndarray | None:
        """Rows, ascending, of the solids whose bounding sphere may come within ``reach``.

        ``reach`` is measured from ``eye``; ``None`` when the query spans too many cells to
        beat a pass over all the solids.
        """
        ex, ey = float(eye[0]), float(eye[1])
        cached = self._last  # one read: another thread may replace it meanwhile
        if cached[0] == (ex, ey, reach):  # a rig's cameras share their eye
            return cached[1]
        pad = reach + self.radius + 1e-3
        if not math.isfinite(pad) or pad > 32 * self.cell:
            return None
        y0, y1 = self._cell(ey - pad), self._cell(ey + pad)
        keys, rows, parts = self.keys, self.rows, [self.always]
        for x in range(self._cell(ex - pad), self._cell(ex + pad) + 1):
            first = bisect.bisect_left(keys, self._key(x, y0))
            last = bisect.bisect_right(keys, self._key(x, y1))
            if last > first:
                parts.append(rows[first:last])
        found = np.sort(np.concatenate(parts))
        self._last = ((ex, ey, reach), found)
        return found


_GRIDS: weakref.WeakKeyDictionary[Primitives, _SolidGrid] = weakref.WeakKeyDictionary()
"""The cull grid of each large scene seen, for as long as the scene lives."""


def _candidates(scene: Primitives, eye: np.ndarray, reach: float) -> np.ndarray | None:
    """Rows of the solids the cull must look at; ``None`` for all of them."""
    if len(scene) < GRID_MIN_SOLIDS:
        return None
    grid = _GRIDS.get(scene)
    if grid is None:
        grid = _GRIDS[scene] = _SolidGrid(scene)
    return grid.near(eye, reach)


def in_range(
    scene: Primitives, eye: np.ndarray, reach: float, rot_wc: np.ndarray | None = None,
    rays: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """Indices of the scene's solids that come within ``reach`` metres of ``eye``.

    Given a camera (``rot_wc`` and its ``rays``), only those whose bounding sphere meets the
    camera's frustum, the pyramid of its rays (a cube map's six faces each keep about a sixth).
    """
    if not len(scene):
        return np.zeros(0, dtype=np.int64)
    rows = _candidates(scene, eye, reach)
    centers, radii = scene.centers, scene.radii
    if rows is not None:
        centers, radii = centers[rows], radii[rows]
    rel = centers - eye
    keep = np.linalg.norm(rel, axis=1) - radii <= reach
    if rot_wc is not None and rays is not None:
        local = rel @ rot_wc  # camera frame: x along the optical axis
        x, r = local[:, 0], radii
        keep &= x >= -r
        for axis in (1, 2):
            slope = float(np.max(np.abs(rays[:, axis])))
            norm = math.sqrt(1.0 + slope * slope)
            keep &= (np.abs(local[:, axis]) - slope * x) / norm <= r
    found = np.flatnonzero(keep)
    return (found if rows is None else rows[found]).astype(np.int64)


ORTHONORMAL_TOL = 1e-6
"""How far from orthonormal (largest entry of ``R^T R - I``) a camera rotation may be."""
_IDENTITY = np.eye(3)


def check_camera_pose(eye: object, rot_wc: object) -> tuple[np.ndarray, np.ndarray]:
    """``eye`` and ``rot_wc`` as a float64 (3,) point and a C-contiguous (3, 3) rotation.

    Raises:
        ValueError: ``eye`` is not 3 finite numbers, or ``rot_wc`` not a finite 3 x 3 matrix
            of numbers that is a rotation: orthonormal within ``ORTHONORMAL_TOL`` with
            determinant +1 (a scaled or sheared matrix would move every depth).
    """
    try:
        point = np.array(finite_triple("eye", eye), dtype=np.float64)
    except ValueError:
        raise ValueError(f"eye must be 3 finite numbers (x, y, z), m, got {eye!r}") from None
    r = np.asarray(rot_wc)
    allowed = "rot_wc must be a finite 3 x 3 rotation matrix"
    if r.dtype.kind not in "fiu":
        raise ValueError(f"{allowed}, got {r.dtype} values {rot_wc!r:.200}")
    if r.shape != (3, 3):
        raise ValueError(f"{allowed}, got shape {r.shape}")
    rot = np.ascontiguousarray(r, dtype=np.float64)
    if not np.isfinite(rot).all():
        raise ValueError(f"{allowed}, got {rot.tolist()}")
    off = float(np.abs(rot.T @ rot - _IDENTITY).max())
    if not off <= ORTHONORMAL_TOL:
        raise ValueError(
            f"rot_wc must be a rotation matrix (orthonormal within {ORTHONORMAL_TOL:g}, "
            f"determinant +1), got one {off:.3g} from orthonormal: {rot.tolist()}"
        )
    det = float(np.linalg.det(rot))
    if det < 0.0:
        raise ValueError(
            f"rot_wc must be a rotation matrix (orthonormal within {ORTHONORMAL_TOL:g}, "
            f"determinant +1), got a reflection, determinant {det:.3g}: {rot.tolist()}"
        )
    return point, rot


def _check_rays(rays: object) -> np.ndarray:
    allowed = "an (N, 3) array of numbers (camera frame, forward component 1)"
    a = np.asarray(rays)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"rays must be {allowed}, got {a.dtype} values {rays!r:.200}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"rays must be {allowed}, got shape {a.shape}")
    a = np.ascontiguousarray(a, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
    if bad.size:
        raise ValueError(f"rays must be finite, got row {bad[0]} {a[bad[0]].tolist()}")
    off = np.flatnonzero(a[:, 0] != 1.0)
    if off.size:
        raise ValueError(
            f"rays must have forward component 1, got {float(a[off[0], 0])!r} (row {off[0]})"
        )
    return a


def _check_range(near: object, reach: object) -> tuple[float, float]:
    lo = positive_number("near", near)
    if not is_real(reach) or math.isnan(_as_float("reach", reach)):
        raise ValueError(f"reach must be a number above near (m) or inf, got {reach!r}")
    hi = float(reach)  # type: ignore[arg-type]
    if not lo < hi:
        raise ValueError(f"need 0 < near < reach, got near={near!r} reach={reach!r}")
    return lo, hi


def cast_depth(
    scene: Primitives, eye: np.ndarray, rot_wc: np.ndarray, rays: np.ndarray, near: float,
    reach: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Depth along the optical axis of every ray and what it met.

    Returns:
        ``(depth, solid)``: (N,) depths (inf where no surface lies beyond ``near``) and (N,)
        the scene row each ray met, ``GROUND`` for the ground plane, ``NOTHING`` for none.

    Args:
        scene: The solids and the ground.
        eye: (3,) optical centre, m.
        rot_wc: (3, 3) camera-to-world rotation (x along the optical axis): orthonormal
            within ``ORTHONORMAL_TOL``, determinant +1.
        rays: (N, 3) finite rays in the camera frame, forward component exactly 1 (the
            frustum cull reads the others as slopes).
        near: Near clipping plane, m (depth along the axis): a finite number above 0.
        reach: Longest range along any ray that matters, m: farther solids are skipped.
            Above ``near``; ``inf`` skips none.

    Raises:
        ValueError: Any argument outside what is allowed above, naming it and the value.
    """
    eye, rot = check_camera_pose(eye, rot_wc)
    lo, hi = _check_range(near, reach)
    return _cast(scene, eye, rot, _check_rays(rays), lo, hi)


def _cast(
    scene: Primitives, eye: np.ndarray, rot: np.ndarray, rays: np.ndarray, near: float,
    reach: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """``cast_depth`` on arguments already checked (a camera's own pose and rays)."""
    depth = np.empty(rays.shape[0])
    solid = np.empty(rays.shape[0], dtype=np.int64)
    _cast_kernel(
        eye, rot, rays, scene.kinds,
        scene.centers, scene.rotations, scene.dims, in_range(scene, eye, reach, rot, rays),
        scene.ground, float(near), depth, solid,
    )  # fmt: skip
    return depth, solid
