"""Depth camera and sensor rigs: ray geometry against exact ray casts, ranges, exclusion, noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_nav_env.geometry import quat_from_yaw
from uav_nav_env.mapping import make_map
from uav_nav_env.sensors import (
    DepthCamera,
    DepthCameraConfig,
    SensorRig,
    surround_rig,
    surround_rig_for_map,
)
from uav_nav_env.sim import SimWorld
from uav_nav_env.vehicle import FIREFLY


@pytest.fixture
def walled_world():
    """A wall whose face is the plane x = 5 (y in [-20, 20], z in [0, 3])."""
    with SimWorld() as world:
        world.add_box((5.1, 0.0, 1.5), (0.1, 20.0, 1.5))
        yield world


def test_wall_points_lie_on_the_wall_and_ground(walled_world):
    cloud = DepthCamera().capture(walled_world, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    pts = cloud.points[cloud.hit]
    on_wall = pts[pts[:, 2] > 0.01]
    on_ground = pts[pts[:, 2] <= 0.01]
    assert len(on_wall) > 1000 and len(on_ground) > 100
    assert np.abs(on_wall[:, 0] - 5.0).max() < 1e-3
    assert np.abs(on_ground[:, 2]).max() < 1e-3


@pytest.mark.parametrize("yaw", [0.0, 0.4, -1.1])
def test_points_match_exact_ray_casts(walled_world, yaw):
    """Every pixel's ray and range agree with PyBullet's analytic ray test to 1 mm."""
    cam = DepthCamera()
    q = quat_from_yaw(yaw)
    cloud = cam.capture(walled_world, (0.0, 0.3, 1.2), q)
    directions = cloud.points - cloud.origin
    unit = directions / np.linalg.norm(directions, axis=1)[:, None]
    far = cloud.origin + unit * cam.config.max_range
    fraction, body = walled_world.ray_test(np.repeat(cloud.origin[None], len(far), 0), far)
    truth_hit = body >= 0
    assert np.mean(truth_hit == cloud.hit) > 0.995  # only grazing pixels may differ
    both = truth_hit & cloud.hit
    measured = np.linalg.norm(directions[both], axis=1)
    assert np.abs(measured - fraction[both] * cam.config.max_range).max() < 1e-3


def test_no_return_rays_end_at_max_range():
    with SimWorld() as world:
        cfg = DepthCameraConfig(max_range=6.0, elevation_deg=30.0)
        cloud = DepthCamera(cfg).capture(world, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    ranges = np.linalg.norm(cloud.points - cloud.origin, axis=1)
    assert not np.any(cloud.hit[: cfg.num_pixels // 2])  # the sky: upper half sees nothing
    np.testing.assert_allclose(ranges[~cloud.hit], 6.0, rtol=1e-9)
    assert np.all(ranges[cloud.hit] <= 6.0)
    assert cloud.max_range == 6.0


def test_ray_geometry_of_pixels():
    cfg = DepthCameraConfig()
    assert cfg.focal_px == pytest.approx(32.0)
    assert cfg.vfov_deg == pytest.approx(math.degrees(2 * math.atan(0.75)))
    rays = DepthCamera(cfg)._rays.reshape(48, 64, 3)
    # Pixel (row 0, column 0) looks up and to the left; the optical axis is column 32, row 23.
    assert rays[0, 0, 1] > 0 and rays[0, 0, 2] > 0
    np.testing.assert_allclose(rays[23, 32], (1.0, 0.0, 0.0))


def test_body_yaw_turns_the_camera(walled_world):
    """Yawed 90 deg left, the forward camera looks along +y and no longer sees the wall."""
    cam = DepthCamera()
    cloud = cam.capture(walled_world, (0.0, 0.0, 1.0), quat_from_yaw(math.pi / 2))
    centre = 23 * 64 + 32
    direction = cloud.points[centre] - cloud.origin
    np.testing.assert_allclose(direction / np.linalg.norm(direction), (0, 1, 0), atol=1e-9)
    assert not cloud.hit[centre]


def test_mount_pose_offsets_the_origin():
    cfg = DepthCameraConfig(mount_position=(0.2, 0.0, -0.05), elevation_deg=-90.0)
    eye, rot = DepthCamera(cfg).pose((1.0, 2.0, 3.0), quat_from_yaw(math.pi / 2))
    np.testing.assert_allclose(eye, (1.0, 2.2, 2.95), atol=1e-12)
    np.testing.assert_allclose(rot[:, 0], (0, 0, -1), atol=1e-12)  # optical axis straight down


def test_excluded_body_is_invisible_only_to_that_render(walled_world):
    cam = DepthCamera()
    blocker = walled_world.add_box((2.0, 0.0, 1.0), (0.1, 0.5, 0.5))
    pose = walled_world.kinematics(blocker)
    centre = 23 * 64 + 32
    seen = cam.capture(walled_world, (0.0, 0.0, 1.0), (0, 0, 0, 1))
    hidden = cam.capture(walled_world, (0.0, 0.0, 1.0), (0, 0, 0, 1), exclude=(blocker,))
    again = cam.capture(walled_world, (0.0, 0.0, 1.0), (0, 0, 0, 1))
    assert seen.points[centre, 0] == pytest.approx(1.9, abs=1e-3)
    assert hidden.points[centre, 0] == pytest.approx(5.0, abs=1e-3)
    np.testing.assert_array_equal(again.points, seen.points)
    assert walled_world.kinematics(blocker) == pose


def test_own_airframe_never_appears(walled_world):
    """A camera at the centre of gravity, its carrier excluded, sees what the carrier hides."""
    uav = walled_world.add_multirotor(FIREFLY, (0.0, 0.0, 1.0))
    rig = SensorRig("surround")
    clouds = rig.capture(walled_world, (0.0, 0.0, 1.0), (0, 0, 0, 1), exclude=(uav,))
    for cloud in clouds:
        ranges = np.linalg.norm(cloud.points - cloud.origin, axis=1)
        assert ranges.min() > FIREFLY.radius
    down = clouds[-1]
    assert down.hit.all()
    np.testing.assert_allclose(down.points[:, 2], 0.0, atol=1e-3)


def test_noise_has_the_configured_spread(walled_world):
    cfg = DepthCameraConfig(noise_std=0.02)
    cam = DepthCamera(cfg)
    clean = DepthCamera().capture(walled_world, (0.0, 0.0, 1.0), (0, 0, 0, 1))
    noisy = cam.capture(walled_world, (0.0, 0.0, 1.0), (0, 0, 0, 1), rng=np.random.default_rng(3))
    same = cam.capture(walled_world, (0.0, 0.0, 1.0), (0, 0, 0, 1), rng=np.random.default_rng(3))
    np.testing.assert_array_equal(noisy.points, same.points)
    both = clean.hit & noisy.hit
    dz = (noisy.points[both] - clean.points[both]) @ np.array([1.0, 0, 0])
    # Depth noise along the optical axis: the x offset of each point is the depth error.
    assert np.std(dz) == pytest.approx(0.02, rel=0.1)
    with pytest.raises(ValueError, match="rng"):
        cam.capture(walled_world, (0.0, 0.0, 1.0), (0, 0, 0, 1))


def test_surround_rig_sees_the_whole_sphere():
    rig = SensorRig("surround")
    dirs = []
    for cam in rig.cameras:
        rot = cam.config.mount_rotation()
        d = cam._rays @ rot.T
        dirs.append(d / np.linalg.norm(d, axis=1)[:, None])
    rays = np.concatenate(dirs)
    probe = np.random.default_rng(0).normal(size=(4000, 3))
    probe /= np.linalg.norm(probe, axis=1)[:, None]
    nearest = np.degrees(np.arccos(np.clip((probe @ rays.T).max(axis=1), -1, 1)))
    pixel = 90.0 / 48
    assert nearest.max() < 1.5 * pixel  # no gap anywhere on the sphere
    assert SensorRig("front").num_rays == 3072 and rig.num_rays == 6 * 48 * 48


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"width": 0}, "width"),
        ({"height": 2.5}, "height"),
        ({"hfov_deg": 180.0}, "hfov_deg"),
        ({"min_range": 2.0, "max_range": 1.0}, "min_range"),
        ({"max_range": float("nan")}, "max_range"),
        ({"elevation_deg": 95.0}, "elevation_deg"),
        ({"noise_std": -0.1}, "noise_std"),
        ({"mount_position": (0.0, 0.0)}, "mount_position"),
    ],
)
def test_bad_camera_config_raises(changes, match):
    with pytest.raises(ValueError, match=match):
        DepthCameraConfig(**changes)


def test_bad_rig_raises():
    with pytest.raises(ValueError, match="unknown sensor rig 'fisheye'"):
        SensorRig("fisheye")
    with pytest.raises(ValueError, match="at least one"):
        SensorRig([])


def test_bad_render_and_ray_test_inputs_raise(walled_world):
    cam = DepthCamera()
    with pytest.raises(ValueError, match="cannot exclude body 99"):
        cam.capture(walled_world, (0.0, 0.0, 1.0), (0, 0, 0, 1), exclude=(99,))
    with pytest.raises(ValueError, match="image size"):
        walled_world.render_depth(*cam.matrices((0, 0, 1), (0, 0, 0, 1)), 0, 48)
    with pytest.raises(ValueError, match="finite"):
        walled_world.ray_test([(0, 0, 1)], [(np.nan, 0, 1)])
    with pytest.raises(ValueError, match="depth buffer"):
        cam.depth_to_cloud(np.zeros((10, 10)), np.zeros(3), np.eye(3))


def test_a_cloud_keeps_its_own_origin_not_the_callers_array():
    cam = DepthCamera()
    eye = np.array([0.0, 0.0, 1.0])
    cloud = cam.depth_to_cloud(np.ones((cam.config.height, cam.config.width)), eye, np.eye(3))
    eye[0] = 5.0  # the caller's array stays the caller's, writable
    assert cloud.origin.tolist() == [0.0, 0.0, 1.0] and not cloud.origin.flags.writeable


def test_rig_capture_hides_far_bodies_without_changing_a_bit():
    """Bodies beyond every camera's reach are hidden from the rig's renders; the clouds are
    the cameras' own, bit for bit, and the bodies get their colour back."""
    with SimWorld() as world:
        uav = world.add_multirotor(FIREFLY, (0.0, 0.0, 1.0))
        world.add_box((3.0, 0.0, 1.0), (0.2, 1.0, 1.0))  # within reach
        far = [world.add_cylinder((x, 2.0, 1.0), 0.3, 2.0) for x in (-8.0, 9.0, 12.0)]
        far.append(world.add_box((0.0, 7.0, 1.0), (1.0, 0.5, 1.0)))
        rig = SensorRig([c.with_changes(max_range=5.0) for c in SensorRig("surround").configs])
        assert sorted(world.bodies_beyond((0.0, 0.0, 1.0), 5.0)) == sorted(far)
        assert world.bodies_beyond((0.0, 0.0, 1.0), 50.0) == []
        pose = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
        together = rig.capture(world, *pose, exclude=(uav,))
        alone = [cam.capture(world, *pose, exclude=(uav,)) for cam in rig.cameras]
        for a, b in zip(together, alone, strict=True):
            np.testing.assert_array_equal(a.points, b.points)
            np.testing.assert_array_equal(a.hit, b.hit)
        assert any(c.hit.sum() > 100 for c in together)  # the near box and the ground are seen
        # Nothing stays hidden after the capture: a camera beside a far body sees it.
        beside = DepthCamera(DepthCameraConfig(max_range=5.0))
        cloud = beside.capture(world, (9.0, 0.0, 1.0), quat_from_yaw(math.pi / 2), exclude=(uav,))
        centre = 24 * 64 + 32
        assert cloud.hit[centre] and cloud.points[centre, 1] == pytest.approx(1.7, abs=0.02)


