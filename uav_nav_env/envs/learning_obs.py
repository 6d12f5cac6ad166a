"""Observation features for learning agents: the task in a target-aligned frame, at unit scale.

The baseline reads the raw blocks (``state``, ``target``, ``zones``, ``local_map``,
``obstacles``), world-framed and in metres. A learning agent does better with everything it
needs in view, with symmetry taken out and scaled to about unit range. These functions build
those features from the env's ground-truth-free quantities (odometry, the known zones, the
arena, the tracker's samples, the previous action). None of them reads the simulator.

The frame: the episode's *task frame* has its x axis along the horizontal bearing from the
start to the target at reset, z up. It stays fixed for the episode, so the features of a
layout do not depend on which way the world happens to point it, and actions can be given
in the same frame (``action_frame="task"``).

Scales (each feature's unit is stated in the env docstring's table):
    ``DISTANCE_SCALE`` for positions and distances, ``RANGE_REACH`` for the range readings
    (1 means nothing within reach), the env's ``max_speed`` for velocities.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.geometry.planar import Rect

__all__ = [
    "DISTANCE_SCALE",
    "MAP_RAYS",
    "MAP_REACH",
    "NEAREST_ZONE_FIELDS",
    "OBSTACLE_FIELDS",
    "RANGE_REACH",
    "WALL_RAYS",
    "ZONE_RAYS",
    "arena_ranges",
    "brake_velocity",
    "braking_speeds",
    "free_reach",
    "from_frame",
    "goal_features",
    "map_ranges",
    "map_ray_directions",
    "map_ray_offsets",
    "nearest_zones",
    "obstacle_features",
    "ray_directions",
    "ray_offsets",
    "to_frame",
    "zone_ranges",
]

DISTANCE_SCALE = 10.0
"""Positions and distances are given in units of this many metres."""
RANGE_REACH = 20.0
"""Range readings saturate at this distance, m (a reading of 1: nothing within reach)."""
WALL_RAYS = 8
"""Horizontal range readings to the arena's walls, evenly spaced from the frame's x axis."""
ZONE_RAYS = 16
"""Horizontal range readings to the restricted zones."""
NEAREST_ZONE_FIELDS = 4
"""Per nearest zone: closest point (x, y) in the frame, signed distance, valid."""
OBSTACLE_FIELDS = 7
"""Per tracked obstacle: relative position (3) and velocity (3) in the frame, valid."""
MAP_RING = 16
"""Map range readings in the horizontal ring, evenly spaced from the frame's x axis."""
MAP_TILTED = 8
"""Map range readings in each of the rings tilted up and down by ``MAP_TILT``."""
MAP_TILT = math.radians(30.0)
"""Elevation of the tilted rings, rad."""
MAP_RAYS = MAP_RING + 2 * MAP_TILTED + 2
"""Map range readings: the horizontal ring, the rings tilted up and down, straight up, down."""
MAP_REACH = 4.0
"""Map range readings saturate at this distance, m (inside the cube rig's 5 m range)."""
BRAKE_PASSES = 64
"""Projections ``brake_velocity`` makes at most before it scales what is left."""


def to_frame(vectors: np.ndarray, yaw: float) -> np.ndarray:
    """World vectors ``(..., 2 or 3)`` in the task frame whose x axis has heading ``yaw``."""
    v = np.asarray(vectors, dtype=np.float64)
    c, s = math.cos(yaw), math.sin(yaw)
    out = v.copy()
    out[..., 0] = c * v[..., 0] + s * v[..., 1]
    out[..., 1] = -s * v[..., 0] + c * v[..., 1]
    return out


def from_frame(vectors: np.ndarray, yaw: float) -> np.ndarray:
    """Task-frame vectors ``(..., 2 or 3)`` back in the world frame (``to_frame``'s inverse)."""
    v = np.asarray(vectors, dtype=np.float64)
    c, s = math.cos(yaw), math.sin(yaw)
    out = v.copy()
    out[..., 0] = c * v[..., 0] - s * v[..., 1]
    out[..., 1] = s * v[..., 0] + c * v[..., 1]
    return out


