"""Static solids that cost nothing per step when far, and queries by neighbourhood.

Static solids are sleeping rigid bodies in maximal coordinates; before, each was a fixed-base
multibody beside an awake ground (``SimWorld._maximal_static = False`` and a ``reset()``
still build them so). The tests fly into them both ways and compare, and hold the grid-backed
queries to the all-bodies scans.
"""

import itertools
import math

import numpy as np
import pybullet as pb
import pytest

from uav_nav_env.flight import Multirotor
from uav_nav_env.sensors import DepthCamera, DepthCameraConfig, SensorRig, raycast
from uav_nav_env.sensors.rig import surround_rig_for_map
from uav_nav_env.sim import SimConfig, SimWorld
from uav_nav_env.state import Setpoint
from uav_nav_env.vehicle import FIREFLY

OBSTACLES = {
    "box": lambda w: w.add_box((3.0, 0.0, 2.0), (0.3, 0.4, 2.0)),
    "cylinder": lambda w: w.add_cylinder((3.0, 0.0, 2.0), 0.35, 4.0),
    "sphere": lambda w: w.add_sphere((3.0, 0.0, 2.0), 0.45),
}


def _fly_into(kind: str, offset: float, maximal: bool, steps: int = 900) -> list[tuple]:
    """Per physics step until the first contact with the obstacle: pose and touching ids."""
    with SimWorld() as world:
        world._maximal_static = maximal
        world.reset()  # the ground too, as it was built
        world.add_box((-20.0, -20.0, 1.0), (0.5, 0.5, 1.0))  # a far body, never touched
        obstacle = OBSTACLES[kind](world)
        world.add_cylinder((30.0, 5.0, 1.0), 0.3, 2.0)
        uav = Multirotor(world, "firefly", (0.0, offset, 2.0))
        uav.reset((0.0, offset, 2.0), rotor_speed=None)
        setpoint = Setpoint.track_velocity((1.5, 0.0, 0.0))
        trace = []
        for _ in range(steps):
            uav.act(setpoint)
            world.step()
            touching = sorted(world.touching_ids(uav.body))
            contacts = sorted((c.other, round(c.distance, 9)) for c in world.contacts(uav.body))
            trace.append((world.pose(uav.body), touching, contacts))
            if obstacle in touching:
                break
        return trace


@pytest.mark.parametrize("kind", sorted(OBSTACLES))
@pytest.mark.parametrize("offset", [0.0, 0.55, 0.71])
def test_a_uav_flown_into_an_obstacle_touches_it_at_the_same_step_as_before(kind, offset):
    """Head on, off centre and grazing the edge: the same flight and the same contacts."""
    new = _fly_into(kind, offset, maximal=True)
    old = _fly_into(kind, offset, maximal=False)
    assert len(new) == len(old)
    assert new == old
    if offset < 0.7:
        assert new[-1][1], f"the UAV never reached the {kind}"


def test_a_static_solid_moved_with_set_pose_collides_where_it_now_stands():
    for maximal in (True, False):
        with SimWorld(SimConfig(gravity=0.0)) as world:
            world._maximal_static = maximal
            world.reset()
            box = world.add_box((10.0, 0.0, 2.0), (0.25, 0.25, 0.25))
            uav = world.add_multirotor(FIREFLY, (0.0, 0.0, 2.0))
            world.step()
            assert world.touching(uav) == set()
            world.set_pose(box, (0.5, 0.0, 2.0))  # now overlapping the UAV's footprint
            world.step()
            assert world.touching(uav) == {box}
            assert world.clearance(uav) == 0.0
            world.set_pose(box, (0.0, 6.0, 2.0))
            world.step()
            assert world.touching(uav) == set()
            assert world.clearance(uav) == pytest.approx(6.0 - 0.25 - FIREFLY.radius, abs=1e-3)


def _clearance_by_scan(world, body, max_distance=10.0, ignore=()):
    """``SimWorld.clearance`` as it was: every other body asked."""
    skip = {body, world.ground_id, *ignore}
    best = math.inf
    for other in world.bodies:
        if other in skip:
            continue
        for p in pb.getClosestPoints(body, other, max_distance, physicsClientId=world._cid):
            best = min(best, max(float(p[8]), 0.0))
    return best


