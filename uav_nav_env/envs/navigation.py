"""``UavNavigation-v2``: restricted areas, unseen static obstacles and moving UAVs in one world."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from uav_nav_env._validate import integer, number_in, scalar
from uav_nav_env.envs.base import named_or_custom
from uav_nav_env.envs.dynamic_obstacle import UavDynamicObstacleEnv
from uav_nav_env.envs.restricted_area import (
    check_zones,
    draw_zones,
    zone_distance,
    zone_observation,
)
from uav_nav_env.envs.static_obstacles import draw_map_slice, draw_static, map_sized_rig
from uav_nav_env.geometry import AABB
from uav_nav_env.geometry.planar import Rect
from uav_nav_env.scenarios.dynamic_obstacle import (
    CROSSING_KINDS,
    MAX_RANDOM_OBSTACLES,
    check_overtaking,
)
from uav_nav_env.scenarios.navigation import (
    NAVIGATION_CASES,
    NavigationScenario,
    navigation_mix,
    random_navigation,
)
from uav_nav_env.scenarios.static_obstacles import FEASIBILITY_MARGIN, density_fraction
from uav_nav_env.sim import SimWorld

__all__ = ["UavNavigationEnv"]


class UavNavigationEnv(UavDynamicObstacleEnv):
    """Fly to a target past known no-fly zones, unseen obstacles and crossing multirotors.

    ## Description
    The paper's three scenarios at once (Li, He, Tiwari, sections III-B to III-D): restricted
    areas known in advance (``UavRestrictedArea-v1``'s rules: intrusion when the airframe
    enters a zone), static obstacles the UAV has never seen, known only through the
    occupancy map its cameras build (``UavStaticObstacles-v1``'s), and other multirotors flying
    their own paths, known only through the obstacle tracker (``UavDynamicObstacle-v1``'s).
    The cameras do not see the moving UAVs; the map holds the static world.

    ## Action Space
    As every env: ``Box(-1, 1, (3,), float32)``, a waypoint offset scaled by ``max_offset``
    (1 m) or a velocity scaled by ``max_speed``; NaN or infinite actions raise ``ValueError``.
    The heading stays fixed by default (``yaw_mode="fixed"``), as in the obstacle envs.

    ## Observation Space
    The same ``Dict`` as every env (see ``UavRestrictedArea-v1``'s table), with every block in
    use: ``zones`` (``max_zones`` (4) x 5), ``local_map`` (the map window, 2 m half extents),
    ``obstacles`` (``max_obstacles`` (2) x ``obstacle_history`` (51) x 4 tracks).

    ## Rewards
    The base's named terms (progress, goal, intrusion, collision, time, smoothness, and, off
    by default, proximity to zones and clearance from bodies), each in ``info``; weights via
    ``reward_weights``.

    ## Starting State
    Standing on the ground at ``start`` (random layouts: (0, 0, 0)), or hovering with its centre
    of gravity there when z > 0 (the corridor case starts at 2 m); level, facing the target.

    ## Episode End
    Terminated: within ``goal_radius`` of the target; an intrusion (with
    ``terminate_on_intrusion``, the default); a collision with an obstacle, a moving UAV or the
    ground after take-off; a crash; leaving the arena (everything plus 6 m around, 3 m above
    the highest point). Truncated: the time limit (``max_episode_steps`` = 1200 decisions,
    120 s at 10 Hz; with another ``decision_hz`` pass
    ``max_episode_steps=round(120 * decision_hz)`` to ``gym.make``).

    ## Arguments
    ``case`` (``"zone-wall"``: Table I's case 1.1 with a wall across the detour;
    ``"corridor-crossing"``: Table III's case 4.1 inside a corridor of boxes), or a custom
    layout (``target``, and any of ``start`` (default (0, 0, 0)), ``zones`` ((xmin, xmax,
    ymin, ymax) each), ``boxes`` ((center, half_extents) each), ``cylinders`` ((center,
    radius, height) each) and ``obstacle_paths`` ((start, target) each)), or a random
    layout per reset (``random_navigation``) at ``difficulty`` in [0, 1] (default 0.5, the
    medium mix: zones as the restricted area draws them at that difficulty, obstacles at the
    medium density, one moving UAV), each part settable on its own: ``density`` (a name of
    ``DENSITIES`` or a footprint fraction), ``num_obstacles`` (moving UAVs, 0 to
    ``min(max_obstacles, 4)``), ``obstacle_speed`` (m/s) and ``crossing`` (one of
    ``CROSSING_KINDS``, or None for any; refused with ``num_obstacles=0``), and
    ``crossing_rules`` (1 or 2, default 2; the dynamic env's): 1 is the v1 generator; 2 times
    "from below" movers' climbs as every other kind's and keeps the movers apart (the movers
    are drawn again when two of them, flying their straight paths at ``obstacle_speed`` from
    the start and then hovering, would come within 1.13 m, their radii plus 0.5 m); named
    and custom layouts ignore it. Every random
    layout is proven feasible by the ground-truth planner: a path that keeps the vehicle's
    radius plus 0.25 m from every obstacle and the ground, and 2 m more than that from every
    zone (the airframe with its 0.25 m keeps the paper's 2 m). ``reset(options={"scenario":
    info["scenario"]})`` replays an episode; a replayed layout passes the same checks.
    The tracker's ``track_hz``, ``track_noise``, ``track_latency`` and ``obstacle_vehicle``
    are the dynamic env's; ``rig`` (the static env's cube map sized to the map),
    ``map_resolution`` (0.2 m) and ``map_window`` (2 m) the static env's. A bad value raises
    ``ValueError`` naming it and what is allowed. ``info`` carries ``zone_distance``,
    ``obstacle_distance`` and ``obstacle_positions`` (metrics and plots only).

    ## Version History
    * v2: random layouts' movers by crossing rules 2 (``crossing_rules=2``; v1 pins 1), as
      ``UavDynamicObstacle-v2``'s: "from below" movers fly their timed run-up (under rule 1
      they arrived early and hovered off the UAV's path), and no two movers fly or hover
      within 1.13 m of each other (under rule 1, 1 of 60 layouts at difficulty 1 sent its
      two movers through each other). Layouts without movers (difficulty 0), the named cases,
      custom layouts, spaces and rewards are v1's.
    * v1: first release (numbered with the other envs' current versions: sensing at every
      decision, depth cast exactly). Two fixes since, as in ``UavDynamicObstacle``: in a step
      that ends in a collision the obstacles fly and are tracked on fresh positions to its
      end, and an observation holds the tracker's sample due at its decision (the baseline
      then flies 8 of 100 random layouts a little differently; the success rate is the same).

    >>> import gymnasium as gym
    >>> import uav_nav_env
    >>> env = gym.make("UavNavigation-v2", case="corridor-crossing")
    >>> obs, info = env.reset(seed=0)
    >>> len(info["scenario"]["boxes"]), len(info["scenario"]["obstacles"])
    (4, 1)
    >>> env.close()
    """

    maps_obstacles = True  # the learning observation keeps the map: it is the only view

    def __init__(
        self,
        case: str | None = None,
        target: Sequence[float] | None = None,
        start: Sequence[float] | None = None,
        zones: Sequence[Sequence[float]] | None = None,
        boxes: Sequence[Sequence[Sequence[float]]] | None = None,
        cylinders: Sequence[Sequence[Any]] | None = None,
        obstacle_paths: Sequence[Sequence[Sequence[float]]] | None = None,
        difficulty: float | None = None,
        density: str | float | None = None,
        num_obstacles: int | None = None,
        obstacle_speed: float = 1.0,
        crossing: str | None = None,
        rig: Any = None,
        sensor_every: int = 1,
        map_resolution: float = 0.2,
        map_window: tuple[float, float, float] = (2.0, 2.0, 2.0),
        yaw_mode: str = "fixed",
        crossing_rules: int = 2,
        **kwargs: Any,
    ) -> None:
        map_resolution = scalar(map_resolution)
        super().__init__(
            obstacle_speed=obstacle_speed, rig=map_sized_rig(rig, map_resolution),
            sensor_every=sensor_every, map_resolution=map_resolution, map_window=map_window,
            yaw_mode=yaw_mode, crossing_rules=crossing_rules, **kwargs,
        )  # fmt: skip
        randoms = {
            "difficulty": difficulty, "density": density, "num_obstacles": num_obstacles,
            "crossing": crossing,
        }  # fmt: skip
        given = {
            "target": target, "start": start, "zones": zones, "boxes": boxes,
            "cylinders": cylinders, "obstacle_paths": obstacle_paths,
        }  # fmt: skip
        self.fixed_layout: NavigationScenario | None = named_or_custom(
            case, NAVIGATION_CASES, "NAVIGATION_CASES", given, ("target",),
            lambda: NavigationScenario(
                (0.0, 0.0, 0.0) if start is None else start,  # type: ignore[arg-type]
                target,  # type: ignore[arg-type]
                () if zones is None else zones,  # type: ignore[arg-type]
                () if boxes is None else boxes,  # type: ignore[arg-type]
                () if cylinders is None else cylinders,  # type: ignore[arg-type]
                () if obstacle_paths is None else obstacle_paths,  # type: ignore[arg-type]
            ),
        )  # fmt: skip
        if self.fixed_layout is not None:
            set_random = [k for k, v in randoms.items() if v is not None]
            if set_random:
                raise ValueError(
                    f"{', '.join(set_random)} set random layouts only; a named case or a custom "
                    "layout has its own (give one or the other)"
                )
        self.case = case
        self.difficulty = 0.5
        if difficulty is not None:
            self.set_difficulty(difficulty)
        self.density = None if density is None else scalar(density)
        if self.density is not None:
            density_fraction(self.density)  # validate early
        most = min(self.max_obstacles, MAX_RANDOM_OBSTACLES)
        self.movers = None
        if num_obstacles is not None:
            name = f"num_obstacles (moving UAVs, at most max_obstacles={self.max_obstacles} and 4)"
            self.movers = integer(name, scalar(num_obstacles), 0, most)
        if crossing is not None and not (isinstance(crossing, str) and crossing in CROSSING_KINDS):
            raise ValueError(
                f"unknown crossing {crossing!r}; choose from {list(CROSSING_KINDS)} or None"
            )
        if crossing is not None and self.movers == 0:
            raise ValueError(
                f"crossing={crossing!r} sets the moving UAVs' conflicts; with num_obstacles=0 "
                "there are none: give crossing with num_obstacles of 1 or more (or None: the "
                "difficulty's number), or leave it out"
            )
        self.crossing = crossing
        if self.movers is not None:
            check_overtaking(crossing, self.movers)  # the difficulty's mix draws at most 2
        self.clearance = self.vehicle.radius + FEASIBILITY_MARGIN
        if self.fixed_layout is not None:
            self._check_navigation(self.fixed_layout, "layout")
        self.layout: NavigationScenario | None = None
        self._obstacle_ids: tuple[int, ...] = ()

    def set_difficulty(self, difficulty: float) -> None:
        """Draw the next random layouts at ``difficulty`` in [0, 1] (a curriculum's lever).

        0: one small zone, sparse obstacles, no moving UAV; 0.5 (the default): the medium mix;
        1: up to ``max_zones`` large zones, dense obstacles, two moving UAVs (see
        ``scenarios.navigation.navigation_mix``), never more than ``max_obstacles``. The
        explicit ``density`` and ``num_obstacles`` keep their values.
        """
        self.difficulty = number_in("difficulty", scalar(difficulty), 0.0, 1.0)

    def _check_navigation(self, scenario: NavigationScenario, what: str) -> None:
        """Refuse a layout this env cannot fly: the three envs' checks, then a safe path."""
        check_zones(
            scenario.zones, scenario.start, scenario.target, self.max_zones, self.vehicle.radius,
            what,
        )  # fmt: skip
        self._check_layout(scenario, what)  # the movers', the start's and the base's limits
        scenario.check_feasible(self.clearance)

    def _build_scene(
        self, world: SimWorld, options: dict[str, Any] | None
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], AABB, dict[str, Any]]:
        if options and "scenario" in options:
            try:
                layout = NavigationScenario.from_dict(options["scenario"])
            except ValueError as err:
                raise ValueError(f"options['scenario']: {err}") from None
            self._check_navigation(layout, "replayed scenario")
        elif self.fixed_layout is not None:
            layout = self.fixed_layout
        else:
            movers = self.movers
            if movers is None:  # the difficulty's number, as many as the observation holds
                movers = min(navigation_mix(self.difficulty)[1], self.max_obstacles)
            layout = random_navigation(
                self.np_random, self.difficulty, self.max_zones, self.density, movers,
                self.obstacle_speed, self.crossing, self.clearance,
                crossing_rules=self.crossing_rules,
            )  # fmt: skip
            self._check_navigation(layout, "random layout")
        self.layout = layout
        ids = [world.add_box(b.center, b.half_extents) for b in layout.boxes]
        ids += [world.add_cylinder(c.center, c.radius, c.height) for c in layout.cylinders]
        self._obstacle_ids = tuple(ids)
        self._start_movers(world, layout.obstacles)
        return self._feet(layout), layout.target, layout.arena(), layout.to_dict()

    def _zone_rects(self) -> tuple[Rect, ...]:
        assert self.layout is not None
        return self.layout.zones

    def _zone_observation(self, position: np.ndarray) -> np.ndarray:
        assert self.layout is not None
        return zone_observation(self.layout.zones, self.max_zones, position)

    def _zone_distance(self, position: np.ndarray) -> float:
        assert self.layout is not None
        return zone_distance(self.layout.zones, position, self.vehicle.radius)

    def _draw(self, canvas: Any) -> None:
        assert self.layout is not None
        draw_zones(canvas, self.layout.zones)
        draw_static(canvas, self.layout.boxes, self.layout.cylinders)
        if self.map is not None and self.uav is not None and self.world is not None:
            draw_map_slice(canvas, self.map, float(self.world.pose(self.uav.body)[0][2]))
        super()._draw(canvas)
