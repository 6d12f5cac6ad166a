"""Axis-aligned boxes: arena bounds, obstacles, map queries."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from uav_nav_env._validate import finite_number, finite_triple, is_real, is_sequence

__all__ = ["AABB"]


@dataclass(frozen=True)
class AABB:
    """A closed axis-aligned box ``[lo, hi]`` in the world frame, metres.

    >>> box = AABB((0, 0, 0), (2, 1, 1))
    >>> box.size, box.contains((1.0, 0.5, 1.0))
    ((2.0, 1.0, 1.0), True)
    >>> AABB((0, 0, 0), (0, 1, 1))
    Traceback (most recent call last):
    ...
    ValueError: AABB needs lo < hi on every axis, got lo=(0.0, 0.0, 0.0) hi=(0.0, 1.0, 1.0)
    """

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def __post_init__(self) -> None:
        lo, hi = finite_triple("lo", self.lo), finite_triple("hi", self.hi)
        if not all(a < b for a, b in zip(lo, hi, strict=True)):
            raise ValueError(f"AABB needs lo < hi on every axis, got lo={lo} hi={hi}")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @classmethod
    def from_center(cls, center: Sequence[float], half_extents: Sequence[float]) -> AABB:
        """The box with this centre and these (positive) half extents."""
        c, h = finite_triple("center", center), finite_triple("half_extents", half_extents)
        return cls((c[0] - h[0], c[1] - h[1], c[2] - h[2]), (c[0] + h[0], c[1] + h[1], c[2] + h[2]))

    @classmethod
    def arena(
        cls, xs: Sequence[float], ys: Sequence[float], top: float, margin: float,
        floor: float = -0.5,
    ) -> AABB:  # fmt: skip
        """The region from ``floor`` to ``top`` over the x and y values plus ``margin`` around.

        Scenario arenas start half a metre below the ground so that the ground's surface cells
        lie inside the map.
        """
        return cls(
            (min(xs) - margin, min(ys) - margin, floor), (max(xs) + margin, max(ys) + margin, top)
        )

    @property
    def size(self) -> tuple[float, float, float]:
        """Edge lengths, m."""
        return (self.hi[0] - self.lo[0], self.hi[1] - self.lo[1], self.hi[2] - self.lo[2])

    @property
    def center(self) -> tuple[float, float, float]:
        """Centre point, m."""
        return (
            0.5 * (self.lo[0] + self.hi[0]),
            0.5 * (self.lo[1] + self.hi[1]),
            0.5 * (self.lo[2] + self.hi[2]),
        )

    @property
    def half_extents(self) -> tuple[float, float, float]:
        """Half edge lengths, m."""
        s = self.size
        return (0.5 * s[0], 0.5 * s[1], 0.5 * s[2])

    @property
    def volume(self) -> float:
        """Volume, m^3."""
        s = self.size
        return s[0] * s[1] * s[2]

    def contains(self, point: Sequence[float]) -> bool:
        """Whether a point lies in the closed box."""
        return all(a <= float(p) <= b for a, p, b in zip(self.lo, point, self.hi, strict=True))

    def inflate(self, margin: float | Sequence[float]) -> AABB:
        """The box grown by ``margin`` metres on each side (per axis if a sequence).

        Raises:
            ValueError: ``margin`` is neither a finite number nor 3 of them, or it shrinks
                the box to nothing.
        """
        if is_real(margin):
            m = (finite_number("margin", margin),) * 3
        elif is_sequence(margin):
            m = finite_triple("margin", margin)
        else:
            raise ValueError(
                f"margin must be a finite number or 3 numbers (x, y, z), m, got {margin!r}"
            )
        return AABB(
            (self.lo[0] - m[0], self.lo[1] - m[1], self.lo[2] - m[2]),
            (self.hi[0] + m[0], self.hi[1] + m[1], self.hi[2] + m[2]),
        )

    def distance(self, point: Sequence[float]) -> float:
        """Euclidean distance from a point to the box; 0 inside."""
        p = finite_triple("point", point)
        d = [max(a - v, 0.0, v - b) for a, v, b in zip(self.lo, p, self.hi, strict=True)]
        return math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
