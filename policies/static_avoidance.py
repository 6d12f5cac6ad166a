"""Static obstacle avoidance (the paper's section III-C), on the observation's map window.

The next waypoint comes from the per-axis step rule. The box from the UAV to that waypoint,
extended both ways in each axis by a margin (vehicle radius plus system error), is checked in
the ``local_map`` window: any occupied or unknown cell, or any part outside the window, blocks
it. When blocked, the search first tries the box above the UAV, then the five boxes "front",
"back", "left", "right" and "down" (front is the horizontal direction to the goal) in the order
of their distance to the target.

Beyond the paper, each documented where it is built:

* A short memory of visited cells (1 m) breaks loops and stalls. Entering a cell is a visit, and
  so is every further 2 s spent in it. Every candidate's distance to the target is increased by
  a penalty per earlier visit of the cell it leads to, so a UAV that keeps returning to the same
  few waypoints in front of an obstacle is pushed to try the others.
* A UAV that gets no closer to the target for 4 s takes a detour: the clear step up, aside or
  back into the least visited cell, held for 1.5 s while it stays clear.
* When every box is blocked at the full step, the search is repeated at half and a quarter of
  it before the UAV brakes.
* It takes off straight up to the floor height before it moves sideways. The lowest cell layer
  is the ground's surface: boxes are cut off one cell above z = 0, and "down" is never taken
  below ``min_height`` unless the target lies lower.
* The checked box also covers where the current velocity carries the UAV in ``braking_time``.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from uav_nav_env._validate import check_non_negative_fields

__all__ = ["MapWindow", "StaticAvoidance", "StaticAvoidanceMemory"]

UNKNOWN, FREE, OCCUPIED = -1, 0, 1


@dataclass(frozen=True)
class MapWindow:
    """The ``local_map`` window of one observation, placed in the world.

    Attributes:
        labels: (nx, ny, nz) labels (-1 unknown, 0 free, 1 occupied).
        position: The UAV position the window is centred on, m.
        resolution: Cell size, m.
    """

    labels: np.ndarray
    position: np.ndarray
    resolution: float

    @classmethod
    def from_observation(
        cls, flat: np.ndarray, position: np.ndarray, shape: tuple[int, int, int], resolution: float
    ) -> MapWindow:
        """Reshape the flat ``local_map`` (C order over x, y, z)."""
        arr = np.asarray(flat)
        if arr.size != shape[0] * shape[1] * shape[2]:
            raise ValueError(
                f"local_map has {arr.size} cells but the window shape {shape} holds "
                f"{shape[0] * shape[1] * shape[2]}; pass the env's window_shape"
            )
        labels = np.rint(arr)
        bad = ~np.isin(labels, (-1.0, 0.0, 1.0))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"local_map holds labels -1 (unknown), 0 (free) and 1 (occupied); cell {i} is "
                f"{float(arr.reshape(-1)[i])!r}"
            )
        return cls(labels.astype(np.int8).reshape(shape), np.asarray(position), resolution)

    def blocked(self, lo: np.ndarray, hi: np.ndarray) -> bool:
        """Whether the box [lo, hi] overlaps an occupied or unknown cell (as ``classify_box``).

        A box reaching beyond the window is blocked too: nothing is known there.
        """
        r = self.resolution
        center = np.floor(self.position / r).astype(np.int64)
        half = np.asarray(self.labels.shape) // 2
        a = np.floor(np.asarray(lo) / r).astype(np.int64) - center + half
        b = np.ceil(np.asarray(hi) / r).astype(np.int64) - 1 - center + half
        b = np.maximum(a, b)
        if np.any(a < 0) or np.any(b >= np.asarray(self.labels.shape)):
            return True
        block = self.labels[a[0] : b[0] + 1, a[1] : b[1] + 1, a[2] : b[2] + 1]
        return bool(np.any(block != FREE))


@dataclass
class StaticAvoidanceMemory:
    """Visits of each 1 m cell within one episode.

    Entering a cell is a visit, and so is every further ``dwell`` decisions spent in it: slowing
    down inside one cell (as on the final approach to the target) is not a loop, but hovering
    back and forth inside one cell for seconds is.
    """

    visits: Counter[tuple[int, int, int]] = field(default_factory=Counter)
    last: tuple[int, int, int] | None = None
    dwell: int = 0
    best_distance: float = math.inf
    since_progress: int = 0
    detour: np.ndarray | None = None
    detour_left: int = 0

    def progress(self, distance: float, by: float) -> None:
        """Record the distance to the target; progress is getting ``by`` closer than ever."""
        if distance < self.best_distance - by:
            self.best_distance, self.since_progress = distance, 0
        else:
            self.since_progress += 1

    def enter(self, cell: tuple[int, int, int], dwell_limit: int = 20) -> None:
        """Record the UAV's cell at a decision."""
        if cell != self.last:
            self.visits[cell] += 1
            self.last, self.dwell = cell, 0
            return
        self.dwell += 1
        if self.dwell % dwell_limit == 0:
            self.visits[cell] += 1


