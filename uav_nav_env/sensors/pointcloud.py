"""One range scan: ray end points in the world frame and the sensor origin they start from."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["PointCloud"]


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class PointCloud:
    """The end points of one scan's rays, world frame, with the origin they were cast from.

    A ray is a *hit* when it ended on a surface; otherwise (no return within range) its end
    point lies at the sensor's maximum range and the ray only tells that the space it
    crossed is free (OctoMap's max-range rule). Non-finite points are kept here as measured;
    the mapper drops and counts them.

    Attributes:
        origin: (3,) sensor origin, m.
        points: (N, 3) ray end points, m.
        hit: (N,) whether each ray ended on a surface.
        max_range: Rays longer than this are cut here and mark free space only, m
            (``inf``: no cut).

    >>> cloud = PointCloud.from_points((0, 0, 1), [[2.0, 0.0, 1.0], [0.0, 3.0, 1.0]])
    >>> len(cloud), cloud.hit.tolist()
    (2, [True, True])
    >>> PointCloud.from_points((0, 0, 1), [1.0, 2.0])
    Traceback (most recent call last):
    ...
    ValueError: points must be an (N, 3) array, got shape (2,)
    """

    origin: np.ndarray
    points: np.ndarray
    hit: np.ndarray
    max_range: float = math.inf

    def __post_init__(self) -> None:
        try:
            origin = np.array(self.origin, dtype=np.float64)
            points = np.array(self.points, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError("origin and points must be numeric arrays") from None
        if origin.shape != (3,) or not np.all(np.isfinite(origin)):
            raise ValueError(f"origin must be 3 finite numbers, got {self.origin!r}")
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"points must be an (N, 3) array, got shape {points.shape}")
        hit = np.array(self.hit)
        if hit.dtype != np.bool_ or hit.shape != (points.shape[0],):
            raise ValueError(
                f"hit must be a bool array of shape ({points.shape[0]},), "
                f"got {hit.dtype} {hit.shape}"
            )
        max_range = float(self.max_range)
        if not max_range > 0:
            raise ValueError(f"max_range must be positive (inf for none), got {self.max_range!r}")
        object.__setattr__(self, "origin", _readonly(origin))
        object.__setattr__(self, "points", _readonly(np.ascontiguousarray(points)))
        object.__setattr__(self, "hit", _readonly(hit))
        object.__setattr__(self, "max_range", max_range)

    @classmethod
    def from_points(
        cls, origin: Sequence[float], points: Sequence[Sequence[float]] | np.ndarray,
        max_range: float = math.inf,
    ) -> PointCloud:  # fmt: skip
        """A scan whose every point is a hit (as OctoMap's ``insertPointCloud`` takes it)."""
        pts = np.asarray(points, dtype=np.float64) if not isinstance(points, np.ndarray) else points
        n = pts.shape[0] if pts.ndim >= 1 else 0
        return cls(np.asarray(origin, dtype=np.float64), pts, np.ones(n, dtype=bool), max_range)

    @classmethod
    def trusted(
        cls, origin: np.ndarray, points: np.ndarray, hit: np.ndarray, max_range: float
    ) -> PointCloud:
        """A cloud from arrays a sensor just built and owns, taken as they are.

        No copies and no checks: ``origin`` float64 (3,), ``points`` C-contiguous float64
        (N, 3), ``hit`` bool (N,). Everything else should use the constructor.
        """
        cloud = object.__new__(cls)
        for name, value in (("origin", origin), ("points", points), ("hit", hit)):
            object.__setattr__(cloud, name, _readonly(value))
        object.__setattr__(cloud, "max_range", float(max_range))
        return cloud

    def __len__(self) -> int:
        return int(self.points.shape[0])

    @property
    def hits(self) -> np.ndarray:
        """(K, 3) end points of the rays that hit a surface."""
        return self.points[self.hit]
