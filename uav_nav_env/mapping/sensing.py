"""One capture of a sensor rig straight into a map: the fused cast-and-insert path.

``SensorRig.capture`` followed by ``OccupancyMap.insert`` of each cloud builds, per camera, a
point cloud object, its arrays and a frustum cull in NumPy before the map sees a ray. For a
rig of six small cameras that per-camera work costs more than the casts. ``sense_into`` does
the same capture in one compiled call when it can (depth by exact casts, the default octree
backend): per camera, the frustum cull, the cast, the depths' hit rules and noise, the end
points and the scan's insertion, one scan per camera as before, with no Python object in
between. The map ends up bit for bit as the clouds would leave it: the same rays, the same
arithmetic, the same noise draws in the same order (``tests/test_fused_sensing.py``).

Anything else (the renderer's depth, the ``octomap`` backend) takes the general path, the
clouds inserted one by one, so ``sense_into`` is the one call for every combination.
"""

from __future__ import annotations

import math
import threading
import weakref
from collections.abc import Sequence

import numpy as np

from uav_nav_env._jit import kernel
from uav_nav_env.geometry.primitives import Primitives
from uav_nav_env.geometry.rotations import quat_to_rotation_matrix
from uav_nav_env.mapping.base import InsertStats, OccupancyMap
from uav_nav_env.mapping.octree import (
    _M_SCAN,
    _M_STOP_AT,
    _M_STOP_PASS,
    _N_STATS,
    _ST_FREE,
    _ST_HITS,
    _ST_NONFINITE,
    _ST_OCC,
    _ST_OUTSIDE,
    _ST_SKIPPED,
    OctreeMap,
    _insert_kernel,
    _propagate_touched,
)
from uav_nav_env.sensors.depth_camera import (
    DepthCamera,
    DepthRenderer,
    _end_points,
    _exact_depths,
    _rng_message,
    check_pose,
    depth_method,
)
from uav_nav_env.sensors.raycast import _candidates, _cast_kernel
from uav_nav_env.sensors.rig import SensorRig

__all__ = ["sense_into"]


def sense_into(
    occupancy: OccupancyMap, rig: SensorRig, world: DepthRenderer, position: Sequence[float],
    orientation: Sequence[float], exclude: Sequence[int] = (),
    rng: np.random.Generator | None = None, method: str = "auto",
) -> list[InsertStats]:  # fmt: skip
    """Capture with every camera of ``rig`` and insert each camera's scan into ``occupancy``.

    The same as ``[occupancy.insert(c) for c in rig.capture(world, position, orientation,
    exclude, rng, method)]``, and as fast as one compiled call when the depths are cast and
    the map is an ``OctreeMap``.

    Threads: one rig may sense in several threads at once (the fused call releases the GIL),
    each thread into its own map, with its own ``rng``: each thread keeps its own scratch
    buffers per rig, so the maps come out as the same captures made one after another would
    leave them. One map must not be written by two threads at once.

    Returns:
        One ``InsertStats`` per camera, in the rig's order.

    Raises:
        ValueError: ``occupancy`` is not an ``OccupancyMap``, ``rig`` not a ``SensorRig``
            (``SensorRig("front")`` builds a preset), ``rng`` neither ``None`` nor a numpy
            ``Generator``, a position that is not 3 finite numbers or an orientation that is
            not a non-zero quaternion (``DepthCamera.capture``'s checks), naming it.
    """
    if not isinstance(occupancy, OccupancyMap):
        raise ValueError(f"occupancy must be an OccupancyMap, got {occupancy!r:.200}")
    if not isinstance(rig, SensorRig):
        raise ValueError(
            f"rig must be a SensorRig, got {rig!r:.200} (SensorRig(name) builds a preset)"
        )
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise ValueError(_rng_message(rng))
    check_pose(position, orientation)
    if isinstance(occupancy, OctreeMap) and depth_method(world, method) == "raycast":
        scene = world.primitives(exclude)  # type: ignore[attr-defined]
        return _fused(occupancy, rig, scene, position, orientation, rng)
    clouds = rig.capture(world, position, orientation, exclude, rng, method)
    return [occupancy.insert(cloud) for cloud in clouds]


