"""The default map against the real OctoMap library and against the known world it maps."""

from __future__ import annotations

import math

import numpy as np
import octomap
import pytest

from experiments.mapping_scene import (
    box_world,
    occupied_precision,
    scan_tour,
    surface_recall,
    tour_poses,
)
from uav_nav_env.mapping import Label, make_map
from uav_nav_env.mapping.compare import all_labels, compare_maps
from uav_nav_env.sensors import DepthCamera

RES = 0.1


@pytest.fixture(scope="module")
def scene():
    s = box_world()
    yield s
    s.world.close()


@pytest.fixture(scope="module")
def tour(scene):
    return scan_tour(scene, 20)


@pytest.fixture(scope="module")
def maps(scene, tour):
    ours, ref = make_map(scene.arena, RES), make_map(scene.arena, RES, backend="octomap")
    for cloud in tour:
        ours.insert(cloud)
        ref.insert(cloud)
    return ours, ref


def test_twenty_scans_agree_with_octomap(maps):
    agreement = compare_maps(*maps)
    assert agreement.known_cells > 100_000 and agreement.occupied_cells > 5_000
    assert agreement.agreement == 1.0, agreement.confusion
    assert agreement.occupied_agreement == 1.0


def test_queries_agree_with_octomap(maps):
    ours, ref = maps
    rng = np.random.default_rng(0)
    for _ in range(5):
        c = rng.uniform(ours.bounds.lo, ours.bounds.hi)
        assert ours.classify_box(c - 0.6, c + 0.6) == ref.classify_box(c - 0.6, c + 0.6)
        np.testing.assert_array_equal(ours.window(c, (9, 9, 5), 1), ref.window(c, (9, 9, 5), 1))


def test_occupied_cells_are_true_surfaces(scene, maps):
    assert occupied_precision(maps[0], scene.boxes) >= 0.95


def test_surfaces_in_view_are_found(scene, maps):
    """Recall over the cells that exact ray casts along the camera's pixels hit."""
    cam = DepthCamera()
    views = [cam.pose(p, q) for p, q in tour_poses(20)]
    recall, cells = surface_recall(maps[0], scene.world, views, cam)
    assert cells > 10_000 and recall >= 0.90


def test_cells_outside_every_frustum_stay_unknown(maps):
    ours, _ = maps
    cfg = DepthCamera().config
    cam = DepthCamera()
    known = np.argwhere(all_labels(ours) != Label.UNKNOWN)
    centers = ours.cell_centers(known)
    half_diag = RES * math.sqrt(3) / 2
    tan_h = math.tan(math.radians(cfg.hfov_deg) / 2)
    tan_v = math.tan(math.radians(cfg.vfov_deg) / 2)
    seen = np.zeros(len(centers), dtype=bool)
    for position, q in tour_poses(20):
        eye, rot = cam.pose(position, q)
        v = (centers - eye) @ rot  # camera frame: forward, left, up
        f = np.maximum(v[:, 0], 1e-9)
        # A cell is in view if the sphere around it reaches inside the frustum's side planes.
        in_frustum = (
            (v[:, 0] > -half_diag)
            & (np.abs(v[:, 1]) / f <= tan_h + half_diag * math.hypot(1.0, tan_h) / f)
            & (np.abs(v[:, 2]) / f <= tan_v + half_diag * math.hypot(1.0, tan_v) / f)
            & (np.linalg.norm(v, axis=1) <= cfg.max_range + half_diag)
        )
        seen |= in_frustum | (np.linalg.norm(v, axis=1) <= 2 * half_diag)
    assert np.all(seen), f"{np.sum(~seen)} known cells were never in view"
    # And there is plenty the camera never saw: it stayed unknown.
    assert np.mean(all_labels(ours) == Label.UNKNOWN) > 0.2


def test_space_between_the_sensor_and_a_wall_is_free(scene):
    m = make_map(scene.arena, RES)
    cam = DepthCamera()
    eye = np.array([5.03, 0.02, 2.03])
    cloud = cam.capture(scene.world, eye, (0.0, 0.0, 0.0, 1.0))
    m.insert(cloud)
    wall_x = 12.43 - 0.27  # the far wall's face
    xs = np.arange(eye[0], wall_x - RES, RES / 4)
    line = np.column_stack([xs, np.full_like(xs, eye[1]), np.full_like(xs, eye[2])])
    assert np.all(m.labels_at(line) == Label.FREE)
    assert m.label_at((wall_x + 0.01, eye[1], eye[2])) == Label.OCCUPIED
    assert m.label_at((wall_x + 0.2, eye[1], eye[2])) == Label.UNKNOWN  # inside the wall


