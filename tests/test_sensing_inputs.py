"""Fixes from the sensors-and-geometry review: bad input refused by name, threads, far surfaces.

Each test here failed before its fix: a rig's scratch buffers shared by threads, unchecked
camera poses, buffers, rays and ranges, NaN segments, non-unit quaternions, the renderer's
far-plane tolerance in the exact path, and numbers refused or strings accepted.
"""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.geometry.planar import (
    Rect,
    segment_intersects_rect,
    segment_rect_crossing,
    shortest_path_around,
)
from uav_nav_env.geometry.rotations import quat_to_rotation_matrix, tilt_angle, yaw_from_quat
from uav_nav_env.mapping.octree import OctreeMap
from uav_nav_env.mapping.sensing import sense_into
from uav_nav_env.sensors import (
    DepthCamera,
    DepthCameraConfig,
    ObstacleTracker,
    SensorRig,
    surround_rig,
)
from uav_nav_env.sensors.raycast import cast_depth
from uav_nav_env.sim import SimWorld

ARENA = AABB((-12.0, -12.0, -0.5), (12.0, 12.0, 6.0))
LEVEL = (0.0, 0.0, 0.0, 1.0)
AXIS_PIXEL = 23 * 64 + 32
"""The pixel of the default 64 x 48 camera whose ray is its optical axis, (1, 0, 0)."""


@pytest.fixture(scope="module")
def scene():
    return _scene()


def _scene():
    """A scene of boxes, cylinders and spheres around the origin, and the ground."""
    with SimWorld() as world:
        for i, angle in enumerate(np.linspace(0.0, 2.0 * math.pi, 9)[:-1]):
            c = (6.0 * math.cos(angle), 6.0 * math.sin(angle), 1.0)
            if i % 3 == 0:
                world.add_cylinder(c, 0.4, 2.0)
            elif i % 3 == 1:
                world.add_sphere(c, 0.7)
            else:
                world.add_box(c, (0.5, 0.8, 1.0))
        return world.primitives()


class _SceneWorld:
    """A world that is only its primitives: what the fused path reads of a ``SimWorld``."""

    all_primitives = True

    def __init__(self, scene):
        self._scene = scene

    def primitives(self, exclude=()):
        return self._scene


def _state(m):
    keys, values = m.known_cells()
    order = np.lexsort(keys.T)
    return keys[order], values[order], m._counts.copy(), m.scans


# -- 1. one rig, two threads ------------------------------------------------------------------


THREAD_FACE, THREAD_CAPTURES, THREAD_RES = 32, 8, 0.2
"""The rig's faces, the captures per thread and the map cells of the threads' test."""