def test_hidden_blocks_nest_and_restore():
    with SimWorld() as world:
        box = world.add_box((3.0, 0.0, 1.0), (0.2, 1.0, 1.0))
        cam = DepthCamera()
        pose = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
        centre = 24 * 64 + 32
        assert cam.capture(world, *pose).hit[centre]
        with world.hidden([box]):
            with world.hidden([box]):
                pass  # the inner block leaves a body hidden by the outer one alone
            assert not cam.capture(world, *pose).hit[centre]
        assert cam.capture(world, *pose).hit[centre]
        with pytest.raises(ValueError, match="cannot exclude body 42"), world.hidden([42]):
            pass
        with pytest.raises(ValueError, match="distance"):
            world.bodies_beyond((0, 0, 0), -1.0)


def _unknown_within(configs, resolution, reach):
    """Unknown cells within ``reach`` of a sensor 3 m up in an empty world, after one capture."""
    with SimWorld() as world:
        occupancy = make_map(((-6, -6, -0.5), (6, 6, 9)), resolution)
        origin = np.array([0.03, 0.07, 3.05])
        for cloud in SensorRig(configs).capture(world, origin, (0, 0, 0, 1)):
            occupancy.insert(cloud)
    g = np.arange(-reach, reach + 1e-9, resolution / 2)
    probe = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    probe = probe[np.linalg.norm(probe, axis=1) <= reach] + origin
    return int((occupancy.labels_at(probe) == -1).sum())


