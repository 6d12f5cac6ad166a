"""The dynamic-obstacle scenario: other multirotors crossing the UAV's way.

Each obstacle is a second multirotor that flies from its start to its target under its own
geometric controller (``uav_nav_env.envs.dynamic_obstacle`` flies it); the scenario is only the
data: the UAV's start and target and one path per obstacle. The paper's Table III is
``TABLE_III``; ``random_crossing`` draws a conflict of a given kind (head-on, crossing,
overtaking, from above, from below) timed so that, flown straight, the two would meet.

Random conflicts follow one of the ``CROSSING_RULES``: 1, the first generator, and 2 (the
default), whose "from below" obstacles climb along a timed run-up as every other kind does
(rule 1 cut their run-up short, so they reached the conflict point early and hovered about
3 m from the UAV's path) and whose obstacles keep apart from each other (``mover_gap``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_nav_env._validate import check_keys, integer, is_sequence, number_in, sequence_of
from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.scenarios.static_obstacles import world_point

__all__ = [
    "CROSSING_KINDS",
    "CROSSING_RULES",
    "MAX_OBSTACLE_SPEED",
    "MAX_OVERTAKEN",
    "MAX_RANDOM_OBSTACLES",
    "MIN_FLIGHT_HEIGHT",
    "MIN_OBSTACLE_SPEED",
    "MIN_PATH_LENGTH",
    "MOVER_RADIUS",
    "MOVER_SEPARATION",
    "TABLE_III",
    "DynamicObstacleScenario",
    "ObstaclePath",
    "check_overtaking",
    "crossing_rules_of",
    "mover_gap",
    "random_crossing",
]

CROSSING_KINDS = ("head-on", "crossing", "overtaking", "from above", "from below")
"""The kinds of conflict ``random_crossing`` draws."""

CROSSING_RULES = (1, 2)
"""The versions of the random-conflict rules (``crossing_rules``), the last the default.

1: the first generator (``UavDynamicObstacle-v0``/``-v1``, ``UavNavigation-v1``). 2: a "from
below" obstacle starts its timed run-up (its speed times the time to meet) as every other kind
does, on a climb made shallower where needed to start no lower than 0.6 m (rule 1 kept the
drawn climb and cut the run-up short, so the obstacle reached the conflict point seconds early
and hovered about 3 m from the UAV's path); and a layout is drawn again when two of its
obstacles would come within ``MOVER_SEPARATION`` of each other (``mover_gap``). Rule 2 draws
the same random numbers as rule 1 for every draw it keeps."""

Point = tuple[float, float, float]
"""A point in the world frame, m."""

MIN_START_SEPARATION = 2.0
"""Starts (the UAV's and every obstacle's) must lie at least this far apart, m, and so must
every obstacle's target from the UAV's (the obstacle hovers there at the end)."""
RANDOM_TARGET_CLEARANCE = 3.0
"""In random crossings, every obstacle ends at least this far from the UAV's target, m."""

UAV_NOMINAL_SPEED = 1.3
"""The baseline's typical ground speed, m/s: random conflicts are timed with it."""

CROSSING_DRAWS = 2000
"""How many layouts ``random_crossing`` draws before it gives up. Each is kept or drawn again
as a whole, so a seed whose layout came within fewer draws draws the same one whatever this
is; two overtaken obstacles need the most (100 draws ran out on 28 of 300 seeds)."""

MOVER_RADIUS = 0.315
"""The obstacles' airframe radius random layouts keep them apart with, m: the firefly's (the
default ``obstacle_vehicle`` and the larger preset; the hummingbird's is 0.27 m)."""
MOVER_SEPARATION = 2 * MOVER_RADIUS + 0.5
"""Least distance between two obstacles of a random layout under crossing rule 2, m (1.13):
the sum of their radii plus a 0.5 m margin for their tracking and timing (see ``mover_gap``)."""

MIN_FLIGHT_HEIGHT = 0.5
"""Lowest a vehicle in the air may start or end, m (its centre of gravity): every obstacle's
start and target, and the UAV's start when it starts hovering (z > 0)."""
MIN_PATH_LENGTH = 0.5
"""Shortest path an obstacle may fly, m: one that starts at its target is a hovering vehicle,
not a moving obstacle."""
MAX_PATHS = 100
"""Most obstacle paths a scenario may hold (the env observes at most ``max_obstacles``)."""
MAX_RANDOM_OBSTACLES = 4
"""Most obstacles a random crossing draws: they meet the UAV at evenly spaced points of its
12-20 m path, and more would crowd it."""
MAX_OVERTAKEN = 2
"""Most obstacles a random ``"overtaking"`` conflict can hold (see ``check_overtaking``)."""
MIN_OBSTACLE_SPEED, MAX_OBSTACLE_SPEED = 0.1, 2.0
"""Obstacle cruise speeds the scenarios take, m/s. Slower than 0.1 m/s an obstacle barely
leaves its start in a 60 s episode. The cap is the speed limit of its position controller; it
flies waypoints 1 m apart and is measured to cruise at 0.9 m/s with the default 1 m/s cap,
never above 1.25 m/s (firefly) or 1.7 m/s (hummingbird) with a higher one, so a cap above
2 m/s would change nothing but the timing of random crossings, which start an obstacle as
far away as the cap times the time to meet."""


@dataclass(frozen=True)
class ObstaclePath:
    """Where one moving obstacle starts and where it flies to, m (centre of gravity)."""

    start: tuple[float, float, float]
    target: tuple[float, float, float]

    def __post_init__(self) -> None:
        start, target = _path_values("obstacle", self.start, self.target)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "target", target)

    @property
    def length(self) -> float:
        """Straight-line length of the path, m."""
        return math.dist(self.start, self.target)


