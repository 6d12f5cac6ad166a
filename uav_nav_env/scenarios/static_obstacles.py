"""The static-obstacle scenario: unseen boxes, pillars, walls with gaps and overhangs.

The UAV flies from a start to a 3-D target through a world it has never seen. Obstacles are
data: axis-aligned boxes by centre and half extents, upright cylinders by centre, radius and
height. Named layouts (``wall``, ``pillars``, ``overhang``, ``corridor``) and random worlds by
density; every random world is proven feasible at generation time by a planner on the ground
truth (``uav_nav_env.scenarios.feasibility``), which never reaches the policy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_nav_env._validate import check_keys, finite_triple, positive_number
from uav_nav_env.geometry.aabb import AABB

__all__ = [
    "DENSITIES",
    "STATIC_CASES",
    "BoxObstacle",
    "CylinderObstacle",
    "StaticObstacleScenario",
    "random_static_obstacles",
]

START_CLEARANCE = 0.5
"""Start and target must lie at least this far from every obstacle, m."""

DENSITIES: dict[str, float] = {"sparse": 0.03, "medium": 0.07, "dense": 0.14}
"""Named densities: the fraction of the arena's ground area that obstacle footprints cover."""


@dataclass(frozen=True)
class BoxObstacle:
    """An axis-aligned box by centre and half extents, m."""

    center: tuple[float, float, float]
    half_extents: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", finite_triple("box center", self.center))
        half = finite_triple("box half_extents", self.half_extents)
        if min(half) <= 0:
            raise ValueError(f"box half_extents must be positive, got {half}")
        object.__setattr__(self, "half_extents", half)

    @property
    def aabb(self) -> AABB:
        """The box as an ``AABB``."""
        return AABB.from_center(self.center, self.half_extents)

    def distance(self, p: Sequence[float]) -> float:
        """Distance from a point to the box, m (0 inside)."""
        return self.aabb.distance(p)

    @property
    def top(self) -> float:
        """Height of the top face, m."""
        return self.center[2] + self.half_extents[2]


@dataclass(frozen=True)
class CylinderObstacle:
    """An upright cylinder by centre, radius and height, m."""

    center: tuple[float, float, float]
    radius: float
    height: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", finite_triple("cylinder center", self.center))
        object.__setattr__(self, "radius", positive_number("cylinder radius", self.radius))
        object.__setattr__(self, "height", positive_number("cylinder height", self.height))

    def distance(self, p: Sequence[float]) -> float:
        """Distance from a point to the cylinder, m (0 inside)."""
        cx, cy, cz = self.center
        radial = max(math.hypot(p[0] - cx, p[1] - cy) - self.radius, 0.0)
        vertical = max(abs(p[2] - cz) - self.height / 2, 0.0)
        return math.hypot(radial, vertical)

    @property
    def top(self) -> float:
        """Height of the top face, m."""
        return self.center[2] + self.height / 2


