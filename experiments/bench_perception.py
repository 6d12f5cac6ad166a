"""Benchmarks of the perception hot paths: the depth sensor and the occupancy map.

Both run in the world of boxes of ``experiments.mapping_scene`` along its 20-pose tour.

``sensor``
    * ``capture_ms``: one ``DepthCamera.capture`` of the default 64 x 48 camera, the carrier
      excluded, as the envs sense (``method="auto"``: the exact ray cast in these worlds of
      primitives).
    * ``cast_us``: the ``DepthCamera.cast`` share of it (cast plus depth-to-cloud, the
      world's solids read once).
    * ``capture_render_ms``: the same capture through PyBullet's tiny renderer
      (``method="render"``); ``render_ms``: its ``SimWorld.render_depth`` share;
      ``to_cloud_us``: its ``depth_to_cloud`` share.
    * ``rig_surround_ms``, ``rig_surround_render_ms``: one capture of the six-camera
      ``surround`` rig, cast and rendered.
    * ``rig_static_ms``, ``rig_static_render_ms``: one capture of the static-obstacle env's
      rig (six 25 x 25 faces to 5 m, ``surround_rig_for_map(0.2)``), cast and rendered (bodies
      beyond its reach hidden from the renders); ``rig_static_insert_ms``: its six clouds into
      a new 0.2 m map, per capture.
    * ``sense_front_ms``, ``sense_static_ms``: the front camera's capture into a new 0.1 m map
      and the static rig's into a new 0.2 m map along the tour, per capture, through
      ``sense_into`` (cast and insert fused, as the envs sense); ``sense_front_clouds_ms`` and
      ``sense_static_clouds_ms``: the same through the clouds (capture, then each inserted).

``mapping``
    Clouds from a 64 x 48 (3072 rays) or 128 x 96 (12288 rays) camera with an 8 m range.

    * ``insert_ms_<rays>_<res>``: one scan into the default backend, median over the tour's 20
      scans into a new map (the map fills as it goes); ``insert_ms_3072`` is the 0.1 m case.
    * ``insert_steps_3072``: the cell steps of a scan's free-space walks (3072 rays, 0.1 m;
      per ray the L1 distance of its end cell from the sensor's), mean over the tour;
      ``insert_cells_3072``: the distinct cells one scan updates (its free and occupied updates
      into a new map), mean; ``insert_ns_per_step_3072``: ``insert_ms_3072`` over the steps,
      the walk's cost per cell step; ``walk_only_ms_3072`` and ``walk_only_ns_per_step_3072``:
      the same scans' walks with no map at all (OctoMap's stepping and stopping rules only),
      the floor that a walk ray by ray, cell by cell, cannot go below.
    * ``insert_steady_ms_3072``: the same scans again into the full map.
    * ``octomap_insert_ms_<rays>_<res>``: the same with the ``octomap`` backend (first 5 scans).
    * ``label_us``, ``box_small_us`` (1 m cube), ``box_medium_us`` (2 x 2 x 1 m),
      ``box_large_us`` (8 x 8 x 3 m),
      ``box_clear_us`` (the early-exit yes/no test on the large box), ``window_us``
      (41 x 41 x 21 cells, level 0) and ``window_l1_us`` (21 x 21 x 11, level 1): one query
      on the full 0.1 m map, at points along the tour.
    * ``memory_mb_<res>``: storage of a new default-backend map of the scene's arena (its
      fixed tables and its first pool of bricks); ``memory_tour_mb_0.1``: the same after the
      tour's 20 scans (3072 rays, 0.1 m); ``octomap_memory_mb_0.1``: OctoMap's own figure
      after the tour.
    * ``parity_agreement`` and ``parity_occupied_agreement``: the fraction of cells labelled
      alike by both backends after the 20 scans (3072 rays, 0.1 m), among the cells either
      knows and among those either calls occupied.
    * ``big_arena_ms_per_scan``: a 200 x 200 x 30 m arena at 0.1 m (1.2 G cells), 150 scans of
      a 64 x 48 camera to 8 m taken every metre along a 150 m straight line, the camera's yaw
      sweeping +-45 deg, into a new default-backend map: the median scan, the bricks' first
      allocation included. The clouds are cast with NumPy against the ground and a few
      hundred pillars (``big_arena_clouds``), before the timing. Each repeat runs in a fresh
      process; ``big_arena_peak_rss_mb`` is that whole process's peak resident memory (the
      interpreter, NumPy, the compiled kernels, the clouds and the map: Linux's ``VmHWM``,
      not ``getrusage``'s ``ru_maxrss``, which also counts the image of the process the child
      was started from), and ``big_arena_memory_mb`` the map's own ``memory_bytes`` after the
      150 scans.
"""