def test_two_threads_sharing_a_rig_sense_as_sequential_captures_do(scene):
    rig = SensorRig(surround_rig(THREAD_FACE, max_range=6.0))
    world = _SceneWorld(scene)
    rng = np.random.default_rng(5)
    poses = [
        [((*rng.uniform(-3, 3, 2), rng.uniform(0.5, 2.5)), LEVEL) for _ in range(THREAD_CAPTURES)]
        for _ in range(2)
    ]

    def run(maps, k, stats, barrier=None):
        if barrier is not None:
            barrier.wait()
        for p, q in poses[k]:
            stats[k].append(sense_into(maps[k], rig, world, p, q))

    expected = [OctreeMap(ARENA, THREAD_RES) for _ in range(2)]
    expected_stats = [[], []]
    for k in range(2):
        run(expected, k, expected_stats)
    for _ in range(3):
        maps = [OctreeMap(ARENA, THREAD_RES) for _ in range(2)]
        stats = [[], []]
        barrier = threading.Barrier(2)
        threads = [threading.Thread(target=run, args=(maps, k, stats, barrier)) for k in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert stats == expected_stats
        for k in range(2):
            for got, want in zip(_state(maps[k]), _state(expected[k]), strict=True):
                assert np.array_equal(got, want, equal_nan=True)
    assert (expected[0].known_cells()[1] > 0).sum() > 100  # the captures hit solids


# -- 2. DepthCamera.depth_to_cloud ------------------------------------------------------------


@pytest.mark.parametrize(
    ("eye", "rot", "message"),
    [
        (
            np.zeros(2),
            np.eye(3),
            r"eye must be 3 finite numbers \(x, y, z\), m, got array\(\[0\., 0\.\]\)",
        ),
        (
            np.array([np.nan, 0.0, 1.0]),
            np.eye(3),
            r"eye must be 3 finite numbers .* got array\(\[nan,",
        ),
        (("0", "0", "1"), np.eye(3), r"eye must be 3 finite numbers .* got \('0', '0', '1'\)"),
        (np.zeros(3), np.eye(2), r"rot_wc must be a finite 3 x 3 rotation matrix, got shape"),
        (np.zeros(3), 2.0 * np.eye(3), r"rot_wc must be a rotation .*orthonormal.*2\."),
        (np.zeros(3), np.diag([1.0, 1.0, -1.0]), r"rot_wc must be a rotation .*determinant"),
        (np.zeros(3), np.full((3, 3), np.nan), r"rot_wc must be a finite 3 x 3"),
    ],
)
def test_depth_to_cloud_refuses_a_bad_pose_by_name(eye, rot, message):
    cam = DepthCamera()
    buffer = np.ones((cam.config.height, cam.config.width))
    with pytest.raises(ValueError, match=message):
        cam.depth_to_cloud(buffer, eye, rot)


@pytest.mark.parametrize(
    ("buffer", "message"),
    [
        (
            np.full((64, 48), 0.5),
            r"depth buffer must have shape \(height, width\) = \(48, 64\) "
            r"or \(3072,\), got shape \(64, 48\)",
        ),
        (np.full((48, 64), 1.5), r"depth buffer values must lie in \[0, 1\], got 1\.5"),
        (np.full((48, 64), 1.00001), r"depth buffer values must lie in \[0, 1\], got 1\.00001"),
        (np.full((48, 64), -0.5), r"depth buffer values must lie in \[0, 1\], got -0\.5"),
        (np.full((48, 64), np.nan), r"depth buffer values must lie in \[0, 1\], got nan"),
        (np.full((48, 64), "0.5"), r"depth buffer must be an array of numbers, got <U3"),
        (np.ones((48, 64), dtype=bool), r"depth buffer must be an array of numbers, got bool"),
    ],
)
def test_depth_to_cloud_refuses_a_bad_buffer_by_name(buffer, message):
    cam = DepthCamera()
    with pytest.raises(ValueError, match=message):
        cam.depth_to_cloud(buffer, np.zeros(3), np.eye(3))


def test_depth_to_cloud_takes_the_image_or_its_flat_pixels_but_not_their_transpose():
    cam = DepthCamera()
    buffer = np.random.default_rng(0).uniform(0.0, 1.0, (48, 64))
    buffer[0, :8] = np.float32(1.0) + np.float32(2**-23)  # the renderer's cleared value
    eye, rot = cam.pose((0.0, 0.0, 1.0), (0.0, 0.0, 0.3, 0.95))
    image, flat = cam.depth_to_cloud(buffer, eye, rot), cam.depth_to_cloud(buffer.ravel(), eye, rot)
    assert np.array_equal(image.points, flat.points) and np.array_equal(image.hit, flat.hit)
    assert not image.hit[:8].any()
    # Every hit lies at or beyond the near plane, along the axis.
    local = (image.points[image.hit] - eye) @ rot
    assert local[:, 0].min() >= cam.config.min_range - 1e-9
    with pytest.raises(ValueError, match=r"got shape \(64, 48\)"):
        cam.depth_to_cloud(buffer.T, eye, rot)


# -- 3. raycast.cast_depth --------------------------------------------------------------------


RAYS = np.array([[1.0, 0.0, 0.0], [1.0, 0.2, -0.1]])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"near": -0.1}, r"near must be a positive number, got -0\.1"),
        ({"near": math.nan}, r"near must be a positive number, got nan"),
        ({"near": "0.1"}, r"near must be a positive number, got '0\.1'"),
        ({"reach": -1.0}, r"need 0 < near < reach, got near=0\.1 reach=-1\.0"),
        ({"reach": 0.05}, r"need 0 < near < reach, got near=0\.1 reach=0\.05"),
        ({"reach": math.nan}, r"reach must be a number above near .* or inf, got nan"),
        ({"reach": True}, r"reach must be a number above near .* or inf, got True"),
        ({"rays": np.ones((2, 2))}, r"rays must be an \(N, 3\) array .* got shape \(2, 2\)"),
        ({"rays": np.array([[1.0, np.nan, 0.0]])}, r"rays must be finite"),
        ({"rays": np.array([[0.5, 0.0, 0.0]])}, r"rays must have forward component 1, got 0\.5"),
        ({"rot": 2.0 * np.eye(3)}, r"rot_wc must be a rotation .*orthonormal"),
    ],
)
def test_cast_depth_refuses_bad_arguments_by_name(scene, change, message):
    args = {"eye": np.array([0.0, 0.0, 1.0]), "rot": np.eye(3), "rays": RAYS, "near": 0.1,
            "reach": 10.0} | change  # fmt: skip
    with pytest.raises(ValueError, match=message):
        cast_depth(scene, args["eye"], args["rot"], args["rays"], args["near"], args["reach"])


