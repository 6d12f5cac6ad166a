"""The benchmark harness measures what its figures say (timings themselves are not tested).

A variant without sensing flies the same flight as the env at its defaults (a baseline that
cannot see the wall flies into it, and its step would be another flight's), the floor's walks
are cut to the map's region as the map's are, and an option a section ignores is refused.
"""

from __future__ import annotations

import numpy as np
import pytest

from experiments import benchmark
from experiments.bench_env import _PIXEL, _sensed_flight, _time_episode
from experiments.bench_perception import _walk_steps, walk_ends
from uav_nav_env.geometry import AABB
from uav_nav_env.mapping import make_map
from uav_nav_env.sensors.pointcloud import PointCloud


def test_the_static_floor_flies_the_sensed_flight_without_its_sensing():
    actions, _ = _sensed_flight("UavStaticObstacles-v1", "wall", 0)
    assert len(actions) == 150  # the whole timed flight, past the wall
    _, simulated = _time_episode(
        {"rig": [_PIXEL]}, "UavStaticObstacles-v1", "wall", seed=0, replay=True
    )
    assert simulated == pytest.approx(15.0)  # checked to end where the sensed flight ended
    # The baseline itself, blind, hits the wall long before.
    _, blind = _time_episode({"rig": [_PIXEL]}, "UavStaticObstacles-v1", "wall", seed=0)
    assert blind < 10.0


def test_the_walks_counted_stop_where_the_rays_leave_the_map():
    arena = AABB((0.0, 0.0, 0.0), (4.0, 4.0, 3.0))
    region = make_map(arena, 0.1).mapped_bounds
    origin = (1.05, 2.05, 1.05)
    points = [(9.05, 2.05, 1.05), (1.05, 2.05, 2.05)]  # one ray leaves the map, one does not
    cloud = PointCloud.from_points(origin, points, max_range=10.0)
    assert _walk_steps(cloud, 0.1, region) == pytest.approx(
        round((region.hi[0] - 1.05) / 0.1) + 10, abs=1
    )
    assert np.all(walk_ends(cloud, region)[:, 0] <= region.hi[0] + 1e-6)


def test_the_vehicle_option_is_the_flight_sections_alone(capsys):
    with pytest.raises(SystemExit):
        benchmark.main(["env", "--vehicle", "hummingbird"])
    assert "--vehicle sets the flight section's vehicle" in capsys.readouterr().err


def test_an_unwritable_json_is_refused_before_the_run(capsys, monkeypatch):
    """/proc takes no new file, even from root: refused up front, not after the section."""
    ran = []
    monkeypatch.setitem(benchmark.SECTIONS, "flight", lambda args: ran.append(1) or [])
    with pytest.raises(SystemExit):
        benchmark.main(["flight", "--json", "/proc/bench.json"])
    assert "cannot create a file in directory '/proc'" in capsys.readouterr().err and not ran
