"""``UavStaticObstacles-v1``: reach a target through static obstacles the UAV has never seen."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from uav_nav_env._validate import finite_triple, number_in, scalar
from uav_nav_env.envs.base import UavNavEnv, named_or_custom
from uav_nav_env.geometry import AABB
from uav_nav_env.mapping.base import MAX_RESOLUTION, MIN_RESOLUTION, OccupancyMap
from uav_nav_env.scenarios.static_obstacles import (
    DENSITIES,
    FEASIBILITY_MARGIN,
    STATIC_CASES,
    BoxObstacle,
    CylinderObstacle,
    StaticObstacleScenario,
    boxes_of,
    density_fraction,
    random_static_obstacles,
)
from uav_nav_env.sensors import surround_rig_for_map
from uav_nav_env.sim import SimWorld

__all__ = [
    "EASIEST_DENSITY",
    "UavStaticObstaclesEnv",
    "draw_map_slice",
    "draw_static",
    "map_sized_rig",
]

EASIEST_DENSITY = 0.01
"""Footprint fraction of random worlds at difficulty 0 (``set_difficulty``)."""


class UavStaticObstaclesEnv(UavNavEnv):
    """Fly from a start on the ground to a 3-D target through unseen static obstacles.

    ## Description
    The paper's static-obstacle scenario (Li, He, Tiwari, sections III-C and IV-B): boxes,
    pillars, walls with gaps and overhangs stand between the start and the target. The UAV knows
    nothing of them in advance: the occupancy map starts all unknown in every episode and learns
    only from the onboard depth cameras; the policy sees the map through the ``local_map``
    window, where unknown counts as blocked.

    Sensing by default: a cube map of six depth cameras (``surround_rig_for_map``), so free
    space is seen on every side, with faces sized to the map (neighbouring rays one cell apart
    up to 2.5 m: 25 x 25 pixels at 0.2 m, 50 x 50 at 0.1 m) and a 5 m range, captured at every
    decision (10 Hz), each pixel's depth cast exactly against the obstacles. The policy's
    window reaches 2 m, so rays beyond 5 m would only cost time.

    ## Action Space
    As ``UavRestrictedArea-v1``: ``Box(-1, 1, (3,), float32)``, a waypoint offset scaled by
    ``max_offset`` (default 1 m) or a velocity scaled by ``max_speed``; finite actions are
    clipped, NaN or infinite ones raise ``ValueError``. The heading stays fixed by default
    (``yaw_mode="fixed"``): the surround rig sees all round, and sharp turns of heading while
    dodging unsettle the controller (measured: a crash at seed 5 with ``"travel"``).

    ## Observation Space
    The same ``Dict`` as every env (see ``UavRestrictedArea-v1``'s table): ``state`` (13),
    ``target`` (3), ``local_map`` (the window around the UAV, flat, C order over x, y, z: -1
    unknown, 0 free, 1 occupied), ``zones`` (all zeros here) and ``obstacles`` (zeros here).

    The learning observation (``observation="learning"``) holds the features of
    ``UavRestrictedArea-v1``'s table and its view of the map, chosen by ``learning_map``
    (default ``"both"``): ``local_map`` as above, and ``map_ranges`` (34,): how far each of
    34 rays in the task frame runs through cells the map knows free (unknown and occupied
    both block it), over 4 m and clipped to [0, 1]: 16 horizontal rays from the frame's x
    axis, 8 tilted up by 30 deg, 8 tilted down, straight up, straight down
    (``learning_obs.map_ranges``). ``learning_map="ranges"`` gives the readings alone, which
    an MLP learns from (the PPO recipe's choice); ``"window"`` the window alone.

    With ``action_mode="velocity"``, ``braking`` (a deceleration, m/s^2; off by default)
    caps each command, along each of those 34 directions, to a speed from which the UAV can
    stop short of the first cell the map does not know free. It reads the same map as the
    policy and the baseline, no ground truth, and limits the approach, not flight away from
    an obstacle (close along a wall, the readings slanted into it cap part of the command).

    ## Rewards
    The base's named terms (progress, goal, intrusion (never here), collision, time,
    smoothness, and, off by default, clearance: a cost per step near an obstacle), each in
    ``info``; weights via ``reward_weights``.

    ## Starting State
    Standing on the ground at ``start`` (default (0, 0, 0)), level, facing the target.

    ## Episode End
    Terminated: within ``goal_radius`` of the target; a collision with an obstacle or the ground
    after take-off; a crash; leaving the arena (everything plus 4 m around, 3 m above the
    highest obstacle or the target). Truncated: the time limit (``max_episode_steps`` = 1200
    decisions, 120 s at 10 Hz; with another ``decision_hz`` pass
    ``max_episode_steps=round(120 * decision_hz)`` to ``gym.make``).

    ## Arguments
    ``case`` (``"wall"``, ``"pillars"``, ``"overhang"``, ``"corridor"``), or ``obstacles=[((cx,
    cy, cz), (hx, hy, hz)), ...]`` boxes with ``target`` (and ``start``, default (0, 0, 0)),
    or neither: a random world per reset at ``density`` (``"sparse"``, ``"medium"``
    (default), ``"dense"`` or a footprint fraction in (0, 0.5]; refused with a case or a custom
    layout, which have their own obstacles), start and target 10-30 m apart, proven feasible
    by a ground-truth planner at generation time. ``difficulty`` in [0, 1] instead of
    ``density`` (a curriculum's lever, ``set_difficulty``): a footprint fraction from 0.01 at
    0 to the medium density at 1.
    ``reset(options={"scenario": info["scenario"]})`` replays an episode. ``rig`` (default
    ``None``: the sized cube map above), ``sensor_every`` (default 1), ``map_resolution``
    (0.2 m, in [0.01, 5] m), ``map_window`` (2 m half extents) and ``yaw_mode`` (``"fixed"``)
    have their own defaults here; the other base arguments are documented in the Args of
    ``UavNavEnv.__init__``.

    Custom and replayed layouts pass the same checks as random ones: points within 500 m of
    the origin and not below the ground, at most 1000 obstacles, start and target 0.5 m clear
    of every obstacle and the target farther than ``goal_radius`` from the start, the map of
    the arena within the map's size limit, and a path from start to target that keeps the
    vehicle's radius plus 0.25 m from every obstacle and the ground, proven by the same
    ground-truth planner (cached per layout; a few milliseconds for the named sizes). A layout
    that fails raises ``ValueError`` saying which rule and value; a named case is known good,
    and a ``start`` given with it must be the case's own (it is not silently replaced).

    ## Version History
    * v1: the cameras and the map at every decision (``sensor_every=1``, 10 Hz, was 3), and
      depth cast exactly against the obstacles (``depth_method="auto"``, was the renderer).
      Spaces and rewards are v0's; the four named cases fly as in v0 but for the overhang
      (ratio 1.188 against 1.169: its faces lie on cell boundaries, where the exact depth
      and the renderer's float32 one put a hit in neighbouring cells).
    * v0: first release (``gym.make("UavStaticObstacles-v0")`` still makes it: sensing every
      third decision, through PyBullet's renderer).
    * Both versions, later additions: ``wind`` (a steady wind, gusts and Dryden turbulence on
      the UAV through drag on its air-relative velocity, recorded in and replayed from
      ``info["scenario"]["wind"]``) and ``integral_gain`` (the controller's integral action),
      both documented in the Args of ``UavNavEnv.__init__`` and off by default (the same
      episodes bit for bit); ``braking`` (velocity actions capped so that the UAV can stop
      short of what the map does not know free, in each direction of the map's range
      readings), likewise off by default.

    >>> import gymnasium as gym
    >>> import uav_nav_env
    >>> env = gym.make("UavStaticObstacles-v1", case="wall")
    >>> obs, info = env.reset(seed=0)
    >>> bool((obs["local_map"] == -1).all())  # nothing known yet beyond what the rig saw
    False
    >>> len(info["scenario"]["boxes"])
    2
    >>> env.close()
    """

    maps_obstacles = True  # the learning observation keeps the map: it is the only view

    def __init__(
        self,
        case: str | None = None,
        obstacles: Sequence[Sequence[Sequence[float]]] | None = None,
        target: Sequence[float] | None = None,
        start: Sequence[float] | None = None,
        density: str | float | None = None,
        difficulty: float | None = None,
        rig: Any = None,
        sensor_every: int = 1,
        map_resolution: float = 0.2,
        map_window: tuple[float, float, float] = (2.0, 2.0, 2.0),
        yaw_mode: str = "fixed",
        **kwargs: Any,
    ) -> None:
        density, map_resolution = scalar(density), scalar(map_resolution)
        super().__init__(
            rig=map_sized_rig(rig, map_resolution), sensor_every=sensor_every,
            map_resolution=map_resolution, map_window=map_window, yaw_mode=yaw_mode, **kwargs,
        )  # fmt: skip
        fixed_layout = case is not None or obstacles is not None or target is not None
        if density is not None and fixed_layout:
            raise ValueError(
                f"density ({density!r}) sets random worlds only; a named case or a custom layout "
                "has its own obstacles (give one or the other)"
            )
        self.density = "medium" if density is None else density
        density_fraction(self.density)  # validate early
        self.difficulty: float | None = None
        if difficulty is not None:
            if density is not None or fixed_layout:
                raise ValueError(
                    f"difficulty ({difficulty!r}) sets the density of random worlds; give it "
                    "without density, case, obstacles and target"
                )
            self.set_difficulty(difficulty)
        # What a feasible world's path keeps from every obstacle and the ground, m.
        self.clearance = self.vehicle.radius + FEASIBILITY_MARGIN
        given = {"obstacles": obstacles, "target": target}
        if case is None:  # a start alone is no layout (with a case it is checked below)
            given["start"] = start
        self.fixed: StaticObstacleScenario | None = named_or_custom(
            case, STATIC_CASES, "STATIC_CASES", given, ("target",),
            lambda: StaticObstacleScenario(
                (0.0, 0.0, 0.0) if start is None else start,  # type: ignore[arg-type]
                target,  # type: ignore[arg-type]
                boxes_of("obstacles", [] if obstacles is None else obstacles),
            ),
        )  # fmt: skip
        if case is not None and start is not None:
            _check_case_start(case, start, STATIC_CASES[case].start, "obstacles and target")
        if self.fixed is not None and case is None:
            self._check_layout(self.fixed, "layout")
        self.scenario: StaticObstacleScenario | None = None
        self._obstacle_ids: tuple[int, ...] = ()

    def set_difficulty(self, difficulty: float) -> None:
        """Draw the next random worlds at ``difficulty`` in [0, 1] (a curriculum's lever).

        The obstacles' footprint fraction grows linearly from ``EASIEST_DENSITY`` (0.01) at 0
        to the medium density (0.07) at 1. Vector envs reach it with
        ``env_method("set_difficulty", d)`` (SB3) or ``call("set_difficulty", d)``.
        """
        d = number_in("difficulty", scalar(difficulty), 0.0, 1.0)
        self.difficulty = d
        self.density = EASIEST_DENSITY + d * (DENSITIES["medium"] - EASIEST_DENSITY)

    def _check_layout(self, scenario: StaticObstacleScenario, what: str) -> None:
        """Refuse a custom or replayed layout that no episode could be flown in.

        The base's limits (observation bounds, map size, target beyond ``goal_radius``), then
        a path that keeps ``self.clearance``: the check random worlds get when drawn.
        """
        self._check_layout_limits(scenario.start, scenario.target, scenario.arena(), what)
        scenario.check_feasible(self.clearance)

    def _build_scene(
        self, world: SimWorld, options: dict[str, Any] | None
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], AABB, dict[str, Any]]:
        if options and "scenario" in options:
            try:
                scenario = StaticObstacleScenario.from_dict(options["scenario"])
            except ValueError as err:
                raise ValueError(f"options['scenario']: {err}") from None
            self._check_layout(scenario, "replayed scenario")
        elif self.fixed is not None:
            scenario = self.fixed
        else:
            scenario = random_static_obstacles(
                self.np_random, self.density, clearance=self.clearance
            )
        self.scenario = scenario
        ids = [world.add_box(b.center, b.half_extents) for b in scenario.boxes]
        ids += [world.add_cylinder(c.center, c.radius, c.height) for c in scenario.cylinders]
        self._obstacle_ids = tuple(ids)
        return scenario.start, scenario.target, scenario.arena(), scenario.to_dict()

    def _draw(self, canvas: Any) -> None:
        assert self.scenario is not None
        draw_static(canvas, self.scenario.boxes, self.scenario.cylinders)
        if self.map is not None and self.uav is not None and self.world is not None:
            draw_map_slice(canvas, self.map, float(self.world.pose(self.uav.body)[0][2]))


def map_sized_rig(rig: Any, map_resolution: object) -> Any:
    """``rig``, or for ``None`` the cube map sized to the map (``surround_rig_for_map``)."""
    if rig is not None:
        return rig
    resolution = number_in("map_resolution", map_resolution, MIN_RESOLUTION, MAX_RESOLUTION, "m")
    return surround_rig_for_map(resolution)


def draw_static(
    canvas: Any, boxes: Sequence[BoxObstacle], cylinders: Sequence[CylinderObstacle]
) -> None:
    """Boxes as grey rectangles and cylinders as circles, on a top-down canvas."""
    for b in boxes:
        lo, hi = b.aabb.lo, b.aabb.hi
        canvas.rect(lo[0], hi[0], lo[1], hi[1], (90, 90, 90), width=1, fill=(170, 170, 170))
    for c in cylinders:
        canvas.circle(c.center[:2], c.radius, (120, 120, 120))


def draw_map_slice(canvas: Any, occupancy: OccupancyMap, z: float) -> None:
    """Occupied cells of the map within 0.5 m of height ``z``, as small dark dots."""
    idx, values = occupancy.known_cells()
    if len(idx) == 0:
        return
    centers = occupancy.cell_centers(idx)
    keep = (values >= occupancy.model.log_occupancy) & (np.abs(centers[:, 2] - z) < 0.5)
    for x, y in centers[keep][:, :2][:: max(1, math.ceil(keep.sum() / 4000))]:
        canvas.marker((float(x), float(y)), (30, 30, 30), size_px=1, kind="dot")


def _check_case_start(
    case: str, start: object, case_start: tuple[float, float, float], custom: str
) -> None:
    """A start given with a named case must be the case's own: it is not silently ignored."""
    if finite_triple("start", start) != case_start:
        raise ValueError(
            f"start={start!r} differs from the named case {case!r}'s start {case_start}; a "
            f"case sets its start: give another start only with a custom layout ({custom})"
        )