@pytest.mark.parametrize(("resolution", "pixels"), [(0.2, 25), (0.1, 50)])
def test_surround_rig_for_map_leaves_no_gap_within_its_spacing_range(resolution, pixels):
    """One capture of the sized rig knows every cell within 2.5 m; faces 20 % smaller leave
    unknown cells between their rays there."""
    configs = surround_rig_for_map(resolution)
    assert len(configs) == 6 and {c.width for c in configs} == {pixels}
    assert {c.max_range for c in configs} == {5.0}
    assert _unknown_within(configs, resolution, 2.5) == 0
    coarse = surround_rig(face_pixels=round(0.8 * pixels), max_range=5.0)
    assert _unknown_within(coarse, resolution, 2.0) == 0
    assert _unknown_within(coarse, resolution, 2.5) > 100


def test_surround_rig_presets_and_bad_sizes():
    assert surround_rig_for_map(0.05)[0].width == 100
    assert surround_rig(face_pixels=48, max_range=10.0) == SensorRig("surround").configs
    with pytest.raises(ValueError, match="resolution"):
        surround_rig_for_map(0.0)
    with pytest.raises(ValueError, match="4096"):
        surround_rig_for_map(1e-4)


@pytest.mark.parametrize("far", [3.0, 5.0, 8.0, 10.0])
def test_an_empty_sky_gives_no_hits_whatever_the_far_plane(far):
    """For some far planes the cleared depth buffer reads 1 - 2**-24, not 1: those pixels
    are no-returns, not surfaces just before the far plane."""
    with SimWorld() as world:
        cloud = DepthCamera(DepthCameraConfig(max_range=far)).capture(
            world, (0.0, 0.0, 2.0), (0, 0, 0, 1)
        )
    above = cloud.points[cloud.hit][:, 2] > 0.01
    assert not above.any()  # only the ground returns
    assert (~cloud.hit).sum() > 1000


