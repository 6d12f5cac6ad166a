"""The exact ray caster against the renderer, and the choice between them.

Parity: over the named static worlds, the paper's dynamic-obstacle scene (its multirotor
seen tilted) and 50 random static worlds, from random poses (tilted up to 0.3 rad), the cast
gives the renderer's depth within 1 cm on at least 99.5 % of the pixels both call hits, and
the two disagree on hit or no-return for at most 0.5 % of the pixels (silhouette pixels,
where the rasteriser's coverage rule decides). The renderer draws a cylinder as a prism whose
facets lie up to 2.4 % of the radius inside the true surface (7 mm on the 0.3 m pillars, more
at grazing incidence), so on cylinders the render must lie between the true surface and the
facets. Spheres are left out of the parity worlds: the renderer draws them as coarse
polyhedra, centimetres inside the true surface.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_nav_env.geometry.primitives import BOX, CYLINDER, SPHERE
from uav_nav_env.scenarios.static_obstacles import STATIC_CASES, random_static_obstacles
from uav_nav_env.sensors import DepthCamera, DepthCameraConfig, SensorRig
from uav_nav_env.sensors.depth_camera import SURFACE_DEPTH, depth_method
from uav_nav_env.sensors.raycast import cast_depth
from uav_nav_env.sensors.rig import surround_rig_for_map
from uav_nav_env.sim import SimWorld
from uav_nav_env.vehicle import FIREFLY


def quat_from_euler(roll, pitch, yaw):
    """(x, y, z, w) of the rotation yaw about z, then pitch about y, then roll about x."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


DEPTH_TOL = 0.01
"""Largest depth difference allowed on a parity pixel, m."""
FACET_DEPTH = 0.03
"""How far the renderer's cylinder facets lie inside the true surface, as a share of the
radius: measured up to 2.4 % (a polygon of about 14 sides), so 3 % bounds it."""
AGREE = 0.995
"""Smallest share of parity pixels within ``DEPTH_TOL``, and of pixels with the same label."""


def _build(world, scenario):
    for b in scenario.boxes:
        world.add_box(b.center, b.half_extents)
    for c in scenario.cylinders:
        world.add_cylinder(c.center, c.radius, c.height)


def _poses(rng, scenario, n):
    lo, hi = scenario.arena().lo, scenario.arena().hi
    for _ in range(n):
        p = (rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1]), rng.uniform(0.4, 3.5))
        roll, pitch = rng.uniform(-0.3, 0.3, 2)
        q = quat_from_euler(roll, pitch, rng.uniform(-math.pi, math.pi))
        yield p, q


def _shrunk(scene):
    """The scene with every cylinder's radius cut to the renderer's inscribed facets."""
    dims = scene.dims.copy()
    dims[scene.kinds == CYLINDER, 0] *= 1.0 - FACET_DEPTH
    return type(scene)(scene.kinds, scene.centers, scene.rotations, dims, scene.radii,
                       scene.bodies, scene.ground)  # fmt: skip


def _compare(world, rig, poses, exclude=()):
    """(pixels, hits in both, hits within tolerance, label disagreements) over the poses.

    A pixel on a box or the ground is within tolerance when the two depths differ by at most
    ``DEPTH_TOL``; one on a cylinder when the render lies between the true surface and the
    renderer's facets (the cast against the shrunk cylinder), ``DEPTH_TOL`` either side.
    """
    totals = np.zeros(4, dtype=np.int64)
    for p, q in poses:
        scene = world.primitives(exclude)
        inner = _shrunk(scene)
        for cam in rig.cameras:
            cfg = cam.config
            a = cam.capture(world, p, q, exclude, method="render")
            b = cam.capture(world, p, q, exclude, method="raycast")
            eye, rot = cam.pose(p, q)
            exact, solid = cast_depth(scene, eye, rot, cam._rays, cfg.min_range, cfg.max_range)
            facets, _ = cast_depth(inner, eye, rot, cam._rays, cfg.min_range, cfg.max_range)
            norm = np.linalg.norm(cam._rays, axis=1)
            rendered = (a.points - eye) @ rot[:, 0]
            both = a.hit & b.hit
            on_cylinder = np.zeros_like(both)
            rows = solid >= 0
            on_cylinder[rows] = scene.kinds[solid[rows]] == CYLINDER
            tol = DEPTH_TOL / norm
            close = np.abs(rendered - exact) <= tol
            band = (rendered >= exact - tol) & (rendered <= np.minimum(facets, cfg.max_range) + tol)
            ok = np.where(on_cylinder, band, close)
            totals += (len(a), both.sum(), (ok & both).sum(), (a.hit != b.hit).sum())
    return totals