@dataclass(frozen=True)
class DynamicObstacleScenario:
    """The UAV's start and target and the moving obstacles' paths of one episode.

    Every point lies within 500 m of the origin on each axis and not below the ground; the
    UAV's start is on the ground (z = 0) or at least ``MIN_FLIGHT_HEIGHT`` (0.5 m) up, as
    every obstacle's start and target are; each obstacle flies at least ``MIN_PATH_LENGTH``
    (0.5 m); starts lie ``MIN_START_SEPARATION`` (2 m) apart and so do obstacles' targets
    from the UAV's. Anything else raises ``ValueError`` naming the value and the rule.

    Attributes:
        start: Where the UAV starts, m: its feet on the ground at z = 0, or hovering with its
            centre of gravity there when z > 0 (Table III starts at 2 m).
        target: Where it must go, m.
        obstacles: One path per moving obstacle (1 to 100).
        name: The Table III case, the crossing kind, or "custom".
    """

    start: tuple[float, float, float]
    target: tuple[float, float, float]
    obstacles: tuple[ObstaclePath, ...] = ()
    name: str = "custom"

    def __post_init__(self) -> None:
        start = world_point("start", self.start)
        if 0.0 < start[2] < MIN_FLIGHT_HEIGHT:
            raise ValueError(
                f"start must stand on the ground (z = 0) or hover at least {MIN_FLIGHT_HEIGHT} "
                f"m up (its centre of gravity), got z = {start[2]:g} in {start}"
            )
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "target", world_point("target", self.target))
        object.__setattr__(self, "obstacles", paths_of("obstacles", self.obstacles))
        if not isinstance(self.name, str):
            raise ValueError(f"name must be a string, got {self.name!r}")
        if not self.obstacles:
            raise ValueError("a dynamic-obstacle scenario needs at least one obstacle path")
        for i, o in enumerate(self.obstacles):
            gap = math.dist(o.target, self.target)
            if gap < MIN_START_SEPARATION:
                raise ValueError(
                    f"obstacles[{i}] target {o.target} is {gap:.2f} m from the UAV's target "
                    f"{self.target}; a vehicle hovering there would block it (need "
                    f"{MIN_START_SEPARATION} m)"
                )
        starts = [self.start, *(o.start for o in self.obstacles)]
        for i, a in enumerate(starts):
            for b in starts[i + 1 :]:
                if math.dist(a, b) < MIN_START_SEPARATION:
                    raise ValueError(
                        f"starts {a} and {b} are {math.dist(a, b):.2f} m apart; they need "
                        f"{MIN_START_SEPARATION} m"
                    )

    def arena(self, margin: float = 6.0, headroom: float = 3.0) -> AABB:
        """Every start and target plus ``margin`` around and ``headroom`` above the highest."""
        points = [self.start, self.target]
        for o in self.obstacles:
            points += [o.start, o.target]
        xs, ys, zs = zip(*points, strict=True)
        return AABB.arena(xs, ys, max(zs) + headroom, margin)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form; ``from_dict`` reads it back."""
        return {
            "name": self.name,
            "start": list(self.start),
            "target": list(self.target),
            "obstacles": [[list(o.start), list(o.target)] for o in self.obstacles],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> DynamicObstacleScenario:
        """Read a scenario written by ``to_dict``.

        Raises:
            ValueError: Unknown or missing keys, or any value the constructor refuses.
        """
        check_keys(data, {"name", "start", "target", "obstacles"}, {"start", "target", "obstacles"})
        return cls(
            data["start"], data["target"], paths_of("scenario obstacles", data["obstacles"]),
            data.get("name", "custom"),
        )  # fmt: skip


def paths_of(name: str, value: object) -> tuple[ObstaclePath, ...]:
    """A list of obstacle paths, each an ``ObstaclePath`` or ``(start, target)``, m."""
    if isinstance(value, Sequence | np.ndarray) and len(value) > MAX_PATHS:
        raise ValueError(f"{name} holds {len(value)} paths; a scenario holds at most {MAX_PATHS}")
    return tuple(sequence_of(name, value, _path, "obstacle paths ((sx, sy, sz), (tx, ty, tz))"))


def _path_values(name: str, start: object, target: object) -> tuple[Point, Point]:
    s = world_point(f"{name} start", start)
    t = world_point(f"{name} target", target)
    low = min(s[2], t[2])
    if low < MIN_FLIGHT_HEIGHT:
        raise ValueError(
            f"{name} start and target must be at least {MIN_FLIGHT_HEIGHT} m above the ground "
            f"(the obstacle flies), got z = {low:g} in {s} -> {t}"
        )
    if math.dist(s, t) < MIN_PATH_LENGTH:
        raise ValueError(
            f"{name} must move at least {MIN_PATH_LENGTH} m: its start {s} and target {t} are "
            f"{math.dist(s, t):.2f} m apart"
        )
    return s, t


def _path(name: str, value: object) -> ObstaclePath:
    if isinstance(value, ObstaclePath):
        return value
    if not is_sequence(value) or len(value) != 2:
        raise ValueError(f"{name} must be an obstacle path (start, target), got {value!r}")
    return ObstaclePath(*_path_values(name, value[0], value[1]))


def _case(name: str, uav: tuple[Any, Any], obstacle: tuple[Any, Any]) -> DynamicObstacleScenario:
    return DynamicObstacleScenario(uav[0], uav[1], (ObstaclePath(*obstacle),), name)


TABLE_III: dict[str, DynamicObstacleScenario] = {
    "4.1": _case("4.1", ((0, -6, 2), (0, 4, 2)), ((-6, 0, 2), (6, 0, 2))),
    "4.2": _case("4.2", ((0, -6, 2), (0, 10, 2)), ((0, 0, 2), (0, 6, 2))),
    "4.3": _case("4.3", ((0, -6, 2), (0, 10, 2)), ((0, 6, 2), (0, 0, 2))),
    "4.4": _case("4.4", ((0, -10, 2), (0, 10, 2)), ((-3, -3, 2), (3, 3, 2))),
    "4.5": _case("4.5", ((0, -10, 2), (0, 10, 2)), ((3, 3, 2), (-3, -3, 2))),
}
"""The paper's Table III: UAV start and target, obstacle start and target (all at 2 m)."""