def ray_directions(n: int, yaw: float) -> np.ndarray:
    """(n, 2) world unit vectors of ``n`` horizontal rays, the first along the frame's x axis."""
    angles = yaw + 2.0 * math.pi * np.arange(n) / n
    return np.column_stack([np.cos(angles), np.sin(angles)])


def goal_features(offset: Sequence[float] | np.ndarray, yaw: float) -> np.ndarray:
    """(5,): the unit direction to the target in the frame, and two distance scales.

    ``[ux, uy, uz, log(1 + d) / log(1 + 100), min(d, 10) / 10]``: the log term sees the whole
    range of targets (up to 100 m), the linear one resolves the last metres.
    """
    d = float(np.linalg.norm(offset))
    u = to_frame(np.asarray(offset, dtype=np.float64), yaw) / d if d > 1e-9 else np.zeros(3)
    return np.array([u[0], u[1], u[2], math.log1p(d) / math.log1p(100.0), min(d, 10.0) / 10.0])


def _ray_box_exit(p: np.ndarray, d: np.ndarray, lo: Sequence[float], hi: Sequence[float]) -> float:
    """Distance along the ray p + t d (2-D) to where it leaves the box; 0 if p is outside."""
    t_exit = math.inf
    for a in range(2):
        if p[a] < lo[a] or p[a] > hi[a]:
            return 0.0
        if d[a] > 1e-12:
            t_exit = min(t_exit, (hi[a] - p[a]) / d[a])
        elif d[a] < -1e-12:
            t_exit = min(t_exit, (lo[a] - p[a]) / d[a])
    return t_exit


def arena_ranges(position: Sequence[float] | np.ndarray, arena: AABB, yaw: float) -> np.ndarray:
    """(WALL_RAYS + 2,): ranges to the arena's walls along the frame's rays, floor, ceiling.

    Each over ``RANGE_REACH`` and clipped to [0, 1] (0: at or beyond the wall).
    """
    p = np.asarray(position, dtype=np.float64)
    out = np.empty(WALL_RAYS + 2)
    for i, d in enumerate(ray_directions(WALL_RAYS, yaw)):
        out[i] = _ray_box_exit(p[:2], d, arena.lo[:2], arena.hi[:2])
    out[WALL_RAYS] = p[2] - arena.lo[2]
    out[WALL_RAYS + 1] = arena.hi[2] - p[2]
    return np.clip(out / RANGE_REACH, 0.0, 1.0)


def _ray_rect_entry(p: np.ndarray, d: np.ndarray, r: Rect) -> float:
    """Distance along the ray p + t d to the rectangle (0 inside it; inf if it misses)."""
    t0, t1 = 0.0, math.inf
    for a, lo, hi in ((0, r.xmin, r.xmax), (1, r.ymin, r.ymax)):
        if abs(d[a]) < 1e-12:
            if not lo <= p[a] <= hi:
                return math.inf
            continue
        ta, tb = (lo - p[a]) / d[a], (hi - p[a]) / d[a]
        t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
        if t0 > t1:
            return math.inf
    return t0


def zone_ranges(
    position: Sequence[float] | np.ndarray, zones: Sequence[Rect], yaw: float, radius: float
) -> np.ndarray:
    """(ZONE_RAYS,): how far the airframe can fly along each frame ray before entering a zone.

    The range from the body centre less the airframe ``radius``, over ``RANGE_REACH``, clipped
    to [0, 1]: 0 in or touching a zone, 1 with no zone within reach.
    """
    p = np.asarray(position, dtype=np.float64)[:2]
    out = np.full(ZONE_RAYS, math.inf)
    grown = [z.inflate(radius) for z in zones]
    for i, d in enumerate(ray_directions(ZONE_RAYS, yaw)):
        for z in grown:
            out[i] = min(out[i], _ray_rect_entry(p, d, z))
    return np.clip(np.nan_to_num(out / RANGE_REACH, posinf=1.0), 0.0, 1.0)


