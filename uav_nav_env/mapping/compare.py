"""How alike two maps of the same arena and resolution are, cell by cell."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_nav_env.mapping.base import OccupancyMap
from uav_nav_env.mapping.model import Label

__all__ = ["MapAgreement", "all_labels", "compare_maps"]


@dataclass(frozen=True)
class MapAgreement:
    """Label agreement of two maps.

    Attributes:
        known_cells: Cells that either map knows (free or occupied).
        agreement: Fraction of ``known_cells`` with the same label in both maps.
        occupied_cells: Cells that either map calls occupied.
        occupied_agreement: Fraction of ``occupied_cells`` occupied in both.
        confusion: 3 x 3 counts, rows the first map's label, columns the second's, in the
            order unknown, free, occupied.
    """

    known_cells: int
    agreement: float
    occupied_cells: int
    occupied_agreement: float
    confusion: np.ndarray


def all_labels(m: OccupancyMap) -> np.ndarray:
    """The label of every leaf cell, shape ``m.shape``."""
    axes = [np.arange(n) for n in m.shape]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return m.labels_at(m.cell_centers(grid)).reshape(m.shape)


def compare_maps(a: OccupancyMap, b: OccupancyMap) -> MapAgreement:
    """Compare two maps cell by cell over their common mapped region."""
    if a.shape != b.shape or a.resolution != b.resolution or np.any(a.key_lo != b.key_lo):
        raise ValueError(
            f"maps cover different grids: {a.shape} at {a.resolution} m from key "
            f"{a.key_lo.tolist()} vs {b.shape} at {b.resolution} m from key {b.key_lo.tolist()}"
        )
    la, lb = all_labels(a).ravel(), all_labels(b).ravel()
    confusion = np.zeros((3, 3), dtype=np.int64)
    np.add.at(confusion, (la.astype(np.int64) + 1, lb.astype(np.int64) + 1), 1)
    known = (la != Label.UNKNOWN) | (lb != Label.UNKNOWN)
    occ = (la == Label.OCCUPIED) | (lb == Label.OCCUPIED)
    same = la == lb
    n_known, n_occ = int(known.sum()), int(occ.sum())
    return MapAgreement(
        known_cells=n_known,
        agreement=float(same[known].mean()) if n_known else 1.0,
        occupied_cells=n_occ,
        occupied_agreement=float(same[occ].mean()) if n_occ else 1.0,
        confusion=confusion,
    )