def test_cast_depth_takes_an_unbounded_reach_but_not_strings_for_rays(scene):
    eye = np.array([0.0, 0.0, 1.0])
    far, _ = cast_depth(scene, eye, np.eye(3), RAYS, np.float32(0.1), math.inf)
    near, _ = cast_depth(scene, eye, np.eye(3), RAYS, 0.1, np.int64(50))
    assert np.array_equal(far, near)
    assert far[0] == pytest.approx(5.6, abs=1e-9)  # the cylinder at x = 6, radius 0.4
    with pytest.raises(ValueError, match=r"rays must be an \(N, 3\) array of numbers"):
        cast_depth(scene, eye, np.eye(3), RAYS.astype(str), 0.1, 10.0)


# -- 4, 5. planar geometry --------------------------------------------------------------------


def test_shortest_path_around_refuses_a_negative_eps_as_the_crossing_does():
    zone = Rect(8, 17, -6, 6)
    for eps in (-1.0, math.nan, "0"):
        with pytest.raises(ValueError, match=r"eps must be finite and >= 0, got"):
            shortest_path_around((0, 0), (30, 0), [zone], eps=eps)
        with pytest.raises(ValueError, match=r"eps must be finite and >= 0, got"):
            segment_rect_crossing((0, 0), (30, 0), zone, eps)
    length, _ = shortest_path_around((0, 0), (30, 0), [zone], eps=np.float32(0.0))
    assert length == pytest.approx(10.0 + 9.0 + math.hypot(13.0, 6.0), abs=1e-12)


@pytest.mark.parametrize(
    ("p", "q", "message"),
    [
        ((math.nan, 0.0), (30.0, 0.0), r"p must be 2 finite numbers \(x, y\), got \(nan, 0\.0\)"),
        ((0.0, 0.0), (30.0, math.inf), r"q must be 2 finite numbers \(x, y\), got \(30\.0, inf\)"),
        (("0", "0"), (30.0, 0.0), r"p must be 2 finite numbers \(x, y\), got \('0', '0'\)"),
        ((0.0, 0.0), (True, 0.0), r"q must be 2 finite numbers \(x, y\), got \(True, 0\.0\)"),
        ((0.0,), (30.0, 0.0), r"p must be 2 finite numbers \(x, y\), got \(0\.0,\)"),
    ],
)
def test_a_segment_with_a_bad_end_is_refused_not_given_a_crossing(p, q, message):
    zone = Rect(8, 17, -6, 6)
    with pytest.raises(ValueError, match=message):
        segment_rect_crossing(p, q, zone)
    with pytest.raises(ValueError, match=message):
        segment_intersects_rect(p, q, zone)