from __future__ import annotations

import json
import math
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from functools import partial

import numpy as np

from experiments.bench_common import Metric, time_call
from experiments.mapping_scene import box_world, scan_tour, tour_poses
from uav_nav_env._jit import kernel
from uav_nav_env.geometry import AABB
from uav_nav_env.mapping import OccupancyMap, make_map
from uav_nav_env.mapping.compare import compare_maps
from uav_nav_env.mapping.octree import _axis_setup, _ray_step
from uav_nav_env.mapping.sensing import sense_into
from uav_nav_env.sensors import (
    DepthCamera,
    DepthCameraConfig,
    PointCloud,
    SensorRig,
    surround_rig_for_map,
)
from uav_nav_env.vehicle import FIREFLY

__all__ = [
    "BIG_ARENA",
    "bench_mapping",
    "bench_sensor",
    "big_arena_clouds",
    "walk_ends",
    "walk_only",
]

RANGE = 8.0
"""Maximum range of the benchmark's clouds, m."""

CAMERAS = {3072: (64, 48), 12288: (128, 96)}
RESOLUTIONS = (0.05, 0.1, 0.2)
QUERY_CALLS = 200
OCTOMAP_SCANS = 5
BIG_ARENA = ((0.0, 0.0, 0.0), (200.0, 200.0, 30.0))
"""The large arena of the ``big_arena_*`` figures, m."""
BIG_ARENA_SCANS = 150