@dataclass(frozen=True)
class StaticAvoidance:
    """Choose a collision-free waypoint offset from the map window.

    Attributes:
        margin: Extension of the checked box both ways in each axis, m: the vehicle radius
            (firefly: 0.315 m) plus system error.
        revisit_penalty: Added to a candidate's distance to the target per earlier visit of
            the cell it leads to, m.
        min_height: "Down" never takes the UAV below this height unless the target is lower, m.
        braking_time: The checked box also covers where the current velocity carries the UAV
            in this time, s: a new waypoint does not stop it at once (beyond the paper).
        dwell_limit: Decisions in one cell that count as one more visit of it (20: 2 s at the
            envs' 10 Hz).
        stall_decisions: Decisions without getting 0.5 m closer to the target than ever that
            make a stall (40: 4 s). A stalled UAV takes a detour: the clear side step (or back
            step) into the least visited cell, held for ``detour_decisions`` while it stays
            clear.
        detour_decisions: How long a detour is held, decisions.
        shorter_steps: When every box at the full step is blocked, the search is repeated
            with the step halved up to this many times before the UAV brakes.
    """

    margin: float = 0.6
    revisit_penalty: float = 1.5
    min_height: float = 0.6
    braking_time: float = 0.6
    dwell_limit: int = 20
    stall_decisions: int = 40
    detour_decisions: int = 15
    shorter_steps: int = 2

    def __post_init__(self) -> None:
        check_non_negative_fields(self, ("margin", "revisit_penalty", "min_height", "braking_time"))
        for name in ("dwell_limit", "stall_decisions", "detour_decisions", "shorter_steps"):
            value = getattr(self, name)
            least = 0 if name == "shorter_steps" else 1
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= least):
                raise ValueError(f"{name} must be an int >= {least}, got {value!r}")

    def box_blocked(
        self, window: MapWindow, p: np.ndarray, offset: np.ndarray, velocity: np.ndarray
    ) -> bool:
        """The paper's collision check of the move ``p -> p + offset`` (and of the drift)."""
        q = p + offset
        drift = p + velocity * self.braking_time
        lo = np.minimum(np.minimum(p, q), drift) - self.margin
        hi = np.maximum(np.maximum(p, q), drift) + self.margin
        # The lowest layer holds the ground's surface; the UAV never flies in it.
        lo[2] = max(lo[2], window.resolution * 1.0001)
        hi[2] = max(hi[2], lo[2])
        return window.blocked(lo, hi)

    def choose(
        self,
        window: MapWindow,
        p: np.ndarray,
        target: np.ndarray,
        proposed: np.ndarray,
        step: float,
        memory: StaticAvoidanceMemory,
        velocity: np.ndarray | None = None,
        refuse: Callable[[np.ndarray], bool] | None = None,
        goal: np.ndarray | None = None,
    ) -> np.ndarray:
        """The proposed offset if its box is clear, else the best clear alternative (or hold).

        ``refuse``: offsets to treat as blocked beside the map's (the composed policy's zones,
        say); none by default. ``goal``: where the alternatives head (the composed policy's
        intermediate goal, say); the target by default. Progress is measured to the target.
        """
        heading_to = target if goal is None else goal
        v = np.zeros(3) if velocity is None else np.asarray(velocity, dtype=np.float64)

        def blocked(offset: np.ndarray) -> bool:
            return self.box_blocked(window, p, offset, v) or (refuse is not None and refuse(offset))

        floor = min(self.min_height, float(target[2]))

        if p[2] < 0.5 * floor:
            # Taking off: straight up to the floor height first; a tilted start this close to
            # the ground would put a rotor arm into it.
            proposed = np.array([0.0, 0.0, min(floor - p[2], step)])
        proposed = _lifted(proposed, p, floor, step)
        memory.enter(_cell(p), self.dwell_limit)
        memory.progress(float(np.linalg.norm(target - p)), 0.5)
        if memory.detour_left > 0 and memory.detour is not None:
            detour = _lifted(memory.detour, p, floor, step)
            if not blocked(detour):
                memory.detour_left -= 1
                return detour
            memory.detour_left = 0
        stalled = memory.since_progress >= self.stall_decisions
        if not stalled and not blocked(proposed) and memory.visits[_cell(p + proposed)] <= 3:
            return proposed
        if stalled:
            memory.since_progress = 0
        # Boxed in at the full step: the same search with shorter steps (beyond the paper,
        # which notes that crowded spaces need a small step).
        for k in range(self.shorter_steps + 1):
            s = step / 2**k
            if k > 0:
                short = _lifted(np.clip(proposed, -s, s), p, floor, s)
                if not blocked(short):
                    return short
            chosen = self._alternative(blocked, p, heading_to, s, memory, floor, stalled)
            if chosen is not None:
                return chosen
        # Boxed in: brake. A zero offset would only hold the moving position the UAV is at;
        # a waypoint against the velocity stops it.
        return np.clip(-v * self.braking_time, -step, step)

    def _alternative(
        self, blocked: Callable[[np.ndarray], bool], p: np.ndarray, target: np.ndarray,
        s: float, memory: StaticAvoidanceMemory, floor: float, stalled: bool,
    ) -> np.ndarray | None:  # fmt: skip
        """The paper's alternative waypoints at step ``s``: the first clear one, or ``None``."""
        up = np.array([0.0, 0.0, s])
        heading = target[:2] - p[:2]
        norm = float(np.hypot(*heading))
        f = heading / norm if norm > 1e-6 else np.array([1.0, 0.0])
        front = np.array([f[0], f[1], 0.0]) * s
        left = np.array([-f[1], f[0], 0.0]) * s
        options = {
            "up": up,
            "front": _lifted(front, p, floor, s),
            "back": _lifted(-front, p, floor, s),
            "left": _lifted(left, p, floor, s),
            "right": _lifted(-left, p, floor, s),
            "down": -up,
        }
        if p[2] - s < floor:
            options.pop("down")

        def score(offset: np.ndarray) -> float:
            q = p + offset
            return (
                float(np.linalg.norm(target - q)) + self.revisit_penalty * memory.visits[_cell(q)]
            )

        if stalled:
            # Going to and fro in front of an obstacle: step aside (or back) into the least
            # visited clear cell and hold that course for a while.
            sides = ("up", "left", "right", "back")
            for name in sorted(
                (k for k in sides if k in options),
                key=lambda k: (memory.visits[_cell(p + options[k])], score(options[k])),
            ):
                if not blocked(options[name]):
                    memory.detour = options[name]
                    memory.detour_left = self.detour_decisions - 1
                    return options[name]
        # The paper: "up" first; then the others by their distance to the target. The visit
        # penalty reorders them once the UAV has been going round in circles.
        ordered = ["up"] if memory.visits[_cell(p + up)] == 0 else []
        ordered += sorted((k for k in options if k not in ordered), key=lambda k: score(options[k]))
        for name in ordered:
            if not blocked(options[name]):
                return options[name]
        return None


def _lifted(offset: np.ndarray, p: np.ndarray, floor: float, step: float) -> np.ndarray:
    """``offset``, climbing back to the floor height where it would end below it.

    Keeps the UAV off the ground: every candidate climbs back to the floor, so sideways moves
    low down (under an overhang, say) do not let the height sag from one waypoint to the next.
    """
    if p[2] + offset[2] >= floor:
        return offset
    out = offset.copy()
    out[2] = min(floor - p[2], step)
    return out


def _cell(p: np.ndarray) -> tuple[int, int, int]:
    return (math.floor(p[0]), math.floor(p[1]), math.floor(p[2]))
