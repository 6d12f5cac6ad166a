"""The restricted-area scenario: known no-fly zones between a start and a target.

A zone is a vertical prism over ``[xmin, xmax] x [ymin, ymax]`` (all heights), known to the UAV
in advance. The paper's Table I cases are data here; random layouts are drawn from a generator
the env passes (its ``np_random``). A scenario is JSON-serialisable so that any episode can be
replayed exactly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_nav_env._validate import (
    check_keys,
    finite_number,
    finite_triple,
    integer,
    is_sequence,
    number_in,
    sequence_of,
)
from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.geometry.planar import Rect, segment_intersects_rect

__all__ = [
    "TABLE_I",
    "RestrictedAreaScenario",
    "Zone",
    "as_zone",
    "difficulty_ranges",
    "random_restricted_area",
    "smallest_random_arena",
]

SAFETY_MARGIN = 2.0
"""The paper's extension of each zone's bounding box per axis, m."""
RANDOM_DISTANCE = (15.0, 40.0)
"""Range of a random layout's horizontal start-to-target distance, m."""
RANDOM_HEIGHT = (1.0, 4.0)
"""Range of a random layout's target height, m."""


Zone = Rect
"""A restricted area: the vertical prism over ``[xmin, xmax] x [ymin, ymax]``, m (all heights).

It is the planar rectangle the planners and the evaluator use (``geometry.planar.Rect``), so a
zone has one set of rules: inflation, containment, signed distance, segment crossings.
"""


def as_zone(name: str, value: object) -> Zone:
    """``value`` as a zone: a ``Zone``, or four finite numbers ``(xmin, xmax, ymin, ymax)``, m.

    Errors name the value as ``name`` ("zones[1]", say) and what is allowed.
    """
    if isinstance(value, Zone):
        return value
    if not is_sequence(value) or len(value) != 4:
        raise ValueError(f"{name} must be 4 numbers (xmin, xmax, ymin, ymax), m, got {value!r}")
    xmin, xmax, ymin, ymax = (
        finite_number(f"{name} {axis}", v)
        for axis, v in zip(("xmin", "xmax", "ymin", "ymax"), value, strict=True)
    )
    if not xmin < xmax:
        raise ValueError(f"{name} needs xmin < xmax, got xmin={xmin} xmax={xmax}")
    if not ymin < ymax:
        raise ValueError(f"{name} needs ymin < ymax, got ymin={ymin} ymax={ymax}")
    return Zone(xmin, xmax, ymin, ymax)


@dataclass(frozen=True)
class RestrictedAreaScenario:
    """Start, target and the known restricted areas of one episode.

    Attributes:
        start: Where the vehicle stands (its feet), m; z = 0 is on the ground.
        target: Where it must go, m.
        zones: The restricted areas: ``Zone``s or ``(xmin, xmax, ymin, ymax)`` tuples.
        name: The paper's case number, or "random".

    Raises:
        ValueError: ``start`` or ``target`` is not three finite numbers or lies below the
            ground or inside a zone, ``zones`` is not a list of zones, or ``name`` is not a
            string. (How close to a zone the airframe may start or end depends on the vehicle,
            so the env checks that.)
    """

    start: tuple[float, float, float]
    target: tuple[float, float, float]
    zones: tuple[Zone, ...]
    name: str = "custom"

    def __post_init__(self) -> None:
        start, target = finite_triple("start", self.start), finite_triple("target", self.target)
        zones = tuple(sequence_of("zones", self.zones, as_zone, "zones (xmin, xmax, ymin, ymax)"))
        if not isinstance(self.name, str):
            raise ValueError(f"scenario name must be a string, got {self.name!r}")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "target", target)
        object.__setattr__(self, "zones", zones)
        for n, zone in enumerate(zones):
            for what, p in (("start", start), ("target", target)):
                if zone.contains(p[0], p[1]):
                    raise ValueError(
                        f"{what} {p} lies inside restricted zone {n} {zone.as_tuple()}"
                    )
        if target[2] < 0:
            raise ValueError(f"target must not be below the ground, got z = {target[2]}")
        if start[2] < 0:
            raise ValueError(f"start must not be below the ground, got z = {start[2]}")

    def arena(self, margin: float = 10.0, ceiling: float = 6.0) -> AABB:
        """The region the episode may use: start, target and zones plus ``margin`` around.

        It reaches half a metre below the ground so the ground's surface is mapped (see
        ``uav_nav_env.mapping``), and ``ceiling`` metres above the highest of start and target.
        """
        xs = [self.start[0], self.target[0]] + [v for z in self.zones for v in (z.xmin, z.xmax)]
        ys = [self.start[1], self.target[1]] + [v for z in self.zones for v in (z.ymin, z.ymax)]
        top = max(self.start[2], self.target[2]) + ceiling
        return AABB.arena(xs, ys, top, margin)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form; ``from_dict`` reads it back."""
        return {
            "name": self.name,
            "start": list(self.start),
            "target": list(self.target),
            "zones": [list(z.as_tuple()) for z in self.zones],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RestrictedAreaScenario:
        """Read a scenario written by ``to_dict``; unknown or missing keys raise ``ValueError``."""
        check_keys(data, {"name", "start", "target", "zones"}, {"start", "target", "zones"})
        # The values are checked where they are used: a triple or a list of zones, never
        # iterated blindly here.
        return cls(data["start"], data["target"], data["zones"], data.get("name", "custom"))


TABLE_I: dict[str, RestrictedAreaScenario] = {
    case: RestrictedAreaScenario((0.0, 0.0, 0.0), target, (Zone(*zone),), case)
    for case, target, zone in (
        ("1.1", (30.0, 0.0, 2.0), (10.0, 15.0, -4.0, 4.0)),
        ("1.2", (10.0, 3.0, 2.0), (5.0, 15.0, -4.0, 0.0)),
        ("1.3", (20.0, 8.0, 2.0), (10.0, 25.0, -4.0, 4.0)),
        ("1.4", (25.0, 3.0, 2.0), (10.0, 15.0, -4.0, 4.0)),
    )
}
"""The paper's Table I: target and restricted area per case; the start is (0, 0, 0)."""


