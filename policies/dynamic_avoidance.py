"""Dynamic obstacle avoidance (the paper's section III-D), on the observation's obstacle tracks.

1. **Velocity** of each obstacle from its displacement over a window ``t`` (the paper: 0.04 s):
   the newest tracked sample against the one closest to ``t`` older.
2. **Collision check**: the obstacle's box from its current (estimated) position to where it
   will be after ``horizon`` seconds, inflated by both vehicles' radii and a margin; the
   separating axis theorem tests the UAV's next leg (the segment to the proposed waypoint)
   against it.
3. **Alternative waypoint** on a conflict: towards one of the four corners of the box in x-y.
   The safe corners are those the UAV reaches without crossing the box: the two of the facing
   side when the UAV is beside the box, three when it is off a corner (the paper takes the
   two nearest of all four, which for a long box can lie across it). With three, the nearer
   of the two closest is taken unless heading there opposes the obstacle's motion in both x
   and y (Fig. 8a), then the other; with two, the corner whose direction opposes the
   obstacle's motion in both axes first, then in one, then (beyond the paper) the one on the
   shorter way to the target. In z the waypoint moves against the obstacle's vertical motion.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uav_nav_env._validate import check_non_negative_fields

__all__ = ["DynamicAvoidance", "ObstacleEstimate", "estimate_obstacles", "segment_hits_box"]

BOUNDARY = 0.02
"""Legs are tested against the box shrunk by this much, m, so one from its boundary is free."""
CORNER_REACHED = 0.3
"""Within this distance of a corner the UAV is at it, m, and heads for a neighbour."""
ESCAPE_GAIN = 0.01
"""From inside a box, a leg must end at least this much farther from the obstacle's predicted
path than the UAV is, m (``conflict_test``), so that rounding never lets one along it pass."""


@dataclass(frozen=True)
class ObstacleEstimate:
    """One tracked obstacle relative to the UAV now.

    Attributes:
        position: Estimated position now, relative to the UAV, m.
        velocity: Estimated world velocity, m/s.
    """

    position: np.ndarray
    velocity: np.ndarray


def estimate_obstacles(tracks: np.ndarray, window: float = 0.04) -> list[ObstacleEstimate]:
    """Estimates from the ``(M, H, 4)`` obstacle block (newest first: relative xyz, age).

    Rows of zeros are empty. An obstacle with one sample gets zero velocity.
    """
    out = []
    for track in np.asarray(tracks, dtype=np.float64):
        valid = np.any(track != 0.0, axis=1)
        if not valid.any():
            continue
        rows = track[valid]
        newest = rows[0]
        velocity = np.zeros(3)
        if len(rows) > 1:
            k = 1 + int(np.argmin(np.abs(rows[1:, 3] - (newest[3] + window))))
            dt = rows[k, 3] - newest[3]
            if dt > 1e-6:
                velocity = (newest[:3] - rows[k, :3]) / dt
        # Carry the newest sample forward by its age.
        out.append(ObstacleEstimate(newest[:3] + velocity * newest[3], velocity))
    return out


def segment_hits_box(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the segment ``a -> b`` meets the closed box ``[lo, hi]``.

    The separating axis theorem for a segment and a box: no separating plane among the box's
    three face normals (slab test) and the three cross products of the segment with them.
    """
    d = b - a
    c = 0.5 * (lo + hi)
    e = 0.5 * (hi - lo)
    m = 0.5 * (a + b) - c
    h = 0.5 * np.abs(d)
    if np.any(np.abs(m) > e + h):
        return False
    # Axes d x e_i.
    if abs(m[1] * d[2] - m[2] * d[1]) > e[1] * h[2] * 2 + e[2] * h[1] * 2 + 1e-12:
        return False
    if abs(m[2] * d[0] - m[0] * d[2]) > e[0] * h[2] * 2 + e[2] * h[0] * 2 + 1e-12:
        return False
    return not abs(m[0] * d[1] - m[1] * d[0]) > e[0] * h[1] * 2 + e[1] * h[0] * 2 + 1e-12


