"""The mapping demo's map slice: one image pixel per map cell, each showing its own cell."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.mapping_demo import MappingFlight, save_outputs
from experiments.mapping_scene import ARENA
from uav_nav_env.mapping import make_map


@pytest.mark.parametrize("resolution", [0.13, 0.2])
def test_the_map_slice_has_a_pixel_per_cell_in_its_place(tmp_path, monkeypatch, resolution):
    pytest.importorskip("matplotlib")
    from matplotlib.axes import Axes

    m = make_map(ARENA, resolution)
    z = 1.1  # mid-cell at both resolutions
    walls = [(x, y, z) for x in np.arange(2.0, 9.0, 0.37) for y in (-3.0, 2.5)]
    m.insert_points((0.5, 0.0, z), walls)
    flight = MappingFlight(map=m, boxes=(), path=np.array([[0.5, 0.0, z], [1.0, 0.0, z]]),
                           sim_seconds=1.0, wall_seconds=1.0, scans=1, capture_ms=0.0,
                           insert_ms=0.0, precision=1.0, recall=1.0, truth_cells=0)  # fmt: skip
    shown: list[tuple[np.ndarray, tuple[float, ...]]] = []
    imshow = Axes.imshow

    def record(self, image, **kwargs):
        shown.append((np.asarray(image), tuple(kwargs["extent"])))
        return imshow(self, image, **kwargs)

    monkeypatch.setattr(Axes, "imshow", record)
    save_outputs("front", flight, tmp_path)
    ((image, extent),) = shown
    nx, ny = m.shape[0], m.shape[1]
    assert image.shape == (ny, nx)  # rows are y (origin="lower"), columns x
    mb = m.mapped_bounds
    assert extent == (mb.lo[0], mb.hi[0], mb.lo[1], mb.hi[1])
    # The pixel of column i, row j is the label of cell (i, j) at the slice's height (+1).
    k = int((z - mb.lo[2]) // resolution)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    index = np.column_stack([i.ravel(), j.ravel(), np.full(i.size, k)])
    labels = m.labels_at(m.cell_centers(index)).reshape(nx, ny)
    np.testing.assert_array_equal(image, labels.T + 1)
    assert (image == 2).sum() >= 10  # the occupied cells are there
