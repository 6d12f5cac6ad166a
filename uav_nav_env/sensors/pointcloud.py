"""One range scan: ray end points in the world frame and the sensor origin they start from."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uav_nav_env._validate import _as_float, is_real

__all__ = ["PointCloud"]


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _numbers(name: str, value: object, allowed: str) -> np.ndarray:
    """``value`` as a float64 array of real numbers (never strings, bools or ragged lists)."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # ragged nesting
        raise ValueError(f"{name} must be {allowed}, got {value!r:.120}") from None
    if arr.dtype.kind not in "fiu":
        raise ValueError(f"{name} must be {allowed}, got {arr.dtype} values {value!r:.120}")
    return np.array(arr, dtype=np.float64)


def check_max_range(value: object) -> float:
    """A ray's maximum range: a positive number of metres, ``inf`` for none."""
    if not (is_real(value) and _as_float("max_range", value) > 0):
        raise ValueError(f"max_range must be a positive number of metres (inf for none), got "
                         f"{value!r}")  # fmt: skip
    return float(value)  # type: ignore[arg-type]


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
    ValueError: points must be an (N, 3) array of numbers, m, got shape (2,)
    """

    origin: np.ndarray
    points: np.ndarray
    hit: np.ndarray
    max_range: float = math.inf

    def __post_init__(self) -> None:
        origin = _numbers("origin", self.origin, "3 finite numbers (x, y, z), m")
        if origin.shape != (3,) or not np.all(np.isfinite(origin)):
            raise ValueError(f"origin must be 3 finite numbers (x, y, z), m, got {self.origin!r}")
        points = _numbers("points", self.points, "an (N, 3) array of numbers, m")
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(
                f"points must be an (N, 3) array of numbers, m, got shape {points.shape}"
            )
        hit = np.array(self.hit)
        if hit.dtype != np.bool_ or hit.shape != (points.shape[0],):
            raise ValueError(
                f"hit must be a bool array of shape ({points.shape[0]},), "
                f"got {hit.dtype} {hit.shape}"
            )
        max_range = check_max_range(self.max_range)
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
        pts = (
            points
            if isinstance(points, np.ndarray)
            else _numbers("points", points, "an (N, 3) array of numbers, m")
        )
        n = pts.shape[0] if pts.ndim >= 1 else 0
        return cls(origin, pts, np.ones(n, dtype=bool), max_range)  # type: ignore[arg-type]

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