@dataclass(frozen=True)
class DynamicAvoidance:
    """Check the next leg against moving obstacles and pick a corner waypoint on a conflict.

    Attributes:
        window: Velocity estimation window, s (the paper: 0.04 s).
        horizon: How far ahead the obstacle's box reaches, s.
        radius: The UAV's radius plus the obstacle's, m (two fireflies: 0.63 m).
        margin: Added to ``radius`` when the box is inflated, m.
        still_speed: Below this vertical speed the obstacle counts as level, m/s.
        min_height: Beyond the paper, a corner waypoint's vertical step (away from the
            obstacle's vertical motion) never takes the UAV below this height, m, unless the
            target lies lower; it needs the UAV's height (``choose``'s ``height``). From
            below, a climbing obstacle sent the UAV down into the ground.
    """

    window: float = 0.04
    horizon: float = 2.0
    radius: float = 0.63
    margin: float = 0.5
    still_speed: float = 0.1
    min_height: float = 0.6

    def __post_init__(self) -> None:
        check_non_negative_fields(
            self, ("window", "horizon", "radius", "margin", "still_speed", "min_height")
        )

    def box(self, est: ObstacleEstimate) -> tuple[np.ndarray, np.ndarray]:
        """The obstacle's inflated box relative to the UAV: from now to ``horizon`` ahead."""
        ahead = est.position + est.velocity * self.horizon
        grow = self.radius + self.margin
        return np.minimum(est.position, ahead) - grow, np.maximum(est.position, ahead) + grow

    def choose(
        self, tracks: np.ndarray, proposed: np.ndarray, step: float, target: np.ndarray,
        height: float | None = None,
    ) -> np.ndarray:  # fmt: skip
        """The proposed offset if no obstacle's box meets its leg, else a corner waypoint.

        Args:
            tracks: The ``(M, H, 4)`` obstacle block of the observation.
            proposed: The next waypoint's offset from the UAV, m.
            step: The waypoint step, m.
            target: The target relative to the UAV, m (breaks ties between corners).
            height: The UAV's height above the ground, m; with it a corner's vertical step
                stops at ``min_height`` (or the target's height, if lower).
        """
        origin = np.zeros(3)
        estimates = estimate_obstacles(tracks, self.window)
        # A leg that leaves from a box's boundary (the UAV at a corner) is fine: only legs
        # into its interior conflict.
        boxes = [self.box(e) for e in estimates]
        inner = [(lo + BOUNDARY, hi - BOUNDARY) for lo, hi in boxes]

        def hits(leg: np.ndarray) -> list[bool]:
            return [segment_hits_box(origin, leg, lo, hi) for lo, hi in inner]

        met = hits(proposed)
        if not any(met):
            return proposed
        # The nearest obstacle whose box the leg meets sets the corners; beyond the paper, a
        # corner leg that meets another obstacle's box gives way to the next corner.
        conflicts = [k for k, m in enumerate(met) if m]
        k = min(conflicts, key=lambda j: float(np.linalg.norm(estimates[j].position)))
        lo, hi = boxes[k]
        options = self._corners(estimates[k], lo, hi, proposed, step, np.asarray(target)[:2])
        if height is not None:
            floor = min(self.min_height, height + float(target[2])) - height
            for leg in options:
                leg[2] = max(leg[2], min(floor, 0.0))
        return next((leg for leg in options if not any(hits(leg))), options[0])

    def conflict_test(self, tracks: np.ndarray) -> Callable[[np.ndarray], bool] | None:
        """A test of waypoint legs against the obstacles' predicted boxes.

        ``None`` when no obstacle is tracked. The composed policy hands it to the static
        avoidance, so a way round a box never leads into a moving obstacle's path. A leg
        conflicts with a box the UAV is outside of when it meets its interior, as ``choose``
        tests. Once the UAV is inside a box every leg meets it, so there (beyond ``choose``)
        a leg conflicts only when it does not take the UAV farther from the obstacle's
        predicted path (the segment from its position now to ``horizon`` ahead): the ways
        out stay open, the ways deeper in or along the path are refused.
        """
        origin = np.zeros(3)
        estimates = estimate_obstacles(tracks, self.window)
        if not estimates:
            return None
        paths = [(e.position, e.position + e.velocity * self.horizon) for e in estimates]
        boxes = [self.box(e) for e in estimates]
        inner = [(lo + BOUNDARY, hi - BOUNDARY) for lo, hi in boxes]
        inside = [bool(np.all(lo < origin) and np.all(origin < hi)) for lo, hi in inner]
        start = [_segment_distance(origin, a, b) for a, b in paths]

        def conflicts(leg: np.ndarray) -> bool:
            for (lo, hi), (a, b), within, d in zip(inner, paths, inside, start, strict=True):
                if within:
                    if _segment_distance(np.asarray(leg, dtype=np.float64), a, b) < d + ESCAPE_GAIN:
                        return True
                elif segment_hits_box(origin, leg, lo, hi):
                    return True
            return False

        return conflicts

    def _corners(
        self, est: ObstacleEstimate, lo: np.ndarray, hi: np.ndarray, proposed: np.ndarray,
        step: float, target: np.ndarray,
    ) -> list[np.ndarray]:  # fmt: skip
        """Corner legs around one obstacle's box, the paper's choice first."""
        # Each corner is taken a little outside the box, so the UAV ends up clear of it.
        out = CORNER_REACHED
        corners = [
            np.array([x, y]) for x in (lo[0] - out, hi[0] + out) for y in (lo[1] - out, hi[1] + out)
        ]
        dist = [float(np.hypot(*c)) for c in corners]
        order = sorted(range(4), key=lambda i: dist[i])
        beside = lo[0] <= 0.0 <= hi[0] or lo[1] <= 0.0 <= hi[1]
        v = est.velocity[:2]
        at_corner = dist[order[0]] < CORNER_REACHED
        if at_corner:
            # At a corner already: on to one of its two neighbours along the box's sides.
            here = corners[order[0]]
            safe = [i for i in order[1:] if np.count_nonzero(corners[i] == here) == 1]
        elif beside:
            safe = _facing(corners, lo, hi) or order[:2]

        def opposed(i: int) -> int:
            """Axes in which heading to corner i opposes the obstacle's motion."""
            c = corners[i]
            return sum(1 for a in range(2) if c[a] * v[a] < 0.0 and abs(v[a]) > 1e-3)

        def via(i: int) -> float:
            """Length of the way to the target through corner i."""
            return dist[i] + float(np.hypot(*(target - corners[i])))

        if at_corner or beside:
            # Beyond the paper: corners that oppose the motion equally (a hovering obstacle)
            # are ranked by the way to the target through them.
            pick = max(safe, key=lambda i: (opposed(i), -via(i)))
        else:
            near, other = order[0], order[1]  # the two closest of the three safe corners
            pick = other if opposed(near) == 2 else near
        if abs(est.velocity[2]) > self.still_speed:
            z = -math.copysign(step, est.velocity[2])
        else:
            z = float(np.clip(proposed[2], -step, step))
        legs = []
        for i in [pick, *(j for j in order if j != pick)]:
            c = corners[i]
            n = float(np.hypot(*c))
            xy = c if n <= step else c * (step / n)
            legs.append(np.array([xy[0], xy[1], z]))
        return legs


def _segment_distance(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """The distance from the point ``x`` to the segment ``a -> b``."""
    d = b - a
    length2 = float(d @ d)
    t = 0.0 if length2 < 1e-12 else min(1.0, max(0.0, float((x - a) @ d) / length2))
    return float(np.linalg.norm(x - (a + t * d)))


def _facing(corners: list[np.ndarray], lo: np.ndarray, hi: np.ndarray) -> list[int]:
    """The two corners of the side the UAV (the origin) faces; none when it is inside."""
    for axis in range(2):
        if lo[axis] > 0.0:
            return [i for i, c in enumerate(corners) if c[axis] < lo[axis]]
        if hi[axis] < 0.0:
            return [i for i, c in enumerate(corners) if c[axis] > hi[axis]]
    return []