def test_bt_export_round_trips_through_octomap(maps, tmp_path):
    ours, ref = maps
    path = tmp_path / "map.bt"
    ours.export_bt(path)
    tree = octomap.OcTree(str(path).encode())
    assert tree.getResolution() == pytest.approx(RES)
    idx, _ = ours.known_cells()
    centers = ours.cell_centers(idx)
    exported = np.asarray(tree.getLabels(np.ascontiguousarray(centers)))
    np.testing.assert_array_equal(exported, ours.labels_at(centers))
    ref.export_bt(tmp_path / "ref.bt")
    assert (tmp_path / "ref.bt").stat().st_size > 1000


def test_exporting_the_octomap_backend_leaves_its_map_as_it_was(tmp_path):
    from uav_nav_env.sensors.pointcloud import PointCloud

    scan = PointCloud.from_points((0.05, 0.05, 0.05), [(1.05, 0.05, 0.05)], max_range=5.0)
    ref = make_map(((-2, -2, -2), (2, 2, 2)), 0.1, backend="octomap")
    ref.insert(scan)
    before = ref.log_odds_at([(1.05, 0.05, 0.05), (0.55, 0.05, 0.05)])
    ref.export_bt(tmp_path / "m.bt")
    # OctoMap's writeBinary sets the tree it writes to maximum likelihood (3.51 / -2.0).
    np.testing.assert_array_equal(ref.log_odds_at([(1.05, 0.05, 0.05), (0.55, 0.05, 0.05)]),
                                  before)  # fmt: skip
    tree = octomap.OcTree(str(tmp_path / "m.bt").encode())
    assert tree.isNodeOccupied(tree.search(np.array([1.05, 0.05, 0.05])))
    assert not tree.isNodeOccupied(tree.search(np.array([0.55, 0.05, 0.05])))


def test_the_backends_agree_at_the_range_limit_and_on_float32_keys():
    from uav_nav_env.mapping import map_size_error
    from uav_nav_env.sensors.pointcloud import PointCloud

    # |d| is 0.7 in float32 but just above it in double, as OctoMap measures: no hit.
    edge = PointCloud.from_points((-0.1, 0.2, 0.4), [(-0.3, -0.1, -0.2)], max_range=0.7)
    # x = 1.3 is cell 12 in float32 (1.29999995), cell 13 in double: one cell with 1.25.
    keyed = PointCloud.from_points((0.05, 0.05, 0.05), [(1.25, 0.05, 0.05), (1.3, 0.05, 0.05)],
                                   max_range=5.0)  # fmt: skip
    for scan, hits, occupied in ((edge, 0, 0), (keyed, 2, 1)):
        stats = []
        for backend in ("octree", "octomap"):
            m = make_map(((-2, -2, -2), (2, 2, 2)), 0.1, backend=backend)
            s = m.insert(scan)
            stats.append((s.hits, s.occupied_updates, m.known_cells()[0].shape[0]))
        assert stats[0] == stats[1] and stats[0][:2] == (hits, occupied), stats
    message = map_size_error(((960, -5, 0), (990, 5, 3)), 0.03, "octomap")
    assert message is not None and "16-bit keys" in message


@pytest.mark.parametrize(
    "eye", [(0.0, 0.0, 1.0), (0.0, 0.0, 0.5), (0.03, 0.017, 1.013), (-0.5, 0.2, 1.5)]
)
def test_the_backends_agree_exactly_on_no_return_rays(eye):
    """An open world, most pixels no-returns, eyes on cell corners too (where the walk's ties
    turn on the direction's last bit): the same cells in both backends."""
    from uav_nav_env.sensors import SensorRig
    from uav_nav_env.sim import SimWorld

    with SimWorld() as world:
        world.add_box((5.0, 0.0, 1.0), (0.3, 2.0, 1.0))
        clouds = SensorRig("front").capture(world, eye, (0, 0, 0, 1))
    maps = [make_map(((-1, -4, -0.5), (8, 4, 3)), RES, backend=b) for b in ("octree", "octomap")]
    for m in maps:
        for cloud in clouds:
            m.insert(cloud)
    agreement = compare_maps(*maps)
    assert int((~clouds[0].hit).sum()) > 1000 and agreement.known_cells > 70_000
    assert agreement.agreement == 1.0, agreement.confusion