class _RigArrays:
    """A rig's cameras as flat arrays for the fused kernel (built once per rig, kept on it).

    The arrays here are only read; the kernel's scratch buffers are each thread's own
    (``scratch``).
    """

    def __init__(self, rig: SensorRig) -> None:
        cams = rig.cameras
        sizes = [c.config.num_pixels for c in cams]
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.rays = np.ascontiguousarray(np.concatenate([c._rays for c in cams]))
        self.ray_norm = np.ascontiguousarray(np.concatenate([c._ray_norm for c in cams]))
        # Per camera: near plane, maximum range, noise terms, and the frustum's slopes (the
        # largest lateral and vertical ray component, forward component 1) for the cull.
        self.params = np.array([_camera_params(c) for c in cams])
        self.noisy = [c.config.noise_std > 0 or c.config.noise_quadratic > 0 for c in cams]
        self.any_noisy = any(self.noisy)
        # What the cull must look at around the carrier: every camera's range from its eye.
        self.reach = max(
            float(np.linalg.norm(c.config.mount_position)) + c.config.max_range for c in cams
        )
        self._local = threading.local()

    def scratch(self) -> _Scratch:
        """The calling thread's scratch buffers for this rig (made on its first capture)."""
        try:
            return self._local.scratch
        except AttributeError:
            scratch = self._local.scratch = _Scratch(int(self.offsets[-1]), len(self.noisy))
            return scratch


class _Scratch:
    """What the fused kernel writes during one capture: one set per rig and thread."""

    def __init__(self, n: int, cameras: int) -> None:
        self.depth = np.empty(n)
        self.solid = np.empty(n, dtype=np.int64)
        self.is_hit = np.empty(n, dtype=np.bool_)
        self.points = np.empty((n, 3))
        self.hit = np.empty(n, dtype=np.bool_)
        self.ends = np.empty((n, 3), dtype=np.float32)
        self.stats = np.zeros((cameras, _N_STATS), dtype=np.int64)


def _camera_params(camera: DepthCamera) -> tuple[float, ...]:
    cfg, rays = camera.config, camera._rays
    lateral, vertical = float(np.max(np.abs(rays[:, 1]))), float(np.max(np.abs(rays[:, 2])))
    return (cfg.min_range, cfg.max_range, cfg.noise_std, cfg.noise_quadratic, lateral, vertical)


_RIG_ARRAYS: weakref.WeakKeyDictionary[SensorRig, _RigArrays] = weakref.WeakKeyDictionary()
"""Each rig's flat arrays, for as long as the rig lives; each thread's scratch buffers hang
on them (``_RigArrays.scratch``), so captures with one rig may run in several threads."""


def _rig_arrays(rig: SensorRig) -> _RigArrays:
    arrays = _RIG_ARRAYS.get(rig)
    if arrays is None:
        arrays = _RIG_ARRAYS[rig] = _RigArrays(rig)
    return arrays


def _fused(
    occupancy: OctreeMap, rig: SensorRig, scene: Primitives, position: Sequence[float],
    orientation: Sequence[float], rng: np.random.Generator | None,
) -> list[InsertStats]:  # fmt: skip
    a = _rig_arrays(rig)
    b = a.scratch()
    cams = rig.cameras
    k = len(cams)
    # Each camera's pose exactly as DepthCamera.pose computes it, so the rays are the same.
    rot_wb = quat_to_rotation_matrix(orientation)
    p = np.asarray(position, dtype=np.float64)
    eyes = np.empty((k, 3))
    rots = np.empty((k, 3, 3))
    for i, camera in enumerate(cams):
        eyes[i] = p + rot_wb @ camera._mount
        rots[i] = rot_wb @ camera._rot_bc
    # The noise draws in the cameras' order, as their captures draw them one after another.
    noise = np.zeros(0)
    if a.any_noisy:
        noise = np.zeros(int(a.offsets[-1]))
        for i, camera in enumerate(cams):
            if a.noisy[i]:
                noise[a.offsets[i] : a.offsets[i + 1]] = camera._noise(rng)
    rows = _candidates(scene, p, a.reach)
    if rows is None:
        rows = np.arange(len(scene), dtype=np.int64)
    chosen = np.empty(len(rows), dtype=np.int64)
    b.stats.fill(0)
    first, resume_pass, resume_at = 0, 0, 0
    m = occupancy
    l_hit, l_miss, l_min, l_max, l_occ = m._consts
    while True:
        stop = _fused_kernel(
            eyes, rots, a.rays, a.ray_norm, a.offsets, a.params, noise, a.any_noisy,
            scene.kinds, scene.centers, scene.rotations, scene.dims, scene.radii, rows,
            scene.ground, chosen, b.depth, b.solid, b.is_hit, b.points, b.hit, b.ends,
            m.resolution, m.key_lo, m._table, m._owner, m._stamp, m._leaves, m._bcounts,
            m._seen, m._touched, m._meta, l_hit, l_miss, l_min, l_max, l_occ, m._dims,
            m._bdims, m._counts, m._offsets, b.stats, first, resume_pass, resume_at,
        )  # fmt: skip
        if stop < 0:
            break
        # Out of bricks in camera ``stop``'s scan: grow the pool, resume that scan where it
        # stopped (its cloud is still in the buffers), then go on with the next cameras.
        first = stop
        resume_pass, resume_at = int(m._meta[_M_STOP_PASS]), int(m._meta[_M_STOP_AT])
        try:
            m._grow_pool()
        except MemoryError:
            m._propagate()
            m.scans += stop  # the scans before it are complete
            raise
    m.scans += k
    m.skipped_runs += int(b.stats[:k, _ST_SKIPPED].sum())
    return [
        InsertStats(
            rays=int(a.offsets[i + 1] - a.offsets[i]),
            hits=int(b.stats[i, _ST_HITS]),
            occupied_updates=int(b.stats[i, _ST_OCC]),
            free_updates=int(b.stats[i, _ST_FREE]),
            dropped_nonfinite=int(b.stats[i, _ST_NONFINITE]),
            out_of_arena=int(b.stats[i, _ST_OUTSIDE]),
        )
        for i in range(k)
    ]


