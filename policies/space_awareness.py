"""Space awareness (the paper's section III-B): steer around known restricted areas.

Each zone's bounding box is extended by a safety margin (2 m) per axis. A zone is checked only
when the UAV is near its extended box. No intrusion is possible when the UAV and the target lie
on the same side outside the box. Otherwise the potential trajectory, the straight line from
the UAV to the target, is tested against the box: when it crosses two adjacent boundaries the
UAV heads for the corner where they meet; when it crosses two parallel boundaries it heads for
the closer of the two safe corners on its side (a tie, as in case 1.1, is broken at random
with the policy's seed). From that corner the same rule takes it around the box and on to the
target. A UAV that finds itself inside an extended box (case 1.3: on the boundary) first moves
out to the safe distance.

The choice of side is remembered per zone for the episode, so measurement noise near a tie
cannot make the UAV swing between corners.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from uav_nav_env._validate import check_non_negative_fields
from uav_nav_env.geometry.planar import (
    Crossing,
    Rect,
    segment_rect_crossing,
    shared_corner,
    side_corners,
)

__all__ = ["KEY_TOLERANCE", "SpaceAwareness", "SpaceAwarenessMemory"]

KEY_TOLERANCE = 0.01
"""Zones whose edges all lie this close, m, are one zone to the memory (see
``SpaceAwarenessMemory.key``)."""


@dataclass
class SpaceAwarenessMemory:
    """What space awareness remembers within one episode, per zone.

    Attributes:
        sides: The safe corner chosen on a tie or by distance (index along the entry side).
        turns: The way round the box once a corner was reached (+1 counter-clockwise, -1
            clockwise), so the UAV does not swing between two near-equal ways.
        reached: The corners of each box reached so far (indices into ``Rect.corners``); a
            reached corner is never a goal again, so the UAV moves on round the box.
    """

    sides: dict[tuple[float, float, float, float], int] = field(default_factory=dict)
    turns: dict[tuple[float, float, float, float], int] = field(default_factory=dict)
    reached: dict[tuple[float, float, float, float], set[int]] = field(default_factory=dict)
    zones: list[tuple[float, float, float, float]] = field(default_factory=list)
    """The zones seen so far, each by its edges when first seen: the keys of the dicts."""

    def key(self, zone: Rect) -> tuple[float, float, float, float]:
        """The zone's key: the first zone seen whose edges all lie within ``KEY_TOLERANCE``.

        Observations are float32 and relative to the UAV, so the absolute edges a zone
        decodes to wobble in their last bits from step to step (about 1e-6 m); matched within
        a centimetre, a zone keeps its key wherever its edges lie (rounding them would flip
        between two keys at an edge such as x.xx5).
        """
        edges = (float(zone.xmin), float(zone.xmax), float(zone.ymin), float(zone.ymax))
        for known in self.zones:
            if all(abs(a - b) <= KEY_TOLERANCE for a, b in zip(edges, known, strict=True)):
                return known
        self.zones.append(edges)
        return edges


@dataclass(frozen=True)
class SpaceAwareness:
    """The goal to head for next, given the known zones.

    Attributes:
        margin: Extension of each zone's box per axis, m (the paper: 2 m).
        check_distance: Zones whose extended box is farther than this are not checked, m.
        tolerance: Depth into the extended box that still counts as on its boundary, m (the
            controller does not track the boundary exactly).
        tie: Corner distances closer than this count as equal, m.
        reach: A corner this close counts as reached, m: the rule then names the next corner
            around the box (of the reached corner's two neighbours, the one with the shorter
            way to the goal), rather than the corner the UAV already stands on.
    """

    margin: float = 2.0
    check_distance: float = 5.0
    tolerance: float = 0.5
    tie: float = 0.25
    reach: float = 1.0

    def __post_init__(self) -> None:
        check_non_negative_fields(self, ("margin", "check_distance", "tolerance", "tie", "reach"))
        if self.tolerance >= self.margin > 0:
            raise ValueError(
                f"tolerance ({self.tolerance}) must be below the margin ({self.margin})"
            )

    def extended(self, zone: Rect, target: np.ndarray) -> Rect:
        """The zone's box extended by the margin, less if the target lies within it."""
        room = zone.distance(float(target[0]), float(target[1]))
        return zone.inflate(min(self.margin, 0.9 * room))

    def goal(
        self,
        position: np.ndarray,
        target: np.ndarray,
        zones: tuple[Rect, ...],
        memory: SpaceAwarenessMemory,
        rng: np.random.Generator,
    ) -> np.ndarray:
        """Where to head now: the target, a safe corner of a zone's box, or out of a box."""
        p = (float(position[0]), float(position[1]))
        goal = np.array(target, dtype=np.float64)
        boxes = [(z, self.extended(z, target)) for z in zones]
        for zone, box in boxes:
            inner = box.inflate(-self.tolerance) if box.xmax - box.xmin > 2 * self.tolerance and (
                box.ymax - box.ymin > 2 * self.tolerance
            ) else box  # fmt: skip
            if inner.contains(p[0], p[1], strict=True) and not zone.contains(p[0], p[1]):
                # Too close to the zone: back out to the safe distance first.
                goal[:2] = _nearest_outside(box, p)
                return goal
        # The first box the straight path to the goal crosses decides; the corner it gives
        # becomes the new goal, which may be blocked by another box in turn.
        for _ in range(len(boxes) + 1):
            blocking = None
            for zone, box in boxes:
                if box.distance(p[0], p[1]) > self.check_distance:
                    continue
                if _same_side(box, p, (float(goal[0]), float(goal[1]))):
                    continue
                inner = box.inflate(-self.tolerance)
                crossing = segment_rect_crossing(p, (float(goal[0]), float(goal[1])), inner)
                if crossing is None or crossing.enter_side is None:
                    continue
                if blocking is None or crossing.t_enter < blocking[2].t_enter:
                    blocking = (zone, box, crossing)
            if blocking is None:
                return goal
            zone, box, crossing = blocking
            here = (float(goal[0]), float(goal[1]))
            goal[:2] = self._exit_corner(zone, box, crossing, p, here, memory, rng)
        return goal

    def _exit_corner(
        self,
        zone: Rect,
        box: Rect,
        crossing: Crossing,
        p: tuple[float, float],
        goal: tuple[float, float],
        memory: SpaceAwarenessMemory,
        rng: np.random.Generator,
    ) -> tuple[float, float]:
        """The paper's exit corner for a path that crosses ``box``."""
        assert crossing.enter_side is not None
        key = memory.key(zone)
        if crossing.kind == "adjacent":
            assert crossing.exit_side is not None
            corner = shared_corner(crossing.enter_side, crossing.exit_side, box)
        else:
            # Two parallel boundaries (or a goal inside the box): the closer safe corner of
            # the side the path enters by; a tie goes to the policy's random stream.
            corners = side_corners(crossing.enter_side, box)
            if key not in memory.sides:
                d = [math.hypot(c[0] - p[0], c[1] - p[1]) for c in corners]
                if abs(d[0] - d[1]) <= self.tie:
                    memory.sides[key] = int(rng.integers(2))
                else:
                    memory.sides[key] = int(d[1] < d[0])
            corner = corners[memory.sides[key]]
        ring = box.corners
        k = min(range(4), key=lambda i: math.hypot(ring[i][0] - corner[0], ring[i][1] - corner[1]))
        reached = memory.reached.setdefault(key, set())
        for i, c in enumerate(ring):
            if math.hypot(c[0] - p[0], c[1] - p[1]) <= self.reach:
                reached.add(i)
        if k not in reached:
            return corner
        # That corner is behind us: on round the box to the next corner not yet reached, the
        # way with the shorter path to the goal, kept for the rest of the episode.
        if key not in memory.turns:

            def way(turn: int) -> float:
                c = ring[(k + turn) % 4]
                return math.hypot(c[0] - p[0], c[1] - p[1]) + math.hypot(
                    goal[0] - c[0], goal[1] - c[1]
                )

            memory.turns[key] = 1 if way(1) <= way(-1) else -1
        for _ in range(4):
            k = (k + memory.turns[key]) % 4
            if k not in reached:
                return ring[k]
        return goal  # every corner reached: nothing left to go round


def _same_side(box: Rect, p: tuple[float, float], q: tuple[float, float]) -> bool:
    """Both points outside the box on the same side of one of its four boundary lines."""
    return (
        (p[0] <= box.xmin and q[0] <= box.xmin)
        or (p[0] >= box.xmax and q[0] >= box.xmax)
        or (p[1] <= box.ymin and q[1] <= box.ymin)
        or (p[1] >= box.ymax and q[1] >= box.ymax)
    )


def _nearest_outside(box: Rect, p: tuple[float, float]) -> tuple[float, float]:
    """The nearest point on the box's boundary, from a point inside it."""
    x, y = p
    options = [
        (x - box.xmin, (box.xmin, y)),
        (box.xmax - x, (box.xmax, y)),
        (y - box.ymin, (x, box.ymin)),
        (box.ymax - y, (x, box.ymax)),
    ]
    return min(options, key=lambda o: o[0])[1]
