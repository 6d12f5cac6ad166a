"""Flight, sensing and mapping together: a vehicle maps the world of boxes it flies through."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.mapping_demo import fly_and_map
from experiments.mapping_scene import ARENA, add_boxes
from uav_nav_env.flight import FlightSim
from uav_nav_env.mapping import Label, make_map
from uav_nav_env.sensors import SensorRig


def test_mapping_flight_maps_the_boxes():
    flight = fly_and_map("front")
    assert flight.scans == 200
    assert flight.precision >= 0.95
    assert flight.recall >= 0.90 and flight.truth_cells > 10_000
    # The vehicle's own airframe never lands in the map: its path is free, not occupied.
    labels = flight.map.labels_at(flight.path)
    assert np.all(labels == Label.FREE)


@pytest.mark.parametrize(
    ("name", "lo", "hi"),
    [
        ("above", (-0.5, -0.5, 0.4), (0.5, 0.5, 1.2)),
        ("below", (-0.5, -0.5, -0.7), (0.5, 0.5, -0.4)),
        ("left", (-0.5, 0.4, -0.3), (0.5, 1.2, 0.3)),
        ("right", (-0.5, -1.2, -0.3), (0.5, -0.4, 0.3)),
        ("behind", (-1.2, -0.5, -0.3), (-0.4, 0.5, 0.3)),
        ("ahead", (0.4, -0.5, -0.3), (1.2, 0.5, 0.3)),
    ],
)
def test_surround_rig_finds_free_space_on_every_side(name, lo, hi):
    """One capture of the surround rig: the paper's "unknown is blocked" planner may move
    in any direction; the front camera alone leaves all but "ahead" unknown."""
    start = np.array([0.5, 0.0, 1.0])
    with FlightSim.hovering("firefly", start) as sim:
        add_boxes(sim.world)
        kin = sim.world.kinematics(sim.uav.body)
        maps = {}
        for rig in ("surround", "front"):
            m = make_map(ARENA, 0.1)
            for cloud in SensorRig(rig).capture(
                sim.world, kin.position, kin.orientation, (sim.uav.body,)
            ):
                m.insert(cloud)
            maps[rig] = m
    assert maps["surround"].box_is_clear(start + lo, start + hi), name
    if name != "ahead":
        assert not maps["front"].box_is_clear(start + lo, start + hi), name


def test_mapping_flight_is_deterministic():
    a, b = fly_and_map("front"), fly_and_map("front")
    np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.map.log_odds, b.map.log_odds)  # NaNs compare equal here