@kernel
def _fused_kernel(
    eyes: np.ndarray, rots: np.ndarray, rays: np.ndarray, ray_norm: np.ndarray,
    offsets: np.ndarray, params: np.ndarray, noise: np.ndarray, noisy: bool, kinds: np.ndarray,
    centers: np.ndarray, rotations: np.ndarray, dims: np.ndarray, radii: np.ndarray,
    rows: np.ndarray, ground: bool, chosen: np.ndarray, depth: np.ndarray, solid: np.ndarray,
    is_hit: np.ndarray, points: np.ndarray, hit: np.ndarray, ends: np.ndarray, res: float,
    key_lo: np.ndarray, table: np.ndarray, owner: np.ndarray, stamp: np.ndarray,
    leaves: np.ndarray, bcounts: np.ndarray, seen: np.ndarray, touched: np.ndarray,
    meta: np.ndarray, l_hit: np.float32, l_miss: np.float32, l_min: np.float32,
    l_max: np.float32, l_occ: np.float32, mdims: np.ndarray, bdims: np.ndarray,
    counts: np.ndarray, level_offsets: np.ndarray, stats: np.ndarray, first: int,
    resume_pass: int, resume_at: int,
) -> int:  # fmt: skip
    """Cast and insert cameras ``first`` on; the camera whose scan ran out of bricks, or -1.

    With ``resume_pass`` non-zero, camera ``first``'s cloud is already in the buffers and
    its scan resumes at ``resume_at`` of that pass (see ``_insert_kernel``).
    """
    empty_noise = noise[:0]
    for c in range(first, eyes.shape[0]):
        lo, hi = offsets[c], offsets[c + 1]
        near, max_range = params[c, 0], params[c, 1]
        eye, rot = eyes[c], rots[c]
        start_pass, start_at = 1, 0
        if c == first and resume_pass != 0:
            start_pass, start_at = resume_pass, resume_at
        else:
            # The cull of raycast.in_range: a solid whose bounding sphere comes within the
            # range and meets the frustum of the camera's rays.
            m = 0
            for q in rows:
                r = radii[q]
                rx, ry, rz = centers[q, 0] - eye[0], centers[q, 1] - eye[1], centers[q, 2] - eye[2]
                if math.sqrt(rx * rx + ry * ry + rz * rz) - r > max_range:
                    continue
                x = rx * rot[0, 0] + ry * rot[1, 0] + rz * rot[2, 0]
                if x < -r:
                    continue
                keep = True
                for axis in range(1, 3):
                    slope = params[c, 3 + axis]
                    lateral = rx * rot[0, axis] + ry * rot[1, axis] + rz * rot[2, axis]
                    if (abs(lateral) - slope * x) / math.sqrt(1.0 + slope * slope) > r:
                        keep = False
                if keep:
                    chosen[m] = q
                    m += 1
            _cast_kernel(
                eye, rot, rays[lo:hi], kinds, centers, rotations, dims, chosen[:m], ground,
                near, depth[lo:hi], solid[lo:hi],
            )  # fmt: skip
            _exact_depths(
                depth[lo:hi], ray_norm[lo:hi], near, max_range, max_range, depth[lo:hi],
                is_hit[lo:hi],
            )  # fmt: skip
            _end_points(
                depth[lo:hi], is_hit[lo:hi], rays[lo:hi], ray_norm[lo:hi], rot, eye, near,
                max_range, noise[lo:hi] if noisy else empty_noise, params[c, 2], params[c, 3],
                points[lo:hi], hit[lo:hi],
            )  # fmt: skip
            meta[_M_SCAN] += 1
        _insert_kernel(
            eye, points[lo:hi], hit[lo:hi], max_range, res, key_lo, ends[lo:hi], table, owner,
            stamp, leaves, bcounts, seen, touched, meta, l_hit, l_miss, l_min, l_max, l_occ,
            mdims, bdims, stats[c], start_pass, start_at,
        )  # fmt: skip
        if meta[_M_STOP_PASS] != 0:
            return c
        _propagate_touched(touched, owner, bcounts, counts, level_offsets, mdims, bdims, meta)
    return -1
