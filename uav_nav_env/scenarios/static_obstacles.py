"""The static-obstacle scenario: unseen boxes, pillars, walls with gaps and overhangs.

The UAV flies from a start to a 3-D target through a world it has never seen. Obstacles are
data: axis-aligned boxes by centre and half extents, upright cylinders by centre, radius and
height. Named layouts (``wall``, ``pillars``, ``overhang``, ``corridor``) and random worlds by
density; every random world is proven feasible at generation time by a planner on the ground
truth (``uav_nav_env.scenarios.feasibility``), which never reaches the policy.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_nav_env._validate import (
    check_keys,
    integer,
    is_real,
    is_sequence,
    number_in,
    positive_triple,
    sequence_of,
    triple_within,
)
from uav_nav_env.geometry.aabb import AABB

__all__ = [
    "DENSITIES",
    "FEASIBILITY_MARGIN",
    "MAX_DENSITY",
    "MAX_OBSTACLES",
    "STATIC_CASES",
    "WORLD_EXTENT",
    "BoxObstacle",
    "CylinderObstacle",
    "StaticObstacleScenario",
    "density_fraction",
    "draw_obstacles",
    "random_static_obstacles",
    "world_point",
]

START_CLEARANCE = 0.5
"""Start and target must lie at least this far from every obstacle, m."""

WORLD_EXTENT = 500.0
"""Every point of a scenario (start, target, obstacle centres) lies within this many metres of
the origin on each axis (and z >= 0), and no obstacle is larger: the observation carries
positions relative to the UAV within +-1000 m, which two points 1000 m apart still fit."""

MAX_OBSTACLES = 1000
"""Most obstacles (boxes and cylinders together) a static world may hold: each is a PyBullet
body, and a random world places at most 400 (a wall is two boxes), so 800 at the most."""

FEASIBILITY_MARGIN = 0.25
"""Safety margin on top of the vehicle's radius that a feasible world's path keeps from every
obstacle and the ground, m: the planner's clearance is ``vehicle radius + FEASIBILITY_MARGIN``
(the margin also covers the planner's straight moves between cell centres)."""

FEASIBILITY_RESOLUTION = 0.25
"""Cell edge of the ground-truth grid that proves a world feasible, m."""

DENSITIES: dict[str, float] = {"sparse": 0.03, "medium": 0.07, "dense": 0.14}
"""Named densities: the footprint fraction a random world is drawn to, of the ground area of
the box around start and target grown by 3 m (not the arena's, which is larger). Obstacles are
drawn until the sum of their footprints (an overhang's counted half, overlaps twice) reaches
it, so the last one may overshoot: measured over 40 worlds each, the union of the footprints
covers a median 0.041, 0.088 and 0.154 of that box (sparse, medium, dense)."""

MAX_DENSITY = 0.5
"""Largest footprint fraction a random world may be asked for (a number in (0, 0.5])."""

Point = tuple[float, float, float]
"""A point or a size in the world frame, m."""

_LOWEST = (-WORLD_EXTENT, -WORLD_EXTENT, 0.0)
_HIGHEST = (WORLD_EXTENT, WORLD_EXTENT, WORLD_EXTENT)


def world_point(name: str, value: object) -> tuple[float, float, float]:
    """``value`` as a point of a scenario: 3 finite numbers within ``WORLD_EXTENT``, z >= 0."""
    return triple_within(name, value, _LOWEST, _HIGHEST)


@dataclass(frozen=True)
class BoxObstacle:
    """An axis-aligned box by centre and half extents, m."""

    center: tuple[float, float, float]
    half_extents: tuple[float, float, float]

    def __post_init__(self) -> None:
        center, half = _box_values("box", self.center, self.half_extents)
        object.__setattr__(self, "center", center)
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
        values = _cylinder_values("cylinder", self.center, self.radius, self.height)
        for field, value in zip(("center", "radius", "height"), values, strict=True):
            object.__setattr__(self, field, value)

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

    Every point lies within ``WORLD_EXTENT`` (500 m) of the origin on each axis and not below
    the ground; start and target keep ``START_CLEARANCE`` (0.5 m) from every obstacle; there
    are at most ``MAX_OBSTACLES`` (1000) obstacles. Anything else raises ``ValueError`` naming
    the value and what is allowed. Whether a path exists is a separate question
    (``check_feasible``), asked by the env of custom and replayed layouts.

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
        object.__setattr__(self, "start", world_point("start", self.start))
        object.__setattr__(self, "target", world_point("target", self.target))
        object.__setattr__(self, "boxes", boxes_of("boxes", self.boxes))
        object.__setattr__(self, "cylinders", cylinders_of("cylinders", self.cylinders))
        if len(self.boxes) + len(self.cylinders) > MAX_OBSTACLES:
            raise ValueError(
                f"a static world holds at most {MAX_OBSTACLES} obstacles, got "
                f"{len(self.boxes)} boxes and {len(self.cylinders)} cylinders"
            )
        if not isinstance(self.name, str):
            raise ValueError(f"name must be a string, got {self.name!r}")
        for what, p in (("start", self.start), ("target", self.target)):
            near, which = self._nearest(p)
            if near < START_CLEARANCE:
                raise ValueError(
                    f"{what} {p} is {near:.2f} m from an obstacle, {which}; start and target "
                    f"must keep {START_CLEARANCE} m from every obstacle"
                )

    def clearance(self, p: Sequence[float]) -> float:
        """Distance from a point to the nearest obstacle, m (inf with none)."""
        return self._nearest(p)[0]

    def _nearest(self, p: Sequence[float]) -> tuple[float, str]:
        """Distance from a point to the nearest obstacle, m, and which one it is."""
        best, which = math.inf, "no obstacle"
        for i, b in enumerate(self.boxes):
            d = b.distance(p)
            if d < best:
                best, which = d, f"boxes[{i}] {(b.center, b.half_extents)}"
        for i, c in enumerate(self.cylinders):
            d = c.distance(p)
            if d < best:
                best, which = d, f"cylinders[{i}] {(c.center, c.radius, c.height)}"
        return best, which

    def check_feasible(self, clearance: float) -> None:
        """Refuse a world where no path keeps ``clearance`` from start to target.

        The ground-truth planner (``uav_nav_env.scenarios.feasibility``) searches a grid of
        ``FEASIBILITY_RESOLUTION`` cells from above the start, where the vehicle has climbed
        clear of the ground (as low as it can fly, or 1 m up as random worlds are proven), to
        the target, raised as far off the ground as the clearance needs. Start and target snap
        to their cells: one nearer an obstacle than the clearance plus about a cell may count
        as blocked. The answer is cached per layout and clearance, so a replayed world costs
        the search once per process (a few milliseconds for the named layouts' sizes).

        Args:
            clearance: The vehicle's radius plus ``FEASIBILITY_MARGIN``, m.

        Raises:
            ValueError: No such path, saying which end is blocked or that none joins them,
                and naming the clearance; or the world is too large for the planner's grid.
        """
        clearance = number_in("clearance", clearance, 0.0, 10.0, "m", open_lo=True)
        problem = _infeasibility(self, clearance)
        if problem is not None:
            raise ValueError(problem)

    def arena(self, margin: float = 4.0, headroom: float = 3.0) -> AABB:
        """The region the episode may use.

        Everything plus ``margin`` around and ``headroom`` above the highest of the target and
        the obstacles, from half a metre below the ground.
        """
        xs, ys, tops = self.extents()
        return AABB.arena(xs, ys, max(tops) + headroom, margin)

    def extents(self) -> tuple[list[float], list[float], list[float]]:
        """The x and y values and the heights the layout reaches: start, target, obstacles."""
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
        return xs, ys, tops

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
        """Read a scenario written by ``to_dict``.

        Raises:
            ValueError: Unknown or missing keys, or any value the constructor refuses.
        """
        check_keys(data, {"name", "start", "target", "boxes", "cylinders"}, {"start", "target"})
        return cls(
            data["start"], data["target"],
            boxes_of("scenario boxes", data.get("boxes", [])),
            cylinders_of("scenario cylinders", data.get("cylinders", [])),
            data.get("name", "custom"),
        )  # fmt: skip


def boxes_of(name: str, value: object) -> tuple[BoxObstacle, ...]:
    """A list of boxes, each a ``BoxObstacle`` or ``(center, half_extents)``, m."""
    _count(name, value)
    return tuple(sequence_of(name, value, _box, "boxes ((cx, cy, cz), (hx, hy, hz))"))


def cylinders_of(name: str, value: object) -> tuple[CylinderObstacle, ...]:
    """A list of cylinders, each a ``CylinderObstacle`` or ``(center, radius, height)``, m."""
    _count(name, value)
    return tuple(sequence_of(name, value, _cylinder, "cylinders ((cx, cy, cz), radius, height)"))


def _count(name: str, value: object) -> None:
    """Refuse a list longer than ``MAX_OBSTACLES`` before looking at its items."""
    if isinstance(value, Sequence | np.ndarray) and len(value) > MAX_OBSTACLES:
        raise ValueError(
            f"{name} holds {len(value)} obstacles; a static world holds at most {MAX_OBSTACLES}"
        )


def _box_values(name: str, center: object, half: object) -> tuple[Point, Point]:
    # A box may reach below the ground (its centre may not): a block sunk into it is fine.
    return (
        world_point(f"{name} center", center),
        positive_triple(f"{name} half_extents", half, WORLD_EXTENT),
    )


def _cylinder_values(
    name: str, center: object, radius: object, height: object
) -> tuple[Point, float, float]:
    return (
        world_point(f"{name} center", center),
        number_in(f"{name} radius", radius, 0.0, WORLD_EXTENT, "m", open_lo=True),
        number_in(f"{name} height", height, 0.0, WORLD_EXTENT, "m", open_lo=True),
    )


def _parts(name: str, value: object, parts: str, count: int) -> Sequence[Any] | np.ndarray:
    if not is_sequence(value) or len(value) != count:
        raise ValueError(f"{name} must be {parts}, got {value!r}")
    return value


def _box(name: str, value: object) -> BoxObstacle:
    if isinstance(value, BoxObstacle):
        return value
    center, half = _parts(name, value, "(center, half_extents)", 2)
    return BoxObstacle(*_box_values(name, center, half))


def _cylinder(name: str, value: object) -> CylinderObstacle:
    if isinstance(value, CylinderObstacle):
        return value
    center, radius, height = _parts(name, value, "(center, radius, height)", 3)
    return CylinderObstacle(*_cylinder_values(name, center, radius, height))


def draw_obstacles(
    rng: np.random.Generator, lo: Sequence[float] | np.ndarray, hi: Sequence[float] | np.ndarray,
    fraction: float, keep_clear: Sequence[Sequence[float]],
    refuse: Callable[[list[BoxObstacle], list[CylinderObstacle]], bool] | None = None,
) -> tuple[list[BoxObstacle], list[CylinderObstacle]]:  # fmt: skip
    """Obstacles drawn over the ground rectangle ``lo``-``hi`` until they cover ``fraction``.

    Boxes, pillars, walls with a gap and overhangs, as random worlds hold them (at most 400
    draws); a draw that comes within 1.5 m of a point of ``keep_clear`` (the start's feet and
    the target, say), or that ``refuse`` turns down, is dropped.
    """
    boxes: list[BoxObstacle] = []
    cylinders: list[CylinderObstacle] = []
    area = float(np.prod(np.asarray(hi) - np.asarray(lo)))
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
        near = [b.distance(p) for b in new_boxes for p in keep_clear]
        near += [c.distance(p) for c in new_cyl for p in keep_clear]
        if min(near) < 1.5 or (refuse is not None and refuse(new_boxes, new_cyl)):
            continue
        boxes += new_boxes
        cylinders += new_cyl
        covered += foot
    return boxes, cylinders


def too_large_to_prove(arena: AABB, parts: str) -> str | None:
    """Why the feasibility planner cannot take a layout's ``arena``, or None if it can.

    ``parts`` names what sizes the arena, for the advice to bring them closer together.
    """
    from uav_nav_env.scenarios.feasibility import MAX_GRID_CELLS

    cells = math.prod(max(math.ceil(v / FEASIBILITY_RESOLUTION), 1) for v in arena.size)
    if cells <= MAX_GRID_CELLS:
        return None
    size = tuple(round(v, 1) for v in arena.size)
    return (
        f"the layout's arena {size} m is too large to prove a path through it: "
        f"{cells:.3g} cells at {FEASIBILITY_RESOLUTION} m, more than the {MAX_GRID_CELLS} "
        f"the planner allows; bring {parts} closer together"
    )


@functools.lru_cache(maxsize=256)
def _infeasibility(scenario: StaticObstacleScenario, clearance: float) -> str | None:
    """Why no path keeps ``clearance`` from the start to the target, or None if one does."""
    from uav_nav_env.scenarios.feasibility import GroundTruthGrid, plan

    arena = scenario.arena()
    too_large = too_large_to_prove(arena, "the start, target and obstacles")
    if too_large is not None:
        return too_large
    grid = GroundTruthGrid(
        arena, FEASIBILITY_RESOLUTION, clearance, scenario.boxes, scenario.cylinders
    )
    # The lowest cell centre clear of the ground's inflation: where the vehicle can fly.
    low = next(
        (z for z in (grid.center((0, 0, k))[2] for k in range(grid.shape[2])) if z > clearance),
        None,
    )
    if low is None:
        return (
            f"a path must keep {clearance:.3g} m from the ground, and the layout's arena is "
            f"only {arena.size[2]:.3g} m tall: no height is clear to fly at"
        )
    sx, sy, sz = scenario.start
    tx, ty, tz = scenario.target
    # It takes off straight up, from as low as it can fly or from 1 m (as random worlds are
    # proven), whichever is clear: a low block beside the start or a shelf above it.
    take_offs = [(sx, sy, max(sz, low)), (sx, sy, max(sz + 1.0, low))]
    take_offs = [p for p in take_offs if not grid.blocked(p)]
    goal = (tx, ty, max(tz, low))
    rule = (
        f"a path must keep {clearance:.3g} m (the vehicle's radius plus a margin) from every "
        "obstacle and the ground"
    )
    if not take_offs:
        return (
            f"the start {scenario.start} has no room to take off: straight above it, up to 1 m, "
            f"every point lies within {clearance:.3g} m of an obstacle; {rule}"
        )
    if grid.blocked(goal):
        return (
            f"the target {scenario.target} cannot be reached: {goal} lies within "
            f"{clearance:.3g} m of an obstacle; {rule}"
        )
    if all(plan(grid, p, goal) is None for p in take_offs):
        return (
            f"no path from the start {scenario.start} to the target {scenario.target} keeps a "
            f"clearance of {clearance:.3g} m from every obstacle and the ground (the vehicle's "
            "radius plus a margin): the layout is infeasible"
        )
    return None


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
    """The footprint fraction of a named density or of a number in (0, 0.5].

    Raises:
        ValueError: Neither a name in ``DENSITIES`` nor a real number in (0, 0.5] (``None``,
            a list, a bool, NaN); the message lists the names and the range.

    >>> density_fraction("dense"), density_fraction(0.2)
    (0.14, 0.2)
    """
    allowed = f"one of {sorted(DENSITIES)} or a footprint fraction in (0, {MAX_DENSITY:g}]"
    if isinstance(density, str):
        if density not in DENSITIES:
            raise ValueError(f"unknown density {density!r}; density must be {allowed}")
        return DENSITIES[density]
    if not is_real(density):
        raise ValueError(f"density must be {allowed}, got {density!r}")
    f = float(density)
    if not (math.isfinite(f) and 0.0 < f <= MAX_DENSITY):
        raise ValueError(f"density must be {allowed}, got {density!r}")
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
    max_attempts = integer("max_attempts", max_attempts, 1, 1000)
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
        boxes, cylinders = draw_obstacles(rng, lo, hi, fraction, ((0.0, 0.0, 0.3), target))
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