def _one_buffer_two_ways(world, cfg, position, rng):
    """The same rendered depth buffer turned into a noise-free and a noisy cloud."""
    clean_cam, noisy_cam = DepthCamera(cfg.with_changes(noise_std=0.0)), DepthCamera(cfg)
    orientation = (0.0, 0.0, 0.0, 1.0)
    buffer = world.render_depth(*clean_cam.matrices(position, orientation), cfg.width, cfg.height)
    eye, rot = clean_cam.pose(position, orientation)
    return clean_cam.depth_to_cloud(buffer, eye, rot), noisy_cam.depth_to_cloud(
        buffer, eye, rot, rng
    )


def test_noise_moves_hits_but_never_turns_them_into_no_returns():
    """A wall 9.9 m away, seen with a 10 m range and 0.5 m of depth noise: about half its
    noisy depths land beyond the range, yet every pixel that sees it stays a hit (a
    no-return would clear free space through the wall), kept within range, and the map
    marks every one of them."""
    cfg = DepthCameraConfig(max_range=10.0, noise_std=0.5)
    with SimWorld() as world:
        world.add_box((10.0, 0.0, 1.5), (0.1, 20.0, 1.5))  # face at x = 9.9
        clean, noisy = _one_buffer_two_ways(world, cfg, (0.0, 0.0, 1.0), np.random.default_rng(0))
    on_wall = clean.hit & (clean.points[:, 2] > 0.01)
    assert on_wall.sum() > 50  # the pixels whose ray meets the wall within 10 m
    # Hit or no-return is the true depth's call: the no-returns are exactly the clean ones.
    np.testing.assert_array_equal(noisy.hit, clean.hit)
    depth = (noisy.points - noisy.origin) @ np.array([1.0, 0.0, 0.0])
    ranges = np.linalg.norm(noisy.points - noisy.origin, axis=1)
    true_depth = 9.9
    assert np.mean(depth[on_wall] > true_depth + 0.05) > 0.3  # the noise does move them out
    assert ranges[noisy.hit].max() <= 10.0
    assert np.mean(ranges[on_wall] > 10.0 * (1 - 1e-4)) > 0.3  # clipped at the range, not cut
    np.testing.assert_allclose(ranges[~noisy.hit], 10.0, rtol=1e-9)
    occupancy = make_map(((-1.0, -12.0, -0.5), (12.0, 12.0, 4.0)), 0.2)
    assert occupancy.insert(noisy).hits == int(noisy.hit.sum())


def test_noise_never_puts_a_hit_behind_the_camera():
    """Noise of 5 m on a wall 0.5 m away: depths stay at or beyond the near plane."""
    cfg = DepthCameraConfig(max_range=10.0, min_range=0.1, noise_std=5.0)
    with SimWorld() as world:
        world.add_box((0.6, 0.0, 1.5), (0.1, 20.0, 1.5))  # face at x = 0.5
        clean, noisy = _one_buffer_two_ways(world, cfg, (0.0, 0.0, 1.0), np.random.default_rng(1))
    np.testing.assert_array_equal(noisy.hit, clean.hit)
    assert clean.hit.all()
    depth = (noisy.points - noisy.origin) @ np.array([1.0, 0.0, 0.0])
    assert depth.min() >= 0.1 - 1e-12
    assert np.mean(depth < 0.1 + 1e-9) > 0.3  # without the clip these were behind the camera
    assert np.mean(depth > 1.5) > 0.3
