"""The combined scenario: known no-fly zones, unseen static obstacles and moving UAVs at once.

One episode's data joins the three paper scenarios' (``restricted_area``, ``static_obstacles``,
``dynamic_obstacle``): the zones are known in advance, the boxes and cylinders only through
the map, the other multirotors only through the tracker. Each part obeys its own scenario's
rules (the constructor builds the three and lets them check), and the parts must fit
together: every moving UAV's straight path keeps ``MOVER_CLEARANCE`` from every static
obstacle (they fly under their own controllers and do not avoid anything).

A layout is feasible when a path from the start to the target keeps the vehicle's radius plus
a margin (the clearance) from every obstacle and the ground, and the paper's ``SAFETY_MARGIN``
(2 m) plus the same clearance from every zone, so that the airframe with its margin keeps 2 m:
the ground-truth planner of ``uav_nav_env.scenarios.feasibility`` proves it, with each zone a
prism over its rectangle grown by ``SAFETY_MARGIN``, through all heights, that the planner
inflates by the clearance as it does every solid. Random layouts
(``random_navigation``) are proven at generation time; the moving UAVs are then timed to meet
the UAV along that proven path. The moving UAVs are not part of the proof: their conflicts are
meant to be avoided, as in the dynamic scenario. Under the dynamic scenario's crossing rule 2
(the default, ``CROSSING_RULES``) their "from below" climbs are timed as every other kind's,
and no two of them come within ``MOVER_SEPARATION`` of each other, flying or hovering.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_nav_env._validate import check_keys, integer, number_in
from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.geometry.planar import Rect
from uav_nav_env.scenarios.dynamic_obstacle import (
    CROSSING_KINDS,
    MAX_RANDOM_OBSTACLES,
    MIN_FLIGHT_HEIGHT,
    MOVER_SEPARATION,
    DynamicObstacleScenario,
    ObstaclePath,
    _conflict,
    check_overtaking,
    crossing_rules_of,
    mover_gap,
    obstacle_speed_of,
    paths_of,
)
from uav_nav_env.scenarios.restricted_area import (
    SAFETY_MARGIN,
    RestrictedAreaScenario,
    Zone,
    random_restricted_area,
)
from uav_nav_env.scenarios.static_obstacles import (
    FEASIBILITY_RESOLUTION,
    BoxObstacle,
    CylinderObstacle,
    StaticObstacleScenario,
    boxes_of,
    cylinders_of,
    density_fraction,
    draw_obstacles,
    too_large_to_prove,
)

__all__ = [
    "MOVER_CLEARANCE",
    "NAVIGATION_CASES",
    "NavigationScenario",
    "navigation_mix",
    "random_navigation",
]

MOVER_CLEARANCE = 1.0
"""Least distance from a moving UAV's straight path (its centre) to any static obstacle, m:
the firefly's radius (0.315 m, arms and rotors) and room for its tracking error."""

ZONE_OBSTACLE_GAP = SAFETY_MARGIN + 0.5
"""Random layouts keep static obstacles' footprints this far from every zone, m: the band the
paper's detours fly along stays clear of boxes (a detour's way on can still be blocked)."""

_MOVER_DRAWS = 20
"""Tries at the moving UAVs of one random static layout before the layout is drawn again."""