def bench_sensor(repeats: int) -> list[Metric]:
    """Time the depth camera and the surround rig in the world of boxes."""
    capture = Metric("capture_ms", "ms", "DepthCamera.capture, 64 x 48, as the envs sense (cast)")
    cast = Metric("cast_us", "us", "DepthCamera.cast, 64 x 48, plus the world's solids")
    capture_render = Metric("capture_render_ms", "ms", "the same capture, rendered")
    render = Metric("render_ms", "ms", "SimWorld.render_depth, 64 x 48")
    convert = Metric("to_cloud_us", "us", "DepthCamera.depth_to_cloud, 64 x 48")
    rig_ms = Metric("rig_surround_ms", "ms", "SensorRig('surround').capture, 6 x 48 x 48, cast")
    rig_render = Metric("rig_surround_render_ms", "ms", "the same, rendered")
    static_ms = Metric("rig_static_ms", "ms", "static env's rig capture, 6 x 25 x 25 to 5 m, cast")
    static_render = Metric("rig_static_render_ms", "ms", "the same, rendered (far bodies hidden)")
    static_map_ms = Metric(
        "rig_static_insert_ms", "ms", "its six clouds into a 0.2 m map (octree backend)"
    )
    sense = {
        (rig, path): Metric(
            f"sense_{rig}{'' if path == 'fused' else '_clouds'}_ms", "ms",
            f"the {rig} rig's capture into a new map, "
            + ("sense_into (fused)" if path == "fused" else "capture, then each cloud inserted"),
        )
        for rig in ("front", "static")
        for path in ("fused", "clouds")
    }  # fmt: skip
    scene = box_world()
    try:
        world = scene.world
        poses = tour_poses(20)
        uav = world.add_multirotor(FIREFLY, poses[0][0])
        cam = DepthCamera()
        rig = SensorRig("surround")
        static_rig = SensorRig(surround_rig_for_map(0.2))
        static_clouds = [static_rig.capture(world, p, q, exclude=(uav,)) for p, q in poses]
        # The render and the conversion of each pose of the tour, as the captures make them.
        frames = [cam.matrices(p, q) for p, q in poses]
        eyes = [cam.pose(p, q) for p, q in poses]
        buffers = [world.render_depth(view, proj, 64, 48, (uav,)) for view, proj in frames]

        def run_capture(method: str = "auto") -> None:
            for p, q in poses:
                cam.capture(world, p, q, exclude=(uav,), method=method)

        def run_cast() -> None:
            for p, q in poses:
                cam.cast(world.primitives((uav,)), p, q)

        def run_render() -> None:
            for view, proj in frames:
                world.render_depth(view, proj, 64, 48, (uav,))

        def run_convert() -> None:
            for buffer, (eye, rot) in zip(buffers, eyes, strict=True):
                cam.depth_to_cloud(buffer, eye, rot)

        def run_rig(method: str = "auto") -> None:
            for p, q in poses:
                rig.capture(world, p, q, exclude=(uav,), method=method)

        def run_static_rig(method: str = "auto") -> None:
            for p, q in poses:
                static_rig.capture(world, p, q, exclude=(uav,), method=method)

        def run_static_insert() -> None:
            occupancy = make_map(scene.arena, 0.2)
            for clouds in static_clouds:
                for cloud in clouds:
                    occupancy.insert(cloud)

        front_rig = SensorRig("front")
        sense_setup = {"front": (front_rig, 0.1), "static": (static_rig, 0.2)}

        def run_sense(rig_name: str, path: str) -> None:
            chosen, res = sense_setup[rig_name]
            occupancy = make_map(scene.arena, res)
            for p, q in poses:
                if path == "fused":
                    sense_into(occupancy, chosen, world, p, q, exclude=(uav,))
                else:
                    for cloud in chosen.capture(world, p, q, exclude=(uav,)):
                        occupancy.insert(cloud)

        run_capture()
        run_sense("front", "fused")  # load the fused kernel
        n = len(poses)
        for _ in range(repeats):
            capture.samples.append(time_call(run_capture) / n * 1e3)
            cast.samples.append(time_call(run_cast) / n * 1e6)
            capture_render.samples.append(time_call(lambda: run_capture("render")) / n * 1e3)
            render.samples.append(time_call(run_render) / n * 1e3)
            convert.samples.append(time_call(run_convert) / n * 1e6)
            rig_ms.samples.append(time_call(run_rig) / n * 1e3)
            rig_render.samples.append(time_call(lambda: run_rig("render")) / n * 1e3)
            static_ms.samples.append(time_call(run_static_rig) / n * 1e3)
            static_render.samples.append(time_call(lambda: run_static_rig("render")) / n * 1e3)
            static_map_ms.samples.append(time_call(run_static_insert) / n * 1e3)
            for (rig_name, path), metric in sense.items():
                metric.samples.append(time_call(partial(run_sense, rig_name, path)) / n * 1e3)
    finally:
        scene.world.close()
    return [
        capture, cast, capture_render, render, convert, rig_ms, rig_render, static_ms,
        static_render, static_map_ms, *sense.values(),
    ]  # fmt: skip


def _insert_times(m: OccupancyMap, clouds: list[PointCloud]) -> list[float]:
    times = []
    for cloud in clouds:
        t0 = time.perf_counter()
        m.insert(cloud)
        times.append(time.perf_counter() - t0)
    return times


def _per_call_us(fn: Callable[[int], object], calls: int) -> float:
    def run() -> None:
        for n in range(calls):
            fn(n)

    return time_call(run) / calls * 1e6