def random_crossing(
    rng: np.random.Generator,
    kind: str | None = None,
    obstacles: int = 1,
    obstacle_speed: float = 1.0,
    crossing_rules: int = 2,
) -> DynamicObstacleScenario:
    """A conflict drawn from ``rng``: flown straight, the UAV and each obstacle would meet.

    The UAV hovers at 1.5-3 m and flies 12-20 m on a random heading. Each obstacle's path
    passes through a conflict point on the UAV's straight path (35-65 % of the way; with
    several, evenly spaced), in the direction its kind gives, and starts where, at
    ``obstacle_speed``, it reaches that point when the UAV would at its nominal speed
    (1.3 m/s). Every obstacle ends (and hovers) at least 3 m from the UAV's target, so every
    crossing can be flown.

    Under ``crossing_rules`` 2 (the default; see ``CROSSING_RULES``) a "from below" obstacle
    flies its whole timed run-up on a climb made shallower where the drawn one would start it
    below 0.6 m (rule 1 cut the run-up short instead: it arrived early and hovered about 3 m
    from the UAV's path), and the layout is drawn again when two obstacles, each flying its
    straight path at ``obstacle_speed`` from the start of the episode and then hovering at
    its target (as the env flies them), would come within ``MOVER_SEPARATION`` (their radii
    plus 0.5 m) of each other, hovering included (``mover_gap``). Rule 1 is the first
    generator, bit for bit.

    Args:
        rng: The env's ``np_random``.
        kind: One of ``CROSSING_KINDS``, or ``None`` to draw one per obstacle.
        obstacles: Number of obstacles (1-4).
        obstacle_speed: Obstacles' cruise speed, in [0.1, 2] m/s.
        crossing_rules: 1 or 2, the generator's version (``CROSSING_RULES``).

    Raises:
        ValueError: A bad argument, naming it.
    """
    if kind is not None and not (isinstance(kind, str) and kind in CROSSING_KINDS):
        raise ValueError(f"unknown crossing kind {kind!r}; choose from {list(CROSSING_KINDS)}")
    obstacles = integer("obstacles", obstacles, 1, MAX_RANDOM_OBSTACLES)
    check_overtaking(kind, obstacles)
    speed = obstacle_speed_of("obstacle_speed", obstacle_speed)
    rules = crossing_rules_of("crossing_rules", crossing_rules)
    for _ in range(CROSSING_DRAWS):
        heading = rng.uniform(-math.pi, math.pi)
        u = np.array([math.cos(heading), math.sin(heading), 0.0])
        z = rng.uniform(1.5, 3.0)
        start = np.array([0.0, 0.0, z])
        target = start + u * rng.uniform(12.0, 20.0)
        paths = []
        for n in range(obstacles):
            k = kind if kind is not None else CROSSING_KINDS[int(rng.integers(len(CROSSING_KINDS)))]
            fraction = rng.uniform(0.35, 0.65) if obstacles == 1 else (n + 1) / (obstacles + 1)
            meet = start + (target - start) * fraction
            paths.append(_conflict(rng, k, u, meet, math.dist(start, meet), speed, rules))
        if any(math.dist(p.target, target) < RANDOM_TARGET_CLEARANCE for p in paths):
            continue  # an obstacle would end up hovering at the UAV's target: draw again
        if rules >= 2 and mover_gap(paths, speed) < MOVER_SEPARATION:
            continue  # two obstacles would fly (or hover) into each other: draw again
        try:
            return DynamicObstacleScenario(
                tuple(start), tuple(target), tuple(paths), kind or "random"
            )
        except ValueError:
            continue  # starts too close: draw again
    raise RuntimeError(f"could not draw a crossing in {CROSSING_DRAWS} tries")  # pragma: no cover