def nearest_zones(
    position: Sequence[float] | np.ndarray,
    zones: Sequence[Rect],
    yaw: float,
    radius: float,
    count: int,
) -> np.ndarray:
    """(count, NEAREST_ZONE_FIELDS): the nearest zones first, padded with zeros.

    Per zone: the vector from the body to the zone's closest point in the frame and the
    airframe's signed distance to the zone (negative: intruding), over ``DISTANCE_SCALE`` and
    clipped to +-3, then 1 (valid).
    """
    x, y = float(position[0]), float(position[1])
    rows = []
    for z in zones:
        cx, cy = min(max(x, z.xmin), z.xmax), min(max(y, z.ymin), z.ymax)
        rows.append((z.signed_distance(x, y) - radius, cx - x, cy - y))
    rows.sort(key=lambda r: r[0])
    out = np.zeros((count, NEAREST_ZONE_FIELDS))
    for k, (sd, dx, dy) in enumerate(rows[:count]):
        v = to_frame(np.array([dx, dy]), yaw)
        out[k] = (v[0] / DISTANCE_SCALE, v[1] / DISTANCE_SCALE, sd / DISTANCE_SCALE, 1.0)
    out[:, :3] = np.clip(out[:, :3], -3.0, 3.0)
    return out


def obstacle_features(
    tracks: np.ndarray, yaw: float, max_speed: float, window: float = 0.04
) -> np.ndarray:
    """(n, OBSTACLE_FIELDS): each tracked obstacle's position and velocity in the frame.

    ``tracks`` is the env's ``obstacles`` block, (n, history, 4): per sample the position
    relative to the UAV (m) and the sample's age (s), newest first, zeros where there is
    none. The velocity is estimated over the newest samples ``window`` seconds apart (the
    paper's 0.04 s). Positions over ``DISTANCE_SCALE`` (clipped to +-3), velocities over
    ``max_speed`` (clipped to +-3), then 1 (valid) for a tracked obstacle, zeros otherwise.
    """
    t = np.asarray(tracks, dtype=np.float64)
    out = np.zeros((t.shape[0], OBSTACLE_FIELDS))
    for i, track in enumerate(t):
        valid = np.any(track != 0.0, axis=1)
        if not valid[0]:
            continue
        newest = track[0]
        older = np.nonzero(valid & (track[:, 3] >= newest[3] + window - 1e-9))[0]
        velocity = np.zeros(3)
        if older.size:
            old = track[older[0]]
            dt = old[3] - newest[3]
            if dt > 1e-9:
                velocity = (newest[:3] - old[:3]) / dt
        out[i, :3] = np.clip(to_frame(newest[:3], yaw) / DISTANCE_SCALE, -3.0, 3.0)
        out[i, 3:6] = np.clip(to_frame(velocity, yaw) / max_speed, -3.0, 3.0)
        out[i, 6] = 1.0
    return out


def map_ray_directions(yaw: float) -> np.ndarray:
    """(MAP_RAYS, 3) world unit vectors of the map's range readings, in ``MAP_RAYS``'s order.

    The horizontal ring starts along the frame's x axis; the tilted rings start there too,
    up first, then down; then straight up and straight down.
    """
    rows = [np.column_stack([ray_directions(MAP_RING, yaw), np.zeros(MAP_RING)])]
    c, s = math.cos(MAP_TILT), math.sin(MAP_TILT)
    for sign in (1.0, -1.0):
        ring = ray_directions(MAP_TILTED, yaw) * c
        rows.append(np.column_stack([ring, np.full(MAP_TILTED, sign * s)]))
    rows.append(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]))
    return np.vstack(rows)