def _random_world(rng, world, n):
    """Solids of every kind and size, a long wall and a floor slab among them."""
    for _ in range(n):
        center = (*rng.uniform(-30.0, 30.0, 2), rng.uniform(0.2, 4.0))
        kind = rng.integers(3)
        if kind == 0:
            world.add_box(center, rng.uniform(0.05, 1.5, 3))
        elif kind == 1:
            world.add_cylinder(center, rng.uniform(0.05, 1.0), rng.uniform(0.1, 4.0))
        else:
            world.add_sphere(center, rng.uniform(0.05, 1.0))
    world.add_box((0.0, 10.0, 1.0), (40.0, 0.1, 1.0))  # spans more cells than one is filed in
    world.add_box((5.0, -5.0, 6.0), (30.0, 30.0, 0.05))


@pytest.mark.parametrize("seed", range(8))
def test_clearance_by_neighbourhood_is_the_all_bodies_scan(seed):
    rng = np.random.default_rng(seed)
    with SimWorld() as world:
        _random_world(rng, world, int(rng.integers(5, 200)))
        uavs = [world.add_multirotor(FIREFLY, (*rng.uniform(-30, 30, 2), 2.0)) for _ in range(3)]
        for _ in range(4):
            world.step()
        for _ in range(30):
            body = uavs[int(rng.integers(len(uavs)))]
            world.set_pose(body, (*rng.uniform(-35.0, 35.0, 2), rng.uniform(0.5, 7.0)))
            for max_distance in (0.5, 2.0, 10.0, 100.0, math.inf):
                ignore = () if rng.random() < 0.5 else tuple(uavs)
                assert world.clearance(body, max_distance, ignore) == _clearance_by_scan(
                    world, body, max_distance, ignore
                )


@pytest.mark.parametrize("gap", [-0.02, -1e-3, -1e-4, 1e-4, 1e-3, 0.02])
@pytest.mark.parametrize("max_distance", [1.0, 3.0, 10.0])
def test_clearance_by_neighbourhood_at_the_edge_of_max_distance(gap, max_distance):
    """Solids just inside and just outside ``max_distance``, alone or behind nearer ones."""
    with SimWorld(SimConfig(gravity=0.0)) as world:
        uav = world.add_multirotor(FIREFLY, (0.0, 0.0, 2.0))
        r = FIREFLY.radius
        d = max_distance + gap
        world.add_box((r + d + 0.2, 0.0, 2.0), (0.2, 0.2, 0.2))  # face at d along +x
        world.add_sphere((0.0, -(r + d + 0.3), 2.0), 0.3)
        world.add_cylinder((-(r + d + 0.1) / math.sqrt(2),) * 2 + (2.0,), 0.1, 1.0)
        world.step()
        expected = _clearance_by_scan(world, uav, max_distance)
        assert world.clearance(uav, max_distance) == expected
        if gap < 0:
            assert expected == pytest.approx(d, abs=2e-3)
        world.add_box((r + 0.5 * max_distance, 1.5, 2.0), (0.1, 0.1, 0.1))
        assert world.clearance(uav, max_distance) == _clearance_by_scan(world, uav, max_distance)


def _beyond_by_scan(world, point, distance):
    far = []
    for body in world._rgba:
        lo, hi = pb.getAABB(body, physicsClientId=world._cid)
        gap = [max(lo[a] - point[a], 0.0, point[a] - hi[a]) for a in range(3)]
        if math.sqrt(gap[0] ** 2 + gap[1] ** 2 + gap[2] ** 2) > distance:
            far.append(body)
    return sorted(far)


@pytest.mark.parametrize("seed", range(4))
def test_bodies_beyond_is_the_all_bodies_scan(seed):
    rng = np.random.default_rng(100 + seed)
    with SimWorld() as world:
        _random_world(rng, world, 150)
        world.add_multirotor(FIREFLY, (1.0, 2.0, 3.0))
        for _ in range(20):
            point = (*rng.uniform(-35.0, 35.0, 2), rng.uniform(0.0, 6.0))
            for distance in (0.0, 1.0, 5.0, 12.0, 80.0):
                assert world.bodies_beyond(point, distance) == _beyond_by_scan(
                    world, point, distance
                )


