"""Benchmark of an env step against the world's size: ``world`` section of the benchmarks.

Both worlds sense as the figures in the README were measured: at v0's rate (every third
decision, ``SENSING``) with the exact depth cast of v1.

Static obstacles: ``UavStaticObstacles-v1`` (its rig: six cube-map cameras of 25 x 25 pixels
to 5 m, captured with the map update every third decision here, 0.2 m map) in a 4 m
grid of 0.4 x 0.4 x 5 m pillars of 25, 100, 400 and 1600 pillars (5 x 5 over 20 x 20 m up to
40 x 40 over 160 x 160 m). The grid grows outward from the same pillars around the origin, and
the baseline (``CognitionPolicy.for_env``) flies the same 12 m lane between two rows of them,
from (-6, 2, 0) to (6, 2, 1.5), every time: the UAV sees the same few pillars in every world,
and only the world's size changes. The pillars are added by the benchmark's env
(``PillarGridEnv``, the static env with its scene built from the grid) rather than passed as a
custom layout, since a layout holds at most 1000 obstacles and its feasibility proof covers
arenas of at most 8 M cells; the lane is clear by construction.

* ``step_ms_pillars_N``: ms per ``env.step`` with N pillars (the policy is not timed).
* ``ratio_pillars_N``: that over ``step_ms_pillars_25`` of the same repeat.

Moving obstacles: ``UavDynamicObstacle-v1`` (its sensing: the 5 m front camera and the map,
every third decision here; the tracker at 100 Hz) with 1, 2, 4 and 8 obstacle multirotors, each
under its own controller. The UAV flies case 4.1 (from (0, -6, 2) to (0, 4, 2), obstacle 1
crossing its path from (-6, 0, 2) to (6, 0, 2)); the others fly lanes parallel to the UAV's,
4, 8, 12 and 16 m to either side. The observation tracks 8 obstacles in every run
(``max_obstacles=8``), so only the obstacles themselves change.

* ``step_ms_movers_N``: ms per ``env.step`` with N moving obstacles.
* ``ratio_movers_N``: that over ``step_ms_movers_1`` of the same repeat.

Each repeat flies every world once, in turn, for up to ``DECISIONS`` decisions after a reset.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments.bench_common import Metric, time_baseline_flight
from uav_nav_env.envs.static_obstacles import UavStaticObstaclesEnv
from uav_nav_env.geometry.aabb import AABB
from uav_nav_env.sim import SimWorld

__all__ = [
    "MOVER_COUNTS",
    "PILLAR_COUNTS",
    "PillarGridEnv",
    "bench_world",
    "mover_paths",
    "pillar_centers",
]

DECISIONS = 150
"""Most decisions timed per run (15 s)."""

PILLAR_COUNTS = (25, 100, 400, 1600)
"""Pillars in the static worlds: square grids of 5, 10, 20 and 40 a side."""

PILLAR_SPACING = 4.0
"""Distance between neighbouring pillars, m."""

PILLAR_HALF = (0.2, 0.2, 2.5)
"""Half extents of a pillar, m: 0.4 x 0.4 x 5 m, standing on the ground."""

PILLAR_FLIGHT = ((-6.0, 2.0, 0.0), (6.0, 2.0, 1.5))
"""Start (on the ground) and target of the flight through every grid, m."""

MOVER_COUNTS = (1, 2, 4, 8)
"""Moving obstacles in the dynamic worlds."""


def pillar_centers(count: int) -> list[tuple[float, float, float]]:
    """Centres of a square grid of ``count`` pillars (a square number) about the origin.

    Pillars stand at whole multiples of ``PILLAR_SPACING``; a grid of ``n`` a side spans
    indices ``-(n - 1) // 2`` to ``n // 2`` on each axis, so every grid holds the smaller ones.
    """
    side = round(count**0.5)
    if side * side != count or side < 2:
        raise ValueError(f"a pillar grid needs a square count of at least 4, got {count!r}")
    ks = range(-((side - 1) // 2), side // 2 + 1)
    z = PILLAR_HALF[2]
    return [(PILLAR_SPACING * i, PILLAR_SPACING * j, z) for i in ks for j in ks]


SENSING: dict[str, Any] = {"sensor_every": 3, "depth_method": "raycast"}
"""How both worlds sense: every third decision, depth cast (the README's figures)."""


class PillarGridEnv(UavStaticObstaclesEnv):
    """``UavStaticObstacles-v1`` flying ``PILLAR_FLIGHT`` through a grid of ``pillars`` pillars.

    Everything but the scene is the static env's (its defaults, or the keyword arguments).
    """

    def __init__(self, pillars: int = 25, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.pillars = pillar_centers(pillars)

    def _build_scene(
        self, world: SimWorld, options: dict[str, Any] | None
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], AABB, dict[str, Any]]:
        start, target = PILLAR_FLIGHT
        self._obstacle_ids = tuple(world.add_box(c, PILLAR_HALF) for c in self.pillars)
        xs = [c[0] for c in self.pillars] + [start[0], target[0]]
        ys = [c[1] for c in self.pillars] + [start[1], target[1]]
        half = PILLAR_HALF[0]
        xs += [min(xs) - half, max(xs) + half]
        ys += [min(ys) - half, max(ys) + half]
        # The static scenarios' arena: 4 m around, 3 m above the highest of pillars and target.
        arena = AABB.arena(xs, ys, max(2.0 * PILLAR_HALF[2], target[2]) + 3.0, 4.0)
        scenario = {"name": f"pillars_{len(self.pillars)}", "start": list(start),
                    "target": list(target)}  # fmt: skip
        return start, target, arena, scenario


def mover_paths(count: int) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """Obstacle paths of the dynamic worlds: case 4.1's crossing, then lanes to either side."""
    paths = [((-6.0, 0.0, 2.0), (6.0, 0.0, 2.0))]
    for n in range(1, count):
        x = 4.0 * ((n + 1) // 2) * (1 if n % 2 else -1)
        paths.append(((x, -8.0, 2.0), (x, 8.0, 2.0)))
    return paths


def _make(kind: str, count: int) -> gym.Env:
    if kind == "pillars":
        spec = gym.envs.registration.EnvSpec(
            "PillarGrid-bench", entry_point=PillarGridEnv, max_episode_steps=1200
        )
        return gym.make(spec, pillars=count, **SENSING)
    return gym.make(
        "UavDynamicObstacle-v1", start=(0.0, -6.0, 2.0), target=(0.0, 4.0, 2.0),
        obstacle_paths=mover_paths(count), max_obstacles=max(MOVER_COUNTS), **SENSING,
    )  # fmt: skip


def time_flight(kind: str, count: int, decisions: int = DECISIONS) -> tuple[float, int]:
    """(wall seconds in ``env.step``, decisions flown) of one baseline flight."""
    env = _make(kind, count)
    try:
        wall, steps, _ = time_baseline_flight(env, decisions)
        return wall, steps
    finally:
        env.close()


def bench_world(repeats: int) -> list[Metric]:
    """Time env steps against the static obstacles' and the moving obstacles' counts."""
    metrics = []
    for kind, counts, what in (
        ("pillars", PILLAR_COUNTS, "pillars in a 4 m grid, UavStaticObstacles-v1"),
        ("movers", MOVER_COUNTS, "moving obstacles, UavDynamicObstacle-v1"),
    ):
        step = {n: Metric(f"step_ms_{kind}_{n}", "ms", f"env.step, {n} {what}") for n in counts}
        ratio = {
            n: Metric(f"ratio_{kind}_{n}", "x", f"step with {n} over {counts[0]}, same repeat")
            for n in counts[1:]
        }
        time_flight(kind, counts[0], decisions=10)  # compile or load every kernel first
        for _ in range(repeats):
            ms = {}
            for n in counts:
                wall, steps = time_flight(kind, n)
                ms[n] = wall / steps * 1e3
                step[n].samples.append(ms[n])
            for n in counts[1:]:
                ratio[n].samples.append(ms[n] / ms[counts[0]])
        metrics += [*step.values(), *ratio.values()]
    return metrics