def _check(totals):
    pixels, both, close, differ = (int(v) for v in totals)
    assert both > 0.05 * pixels  # the poses saw something
    assert close >= AGREE * both, f"{both - close} of {both} hit pixels out of tolerance"
    assert differ <= (1 - AGREE) * pixels, f"{differ} of {pixels} pixels change label"


RIGS = {
    "front": SensorRig("front"),
    "static": SensorRig(surround_rig_for_map(0.2)),
}


@pytest.mark.parametrize("rig", sorted(RIGS))
@pytest.mark.parametrize("case", sorted(STATIC_CASES))
def test_cast_matches_the_renderer_in_the_named_worlds(case, rig):
    scenario = STATIC_CASES[case]
    with SimWorld() as world:
        _build(world, scenario)
        _check(_compare(world, RIGS[rig], _poses(np.random.default_rng(7), scenario, 12)))


def test_cast_matches_the_renderer_in_50_random_worlds():
    totals = np.zeros(4, dtype=np.int64)
    rng = np.random.default_rng(11)
    for seed in range(50):
        scenario = random_static_obstacles(np.random.default_rng(seed), "dense")
        with SimWorld() as world:
            _build(world, scenario)
            per_world = _compare(world, RIGS["static"], _poses(rng, scenario, 2))
            _check(per_world)
            totals += per_world
    _check(totals)


def test_cast_sees_a_tilted_multirotor_as_the_renderer_does():
    with SimWorld() as world:
        body = world.add_multirotor(FIREFLY, (3.0, 0.0, 1.5), quat_from_euler(0.4, -0.3, 0.7))
        rig = SensorRig((DepthCameraConfig(width=128, height=96, hfov_deg=40.0),))
        totals = _compare(world, rig, [((0.0, 0.0, 1.5), (0.0, 0.0, 0.0, 1.0))])
        _check(totals)
        # Excluded, it is gone from both.
        cloud = rig.cameras[0].capture(world, (0, 0, 1.5), (0, 0, 0, 1), (body,), method="raycast")
        assert not cloud.hit[np.abs(cloud.points[:, 2] - 1.5) < 0.5].any()


def _one_ray(solid, direction, eye=(0.0, 0.0, 0.0), near=0.1):
    """Depth along ``direction`` (a unit camera x axis) from ``eye`` in a world of one solid."""
    with SimWorld(config=None) as world:
        kind, args = solid
        getattr(world, f"add_{kind}")(*args)
        scene = world.primitives()
    x = np.asarray(direction, float)
    x /= np.linalg.norm(x)
    y = np.cross([0.0, 0.0, 1.0], x) if abs(x[2]) < 0.9 else np.cross(x, [0.0, 1.0, 0.0])
    y /= np.linalg.norm(y)
    rot = np.column_stack([x, y, np.cross(x, y)])
    scene = type(scene)(scene.kinds, scene.centers, scene.rotations, scene.dims, scene.radii,
                        scene.bodies, False)  # fmt: skip
    ray = np.array([[1.0, 0.0, 0.0]])
    depth, _ = cast_depth(scene, np.asarray(eye, float), rot, ray, near, 50.0)
    return float(depth[0])


@pytest.mark.parametrize(
    ("solid", "direction", "eye", "depth"),
    [
        (("box", ((5.0, 0, 1), (0.5, 1, 1))), (1, 0, 0), (0, 0, 1), 4.5),
        (("box", ((5.0, 0, 1), (0.5, 1, 1))), (-1, 0, 0), (0, 0, 1), math.inf),
        (("box", ((0.0, 0, 1), (0.5, 1, 1))), (1, 0, 0), (0, 0, 1), math.inf),  # from inside
        (("cylinder", ((4.0, 0, 1), 0.5, 2.0)), (1, 0, 0), (0, 0, 1), 3.5),
        (("cylinder", ((4.0, 0, 1), 0.5, 2.0)), (4, 0, 1.5), (0, 0, 0), math.hypot(3.5, 1.3125)),
        (("cylinder", ((4.0, 0, 1), 0.5, 2.0)), (4, 0, 2.5), (0, 0, 0), math.inf),  # over it
        (("cylinder", ((4.0, 0, 1), 0.5, 2.0)), (0, 0, -1), (4, 0, 5), 3.0),  # the top cap
        (("cylinder", ((4.0, 0, 1), 0.5, 2.0)), (1, 0, 0), (0, 0, 2.5), math.inf),  # above it
        (("sphere", ((0.0, 6.0, 1), 1.0)), (0, 1, 0), (0, 0, 1), 5.0),
        (("sphere", ((0.0, 6.0, 1), 1.0)), (0, 1, 0), (1.5, 0, 1), math.inf),
        (("box", ((0.05, 0, 1), (0.01, 1, 1))), (1, 0, 0), (0, 0, 1), math.inf),  # before near
    ],
)
def test_single_rays_meet_the_true_surfaces(solid, direction, eye, depth):
    got = _one_ray(solid, direction, eye)
    if math.isinf(depth):
        assert math.isinf(got)
    else:
        assert got == pytest.approx(depth, abs=1e-9)