def test_segments_of_numpy_numbers_still_cross_but_not_a_nan_one():
    zone = Rect(8, 17, -6, 6)
    c = segment_rect_crossing(np.array([0.0, 0.0]), (np.float32(30), np.int64(0)), zone)
    assert (c.t_enter, c.t_exit, c.enter_side, c.exit_side) == (8 / 30, 17 / 30, "left", "right")
    with pytest.raises(ValueError, match=r"p must be 2 finite numbers \(x, y\), got array"):
        segment_rect_crossing(np.array([np.nan, 0.0]), (30.0, 0.0), zone)


# -- 6. rotations -----------------------------------------------------------------------------


def test_yaw_of_a_non_unit_quaternion_is_its_rotations_heading():
    for scale in (2.0, 0.5, 1e-6, 1e150):
        q = tuple(scale * v for v in (0.0, 0.0, math.sin(0.5), math.cos(0.5)))
        r = quat_to_rotation_matrix(q)
        assert yaw_from_quat(q) == pytest.approx(1.0, abs=1e-12)
        assert yaw_from_quat(q) == pytest.approx(math.atan2(r[1, 0], r[0, 0]), abs=1e-12)
    # Unit quaternions keep the old formula's value bit for bit.
    rng = np.random.default_rng(1)
    for q in rng.normal(size=(200, 4)):
        x, y, z, w = (q / np.linalg.norm(q)).tolist()
        old = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        assert yaw_from_quat((x, y, z, w)) == old


@pytest.mark.parametrize(
    ("q", "message"),
    [
        ((0.0, 0.0, math.nan, 1.0), r"quaternion must be finite, got \(0\.0, 0\.0, nan, 1\.0\)"),
        ((0.0, 0.0, 0.0, math.inf), r"quaternion must be finite"),
        ((0.0, 0.0, 0.0, 0.0), r"quaternion must be non-zero, got \(0\.0, 0\.0, 0\.0, 0\.0\)"),
    ],
)
def test_tilt_and_yaw_refuse_a_quaternion_with_no_rotation(q, message):
    if all(math.isfinite(v) for v in q):
        with pytest.raises(ValueError, match=message):
            tilt_angle(q)
    else:  # a state that blew up has no tilt (the envs end such an episode as a crash)
        assert math.isnan(tilt_angle(q))
    with pytest.raises(ValueError, match=message):
        yaw_from_quat(q)


def test_huge_and_tiny_quaternions_keep_their_rotation():
    assert tilt_angle((0.0, 0.0, 0.0, 1e160)) == 0.0
    assert tilt_angle((1e160, 0.0, 0.0, 1e160)) == pytest.approx(math.pi / 2, abs=1e-12)
    assert tilt_angle((1e-170, 0.0, 0.0, 1e-170)) == pytest.approx(math.pi / 2, abs=1e-12)
    assert np.array_equal(quat_to_rotation_matrix((0.0, 0.0, 0.0, 1e160)), np.eye(3))
    eye, rot = DepthCamera().pose((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1e160))
    assert eye.tolist() == [0.0, 0.0, 1.0] and np.array_equal(rot, np.eye(3))
    with pytest.raises(ValueError, match=r"quaternion must be finite"):
        quat_to_rotation_matrix((0.0, 0.0, math.nan, 1.0))


# -- 7. the exact path's far end --------------------------------------------------------------


def test_a_surface_just_inside_the_range_is_a_hit_on_the_exact_path():
    cam = DepthCamera(DepthCameraConfig(max_range=100.0))
    with SimWorld(config=None) as world:
        world.add_box((100.495, 0.0, 1.0), (0.5, 2.0, 2.0))  # its face at 99.995 m
        scene = world.primitives()
    cloud = cam.cast(scene, (0.0, 0.0, 1.0), LEVEL)
    assert cloud.hit[AXIS_PIXEL]
    assert float(cloud.points[AXIS_PIXEL, 0]) == pytest.approx(99.995 + 1e-4, abs=1e-9)
    # The renderer's tolerance stays on its path: a buffer value that close to the far plane
    # is a no-return there.
    eye, rot = cam.pose((0.0, 0.0, 1.0), LEVEL)
    cfg = cam.config
    near, far, z = cfg.min_range, cfg.max_range, 99.995
    b = (far - far * near / z) / (far - near)
    rendered = cam.depth_to_cloud(np.full((48, 64), b), eye, rot)
    assert not rendered.hit[AXIS_PIXEL]