@dataclass(frozen=True)
class NavigationScenario:
    """Start, target, zones, static obstacles and moving UAVs of one episode.

    Attributes:
        start: Where the UAV starts, m: its feet on the ground at z = 0, or hovering with its
            centre of gravity there when z > 0 (as the dynamic scenario's).
        target: Where it must go, m.
        zones: Restricted areas, ``Zone``s or ``(xmin, xmax, ymin, ymax)``.
        boxes: Static boxes, ``BoxObstacle``s or ``(center, half_extents)``.
        cylinders: Static cylinders, ``CylinderObstacle``s or ``(center, radius, height)``.
        obstacles: Moving UAVs' paths, ``ObstaclePath``s or ``(start, target)`` (may be none).
        name: The named case, "random" or "custom".

    Raises:
        ValueError: A part that its own scenario refuses (see ``RestrictedAreaScenario``,
            ``StaticObstacleScenario``, ``DynamicObstacleScenario``), or a moving UAV whose path
            comes within ``MOVER_CLEARANCE`` of a static obstacle; the message names the value.
    """

    start: tuple[float, float, float]
    target: tuple[float, float, float]
    zones: tuple[Zone, ...] = ()
    boxes: tuple[BoxObstacle, ...] = ()
    cylinders: tuple[CylinderObstacle, ...] = ()
    obstacles: tuple[ObstaclePath, ...] = ()
    name: str = "custom"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ValueError(f"name must be a string, got {self.name!r}")
        restricted = RestrictedAreaScenario(self.start, self.target, self.zones, self.name)
        static = StaticObstacleScenario(
            restricted.start, restricted.target, boxes_of("boxes", self.boxes),
            cylinders_of("cylinders", self.cylinders), self.name,
        )  # fmt: skip
        movers = paths_of("obstacles", self.obstacles)
        if movers:
            DynamicObstacleScenario(static.start, static.target, movers, self.name)
        elif 0.0 < static.start[2] < MIN_FLIGHT_HEIGHT:
            raise ValueError(  # the dynamic scenario's rule, with or without movers
                f"start must stand on the ground (z = 0) or hover at least {MIN_FLIGHT_HEIGHT} "
                f"m up (its centre of gravity), got z = {static.start[2]:g} in {static.start}"
            )
        for field, value in (
            ("start", static.start), ("target", static.target), ("zones", restricted.zones),
            ("boxes", static.boxes), ("cylinders", static.cylinders), ("obstacles", movers),
        ):  # fmt: skip
            object.__setattr__(self, field, value)
        for i, path in enumerate(movers):
            near, which = _segment_clearance(path.start, path.target, static)
            if near < MOVER_CLEARANCE:
                raise ValueError(
                    f"obstacles[{i}] flies {path.start} -> {path.target}, {near:.2f} m from "
                    f"{which}; a moving UAV's path must keep {MOVER_CLEARANCE} m from every "
                    "static obstacle (it does not avoid them)"
                )

    @property
    def restricted(self) -> RestrictedAreaScenario:
        """The zones part, as the restricted-area scenario."""
        return RestrictedAreaScenario(self.start, self.target, self.zones, self.name)

    @property
    def static(self) -> StaticObstacleScenario:
        """The static obstacles part, as the static-obstacle scenario."""
        return StaticObstacleScenario(
            self.start, self.target, self.boxes, self.cylinders, self.name
        )

    def arena(self, margin: float = 6.0, headroom: float = 3.0) -> AABB:
        """Everything (zones, obstacles, the movers' paths) plus ``margin`` around.

        ``headroom`` above the highest of the target, the obstacles and the movers' points,
        from half a metre below the ground.
        """
        xs, ys, tops = self.static.extents()
        xs += [v for z in self.zones for v in (z.xmin, z.xmax)]
        ys += [v for z in self.zones for v in (z.ymin, z.ymax)]
        for o in self.obstacles:
            for p in (o.start, o.target):
                xs.append(p[0])
                ys.append(p[1])
                tops.append(p[2])
        return AABB.arena(xs, ys, max(tops) + headroom, margin)

    def safe_path(self, clearance: float) -> list[tuple[float, float, float]] | None:
        """A safe path from the start to the target, or None (see the module docstring).

        It keeps ``clearance`` from the obstacles and the ground, and ``SAFETY_MARGIN`` plus
        ``clearance`` from the zones' rectangles; cached per layout and clearance (each call
        returns its own list).
        """
        clearance = number_in("clearance", clearance, 0.0, 10.0, "m", open_lo=True)
        path = _safe_path(self, clearance)
        return None if path is None else list(path)

    def check_feasible(self, clearance: float) -> None:
        """Refuse a layout where no path keeps ``clearance`` and the zones' margin.

        Raises:
            ValueError: No such path, naming the clearance and the margin.
        """
        if self.safe_path(clearance) is None:
            raise ValueError(
                f"no path from the start {self.start} to the target {self.target} keeps "
                f"{clearance:.3g} m (the vehicle's radius plus a margin) from every obstacle "
                f"and the ground and {SAFETY_MARGIN + clearance:.3g} m (SAFETY_MARGIN, "
                f"{SAFETY_MARGIN:g} m, plus that clearance) from every zone: the layout is "
                "infeasible"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form; ``from_dict`` reads it back."""
        return {
            "name": self.name,
            "start": list(self.start),
            "target": list(self.target),
            "zones": [list(z.as_tuple()) for z in self.zones],
            "boxes": [[list(b.center), list(b.half_extents)] for b in self.boxes],
            "cylinders": [[list(c.center), c.radius, c.height] for c in self.cylinders],
            "obstacles": [[list(o.start), list(o.target)] for o in self.obstacles],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> NavigationScenario:
        """Read a scenario written by ``to_dict``.

        Raises:
            ValueError: Unknown or missing keys, or any value the constructor refuses.
        """
        keys = {"name", "start", "target", "zones", "boxes", "cylinders", "obstacles"}
        check_keys(data, keys, {"start", "target"})
        return cls(
            data["start"], data["target"], data.get("zones", ()), data.get("boxes", ()),
            data.get("cylinders", ()), data.get("obstacles", ()), data.get("name", "custom"),
        )  # fmt: skip


def _segment_clearance(
    a: Sequence[float], b: Sequence[float], static: StaticObstacleScenario
) -> tuple[float, str]:
    """Distance from the segment ``a``-``b`` to the nearest static obstacle, and which it is.

    Sampled every 5 cm along the segment, so within 2.5 cm of the true distance.
    """
    n = max(2, math.ceil(math.dist(a, b) / 0.05) + 1)
    u = np.linspace(0.0, 1.0, n)[:, None]
    pts = np.asarray(a, dtype=np.float64) + u * (np.asarray(b, dtype=np.float64) - a)
    best, which = math.inf, "no obstacle"
    if static.boxes:
        centers = np.array([o.center for o in static.boxes])
        halves = np.array([o.half_extents for o in static.boxes])
        out = np.maximum(np.abs(pts[:, None, :] - centers) - halves, 0.0)
        d = np.linalg.norm(out, axis=2).min(axis=0)
        i = int(np.argmin(d))
        best, which = float(d[i]), f"boxes[{i}] {(static.boxes[i].center, halves[i].tolist())}"
    if static.cylinders:
        centers = np.array([c.center for c in static.cylinders])
        radii = np.array([c.radius for c in static.cylinders])
        heights = np.array([c.height for c in static.cylinders])
        rel = pts[:, None, :] - centers
        radial = np.maximum(np.hypot(rel[..., 0], rel[..., 1]) - radii, 0.0)
        vertical = np.maximum(np.abs(rel[..., 2]) - heights / 2, 0.0)
        d = np.hypot(radial, vertical).min(axis=0)
        i = int(np.argmin(d))
        if d[i] < best:
            c = static.cylinders[i]
            best, which = float(d[i]), f"cylinders[{i}] {(c.center, c.radius, c.height)}"
    return best, which


def _zone_prisms(scenario: NavigationScenario, arena: AABB) -> list[tuple[Any, Any]]:
    """Each zone grown by the safety margin, as a box through every height of the arena."""
    z0, z1 = arena.lo[2] - 1.0, arena.hi[2] + 1.0
    prisms = []
    for zone in scenario.zones:
        g = zone.inflate(SAFETY_MARGIN)
        center = ((g.xmin + g.xmax) / 2, (g.ymin + g.ymax) / 2, (z0 + z1) / 2)
        half = ((g.xmax - g.xmin) / 2, (g.ymax - g.ymin) / 2, (z1 - z0) / 2)
        prisms.append((center, half))
    return prisms


@functools.lru_cache(maxsize=256)
def _safe_path(
    scenario: NavigationScenario, clearance: float
) -> tuple[tuple[float, float, float], ...] | None:
    from uav_nav_env.scenarios.feasibility import GroundTruthGrid, plan

    arena = scenario.arena()
    too_large = too_large_to_prove(arena, "the start, target, zones, obstacles and movers")
    if too_large is not None:
        raise ValueError(too_large)
    boxes = [(b.center, b.half_extents) for b in scenario.boxes]
    grid = GroundTruthGrid(
        arena, FEASIBILITY_RESOLUTION, clearance, boxes + _zone_prisms(scenario, arena),
        [(c.center, c.radius, c.height) for c in scenario.cylinders],
    )  # fmt: skip
    low = next(
        (z for z in (grid.center((0, 0, k))[2] for k in range(grid.shape[2])) if z > clearance),
        None,
    )
    if low is None:
        return None
    sx, sy, sz = scenario.start
    tx, ty, tz = scenario.target
    goal = (tx, ty, max(tz, low))
    for take_off in ((sx, sy, max(sz, low)), (sx, sy, max(sz + 1.0, low))):
        path = plan(grid, take_off, goal)
        if path is not None:
            return (scenario.start, *path)
    return None


def navigation_mix(difficulty: float) -> tuple[float, int]:
    """A random layout's obstacle footprint fraction and number of moving UAVs at ``difficulty``.

    0.03 (sparse) and no mover at 0, 0.07 (medium) and one at 0.5 (the default), 0.11 and two
    at 1; the zones follow the restricted area's ``difficulty_ranges``.
    """
    d = number_in("difficulty", difficulty, 0.0, 1.0)
    return 0.03 + 0.08 * d, round(2 * d)


def random_navigation(
    rng: np.random.Generator, difficulty: float = 0.5, max_zones: int = 4,
    density: str | float | None = None, movers: int | None = None,
    obstacle_speed: float = 1.0, crossing: str | None = None, clearance: float = 0.55,
    max_attempts: int = 500, crossing_rules: int = 2,
) -> NavigationScenario:  # fmt: skip
    """A feasible random layout drawn from ``rng``.

    Zones as the restricted area draws them at ``difficulty`` (at least one on the straight
    line), static obstacles over the ground between start and target (``density``, or the
    difficulty's fraction, see ``navigation_mix``) kept ``ZONE_OBSTACLE_GAP`` from the zones,
    then ``movers`` moving UAVs (the difficulty's number if ``None``; 0 to 4), each on a
    conflict of ``crossing`` kind (any if ``None``) with the UAV flying the proven safe path
    at its nominal speed. The whole layout is drawn again when the planner finds no safe path
    (or the movers' draws all meet an obstacle), up to ``max_attempts`` times: a dense layout
    with 4 movers took up to 79 draws over 200 seeds (median 12), so the default leaves room.

    ``crossing_rules`` (1 or 2, default 2) is the dynamic scenario's version of the conflict
    rules (``CROSSING_RULES``): under 2, a "from below" mover flies its whole timed run-up on a
    climb made shallower where needed, and the movers are drawn again when two of them, each
    flying its straight path at ``obstacle_speed`` from the start of the episode and then
    hovering at its target (as the env flies them), would come within ``MOVER_SEPARATION``
    (their radii plus 0.5 m) of each other, hovering included (``mover_gap``). Rule 1 is the
    first generator, bit for bit.

    Raises:
        ValueError: A bad argument, naming it.
        RuntimeError: No feasible layout in ``max_attempts`` draws.
    """
    fraction, default_movers = navigation_mix(difficulty)
    if density is not None:
        fraction = density_fraction(density)
    n_movers = default_movers if movers is None else movers
    n_movers = integer("movers", n_movers, 0, MAX_RANDOM_OBSTACLES)
    if crossing is not None and not (isinstance(crossing, str) and crossing in CROSSING_KINDS):
        raise ValueError(f"unknown crossing {crossing!r}; choose from {list(CROSSING_KINDS)}")
    check_overtaking(crossing, n_movers)
    speed = obstacle_speed_of("obstacle_speed", obstacle_speed)
    max_attempts = integer("max_attempts", max_attempts, 1, 10_000)
    rules = crossing_rules_of("crossing_rules", crossing_rules)
    for _ in range(max_attempts):
        layout = random_restricted_area(rng, max_zones, difficulty=difficulty)
        start, target, zones = layout.start, layout.target, layout.zones
        lo = np.minimum(start[:2], target[:2]) - 3.0
        hi = np.maximum(start[:2], target[:2]) + 3.0
        boxes, cylinders = draw_obstacles(
            rng, lo, hi, fraction, ((*start[:2], 0.3), target),
            functools.partial(_near_a_zone, [z.inflate(ZONE_OBSTACLE_GAP) for z in zones]),
        )  # fmt: skip
        still = NavigationScenario(start, target, zones, tuple(boxes), tuple(cylinders))
        path = still.safe_path(clearance)
        if path is None:
            continue
        if n_movers == 0:
            return NavigationScenario(
                start, target, zones, still.boxes, still.cylinders, (), "random"
            )
        for _ in range(_MOVER_DRAWS):
            paths = _movers(rng, path, n_movers, crossing, speed, rules)
            if rules >= 2 and mover_gap(paths, speed) < MOVER_SEPARATION:
                continue  # two movers would fly (or hover) into each other: again
            try:
                return NavigationScenario(
                    start, target, zones, still.boxes, still.cylinders, paths, "random"
                )
            except ValueError:
                continue  # a mover's path meets an obstacle, or starts too close: again
    raise RuntimeError(f"no feasible layout in {max_attempts} draws at difficulty {difficulty!r}")


def _movers(
    rng: np.random.Generator, path: Sequence[Sequence[float]], n: int, kind: str | None,
    speed: float, rules: int,
) -> tuple[ObstaclePath, ...]:  # fmt: skip
    """``n`` conflicts with a UAV flying ``path``: each meets it at a point along the path.

    ``rules``: the crossing rules' version (``CROSSING_RULES``), for each ``_conflict``.
    """
    p = np.asarray(path, dtype=np.float64)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(along[-1])
    cruise = float(p[-1, 2])
    out = []
    for k in range(n):
        name = kind if kind is not None else CROSSING_KINDS[int(rng.integers(len(CROSSING_KINDS)))]
        fraction = rng.uniform(0.35, 0.65) if n == 1 else (k + 1) / (n + 1)
        s = fraction * total
        i = min(int(np.searchsorted(along, s, side="right")) - 1, len(seg) - 1)
        u = (p[i + 1] - p[i]) / max(seg[i], 1e-9)
        heading = np.array([u[0], u[1], 0.0])
        norm = float(np.linalg.norm(heading))
        heading = heading / norm if norm > 1e-6 else np.array([1.0, 0.0, 0.0])
        meet = p[i] + u * (s - along[i])
        # The UAV flies at about its target's height after take-off: meet it there.
        meet[2] = max(cruise, 1.0)
        out.append(_conflict(rng, name, heading, meet, s, speed, rules))
    return tuple(out)


def _near_a_zone(
    keep_out: Sequence[Rect], boxes: list[BoxObstacle], cylinders: list[CylinderObstacle]
) -> bool:
    """Whether a draw's footprint overlaps one of the rectangles kept free of obstacles."""
    feet = [_footprint(b) for b in boxes] + [_disc(c) for c in cylinders]
    return any(_overlap(f, z) for f in feet for z in keep_out)


def _footprint(b: BoxObstacle) -> Rect:
    (cx, cy, _), (hx, hy, _) = b.center, b.half_extents
    return Rect(cx - hx, cx + hx, cy - hy, cy + hy)


def _disc(c: CylinderObstacle) -> Rect:
    cx, cy, _ = c.center
    return Rect(cx - c.radius, cx + c.radius, cy - c.radius, cy + c.radius)


def _overlap(a: Rect, b: Rect) -> bool:
    return a.xmin < b.xmax and b.xmin < a.xmax and a.ymin < b.ymax and b.ymin < a.ymax


NAVIGATION_CASES: dict[str, NavigationScenario] = {
    # Table I's case 1.1 (the target 30 m on, a zone across the way) with a wall standing
    # across the detour on either side of the zone: 3 m high, 7 m long, from the margin out.
    "zone-wall": NavigationScenario(
        (0.0, 0.0, 0.0), (30.0, 0.0, 2.0), (Zone(10.0, 15.0, -4.0, 4.0),),
        (
            BoxObstacle((12.5, 10.0, 1.5), (0.2, 3.5, 1.5)),
            BoxObstacle((12.5, -10.0, 1.5), (0.2, 3.5, 1.5)),
        ),
        name="zone-wall",
    ),
    # Table III's case 4.1 (a UAV crossing at right angles) inside a corridor of boxes, the
    # crossing UAV passing through a gap in both of its walls.
    "corridor-crossing": NavigationScenario(
        (0.0, -6.0, 2.0), (0.0, 4.0, 2.0),
        boxes=(
            BoxObstacle((-2.0, -3.1, 2.0), (0.2, 1.9, 2.0)),
            BoxObstacle((2.0, -3.1, 2.0), (0.2, 1.9, 2.0)),
            BoxObstacle((-2.0, 2.1, 2.0), (0.2, 0.9, 2.0)),
            BoxObstacle((2.0, 2.1, 2.0), (0.2, 0.9, 2.0)),
        ),
        obstacles=(ObstaclePath((-6.0, 0.0, 2.0), (6.0, 0.0, 2.0)),),
        name="corridor-crossing",
    ),
}  # fmt: skip
"""Named layouts that combine the paper's cases: a zone with a wall across each of its
detours, and a crossing inside a corridor of boxes."""