def test_the_ground_is_a_plane_below_the_camera():
    with SimWorld() as world:
        cloud = DepthCamera(DepthCameraConfig(elevation_deg=-90.0)).capture(
            world, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0, 1.0), method="raycast"
        )
    assert cloud.hit.all()
    # Every hit lies SURFACE_DEPTH beyond the plane along its ray: just inside the ground.
    ray = cloud.points - cloud.origin
    length = np.linalg.norm(ray, axis=1)
    down = -ray[:, 2] / length  # the ray's downward share
    np.testing.assert_allclose(length, 2.0 / down + SURFACE_DEPTH, rtol=0, atol=1e-9)
    assert np.all((cloud.points[:, 2] < 0.0) & (cloud.points[:, 2] >= -SURFACE_DEPTH - 1e-12))


def test_world_primitives_follow_the_bodies():
    with SimWorld() as world:
        box = world.add_box((1.0, 2.0, 0.5), (0.1, 0.2, 0.5))
        cyl = world.add_cylinder((3.0, 0.0, 1.0), 0.3, 2.0)
        ball = world.add_sphere((0.0, 4.0, 1.0), 0.25)
        uav = world.add_multirotor(FIREFLY, (0.0, 0.0, 1.0))
        scene = world.primitives()
        assert dict(zip(scene.bodies.tolist(), scene.kinds.tolist(), strict=True)) == {
            box: BOX,
            cyl: CYLINDER,
            ball: SPHERE,
            uav: CYLINDER,
        }
        row = scene.bodies.tolist().index(cyl)
        np.testing.assert_allclose(scene.dims[row], (0.3, 1.0, 0.0))
        # Moved by set_pose (the static cache is dropped) and by the physics (read per call).
        world.set_pose(box, (5.0, 5.0, 0.5))
        for _ in range(24):
            world.step()
        scene = world.primitives(exclude=(ball,))
        assert ball not in scene.bodies
        rows = {b: r for r, b in enumerate(scene.bodies.tolist())}
        np.testing.assert_allclose(scene.centers[rows[box]], (5.0, 5.0, 0.5))
        assert scene.centers[rows[uav]][2] < 1.0  # fell
        with world.hidden([cyl]):
            assert cyl not in world.primitives().bodies
        assert world.all_primitives


def test_depth_method_choice_and_refusals():
    with SimWorld() as world:
        assert depth_method(world, "auto") == "raycast"
        assert depth_method(world, "render") == "render"
    assert depth_method(object(), "auto") == "render"
    with pytest.raises(ValueError, match="needs a world whose visible bodies are all primitives"):
        depth_method(object(), "raycast")
    with pytest.raises(ValueError, match=r"unknown depth method 'fast'; choose from \['auto'"):
        depth_method(object(), "fast")


def test_noise_draws_are_the_same_on_both_paths():
    cfg = DepthCameraConfig(noise_std=0.02, noise_quadratic=0.01)
    with SimWorld() as world:
        world.add_box((4.0, 0.0, 1.0), (0.2, 2.0, 1.0))
        cam = DepthCamera(cfg)
        a, b = (
            cam.capture(world, (0, 0, 1), (0, 0, 0, 1), rng=np.random.default_rng(3), method=m)
            for m in ("render", "raycast")
        )
    assert (a.hit == b.hit).all()
    d = np.linalg.norm(a.points - b.points, axis=1)[a.hit]
    assert np.quantile(d, 0.995) < DEPTH_TOL  # the same noise on nearly the same depths
