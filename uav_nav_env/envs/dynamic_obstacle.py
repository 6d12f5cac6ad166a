"""``UavDynamicObstacle-v2``: reach a target while other multirotors cross the UAV's way."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from uav_nav_env._validate import integer, number_in, scalar
from uav_nav_env.control import ControllerLimits, LeeController
from uav_nav_env.envs.base import UavNavEnv, named_or_custom
from uav_nav_env.envs.static_obstacles import _check_case_start
from uav_nav_env.flight import Multirotor
from uav_nav_env.geometry import AABB
from uav_nav_env.scenarios.dynamic_obstacle import (
    CROSSING_KINDS,
    MAX_RANDOM_OBSTACLES,
    TABLE_III,
    DynamicObstacleScenario,
    ObstaclePath,
    check_overtaking,
    crossing_rules_of,
    obstacle_speed_of,
    paths_of,
    random_crossing,
)
from uav_nav_env.sensors import DepthCameraConfig
from uav_nav_env.sensors.tracker import (
    MAX_LATENCY,
    MAX_NOISE_STD,
    MAX_RATE_HZ,
    MIN_RATE_HZ,
    ObstacleTracker,
    TrackerConfig,
)
from uav_nav_env.sim import SimWorld
from uav_nav_env.state import Setpoint
from uav_nav_env.vehicle import get_vehicle

__all__ = ["MovingObstacle", "UavDynamicObstacleEnv"]

MOVER_RGBA = (0.9, 0.45, 0.1, 1.0)
"""The moving obstacles' colour in the 3-D views (orange; the UAV is blue)."""
WAYPOINT_SPACING = 1.0
"""Distance between an obstacle's intermediate waypoints, m."""
WAYPOINT_REACHED = 0.5
"""An obstacle moves on to its next waypoint within this distance of the current one, m."""


class MoverLayout(Protocol):
    """What the layout checks read: a UAV start and target, the movers' paths, an arena.

    ``DynamicObstacleScenario`` has them, and so has the combined env's ``NavigationScenario``.
    """

    @property
    def start(self) -> tuple[float, float, float]: ...
    @property
    def target(self) -> tuple[float, float, float]: ...
    @property
    def obstacles(self) -> tuple[ObstaclePath, ...]: ...
    def arena(self) -> AABB: ...


class MovingObstacle:
    """A second multirotor flying its path through intermediate waypoints, then hovering.

    It is a full vehicle under its own geometric controller, capped at ``speed``: it
    accelerates out of its start, cruises from waypoint to waypoint and slows down into its
    target, as the paper's obstacle UAV does.

    Args:
        world: The world it flies in.
        path: Start and target of its centre of gravity, m.
        vehicle: Vehicle preset or parameters.
        speed: Cruise speed, m/s.
    """

    def __init__(
        self, world: SimWorld, path: ObstaclePath, vehicle: Any = "firefly", speed: float = 1.0
    ) -> None:
        self.path = path
        params = get_vehicle(vehicle)
        start, target = np.asarray(path.start), np.asarray(path.target)
        d = target - start
        self.yaw = math.atan2(d[1], d[0]) if math.hypot(d[0], d[1]) > 1e-6 else 0.0
        n = max(1, math.ceil(path.length / WAYPOINT_SPACING))
        self.waypoints = [tuple(start + d * (k / n)) for k in range(1, n + 1)]
        limits = ControllerLimits(max_speed_xy=speed, max_speed_z=min(speed, 3.0))
        controller = LeeController(params, limits=limits, gravity=world.config.gravity)
        self.vehicle = Multirotor(world, params, path.start, self.yaw, controller, rgba=MOVER_RGBA)
        self.vehicle.reset(path.start, self.yaw, rotor_speed=None)
        self.index = 0
        self._setpoint = Setpoint.hold_position(self.waypoints[0], yaw=self.yaw)

    @property
    def body(self) -> int:
        """Its PyBullet body."""
        return self.vehicle.body

    @property
    def radius(self) -> float:
        """Its airframe radius, m."""
        return self.vehicle.vehicle.radius

    def position(self) -> tuple[float, float, float]:
        """True position of its centre of gravity, m."""
        p = self.vehicle.world.pose(self.body)[0]
        return (float(p[0]), float(p[1]), float(p[2]))

    def act(self, position: Sequence[float] | None = None) -> None:
        """One physics step of its own control loop (``position``: its true position now)."""
        if self.index < len(self.waypoints) - 1:
            p = self.position() if position is None else position
            if math.dist(p, self.waypoints[self.index]) < WAYPOINT_REACHED:
                self.index += 1
                self._setpoint = Setpoint.hold_position(self.waypoints[self.index], yaw=self.yaw)
        self.vehicle.act(self._setpoint)