@dataclass(frozen=True)
class StaticObstacleScenario:
    """Start, target and the obstacles of one episode.

    Attributes:
        start: Where the vehicle stands (its feet), m; z = 0 is on the ground.
        target: Where it must go, m.
        boxes: Box obstacles.
        cylinders: Cylinder obstacles.
        name: The named layout, "random" or "custom".
    """

    start: tuple[float, float, float]
    target: tuple[float, float, float]
    boxes: tuple[BoxObstacle, ...] = ()
    cylinders: tuple[CylinderObstacle, ...] = ()
    name: str = "custom"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", finite_triple("start", self.start))
        object.__setattr__(self, "target", finite_triple("target", self.target))
        object.__setattr__(self, "boxes", tuple(_box(b) for b in self.boxes))
        object.__setattr__(self, "cylinders", tuple(_cylinder(c) for c in self.cylinders))
        if self.target[2] < 0 or self.start[2] < 0:
            raise ValueError(
                f"start and target must not be below the ground: {self.start}, {self.target}"
            )
        for what, p in (("start", self.start), ("target", self.target)):
            near = self.clearance(p)
            if near < START_CLEARANCE:
                raise ValueError(
                    f"{what} {p} is {near:.2f} m from an obstacle; it needs {START_CLEARANCE} m"
                )

    def clearance(self, p: Sequence[float]) -> float:
        """Distance from a point to the nearest obstacle, m (inf with none)."""
        d = [b.distance(p) for b in self.boxes] + [c.distance(p) for c in self.cylinders]
        return min(d, default=math.inf)

    def arena(self, margin: float = 4.0, headroom: float = 3.0) -> AABB:
        """The region the episode may use.

        Everything plus ``margin`` around and ``headroom`` above the highest of the target and
        the obstacles, from half a metre below the ground.
        """
        xs = [self.start[0], self.target[0]]
        ys = [self.start[1], self.target[1]]
        tops = [self.target[2], self.start[2]]
        for b in self.boxes:
            lo, hi = b.aabb.lo, b.aabb.hi
            xs += [lo[0], hi[0]]
            ys += [lo[1], hi[1]]
            tops.append(hi[2])
        for c in self.cylinders:
            xs += [c.center[0] - c.radius, c.center[0] + c.radius]
            ys += [c.center[1] - c.radius, c.center[1] + c.radius]
            tops.append(c.top)
        top = max(tops) + headroom
        return AABB.arena(xs, ys, top, margin)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form; ``from_dict`` reads it back."""
        return {
            "name": self.name,
            "start": list(self.start),
            "target": list(self.target),
            "boxes": [[list(b.center), list(b.half_extents)] for b in self.boxes],
            "cylinders": [[list(c.center), c.radius, c.height] for c in self.cylinders],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> StaticObstacleScenario:
        """Read a scenario written by ``to_dict``; unknown or missing keys raise ``ValueError``."""
        check_keys(data, {"name", "start", "target", "boxes", "cylinders"}, {"start", "target"})
        return cls(
            data["start"], data["target"],
            tuple(_box(b) for b in data.get("boxes", [])),
            tuple(_cylinder(c) for c in data.get("cylinders", [])),
            str(data.get("name", "custom")),
        )  # fmt: skip


def _box(value: BoxObstacle | Sequence[Any]) -> BoxObstacle:
    if isinstance(value, BoxObstacle):
        return value
    try:
        center, half = value
    except (TypeError, ValueError):
        raise ValueError(f"a box is (center, half_extents), got {value!r}") from None
    return BoxObstacle(center, half)


def _cylinder(value: CylinderObstacle | Sequence[Any]) -> CylinderObstacle:
    if isinstance(value, CylinderObstacle):
        return value
    try:
        center, radius, height = value
    except (TypeError, ValueError):
        raise ValueError(f"a cylinder is (center, radius, height), got {value!r}") from None
    return CylinderObstacle(center, radius, height)


def _wall_with_gap(
    x: float, y0: float, y1: float, gap_lo: float, gap_hi: float, height: float, thick: float
) -> list[BoxObstacle]:
    """A wall across y at ``x`` from y0 to y1, open between gap_lo and gap_hi."""
    t = thick / 2
    parts = []
    for a, b in ((y0, gap_lo), (gap_hi, y1)):
        if b - a > 1e-6:
            parts.append(BoxObstacle((x, (a + b) / 2, height / 2), (t, (b - a) / 2, height / 2)))
    return parts


STATIC_CASES: dict[str, StaticObstacleScenario] = {
    "wall": StaticObstacleScenario(
        (0.0, 0.0, 0.0), (12.0, 0.0, 2.0),
        tuple(_wall_with_gap(6.0, -8.0, 8.0, 1.5, 3.5, 4.0, 0.4)), name="wall",
    ),
    "pillars": StaticObstacleScenario(
        (0.0, 0.0, 0.0), (15.0, 0.0, 2.0),
        cylinders=tuple(
            CylinderObstacle((x, y, 2.5), 0.3, 5.0)
            for x in (4.0, 6.5, 9.0, 11.5)
            for y in ((-2.5, 0.0, 2.5) if x in (4.0, 9.0) else (-1.25, 1.25, -3.75, 3.75))
        ),
        name="pillars",
    ),
    "overhang": StaticObstacleScenario(
        (0.0, 0.0, 0.0), (13.0, 0.0, 2.0),
        (BoxObstacle((6.5, 0.0, 2.1), (2.5, 6.0, 0.5)),), name="overhang",
    ),
    "corridor": StaticObstacleScenario(
        (0.0, 0.0, 0.0), (16.0, 0.0, 2.0),
        (
            BoxObstacle((8.0, 1.7, 2.0), (6.0, 0.2, 2.0)),
            BoxObstacle((8.0, -1.7, 2.0), (6.0, 0.2, 2.0)),
            BoxObstacle((8.0, 0.0, 0.6), (0.5, 1.5, 0.6)),
        ),
        name="corridor",
    ),
}  # fmt: skip
"""Named layouts: a wall with a 2 m gap off the straight line, staggered pillars, an overhang
across the cruise height, and a corridor with a low block to climb over."""


def density_fraction(density: str | float) -> float:
    """The footprint fraction of a named density or of a number in (0, 0.5]."""
    if isinstance(density, str):
        if density not in DENSITIES:
            raise ValueError(
                f"unknown density {density!r}; use one of {sorted(DENSITIES)} or a fraction"
            )
        return DENSITIES[density]
    f = float(density)
    if not (math.isfinite(f) and 0.0 < f <= 0.5):
        raise ValueError(
            f"density must be a named density or a fraction in (0, 0.5], got {density!r}"
        )
    return f


def random_static_obstacles(
    rng: np.random.Generator,
    density: str | float = "medium",
    clearance: float = 0.55,
    max_attempts: int = 50,
) -> StaticObstacleScenario:
    """A random world of obstacles, proven feasible for a body of ``clearance`` metres radius.

    Start and target lie 10-30 m apart, the target at 1-4 m height. Obstacles (boxes, pillars,
    walls with a gap, overhangs) are drawn until their footprints cover the density's fraction
    of the region between and around start and target; a grid planner on the ground truth then
    proves a path exists, or the world is drawn again.
    """
    from uav_nav_env.scenarios.feasibility import GroundTruthGrid, plan

    fraction = density_fraction(density)
    for _ in range(max_attempts):
        distance = float(rng.uniform(10.0, 30.0))
        heading = float(rng.uniform(-math.pi, math.pi))
        target = (
            distance * math.cos(heading),
            distance * math.sin(heading),
            float(rng.uniform(1.0, 4.0)),
        )
        lo = np.minimum((0.0, 0.0), target[:2]) - 3.0
        hi = np.maximum((0.0, 0.0), target[:2]) + 3.0
        area = float(np.prod(hi - lo))
        boxes: list[BoxObstacle] = []
        cylinders: list[CylinderObstacle] = []
        covered = 0.0
        for _ in range(400):
            if covered >= fraction * area:
                break
            kind = rng.choice(["box", "pillar", "wall", "overhang"], p=[0.45, 0.3, 0.15, 0.1])
            cx, cy = (float(v) for v in rng.uniform(lo, hi))
            new_boxes: list[BoxObstacle] = []
            new_cyl: list[CylinderObstacle] = []
            if kind == "box":
                hx, hy = (float(v) for v in rng.uniform(0.25, 1.5, size=2))
                hz = float(rng.uniform(0.5, 2.5))
                new_boxes.append(BoxObstacle((cx, cy, hz), (hx, hy, hz)))
                foot = 4 * hx * hy
            elif kind == "pillar":
                r, h = float(rng.uniform(0.15, 0.5)), float(rng.uniform(2.0, 6.0))
                new_cyl.append(CylinderObstacle((cx, cy, h / 2), r, h))
                foot = math.pi * r * r
            elif kind == "wall":
                length, h = float(rng.uniform(5.0, 10.0)), float(rng.uniform(2.5, 5.0))
                gap = float(rng.uniform(1.5, 3.0))
                g0 = float(rng.uniform(-length / 2 + 0.5, length / 2 - gap - 0.5))
                wall = _wall_with_gap(0.0, -length / 2, length / 2, g0, g0 + gap, h, 0.3)
                along_y = bool(rng.integers(2))
                for b in wall:
                    (bx, by, bz), (tx, ty, tz) = b.center, b.half_extents
                    if along_y:
                        new_boxes.append(BoxObstacle((cx + bx, cy + by, bz), (tx, ty, tz)))
                    else:
                        new_boxes.append(BoxObstacle((cx + by, cy + bx, bz), (ty, tx, tz)))
                foot = 0.3 * (length - gap)
            else:
                hx, hy = (float(v) for v in rng.uniform(1.0, 3.0, size=2))
                z0, thick = float(rng.uniform(1.2, 2.5)), float(rng.uniform(0.3, 1.0))
                new_boxes.append(BoxObstacle((cx, cy, z0 + thick / 2), (hx, hy, thick / 2)))
                foot = 4 * hx * hy * 0.5  # an overhang blocks only a band of heights
            start_feet, target_p = (0.0, 0.0, 0.3), target
            near = [b.distance(p) for b in new_boxes for p in (start_feet, target_p)]
            near += [c.distance(p) for c in new_cyl for p in (start_feet, target_p)]
            if min(near) < 1.5:
                continue
            boxes += new_boxes
            cylinders += new_cyl
            covered += foot
        scenario = StaticObstacleScenario(
            (0.0, 0.0, 0.0), target, tuple(boxes), tuple(cylinders), "random"
        )
        arena = scenario.arena()
        grid = GroundTruthGrid(
            arena, 0.25, clearance,
            [(b.center, b.half_extents) for b in boxes],
            [(c.center, c.radius, c.height) for c in cylinders],
        )  # fmt: skip
        take_off = (0.0, 0.0, max(clearance + 0.3, 1.0))
        if plan(grid, take_off, target) is not None:
            return scenario
    raise RuntimeError(f"no feasible world in {max_attempts} draws at density {density!r}")