def test_queries_follow_bodies_added_after_a_query():
    with SimWorld(SimConfig(gravity=0.0)) as world:
        uav = world.add_multirotor(FIREFLY, (0.0, 0.0, 2.0))
        world.add_box((5.0, 0.0, 2.0), (0.2, 0.2, 0.2))
        assert world.clearance(uav) == pytest.approx(4.8 - FIREFLY.radius, abs=1e-3)
        near = world.add_sphere((0.0, 2.0, 2.0), 0.5)
        assert world.clearance(uav) == pytest.approx(1.5 - FIREFLY.radius, abs=1e-3)
        assert near not in world.bodies_beyond((0.0, 0.0, 2.0), 2.0)
        assert world.clearance(uav, ignore=(near,)) == pytest.approx(4.8 - FIREFLY.radius, abs=1e-3)
        world.reset()
        uav = world.add_multirotor(FIREFLY, (0.0, 0.0, 2.0))
        assert world.clearance(uav) == math.inf
        assert world.bodies_beyond((0.0, 0.0, 2.0), 1.0) == []


def _take_off_and_land(maximal: bool) -> list[tuple]:
    with SimWorld() as world:
        world._maximal_static = maximal
        world.reset()
        world.add_box((1.5, 0.0, 1.0), (0.2, 0.2, 1.0))
        feet = (0.0, 0.0, FIREFLY.rest_height)
        uav = Multirotor(world, "firefly", feet)
        uav.reset(feet, rotor_speed=0.0)
        trace = []
        for setpoint, steps in (
            (Setpoint.hold_position(feet), 120),  # standing on the ground
            (Setpoint.hold_position((0.0, 0.0, 1.5)), 480),
            (Setpoint.hold_position((0.0, 0.0, 0.0)), 720),  # down onto the ground again
        ):
            for _ in range(steps):
                uav.act(setpoint)
                world.step()
                trace.append((world.pose(uav.body), sorted(world.touching_ids(uav.body))))
        return trace


def test_a_uav_standing_on_the_ground_takes_off_and_lands_as_before():
    """The ground sleeps now, like the static solids: the same contacts, bit for bit."""
    new, old = _take_off_and_land(True), _take_off_and_land(False)
    assert new == old
    assert set(new[0][1]) == set(new[-1][1]) == {0}  # on the ground at both ends
    assert max(pose[0][2] for pose, _ in new) > 1.0


def _random_scene(rng, world, n):
    """Solids of every kind over 160 x 160 m, some larger than a grid cell, some tilted."""
    for _ in range(n):
        center = (*rng.uniform(-80.0, 80.0, 2), rng.uniform(0.2, 6.0))
        kind, big = rng.integers(3), rng.random() < 0.03
        size = rng.uniform(4.0, 12.0) if big else rng.uniform(0.2, 2.0)
        if kind == 0:
            world.add_box(center, rng.uniform(0.05, size, 3))
        elif kind == 1:
            world.add_cylinder(center, rng.uniform(0.05, size / 2), rng.uniform(0.1, 2 * size))
        else:
            world.add_sphere(center, rng.uniform(0.05, size / 2))
    for _ in range(3):  # moving solids, read per capture: a fresh scene every time
        world.add_multirotor(FIREFLY, (*rng.uniform(-20.0, 20.0, 2), 2.0))