def difficulty_ranges(
    difficulty: float, max_zones: int
) -> tuple[tuple[float, float], int, tuple[float, float]]:
    """What a random layout at ``difficulty`` draws from: distances, most zones, zone sides.

    At 1 (the hardest, and the default) the target is 15-40 m away with up to ``max_zones``
    zones of 3-12 m sides; at 0 it is 8-15 m away behind one zone of 3 m sides. The ranges
    grow linearly in between. These are the ranges drawn from: ``random_restricted_area``
    redraws a layout whose zone cannot keep its clearance from both ends while crossing the
    path, so at 0 no target nearer than about 9 m is kept (9.1-15 m over 400 seeds).
    """
    d = number_in("difficulty", difficulty, 0.0, 1.0)
    distance = (8.0 + 7.0 * d, 15.0 + 25.0 * d)
    zones = 1 + round(d * (max_zones - 1))
    sides = (3.0, 3.0 + 9.0 * d)
    return distance, zones, sides


def random_restricted_area(
    rng: np.random.Generator,
    max_zones: int = 4,
    margin: float = SAFETY_MARGIN,
    difficulty: float = 1.0,
) -> RestrictedAreaScenario:
    """A feasible random layout drawn from ``rng``.

    At ``difficulty`` 1 (the default) the target lies 15-40 m from the start at 1-4 m height;
    1 to ``max_zones`` zones of 3-12 m sides are placed so that the straight path crosses at
    least one. Lower difficulties draw nearer targets and fewer, smaller zones
    (``difficulty_ranges``). Start and target keep more than the safety margin (plus 1 m)
    from every zone, and the zones' inflated boxes stay at least 1 m apart, so a path that
    keeps the margin always exists. ``margin`` is in [0, 5] m (the paper's 2 m by default).
    """
    max_zones = integer("max_zones", max_zones, 1)
    margin = number_in("margin", margin, 0.0, 5.0, "m")
    distances, most_zones, sides = difficulty_ranges(difficulty, max_zones)
    clearance = margin + 1.0
    for _ in range(1000):
        distance = float(rng.uniform(*distances))
        heading = float(rng.uniform(-math.pi, math.pi))
        start = (0.0, 0.0, 0.0)
        target = (
            distance * math.cos(heading),
            distance * math.sin(heading),
            float(rng.uniform(*RANDOM_HEIGHT)),
        )
        n_zones = int(rng.integers(1, most_zones + 1))
        zones: list[Zone] = []
        for k in range(50 * n_zones):
            if len(zones) == n_zones:
                break
            if k == 0 or not zones:
                # The first zone sits on the straight path.
                s = float(rng.uniform(0.3, 0.7))
                cx, cy = s * target[0], s * target[1]
            else:
                cx = float(rng.uniform(min(0.0, target[0]) - 5, max(0.0, target[0]) + 5))
                cy = float(rng.uniform(min(0.0, target[1]) - 5, max(0.0, target[1]) + 5))
            w, h = (float(v) for v in rng.uniform(*sides, size=2))
            cx += float(rng.uniform(-0.4, 0.4)) * w
            cy += float(rng.uniform(-0.4, 0.4)) * h
            zone = Zone(cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2)
            grown = zone.inflate(clearance)
            if grown.contains(start[0], start[1]) or grown.contains(target[0], target[1]):
                continue
            spaced = zone.inflate(margin + 0.5)
            if any(_overlap(spaced, other.inflate(margin + 0.5)) for other in zones):
                continue
            zones.append(zone)
        if not zones:
            continue
        path = ((start[0], start[1]), (target[0], target[1]))
        if any(segment_intersects_rect(*path, z) for z in zones):
            return RestrictedAreaScenario(start, target, tuple(zones), "random")
    raise RuntimeError("could not draw a feasible restricted-area layout")  # pragma: no cover


def smallest_random_arena() -> AABB:
    """The arena of the smallest layout ``random_restricted_area`` can draw, m.

    The target at the shortest distance and lowest height, straight along an axis (any other
    heading widens the footprint), with no zone beyond the start and target's margin. A map
    that cannot hold this arena can hold no random layout.
    """
    target = (RANDOM_DISTANCE[0], 0.0, RANDOM_HEIGHT[0])
    return RestrictedAreaScenario((0.0, 0.0, 0.0), target, ()).arena()


def _overlap(a: Zone, b: Zone) -> bool:
    return a.xmin < b.xmax and b.xmin < a.xmax and a.ymin < b.ymax and b.ymin < a.ymax