def bench_mapping(repeats: int) -> list[Metric]:
    """Time scan insertion and queries of both backends; measure memory and parity."""
    scene = box_world()
    try:
        clouds = {
            rays: scan_tour(scene, 20, DepthCameraConfig(width=w, height=h, max_range=RANGE))
            for rays, (w, h) in CAMERAS.items()
        }
    finally:
        scene.world.close()
    arena = scene.arena
    metrics: list[Metric] = []
    make_map(arena, 0.2).insert(clouds[3072][0])  # compile or load the kernels
    for rays in CAMERAS:
        for res in RESOLUTIONS:
            name = "insert_ms_3072" if (rays, res) == (3072, 0.1) else f"insert_ms_{rays}_{res}"
            metric = Metric(name, "ms", f"octree insert, {rays} rays, {res} m, new map")
            for _ in range(repeats):
                m = make_map(arena, res)
                metric.samples.append(float(np.median(_insert_times(m, clouds[rays]))) * 1e3)
            metrics.append(metric)
    insert = next(m for m in metrics if m.name == "insert_ms_3072")
    metrics += _walk_figures(arena, clouds[3072], insert, repeats)
    steady = Metric("insert_steady_ms_3072", "ms", "octree insert, 3072 rays, 0.1 m, full map")
    full = make_map(arena, 0.1)
    _insert_times(full, clouds[3072])
    for _ in range(repeats):
        steady.samples.append(float(np.median(_insert_times(full, clouds[3072]))) * 1e3)
    metrics.append(steady)
    for rays in CAMERAS:
        for res in RESOLUTIONS:
            metric = Metric(
                f"octomap_insert_ms_{rays}_{res}", "ms", f"octomap insert, {rays} rays, {res} m"
            )
            for _ in range(repeats):
                m = make_map(arena, res, backend="octomap")
                times = _insert_times(m, clouds[rays][:OCTOMAP_SCANS])
                metric.samples.append(float(np.median(times)) * 1e3)
            metrics.append(metric)
    metrics += _bench_queries(full, repeats)
    for res in RESOLUTIONS:
        mem = Metric(f"memory_mb_{res}", "MB", f"octree storage, scene arena at {res} m")
        mem.samples = [make_map(arena, res).memory_bytes() / 1e6] * repeats
        metrics.append(mem)
    ref = make_map(arena, 0.1, backend="octomap")
    _insert_times(ref, clouds[3072])
    ours = make_map(arena, 0.1)
    _insert_times(ours, clouds[3072])
    octo_mem = Metric("octomap_memory_mb_0.1", "MB", "OctoMap's memoryUsage after the tour")
    octo_mem.samples = [ref.memory_bytes() / 1e6] * repeats
    agreement = compare_maps(ours, ref)
    parity = Metric("parity_agreement", "fraction", "same label, cells either backend knows")
    parity.samples = [agreement.agreement] * repeats
    parity_occ = Metric(
        "parity_occupied_agreement", "fraction", "same label, cells either calls occupied"
    )
    parity_occ.samples = [agreement.occupied_agreement] * repeats
    tour_mem = Metric("memory_tour_mb_0.1", "MB", "octree storage after the tour, 0.1 m")
    tour_mem.samples = [ours.memory_bytes() / 1e6] * repeats
    return [*metrics, tour_mem, octo_mem, parity, parity_occ, *_bench_big_arena(repeats)]


def _walk_steps(cloud: PointCloud, resolution: float, region: AABB) -> int:
    """The cell steps of a scan's free-space walks: per ray, its cells apart along each axis.

    A walk moves one cell along one axis per step, so a ray from cell ``o`` to cell ``e``
    takes ``|e - o|`` (the L1 distance of their indices) steps; a point beyond the range is
    cut to it first, and a ray where it leaves the map's ``region``, as the map cuts it.
    """
    keys = np.floor(walk_ends(cloud, region).astype(np.float64) / resolution)
    return int(np.abs(keys - np.floor(np.asarray(cloud.origin) / resolution)).sum())