@pytest.mark.parametrize("seed", range(3))
def test_the_cast_through_the_cull_grid_is_the_cast_over_all_solids(seed, monkeypatch):
    """Large scenes are culled through a grid: the same solids per camera, the same depths."""
    rng = np.random.default_rng(200 + seed)
    cameras = [
        *SensorRig(surround_rig_for_map(0.2)).cameras,
        DepthCamera(DepthCameraConfig(max_range=12.0)),
        DepthCamera(DepthCameraConfig(width=16, height=12, max_range=60.0)),
    ]
    with SimWorld() as world:
        _random_scene(rng, world, int(rng.integers(raycast.GRID_MIN_SOLIDS, 1600)))
        statics = world.primitives(exclude=sorted(world._moving))  # the cached scene
        scenes = [statics, world.primitives()]
        assert len(statics) >= raycast.GRID_MIN_SOLIDS
        culls = hits = 0
        for _ in range(40):
            position = (*rng.uniform(-85.0, 85.0, 2), rng.uniform(0.3, 8.0))
            yaw, pitch, roll = rng.uniform(-math.pi, math.pi, 3) * (1.0, 0.3, 0.3)
            orientation = pb.getQuaternionFromEuler((roll, pitch, yaw))
            for scene in scenes:
                for cam in cameras:
                    eye, rot = cam.pose(position, orientation)
                    reach, rays = cam.config.max_range, cam._rays
                    near = cam.config.min_range
                    culled = raycast.in_range(scene, eye, reach, rot, rays)
                    depth, solid = raycast.cast_depth(scene, eye, rot, rays, near, reach)
                    with monkeypatch.context() as m:
                        m.setattr(raycast, "GRID_MIN_SOLIDS", 10**9)
                        np.testing.assert_array_equal(
                            culled, raycast.in_range(scene, eye, reach, rot, rays)
                        )
                        all_depth, all_solid = raycast.cast_depth(
                            scene, eye, rot, rays, near, reach
                        )
                    np.testing.assert_array_equal(depth, all_depth)
                    np.testing.assert_array_equal(solid, all_solid)
                    culls += len(culled)
                    hits += int((solid >= 0).sum())
        assert raycast._GRIDS.get(statics) is not None
        assert culls > 200 and hits > 2000  # solids were in view


def test_the_world_benchmark_grids_and_flights():
    """``uav-nav benchmark world``: each grid holds the smaller ones, and its flight runs."""
    from experiments.bench_world import (
        PILLAR_COUNTS,
        PILLAR_FLIGHT,
        PILLAR_HALF,
        mover_paths,
        pillar_centers,
        time_flight,
    )

    grids = [set(pillar_centers(n)) for n in PILLAR_COUNTS]
    assert [len(g) for g in grids] == list(PILLAR_COUNTS)
    assert all(small < large for small, large in itertools.pairwise(grids))
    start = PILLAR_FLIGHT[0]
    lane = min(abs(c[1] - start[1]) for c in grids[0]) - PILLAR_HALF[1]
    assert lane > 1.5  # the lane between two rows of pillars is clear
    assert len(mover_paths(8)) == 8 and len({p[0] for p in mover_paths(8)}) == 8
    with pytest.raises(ValueError, match="square count"):
        pillar_centers(30)
    for kind, count in (("pillars", 1600), ("movers", 8)):
        wall, steps = time_flight(kind, count, decisions=3)
        assert steps == 3 and wall > 0.0


def _pillar_world(world, n=100):
    from experiments.bench_world import PILLAR_HALF, pillar_centers

    for c in pillar_centers(n):
        world.add_box(c, PILLAR_HALF)
    return world.add_multirotor(FIREFLY, (-6.0, 2.0, 1.5))


def test_render_captures_change_only_the_colours_that_differ(monkeypatch):
    """The render path hides far bodies lazily: consecutive captures recolour only the bodies
    whose side of the reach changed, and every cloud is a fresh world's, bit for bit."""
    rig = SensorRig(surround_rig_for_map(0.2))
    poses = [((x, 2.0, 1.5), (0.0, 0.0, 0.0, 1.0)) for x in (-6.0, -5.0, -1.0, 3.0, 3.0, 6.0)]
    recoloured = []
    change = pb.changeVisualShape

    def counting(*args, **kwargs):
        recoloured.append(args[0])
        return change(*args, **kwargs)

    clouds, counts = [], []
    with SimWorld() as world:
        uav = _pillar_world(world)
        monkeypatch.setattr(pb, "changeVisualShape", counting)
        for position, orientation in poses:
            world.set_pose(uav, position)
            recoloured.clear()
            clouds.append(rig.capture(world, position, orientation, (uav,), method="render"))
            counts.append(len(recoloured))
        monkeypatch.undo()
    assert counts[0] > 90  # the first capture hides nearly every pillar, and the carrier
    assert counts[4] == 0 and max(counts[1:]) < 25
    for (position, orientation), got in zip(poses, clouds, strict=True):
        with SimWorld() as fresh:
            carrier = _pillar_world(fresh)
            fresh.set_pose(carrier, position)
            want = [
                cam.capture(fresh, position, orientation, (carrier,), method="render")
                for cam in rig.cameras
            ]
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a.points, b.points)
            np.testing.assert_array_equal(a.hit, b.hit)
        assert sum(int(c.hit.sum()) for c in got) > 500