# -- 8. numbers, strings and types ------------------------------------------------------------


def test_camera_configs_take_numpy_ints_and_refuse_a_scalar_mount():
    cfg = DepthCameraConfig(width=np.int64(64), height=np.int32(48))
    assert cfg == DepthCameraConfig() and type(cfg.width) is int and type(cfg.height) is int
    assert surround_rig(np.int64(48)) == surround_rig(48)
    with pytest.raises(ValueError, match=r"mount_position must be 3 numbers \(x, y, z\), got 1\.0"):
        DepthCameraConfig(mount_position=1.0)
    with pytest.raises(ValueError, match=r"width must be an int in \[1, 4096\] pixels, got True"):
        DepthCameraConfig(width=True)
    with pytest.raises(ValueError, match=r"face_pixels must be an int in \[1, 4096\], got '48'"):
        surround_rig("48")


def test_a_capture_refuses_an_rng_that_is_not_a_generator(scene):
    noisy = DepthCamera(DepthCameraConfig(noise_std=0.01))
    for cam in (noisy, DepthCamera()):
        with pytest.raises(ValueError, match=r"rng must be a numpy Generator.*, got 0"):
            cam.cast(scene, (0.0, 0.0, 1.0), LEVEL, rng=0)
    rig = SensorRig([noisy.config])
    with pytest.raises(ValueError, match=r"rng must be a numpy Generator.*, got 0"):
        sense_into(OctreeMap(ARENA, 0.2), rig, _SceneWorld(scene), (0, 0, 1), LEVEL, rng=0)


def test_sense_into_refuses_what_is_not_a_rig_or_a_map(scene):
    world = _SceneWorld(scene)
    with pytest.raises(ValueError, match=r"rig must be a SensorRig, got 'front'"):
        sense_into(OctreeMap(ARENA, 0.2), "front", world, (0, 0, 1), LEVEL)
    with pytest.raises(ValueError, match=r"occupancy must be an OccupancyMap, got None"):
        sense_into(None, SensorRig("front"), world, (0, 0, 1), LEVEL)


def test_box_and_rect_margins_are_numbers_not_bools_or_strings():
    box = AABB((0, 0, 0), (1, 1, 1))
    assert box.inflate(np.float32(0.5)) == box.inflate(0.5) == AABB((-0.5,) * 3, (1.5,) * 3)
    assert box.inflate(np.int64(1)) == AABB((-1,) * 3, (2,) * 3)
    for bad in (True, "1", None):
        with pytest.raises(ValueError, match=r"margin must be a finite number or 3 numbers"):
            box.inflate(bad)
    with pytest.raises(ValueError, match=r"margin must be finite, got nan"):
        box.inflate(math.nan)
    rect = Rect(0, 4, 0, 2)
    assert rect.inflate(np.float32(0.5)) == Rect(-0.5, 4.5, -0.5, 2.5)
    for bad in ("1", True, None):
        with pytest.raises(ValueError, match=r"margin must be a finite number, got"):
            rect.inflate(bad)
    with pytest.raises(ValueError, match=r"Rect bounds must be numbers, got xmin='0'"):
        Rect("0", 4, 0, 2)


def test_tracker_positions_are_numbers_not_strings_or_bools():
    tracker = ObstacleTracker(2)
    for bad in ([("0", "0", "0"), ("1", "1", "1")], np.ones((2, 3), dtype=bool)):
        with pytest.raises(ValueError, match=r"positions must be 2 rows of 3 numbers"):
            tracker.observe(0.0, bad)
    assert tracker.observe(0.0, np.arange(6).reshape(2, 3))
    assert tracker.samples[0][1].dtype == np.float64