@kernel
def walk_only(origin: np.ndarray, ends: np.ndarray, res: float) -> int:
    """The free-space walks of a scan with no map: OctoMap's computeRayKeys stepping only.

    The map's own axis set-up and stopping rules (the end cell, the ray's length), no cell
    read or written; the keys are summed so that no step can be left out. Returns the sum.
    """
    inv = 1.0 / res
    half = np.float32(0.5 * res)
    ox, oy, oz = np.float32(origin[0]), np.float32(origin[1]), np.float32(origin[2])
    total = 0
    for p in range(ends.shape[0]):
        ex, ey, ez = ends[p, 0], ends[p, 1], ends[p, 2]
        dx, dy, dz = ex - ox, ey - oy, ez - oz
        length = np.float32(math.sqrt(dx * dx + dy * dy + dz * dz))
        i, j, k = math.floor(inv * ox), math.floor(inv * oy), math.floor(inv * oz)
        ei, ej, ek = math.floor(inv * ex), math.floor(inv * ey), math.floor(inv * ez)
        if i == ei and j == ej and k == ek:
            continue
        s0, tm0, td0 = _axis_setup(i, ox, dx / length, res, half)
        s1, tm1, td1 = _axis_setup(j, oy, dy / length, res, half)
        s2, tm2, td2 = _axis_setup(k, oz, dz / length, res, half)
        budget = abs(ei - i) + abs(ej - j) + abs(ek - k) + 3
        while True:
            total += i + j + k
            budget -= 1
            if budget <= 0:
                break
            i, j, k, tm0, tm1, tm2 = _ray_step(
                i, j, k, tm0, tm1, tm2, s0, s1, s2, td0, td1, td2
            )  # fmt: skip
            if (i == ei and j == ej and k == ek) or min(tm0, tm1, tm2) > length:
                break
    return total


def walk_ends(cloud: PointCloud, region: AABB | None = None) -> np.ndarray:
    """A cloud's free-ray ends as the map takes them: float32, cut to the range.

    With ``region`` (a map's ``mapped_bounds``, the sensor inside it), each ray is cut where
    it leaves the region too, as the map's walk stops there (to within the one cell of the
    boundary itself).
    """
    origin = np.asarray(cloud.origin, dtype=np.float64)
    points = np.asarray(cloud.points, dtype=np.float64)
    d = points - origin
    length = np.linalg.norm(d, axis=1)
    far = length > cloud.max_range
    points = points.copy()
    points[far] = origin + d[far] / length[far, None] * cloud.max_range
    if region is not None:
        lo, hi = np.asarray(region.lo, dtype=np.float64), np.asarray(region.hi, dtype=np.float64)
        if not np.all((lo <= origin) & (origin < hi)):
            raise ValueError(f"the sensor at {origin.tolist()} is outside the region {region}")
        d = points - origin
        with np.errstate(divide="ignore", invalid="ignore"):
            exit_at = np.where(d > 0, (hi - origin) / d, np.where(d < 0, (lo - origin) / d, np.inf))
        points = origin + d * np.minimum(1.0, exit_at.min(axis=1))[:, None]
    return np.ascontiguousarray(points, dtype=np.float32)


