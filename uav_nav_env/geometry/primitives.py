"""Solid primitives in the world frame: what an exact ray caster needs to know of a scene.

A scene is a flat set of arrays, one row per solid (boxes, capped cylinders and spheres, each
with a centre and an orientation), plus whether the ground plane ``z = 0`` exists. The world
(``SimWorld.primitives``) fills it from the shapes it built, at the bodies' current poses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BOX", "CYLINDER", "KIND_NAMES", "SPHERE", "Primitives"]

BOX = 0
"""A box: ``dims`` are its half extents along its own axes, m."""
CYLINDER = 1
"""A capped cylinder along its own z axis: ``dims`` are (radius, half height, 0), m."""
SPHERE = 2
"""A sphere: ``dims`` are (radius, 0, 0), m."""
KIND_NAMES = {BOX: "box", CYLINDER: "cylinder", SPHERE: "sphere"}


@dataclass(frozen=True, eq=False)
class Primitives:
    """Solids in the world frame, one row each.

    Attributes:
        kinds: (N,) int64, ``BOX``, ``CYLINDER`` or ``SPHERE``.
        centers: (N, 3) centres, m.
        rotations: (N, 3, 3) rotations from each solid's frame to the world.
        dims: (N, 3) sizes, m (see the kinds).
        radii: (N,) radius of a sphere about the centre that holds the solid, m.
        bodies: (N,) the world's body id of each solid.
        ground: Whether the ground plane ``z = 0`` (solid below) is part of the scene.
    """

    kinds: np.ndarray
    centers: np.ndarray
    rotations: np.ndarray
    dims: np.ndarray
    radii: np.ndarray
    bodies: np.ndarray
    ground: bool

    def __len__(self) -> int:
        return int(self.kinds.shape[0])

    @staticmethod
    def bounding_radius(kind: int, dims: np.ndarray) -> float:
        """Radius of the smallest sphere about the centre that holds a solid of this kind."""
        if kind == BOX:
            return float(np.linalg.norm(dims))
        if kind == CYLINDER:
            return float(np.hypot(dims[0], dims[1]))
        return float(dims[0])

    @classmethod
    def empty(cls, ground: bool = False) -> Primitives:
        """A scene with no solids (the ground plane if asked)."""
        return cls(
            np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3)),
            np.zeros(0), np.zeros(0, np.int64), ground,
        )  # fmt: skip