class UavDynamicObstacleEnv(UavNavEnv):
    """Fly to a target while moving obstacles, other multirotors, cross the UAV's way.

    ## Description
    The paper's dynamic-obstacle scenario (Li, He, Tiwari, sections III-D and IV-C). Each
    obstacle is a second multirotor (``obstacle_vehicle``, the firefly by default) flying from
    its start to its target under its own geometric controller through intermediate waypoints
    1 m apart at up to ``obstacle_speed``, then hovering there. The UAV does not know their
    paths: an obstacle tracker (``uav_nav_env.sensors.tracker``) samples their positions at
    ``track_hz`` with optional noise and latency, and the observation carries the last samples.
    Obstacles are tracked, not mapped: the depth camera does not see them, and the map (which
    starts all unknown) holds only the static world (the ground here).

    ## Action Space
    As ``UavRestrictedArea-v1``: ``Box(-1, 1, (3,), float32)``, a waypoint offset scaled by
    ``max_offset`` (1 m) or a velocity scaled by ``max_speed``; finite actions are clipped, NaN
    or infinite ones raise ``ValueError``. The heading stays fixed by default
    (``yaw_mode="fixed"``): the obstacles are tracked, not seen by the camera, and turning the
    heading through sharp dodges tipped the UAV past 50 deg into the ground (seed 62).

    ## Observation Space
    The same ``Dict`` as every env (see ``UavRestrictedArea-v1``'s table). ``obstacles`` holds
    ``max_obstacles`` (2) x ``obstacle_history`` (51) x 4 values, flat: per obstacle, newest
    first, the tracked position minus the UAV's position (m) and the sample's age (s); 51
    samples at 100 Hz cover 0.5 s. Rows not yet filled, and obstacles beyond the scenario's,
    are zeros. ``zones`` is all zeros here.

    ## Rewards
    The base's named terms (progress, goal, intrusion (never here), collision, time,
    smoothness, and, off by default, clearance: a cost per step near another body), each in
    ``info``; weights via ``reward_weights``.

    ## Starting State
    Hovering with the centre of gravity at ``start`` when its z is above the ground (Table III
    starts at 2 m), standing on the ground otherwise; level, facing the target. The obstacles
    hover at their starts and set off at once.

    ## Episode End
    Terminated: within ``goal_radius`` of the target; a collision: any contact, or the centres
    of the UAV and an obstacle closer than the sum of their radii; a crash; leaving the arena
    (every start and target plus 6 m around, 3 m above the highest). Truncated: the time limit
    (``max_episode_steps`` = 600 decisions, 60 s at 10 Hz; with another ``decision_hz``
    pass ``max_episode_steps=round(60 * decision_hz)`` to ``gym.make`` for the same time).

    ## Arguments
    ``case`` (``"4.1"`` to ``"4.5"``, the paper's Table III), or ``target`` (and ``start``,
    default (0, 0, 2)) with ``obstacle_paths=[((sx, sy, sz), (tx, ty, tz)), ...]`` (up to
    ``max_obstacles``), or neither: each reset draws a conflict from ``np_random``
    (``crossing``: one of ``CROSSING_KINDS`` or ``None`` for any; ``num_obstacles`` of them,
    1 to ``min(max_obstacles, 4)``, default 1; both only for random conflicts).
    ``crossing_rules``: the version of the rules random conflicts are drawn by, 1 or 2
    (default 2; ``scenarios.dynamic_obstacle.CROSSING_RULES``): 1 is the v1 generator; 2 times
    "from below" climbs as every other kind (a shallower climb where needed, so the obstacle
    meets the UAV instead of arriving early and hovering about 3 m off its path) and keeps the
    obstacles apart (a layout is drawn again when two of them, flying their straight paths at
    ``obstacle_speed`` from the start and then hovering, would come within 1.13 m, their radii
    plus 0.5 m). Named and custom layouts ignore it (so an id's pinned value fits them all).
    ``obstacle_speed``: the obstacles' speed limit, in [0.1, 2] m/s (1 m/s; they fly
    waypoints 1 m apart and cruise at about 0.9 m/s at the default, never above 1.25 m/s for
    the firefly, whatever the limit). ``obstacle_vehicle`` (firefly).
    The tracker: ``track_hz`` (100 Hz, in [1, min(1000, physics_hz)]: samples are taken on
    physics steps), ``track_noise`` (position noise std per axis, in [0, 1] m, 0) and
    ``track_latency`` (in [0, 1] s, 0: a latency as long as an episode would hide the
    obstacles for all of it); the observation holds the last ``obstacle_history`` (51, at most
    1000) samples, 0.5 s at 100 Hz. Custom and replayed layouts follow the scenario's rules
    (``DynamicObstacleScenario``: points within 500 m, starts on the ground or hovering at
    least 0.5 m up), and a hovering start must also clear the vehicle's rest height, the
    target must lie farther than ``goal_radius`` from the start and the arena's map must fit
    the map's size limit; a ``start`` given with a case must be the case's own. A bad value
    raises ``ValueError`` naming it and what is allowed. Sensing by default (``rig=None``):
    the front camera with a 5 m range, with the map, at every decision (``sensor_every=1``,
    10 Hz). The map holds only the static world here (the ground): the obstacles are tracked,
    not mapped.
    ``info["obstacle_distance"]`` is the true distance between the centres of the UAV and the
    nearest obstacle, and ``info["obstacle_positions"]`` the obstacles' true positions (metrics
    and plots only). ``reset(options={"scenario": info["scenario"]})`` replays
    an episode. The base arguments are documented in the Args of ``UavNavEnv.__init__``.

    ## Version History
    * v2: random conflicts by crossing rules 2 (``crossing_rules=2``; v0 and v1 pin 1): "from
      below" obstacles fly their timed run-up on a shallower climb where needed (under rule
      1 they reached the conflict point seconds early and hovered, a median 3 m from the UAV
      flown straight, so the conflict was never there to avoid), and no two obstacles of a
      layout fly or hover within 1.13 m of each other (under rule 1, 24 of 300 layouts with
      two obstacles, 60 with three and 65 with four sent two obstacles through each other).
      Table III, custom layouts, spaces and rewards are v1's.
    * v1: the camera and the map at every decision (``sensor_every=1``, 10 Hz, was 3), and
      depth cast exactly (``depth_method="auto"``, was the renderer). Spaces and rewards are
      v0's; the paper's Table III is the same to the digit.
    * v0: first release (``gym.make("UavDynamicObstacle-v0")`` still makes it: sensing every
      third decision, through PyBullet's renderer).
    * Every version, later additions: ``wind`` (a steady wind, gusts and Dryden turbulence on
      the UAV through drag on its air-relative velocity, recorded in and replayed from
      ``info["scenario"]["wind"]``) and ``integral_gain`` (the controller's integral action),
      both documented in the Args of ``UavNavEnv.__init__`` and off by default (the same
      episodes bit for bit). The obstacles fly in calm air: only the UAV meets the wind.
    * Every version, two fixes. In a step that ends in a collision, the obstacles' controllers
      and the tracker read their positions to the step's end (they were frozen from the
      substep of the contact on). And the tracker samples after each physics step, so an
      observation holds the sample due at its decision (it arrived a step later: at 100 Hz the
      newest sample was 8 ms old, at 10 Hz a whole decision). Observations change by that
      much; the paper's Table III and the 100 random crossings fly as before, to the digit.

    >>> import gymnasium as gym
    >>> import uav_nav_env
    >>> env = gym.make("UavDynamicObstacle-v2", case="4.1")
    >>> obs, info = env.reset(seed=0)
    >>> round(info["obstacle_distance"], 2)  # obstacle at (-6, 0, 2), UAV at (0, -6, 2)
    8.49
    >>> obs, *_ = env.step(np.zeros(3, dtype=np.float32))
    >>> track = obs["obstacles"].reshape(2, 51, 4)
    >>> [round(float(v), 2) for v in track[0, 0, :2]]  # newest sample, relative to the UAV
    [-6.0, 6.0]
    >>> env.close()
    """

    def __init__(
        self,
        case: str | None = None,
        obstacle_paths: Sequence[Sequence[Sequence[float]]] | None = None,
        target: Sequence[float] | None = None,
        start: Sequence[float] | None = None,
        crossing: str | None = None,
        num_obstacles: int | None = None,
        obstacle_speed: float = 1.0,
        obstacle_vehicle: str = "firefly",
        track_hz: float = 100.0,
        track_noise: float = 0.0,
        track_latency: float = 0.0,
        sensor_every: int = 1,
        yaw_mode: str = "fixed",
        rig: Any = None,
        crossing_rules: int = 2,
        **kwargs: Any,
    ) -> None:
        if rig is None:
            rig = (DepthCameraConfig(max_range=5.0),)
        super().__init__(sensor_every=sensor_every, yaw_mode=yaw_mode, rig=rig, **kwargs)
        # A 0-d array is a number too, as in the base.
        num_obstacles, obstacle_speed = scalar(num_obstacles), scalar(obstacle_speed)
        track_hz, track_noise, track_latency = (
            scalar(v) for v in (track_hz, track_noise, track_latency)
        )
        fixed_layout = case is not None or target is not None or obstacle_paths is not None
        if crossing is not None:
            if not (isinstance(crossing, str) and crossing in CROSSING_KINDS):
                raise ValueError(
                    f"unknown crossing {crossing!r}; choose from {list(CROSSING_KINDS)} or None"
                )
            if fixed_layout:
                raise ValueError(
                    f"crossing={crossing!r} applies to random conflicts only; give it without "
                    "case, target and obstacle_paths"
                )
        most = min(self.max_obstacles, MAX_RANDOM_OBSTACLES)
        if num_obstacles is not None:
            if fixed_layout:
                raise ValueError(
                    f"num_obstacles={num_obstacles!r} applies to random conflicts only; a case "
                    "or obstacle_paths sets the obstacles"
                )
            name = f"num_obstacles (at most max_obstacles={self.max_obstacles} and 4)"
            num_obstacles = integer(name, num_obstacles, 1, most)
        self.crossing, self.num_obstacles = crossing, 1 if num_obstacles is None else num_obstacles
        check_overtaking(self.crossing, self.num_obstacles)
        self.obstacle_speed = obstacle_speed_of("obstacle_speed", obstacle_speed)
        self.crossing_rules = crossing_rules_of("crossing_rules", scalar(crossing_rules))
        self.obstacle_vehicle = get_vehicle(obstacle_vehicle)
        # The env's names for the tracker's settings; the config checks the same ranges.
        physics = self.sim_config.physics_hz
        rate = number_in(
            "track_hz (the tracker's rate_hz, at most physics_hz)", track_hz, MIN_RATE_HZ,
            min(MAX_RATE_HZ, physics), "Hz",
        )  # fmt: skip
        noise = number_in(
            "track_noise (the tracker's noise_std)", track_noise, 0.0, MAX_NOISE_STD, "m"
        )
        latency = number_in("track_latency", track_latency, 0.0, MAX_LATENCY, "s")
        # The observation's history sets the tracker's.
        self.tracker_config = TrackerConfig(rate, noise, latency, self.obstacle_history)
        given = {"target": target, "obstacle_paths": obstacle_paths}
        if case is None:  # a start alone is no layout (with a case it is checked below)
            given["start"] = start
        self.fixed: DynamicObstacleScenario | None = named_or_custom(
            case, TABLE_III, "Table III", given, ("target", "obstacle_paths"),
            lambda: DynamicObstacleScenario(
                (0.0, 0.0, 2.0) if start is None else start,  # type: ignore[arg-type]
                target,  # type: ignore[arg-type]
                paths_of("obstacle_paths", obstacle_paths),
            ),
        )  # fmt: skip
        if case is not None and start is not None:
            _check_case_start(case, start, TABLE_III[case].start, "target and obstacle_paths")
        if self.fixed is not None:
            self._check_layout(self.fixed, "layout")
        self.scenario: DynamicObstacleScenario | None = None
        self.obstacles: list[MovingObstacle] = []
        self.tracker: ObstacleTracker | None = None
        self._positions: list[tuple[float, float, float]] = []

    def _check_layout(self, scenario: MoverLayout, what: str) -> None:
        """Refuse a layout this env cannot fly: too many obstacles, a start in the ground.

        Then the base's limits (observation bounds, map size, target beyond ``goal_radius``).
        """
        if len(scenario.obstacles) > self.max_obstacles:
            raise ValueError(
                f"the {what} has {len(scenario.obstacles)} obstacles but the observation holds "
                f"max_obstacles={self.max_obstacles}; make the env with "
                f"max_obstacles={len(scenario.obstacles)}"
            )
        z, rest = scenario.start[2], self.vehicle.rest_height
        if 0.0 < z < rest:
            raise ValueError(
                f"{what} start z = {z:g} m would put the {self.vehicle.name}'s feet below the "
                f"ground: a hovering start (its centre of gravity) must be at least its rest "
                f"height {rest:g} m up, or z = 0 to stand on the ground"
            )
        self._check_layout_limits(self._feet(scenario), scenario.target, scenario.arena(), what)

    def _feet(self, scenario: MoverLayout) -> tuple[float, float, float]:
        """Where the UAV's feet start: on the ground, or below a hovering centre of gravity."""
        x, y, z = scenario.start
        return (x, y, z - self.vehicle.rest_height if z > 0 else z)

    def _build_scene(
        self, world: SimWorld, options: dict[str, Any] | None
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], AABB, dict[str, Any]]:
        if options and "scenario" in options:
            try:
                scenario = DynamicObstacleScenario.from_dict(options["scenario"])
            except ValueError as err:
                raise ValueError(f"options['scenario']: {err}") from None
            self._check_layout(scenario, "replayed scenario")
        elif self.fixed is not None:
            scenario = self.fixed
        else:
            scenario = random_crossing(
                self.np_random, self.crossing, self.num_obstacles, self.obstacle_speed,
                self.crossing_rules,
            )  # fmt: skip
        self.scenario = scenario
        self._start_movers(world, scenario.obstacles)
        # In the air, the UAV starts hovering with its centre of gravity at the start.
        return self._feet(scenario), scenario.target, scenario.arena(), scenario.to_dict()

    def _start_movers(self, world: SimWorld, paths: Sequence[ObstaclePath]) -> None:
        """Put the moving obstacles at their starts and take the tracker's first sample."""
        self.obstacles = [
            MovingObstacle(world, path, self.obstacle_vehicle, self.obstacle_speed)
            for path in paths
        ]
        noise_rng = None
        if self.tracker_config.noise_std > 0:
            noise_rng = np.random.default_rng(self._stream_seed("tracker"))
        self.tracker = ObstacleTracker(len(self.obstacles), self.tracker_config, noise_rng)
        self._observe_scene()  # the positions at the start, the tracker's first sample

    def _advance_scene(self, dt: float) -> None:
        # The positions read after the last physics step are the positions now: one pose
        # read per obstacle and step (``_observe_scene``).
        for o, p in zip(self.obstacles, self._positions, strict=True):
            o.act(p)

    def _observe_scene(self) -> None:
        # After each physics step: the obstacles' positions, for the collision check, for
        # their controllers in the next step and for the tracker, which so holds every sample
        # due by the end of a decision when its observation is made.
        assert self.world is not None and self.tracker is not None
        self._positions = [o.position() for o in self.obstacles]
        self.tracker.observe(self.world.time, self._positions)  # it samples when one is due

    def _sensor_exclude(self) -> tuple[int, ...]:
        return (*super()._sensor_exclude(), *(o.body for o in self.obstacles))

    def close(self) -> None:
        """Release the PyBullet client and the obstacles flying in it; twice is fine."""
        # The obstacles hold the world: dropping them lets a closed env be copied.
        self.obstacles, self._positions = [], []
        super().close()

    def _collided(self, body: int) -> bool:
        assert self.world is not None
        if super()._collided(body):
            return True
        p = self.world.pose(body)[0]
        r = self.vehicle.radius
        return any(
            math.dist(p, q) < r + o.radius
            for o, q in zip(self.obstacles, self._positions, strict=True)
        )

    def _obstacle_observation(self, position: np.ndarray) -> np.ndarray:
        out = np.zeros((self.max_obstacles, self.obstacle_history, 4))
        if self.tracker is not None and self.world is not None and self.obstacles:
            out[: len(self.obstacles)] = self.tracker.window(self.world.time, position)
        return out

    def _extra_info(self) -> dict[str, Any]:
        assert self.world is not None and self.uav is not None
        p = self.world.pose(self.uav.body)[0]
        where = [o.position() for o in self.obstacles]
        near = min((math.dist(p, q) for q in where), default=math.inf)
        return {"obstacle_distance": near, "obstacle_positions": where}

    def _view_points(self) -> list[Sequence[float]]:
        points = super()._view_points()
        for o in self.obstacles:
            points += [o.path.start, o.path.target]
        return points

    def _view_lines(self) -> list[tuple[np.ndarray, tuple[int, int, int]]]:
        paths = [np.array([o.path.start, o.path.target], dtype=np.float64) for o in self.obstacles]
        return [*super()._view_lines(), *((p, (200, 120, 40)) for p in paths)]

    def _draw(self, canvas: Any) -> None:
        for o in self.obstacles:
            (sx, sy, _), (tx, ty, _) = o.path.start, o.path.target
            canvas.polyline([(sx, sy), (tx, ty)], (200, 120, 40), width=1, dash=6.0)
            x, y, _ = o.position()
            canvas.circle((x, y), o.radius, (200, 60, 30))