def _walk_figures(
    arena: AABB, clouds: list[PointCloud], insert: Metric, repeats: int
) -> list[Metric]:
    """What a scan of ``insert`` (3072 rays, 0.1 m) walks, and its cost per step."""
    steps = Metric("insert_steps_3072", "steps", "cell steps of a scan's walks, mean of the tour")
    distinct = Metric(
        "insert_cells_3072", "cells", "distinct cells a scan updates (into a new map), mean"
    )
    per_step = Metric("insert_ns_per_step_3072", "ns", "insert_ms_3072 over insert_steps_3072")
    walk = Metric("walk_only_ms_3072", "ms", "the same scans' walks with no map, median scan")
    walk_step = Metric("walk_only_ns_per_step_3072", "ns", "walk_only_ms_3072 over the steps")
    # Each ray cut where it leaves the map's region, as the map's walk stops there.
    region = make_map(arena, 0.1).mapped_bounds
    mean_steps = float(np.mean([_walk_steps(c, 0.1, region) for c in clouds]))
    scans = [(np.asarray(c.origin, dtype=np.float64), walk_ends(c, region)) for c in clouds]
    walk_only(*scans[0], 0.1)  # compile or load
    for _ in range(repeats):
        times = []
        for origin, ends in scans:
            t0 = time.perf_counter()
            walk_only(origin, ends, 0.1)
            times.append(time.perf_counter() - t0)
        walk.samples.append(float(np.median(times)) * 1e3)
        walk_step.samples.append(walk.samples[-1] * 1e6 / mean_steps)
    updated = []
    for cloud in clouds:
        stats = make_map(arena, 0.1).insert(cloud)
        updated.append(stats.free_updates + stats.occupied_updates)
    steps.samples = [mean_steps] * repeats
    distinct.samples = [float(np.mean(updated))] * repeats
    per_step.samples = [ms * 1e6 / mean_steps for ms in insert.samples]
    return [steps, distinct, per_step, walk, walk_step]