def map_ray_offsets(yaw: float, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """The sample points of the map's range readings relative to the body, and their distances.

    Each ray is sampled every half map cell (at most every 0.1 m) out to ``MAP_REACH``, so
    no cell a ray crosses by more than a sliver is skipped. Returns ``(offsets, distances)``:
    ``(MAP_RAYS * n, 3)`` world offsets, ray by ray, and the ``(n,)`` distances along a ray.
    """
    step = min(0.5 * float(resolution), 0.1)
    n = max(1, math.ceil(MAP_REACH / step - 1e-9))
    distances = step * np.arange(1, n + 1)
    return ray_offsets(map_ray_directions(yaw), distances), distances


def ray_offsets(directions: np.ndarray, distances: np.ndarray) -> np.ndarray:
    """Each unit direction's sample offsets at ``distances``, ray by ray.

    Returns ``(len(directions) * len(distances), 3)``, the layout ``map_ranges`` and
    ``free_reach`` read.
    """
    return (directions[:, None, :] * distances[None, :, None]).reshape(-1, 3)


def map_ranges(labels: np.ndarray, distances: np.ndarray) -> np.ndarray:
    """(MAP_RAYS,): how far each ray runs through cells the map knows to be free.

    ``labels`` are the map's labels at the points of ``map_ray_offsets`` (-1 unknown, 0 free,
    1 occupied), ray by ray. A reading is the distance to a ray's first sample in a cell that
    is not known free (unknown counts as blocked, as for the baseline), over ``MAP_REACH``:
    1 where the whole ray is free, a small value where the blocked cell is close. The samples
    start one step out from the body's centre (``map_ray_offsets``), so the first may still
    lie in the body's own cell, which the flight keeps free.
    """
    return np.clip(free_reach(labels, distances) / MAP_REACH, 0.0, 1.0)


def free_reach(labels: np.ndarray, distances: np.ndarray) -> np.ndarray:
    """How far each ray runs through known-free cells, m (``MAP_REACH`` where all of it does).

    ``labels`` are the map's labels at each ray's samples, ray by ray, ``distances`` the
    samples' distances along a ray (``map_ray_offsets``'s).
    """
    blocked = np.asarray(labels).reshape(-1, distances.size) != 0
    first = np.argmax(blocked, axis=1)
    hit = blocked[np.arange(blocked.shape[0]), first]
    return np.where(hit, distances[first], MAP_REACH)


def braking_speeds(room: np.ndarray, deceleration: float, reaction: float) -> np.ndarray:
    """The fastest speeds towards obstacles ``room`` metres away that can still stop short.

    A UAV closing at speed ``v`` travels ``v * reaction`` before it starts to brake and then
    ``v**2 / (2 * deceleration)``; the speed whose sum is ``room`` is
    ``deceleration * (sqrt(reaction**2 + 2 * room / deceleration) - reaction)``, 0 where
    ``room <= 0``.
    """
    room = np.maximum(np.asarray(room, dtype=np.float64), 0.0)
    a, t = float(deceleration), float(reaction)
    return a * (np.sqrt(t * t + 2.0 * room / a) - t)


def brake_velocity(velocity: np.ndarray, directions: np.ndarray, caps: np.ndarray) -> np.ndarray:
    """``velocity`` with its component along each of ``directions`` at most that one's cap.

    ``directions`` (n, 3) are unit vectors and ``caps`` (n,) non-negative speeds. The most
    exceeded component is removed, again and again (projections onto the half-spaces, which
    converge on a command within every cap: it keeps what it asks for along every direction
    within its cap, say sliding along a wall, or climbing where the ground blocks the rays
    tilted down), and if after ``BRAKE_PASSES`` some direction is still exceeded the whole
    vector is scaled down until none is. Components away from a
    direction (negative ones) are never limited, so flying away from an obstacle is free.
    """
    v = np.array(velocity, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    caps = np.asarray(caps, dtype=np.float64)
    for _ in range(BRAKE_PASSES):
        excess = d @ v - caps
        i = int(np.argmax(excess))
        if excess[i] <= 1e-9:
            return v
        v -= excess[i] * d[i]
    along = d @ v
    over = along > caps + 1e-9
    if np.any(over):
        v *= max(0.0, float(np.min(caps[over] / along[over])))
    return v