def check_overtaking(kind: object, obstacles: int) -> None:
    """Refuse more overtaken obstacles than the UAV's path has room for.

    They meet the UAV evenly along its way and run 3-6 m on past the meeting point, ending
    at least ``RANDOM_TARGET_CLEARANCE`` from its target: with three or more, the last meets
    it too near the target for that ever to hold.
    """
    if kind == "overtaking" and obstacles > MAX_OVERTAKEN:
        raise ValueError(
            f"crossing='overtaking' takes at most {MAX_OVERTAKEN} obstacles, got {obstacles}: "
            "the last would always end within 3 m of the UAV's target; draw fewer, or mix the "
            "kinds (crossing=None)"
        )


def obstacle_speed_of(name: str, value: object) -> float:
    """An obstacle cruise speed in [``MIN_OBSTACLE_SPEED``, ``MAX_OBSTACLE_SPEED``] m/s."""
    return number_in(name, value, MIN_OBSTACLE_SPEED, MAX_OBSTACLE_SPEED, "m/s")


def crossing_rules_of(name: str, value: object) -> int:
    """A version of the random-conflict rules: an int in ``CROSSING_RULES`` (1 or 2)."""
    return integer(name, value, CROSSING_RULES[0], CROSSING_RULES[-1])


def mover_gap(paths: Sequence[ObstaclePath], speed: float) -> float:
    """Least distance between any two of ``paths`` flown at once, m (inf with fewer than two).

    Each obstacle flies its straight path at ``speed`` from t = 0, as the env sets them all
    off at the start of an episode, and then hovers at its target, so the distance includes
    the one between their hover targets. Exact: the distance between two such motions is
    smallest at a time that solves a quadratic on each stretch between their arrivals.
    """
    best = math.inf
    for i, a in enumerate(paths):
        for b in paths[i + 1 :]:
            best = min(best, _flight_gap(a, b, speed))
    return best