def big_arena_clouds(scans: int = BIG_ARENA_SCANS, seed: int = 0) -> list[PointCloud]:
    """Clouds of a 64 x 48 camera (90 deg across, 8 m) every metre along a straight line.

    The line runs 150 m through the middle of ``BIG_ARENA`` at 2 m up, the camera's yaw
    sweeping +-45 deg about it. The world is the ground (z = 0.03 m, off the cell grid) and
    400 pillars 0.4-2 m wide and 1-12 m tall at random places; each pixel's ray is cast
    against them exactly, and a ray that meets nothing within range is a no-return.
    """
    rng = np.random.default_rng(seed)
    centers = np.column_stack([rng.uniform(5.0, 195.0, 400), rng.uniform(85.0, 115.0, 400)])
    half = rng.uniform(0.2, 1.0, size=(400, 2))
    heights = rng.uniform(1.0, 12.0, 400)
    box_lo = np.column_stack([centers - half, np.zeros(400)])
    box_hi = np.column_stack([centers + half, heights])
    w, h = CAMERAS[3072]
    tan_h = math.tan(math.radians(45.0))
    u = (np.arange(w) + 0.5) / w * 2.0 - 1.0
    v = (np.arange(h) + 0.5) / h * 2.0 - 1.0
    uu, vv = np.meshgrid(u * tan_h, v * tan_h * h / w)
    camera = np.column_stack([np.ones(w * h), -uu.ravel(), -vv.ravel()])  # forward, left, up
    camera /= np.linalg.norm(camera, axis=1)[:, None]
    clouds = []
    for n in range(scans):
        origin = np.array([25.0 + 150.0 * n / max(scans - 1, 1), 100.0, 2.0])
        yaw = math.radians(45.0) * math.sin(n * 0.21)
        c, s = math.cos(yaw), math.sin(yaw)
        rays = camera @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        t = np.full(len(rays), np.inf)
        down = rays[:, 2] < 0.0
        t[down] = (0.03 - origin[2]) / rays[down, 2]
        near = np.all(np.abs(centers - origin[:2]) < RANGE + 2.0, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / rays
            for lo, hi in zip(box_lo[near], box_hi[near], strict=True):
                t0, t1 = (lo - origin) * inv, (hi - origin) * inv
                enter = np.nanmax(np.minimum(t0, t1), axis=1)
                leave = np.nanmin(np.maximum(t0, t1), axis=1)
                hit = (enter <= leave) & (enter > 0.0)
                t = np.where(hit & (enter < t), enter, t)
        hit = t <= RANGE
        points = origin + rays * np.where(hit, t, RANGE)[:, None]
        clouds.append(PointCloud(origin, points, hit, RANGE))
    return clouds


def _peak_rss_kib() -> int:
    """This process image's peak resident memory, KiB."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:  # not Linux: getrusage (KiB on Linux, bytes on macOS)
        pass
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def _big_arena_run(scans: int) -> None:
    """The big-arena figures of one repeat, in this (fresh) process; printed as JSON."""
    clouds = big_arena_clouds(scans)
    make_map(((0.0, 0.0, 0.0), (1.0, 1.0, 1.0)), 0.1).insert(clouds[0])  # load the kernels
    m = make_map(BIG_ARENA, 0.1)
    times = []
    for cloud in clouds:
        t0 = time.perf_counter()
        m.insert(cloud)
        times.append(time.perf_counter() - t0)
    peak_kib = _peak_rss_kib()
    print(json.dumps({"ms": float(np.median(times)) * 1e3, "peak_mb": peak_kib * 1024 / 1e6,
                      "memory_mb": m.memory_bytes() / 1e6}))  # fmt: skip


def _bench_big_arena(repeats: int) -> list[Metric]:
    """The big-arena scans, each repeat in a fresh process so that nothing else counts."""
    per_scan = Metric(
        "big_arena_ms_per_scan", "ms", "200 x 200 x 30 m at 0.1 m, 150 scans of 3072 rays, median"
    )
    peak = Metric("big_arena_peak_rss_mb", "MB", "that process's peak resident memory")
    storage = Metric("big_arena_memory_mb", "MB", "the map's memory_bytes after the 150 scans")
    code = (
        "from experiments.bench_perception import _big_arena_run; "
        f"_big_arena_run({BIG_ARENA_SCANS})"
    )
    for _ in range(repeats):
        done = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=600
        )
        figures = json.loads(done.stdout.strip().splitlines()[-1])
        per_scan.samples.append(figures["ms"])
        peak.samples.append(figures["peak_mb"])
        storage.samples.append(figures["memory_mb"])
    return [per_scan, peak, storage]


def _bench_queries(m: OccupancyMap, repeats: int) -> list[Metric]:
    """Query costs on a full map at points along the tour."""
    points = [np.asarray(p) for p, _ in tour_poses(20)]
    k = len(points)
    queries: dict[str, tuple[str, Callable[[int], object]]] = {
        "label_us": ("label_at, one point", lambda n: m.label_at(points[n % k])),
        "box_small_us": (
            "classify_box, 1 m cube",
            lambda n: m.classify_box(points[n % k] - 0.5, points[n % k] + 0.5),
        ),
        "box_medium_us": (
            "classify_box, 2 x 2 x 1 m",
            lambda n: m.classify_box(points[n % k] - (1, 1, 0.5), points[n % k] + (1, 1, 0.5)),
        ),
        "box_large_us": (
            "classify_box, 8 x 8 x 3 m",
            lambda n: m.classify_box(points[n % k] - (4, 4, 1.5), points[n % k] + (4, 4, 1.5)),
        ),
        "box_clear_us": (
            "box_is_clear, 8 x 8 x 3 m",
            lambda n: m.box_is_clear(points[n % k] - (4, 4, 1.5), points[n % k] + (4, 4, 1.5)),
        ),
        "window_us": (
            "window 41 x 41 x 21, level 0",
            lambda n: m.window(points[n % k], (41, 41, 21)),
        ),
        "window_l1_us": (
            "window 21 x 21 x 11, level 1",
            lambda n: m.window(points[n % k], (21, 21, 11), 1),
        ),
    }
    out = []
    for name, (description, fn) in queries.items():
        metric = Metric(name, "us", description)
        fn(0)
        for _ in range(repeats):
            metric.samples.append(_per_call_us(fn, QUERY_CALLS))
        out.append(metric)
    return out
