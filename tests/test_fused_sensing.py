"""The fused capture-to-map path leaves the map exactly as the clouds inserted one by one.

``sense_into`` casts and inserts every camera of a rig in one compiled call; these tests hold
it to the general path (``SensorRig.capture`` then ``OccupancyMap.insert`` per cloud) bit for
bit: the same leaves, the same counts, the same per-scan statistics, over the rigs the envs
carry, worlds of every solid kind, moving bodies, noise, a pool that grows mid-capture and a
map that runs out of room.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_raycast import quat_from_euler

from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.mapping import make_map
from uav_nav_env.mapping.base import Label
from uav_nav_env.mapping.octree import OctreeMap
from uav_nav_env.mapping.sensing import sense_into
from uav_nav_env.scenarios.static_obstacles import random_static_obstacles
from uav_nav_env.sensors import DepthCameraConfig, SensorRig
from uav_nav_env.sensors.rig import surround_rig_for_map
from uav_nav_env.sim import SimWorld
from uav_nav_env.vehicle import FIREFLY

ARENA = AABB((-12.0, -12.0, 0.0), (12.0, 12.0, 6.0))


def _poses(seed, n):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        p = (rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(0.5, 3.5))
        roll, pitch = rng.uniform(-0.3, 0.3, 2)
        yield p, quat_from_euler(roll, pitch, rng.uniform(-math.pi, math.pi))


def _world(seed):
    """A world of boxes, cylinders, spheres and a second multirotor (a moving body)."""
    world = SimWorld()
    rng = np.random.default_rng(seed)
    scenario = random_static_obstacles(np.random.default_rng(seed), density="dense")
    for b in scenario.boxes:
        world.add_box(b.center, b.half_extents)
    for c in scenario.cylinders:
        world.add_cylinder(c.center, c.radius, c.height)
    for _ in range(6):
        world.add_sphere(
            (rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(0.5, 3)), rng.uniform(0.2, 0.8)
        )
    carrier = world.add_multirotor(FIREFLY, (0.0, 0.0, 1.0))
    other = world.add_multirotor(FIREFLY, (2.0, 1.0, 1.5))
    return world, carrier, other


def _state(m):
    """Everything a scan writes: the known cells' keys and log-odds, and every level's counts."""
    keys, values = m.known_cells()
    order = np.lexsort(keys.T)
    return keys[order], values[order], m._counts.copy(), m.scans


def _same(a, b):
    for x, y in zip(_state(a), _state(b), strict=True):
        assert np.array_equal(x, y, equal_nan=True)


def _both(rig, world, carrier, poses, rng_seed=None, **map_kwargs):
    fused, general = (OctreeMap(ARENA, 0.1, **map_kwargs) for _ in range(2))
    rngs = [None if rng_seed is None else np.random.default_rng(rng_seed) for _ in range(2)]
    for p, q in poses:
        s1 = sense_into(fused, rig, world, p, q, exclude=(carrier,), rng=rngs[0])
        clouds = rig.capture(world, p, q, exclude=(carrier,), rng=rngs[1])
        s2 = [general.insert(c) for c in clouds]
        assert s1 == s2
    return fused, general


RIGS = {
    "front": SensorRig("front"),
    "surround": SensorRig("surround"),
    "static": SensorRig(surround_rig_for_map(0.2)),
}


@pytest.mark.parametrize("rig", sorted(RIGS))
def test_fused_capture_leaves_the_map_as_the_clouds_do(rig):
    world, carrier, _ = _world(7)
    with world:
        fused, general = _both(RIGS[rig], world, carrier, list(_poses(1, 6)))
    _same(fused, general)
    keys, values = fused.known_cells()
    assert len(keys) > 10_000  # the captures saw a lot
    assert (values >= fused.model.log_occupancy).sum() > 200  # and hit solids


def test_fused_capture_with_noise_draws_as_the_cameras_do():
    cfg = DepthCameraConfig(noise_std=0.02, noise_quadratic=0.01)
    rig = SensorRig([cfg, cfg.with_changes(azimuth_deg=180.0)])
    world, carrier, _ = _world(3)
    with world:
        fused, general = _both(rig, world, carrier, list(_poses(2, 4)), rng_seed=11)
        _same(fused, general)
        with pytest.raises(ValueError, match="a noisy camera needs an rng"):
            sense_into(fused, rig, world, (0, 0, 1), (0, 0, 0, 1), exclude=(carrier,))


def test_a_pool_that_grows_mid_capture_gives_the_same_map():
    world, carrier, _ = _world(5)
    with world:
        fused, general = _both(
            RIGS["surround"], world, carrier, list(_poses(4, 3)), initial_bricks=1
        )
    _same(fused, general)
    assert fused.bricks > 100  # the pool grew many times over


def test_a_full_map_stops_the_capture_as_the_clouds_would():
    world, carrier, _ = _world(5)
    small = 512 * 1024
    with world:
        fused, general = (OctreeMap(ARENA, 0.1, max_memory_bytes=small) for _ in range(2))
        p, q = (0.0, 0.0, 1.5), (0.0, 0.0, 0.0, 1.0)
        with pytest.raises(MemoryError, match="max_memory_bytes=524288"):
            sense_into(fused, RIGS["surround"], world, p, q, exclude=(carrier,))
        with pytest.raises(MemoryError, match="max_memory_bytes=524288"):
            for cloud in RIGS["surround"].capture(world, p, q, exclude=(carrier,)):
                general.insert(cloud)
    _same(fused, general)  # the same scans complete, the same part of the failing one


def test_other_paths_fall_back_to_the_clouds():
    """The renderer's depth and the octomap backend insert the rig's clouds one by one."""
    world, carrier, _ = _world(9)
    rig = RIGS["front"]
    p, q = (0.0, 0.0, 1.5), (0.0, 0.0, 0.0, 1.0)
    with world:
        rendered = OctreeMap(ARENA, 0.1)
        stats = sense_into(rendered, rig, world, p, q, exclude=(carrier,), method="render")
        expect = OctreeMap(ARENA, 0.1)
        assert stats == [
            expect.insert(c) for c in rig.capture(world, p, q, (carrier,), method="render")
        ]
        _same(rendered, expect)
        octomap = make_map(ARENA, 0.1, backend="octomap")
        sense_into(octomap, rig, world, p, q, exclude=(carrier,))
        centre = np.array([[3.0, 0.0, 1.5]])
        assert octomap.labels_at(centre)[0] == rendered.labels_at(centre)[0] == Label.FREE