def _flight_gap(a: ObstaclePath, b: ObstaclePath, speed: float) -> float:
    sa, sb = np.asarray(a.start, dtype=np.float64), np.asarray(b.start, dtype=np.float64)
    ta, tb = a.length / speed, b.length / speed  # arrival times (paths are at least 0.5 m)
    va = (np.asarray(a.target, dtype=np.float64) - sa) / ta
    vb = (np.asarray(b.target, dtype=np.float64) - sb) / tb
    cuts = sorted({0.0, ta, tb})
    best = math.inf
    for k, t0 in enumerate(cuts):
        t1 = cuts[k + 1] if k + 1 < len(cuts) else math.inf
        gap = (sa + va * min(t0, ta)) - (sb + vb * min(t0, tb))  # b to a at t0
        rate = (va if t0 < ta else 0.0 * va) - (vb if t0 < tb else 0.0 * vb)
        rr = float(rate @ rate)
        tau = 0.0 if rr == 0.0 else min(max(-float(gap @ rate) / rr, 0.0), t1 - t0)
        best = min(best, float(np.linalg.norm(gap + rate * tau)))
    return best


def _conflict(
    rng: np.random.Generator, kind: str, u: np.ndarray, meet: np.ndarray, run_up: float,
    speed: float, rules: int,
) -> ObstaclePath:  # fmt: skip
    """An obstacle path of ``kind`` through ``meet``, reached after ``run_up / nominal`` s.

    ``rules``: the crossing rules' version (``CROSSING_RULES``); it changes "from below" only,
    and never the random numbers drawn.
    """
    t_meet = run_up / UAV_NOMINAL_SPEED
    side = np.array([-u[1], u[0], 0.0]) * (1.0 if rng.random() < 0.5 else -1.0)
    if kind == "head-on":
        d = -u
    elif kind == "crossing":
        angle = rng.uniform(math.radians(60), math.radians(120))
        d = math.cos(angle) * u + math.sin(angle) * side
    elif kind == "overtaking":
        # Ahead on the same course and slower: the UAV closes in from behind.
        before = meet - u * (0.4 * run_up)
        after = meet + u * rng.uniform(3.0, 6.0)
        return ObstaclePath(tuple(before), tuple(after))
    else:  # from above / from below: a diagonal through the UAV's height
        sign = -1.0 if kind == "from above" else 1.0  # the obstacle's vertical motion
        d = side * rng.uniform(0.3, 0.8) + np.array([0.0, 0.0, sign])
        d /= np.linalg.norm(d)
        reach = speed * t_meet
        if sign > 0 and rules >= 2:  # climbing from below: start no lower than 0.6 m, on time
            steepest = (meet[2] - 0.6) / reach
            if d[2] > steepest:  # a shallower climb, the rest of the way along ``side``
                d = side * math.sqrt(1.0 - steepest**2) + np.array([0.0, 0.0, steepest])
        elif sign > 0:  # rule 1: the run-up cut short, so it arrives early
            reach = min(reach, (meet[2] - 0.6) / d[2])
        beyond = 3.0 if sign > 0 else min(3.0, (meet[2] - 0.6) / -d[2])
        return ObstaclePath(tuple(meet - d * reach), tuple(meet + d * beyond))
    d /= np.linalg.norm(d)
    begin = meet - d * max(speed * t_meet, 2.0)
    end = meet + d * rng.uniform(3.0, 6.0)
    return ObstaclePath(tuple(begin), tuple(end))
