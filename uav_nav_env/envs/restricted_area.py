"""``UavRestrictedArea-v1``: reach a target without entering known restricted areas."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from uav_nav_env._validate import scalar
from uav_nav_env.envs.base import POSITION_BOUND, UavNavEnv, named_or_custom
from uav_nav_env.geometry import AABB
from uav_nav_env.geometry.planar import Rect, shortest_path_around
from uav_nav_env.mapping import map_size_error
from uav_nav_env.scenarios.restricted_area import (
    SAFETY_MARGIN,
    TABLE_I,
    RestrictedAreaScenario,
    difficulty_ranges,
    random_restricted_area,
    smallest_random_arena,
)
from uav_nav_env.sim import SimWorld

__all__ = [
    "ZONE_CLEARANCE",
    "UavRestrictedAreaEnv",
    "check_zones",
    "draw_zones",
    "zone_distance",
    "zone_observation",
]

ZONE_CLEARANCE = 0.05
"""How much further than the airframe radius from every zone the start and target must lie, m.

Intrusion is measured from the body: the horizontal distance from its centre to a zone less the
airframe radius. Take-off and hovering drift by about a centimetre (measured), so a start at
exactly the radius from a zone would begin an intrusion.
"""


class UavRestrictedAreaEnv(UavNavEnv):
    """Fly from a start on the ground to a 3-D target without entering restricted areas.

    ## Description
    The paper's space-awareness scenario (Li, He, Tiwari, section IV-A): restricted areas are
    vertical prisms over ``[xmin, xmax] x [ymin, ymax]`` whose size and position the UAV knows
    in advance. A firefly hexacopter (RotorS parameters) flies under Lee's geometric controller
    on PyBullet. The forward depth camera captures (its depth cast exactly) and the occupancy
    map learns every ``sensor_every`` decisions (every one by default, 10 Hz; v0: every second,
    rendered); the map starts all unknown and is never given to the policy in advance.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``. With ``action_mode="waypoint"`` (default) the action is a
    waypoint offset from the current position, scaled by ``max_offset`` metres per axis, that
    the controller tracks in position mode; with ``"velocity"`` it is a velocity scaled by
    ``max_speed``. Finite actions outside the box are clipped; NaN or infinite actions, and
    any that are not 3 real numbers of shape (3,) (strings, objects, bools, complex numbers,
    (1, 3)), raise ``ValueError``. ``yaw_mode="travel"`` (default) faces the direction of
    travel so the front camera looks ahead; ``"fixed"`` keeps the initial heading (towards
    the target).

    ## Observation Space
    A ``Dict`` of flat float32 boxes (SB3's ``MultiInputPolicy`` takes it as is):

    | key | shape | meaning | unit | bounds |
    | --- | --- | --- | --- | --- |
    | ``state`` | (13,) | position, velocity, quaternion, body rates (1) | m, m/s, -, rad/s | (2) |
    | ``target`` | (3,) | target minus position | m | +-1000 |
    | ``local_map`` | (nx * ny * nz,) | map labels around the UAV (3) | - | [-1, 1] |
    | ``zones`` | (max_zones * 5,) | restricted areas relative to the UAV (4) | m, - | +-1000 |
    | ``obstacles`` | (max_obstacles * history * 4,) | obstacle tracks, zeros here | m, s | +-1000 |

    (1) From odometry; world-frame velocity, quaternion (x, y, z, w), body-frame rates.
    (2) +-1000 m, +-50 m/s, +-1, +-50 rad/s.
    (3) A world-axis-aligned window, C order over (x, y, z): -1 unknown, 0 free, 1 occupied.
    (4) Per zone (xmin - x, xmax - x, ymin - y, ymax - y, valid), padded with zeros.

    The window covers +-(max_offset + 1) m horizontally and +-1 m vertically by default
    (``map_window``) at ``map_resolution`` (0.2 m): 21 x 21 x 11 cells.

    With ``observation="learning"`` (or ``"both"``, beside the blocks above) the observation
    holds features for learning agents instead (``uav_nav_env.envs.learning_obs``), in the
    episode's *task frame* (x along the horizontal bearing from the start to the target at
    reset, z up), each scaled to about unit range:

    | key | shape | meaning (5) | scale | bounds |
    | --- | --- | --- | --- | --- |
    | ``goal`` | (5,) | direction to the target, two distance terms (6) | - | [-1, 1.5] |
    | ``velocity`` | (3,) | velocity | ``max_speed`` | +-3 |
    | ``arena`` | (10,) | ranges to the walls along 8 rays, floor, ceiling (7) | 20 m | [0, 1] |
    | ``zone_ranges`` | (16,) | free flight along 16 rays before a zone (7) | 20 m | [0, 1] |
    | ``nearest_zones`` | (max_zones * 4,) | closest point, distance, valid (8) | 10 m | +-3 |
    | ``movers`` | (max_obstacles * 7,) | position, velocity, valid (9); zeros here | 10 m | +-3 |
    | ``prev_action`` | (3,) | the previous action | - | [-1, 1] |

    (5) Vectors in the task frame. (6) The unit vector, ``log(1 + d) / log(101)`` and
    ``min(d, 10) / 10``, d in m. (7) Rays 45 (22.5) deg apart from the frame's x axis; 1 means
    nothing within 20 m; zone ranges are the airframe's (the body less its radius). (8) Per
    zone, nearest first: the vector to its closest point (x, y) and the airframe's signed
    distance (negative: intruding). (9) Per tracked obstacle: relative position (10 m),
    velocity over 0.04 s (``max_speed``).

    ``action_frame="task"`` gives the action's x and y in the same frame, and
    ``anchor="setpoint"`` starts each waypoint offset at the last waypoint, so a zero action
    holds it (with ``action_mode="velocity"`` a zero action holds too).

    ## Rewards
    Named terms, each in ``info``: ``reward_progress`` (distance to the target gained, m, times
    ``progress``), ``reward_goal`` (+``goal`` on success), ``reward_intrusion`` (-``intrusion``
    while the body is inside a zone), ``reward_collision`` (-``collision`` on a collision or
    crash), ``reward_out_of_arena`` (-``out_of_arena`` on leaving the arena), ``reward_time``
    (-``time`` per step), ``reward_smoothness`` (-``smoothness`` times the
    squared change of the action), ``reward_proximity`` (-``proximity`` at a zone's edge,
    falling to 0 at ``proximity_margin``; off by default), ``reward_clearance``
    (-``clearance`` at contact with another body, falling to 0 at ``clearance_margin``; off
    by default). Weights:
    ``reward_weights=RewardWeights(...)``. The progress term is ``progress * (Phi(d) -
    shaping_gamma * Phi(d'))`` for the ``potential`` ``"linear"`` (d, the default, with
    ``shaping_gamma`` 1: the distance gained) or ``"log"`` (``log(1 + d)``); with the
    training gamma and the log potential it is potential-based shaping that does not pay
    for standing still (see ``RewardWeights``).

    ## Starting State
    Standing on the ground at ``start`` (default (0, 0, 0)), level, facing the target, rotors
    at hover speed.

    ## Episode End
    Terminated: within ``goal_radius`` (0.3 m) of the target (``info["is_success"]``); the body
    enters a zone (unless ``terminate_on_intrusion=False``); a collision (any contact except
    resting on the ground before take-off); a crash (tilt beyond 90 deg or a non-finite state);
    leaving the arena (the box around start, target and zones plus 10 m on each side, from
    0.5 m below the ground to 6 m above the higher of start and target: the ceiling ends an
    episode like a wall). Truncated: the time limit only
    (``max_episode_steps`` = 1200 decisions, 120 s at 10 Hz; with another ``decision_hz``
    pass ``max_episode_steps=round(120 * decision_hz)`` to ``gym.make`` for the same time).

    ## Arguments
    ``case`` ("1.1" to "1.4", the paper's Table I), or ``target=(x, y, z)`` with
    ``zones=[(xmin, xmax, ymin, ymax), ...]`` (up to ``max_zones``, default 4; an empty list is
    allowed) and ``start`` (default (0, 0, 0)); with none of them, every reset draws a layout
    from ``np_random`` (1 to ``max_zones`` zones across the straight path, the target 15-40 m
    away, always feasible), at ``difficulty`` in [0, 1] (default 1; 0: the target 9-15 m away
    behind one 3 m zone; ``set_difficulty`` changes it for the next resets, a curriculum's
    lever). ``reset(options={"scenario": info["scenario"]})`` replays an episode.

    A custom or replayed layout is refused (``ValueError``, at ``gym.make`` for a custom one)
    when the start or the target lies within the airframe radius plus ``ZONE_CLEARANCE`` (0.315
    + 0.05 m for the firefly) of a zone, zones so grown wall the start or the target in (no way
    round them), the target within ``goal_radius`` of the start, a coordinate or the arena (the
    layout plus 10 m) beyond the observation bound of +-1000 m, or the arena's map would not fit
    (``map_size_error``: the default backend's fixed tables within its memory cap, the
    ``octomap`` backend's 64 M cells). Random layouts span up to about 80 x 80 x 10.5 m: at a
    ``map_resolution`` and ``map_backend`` that no random layout fits ``gym.make`` refuses, and
    a drawn layout that does not fit is refused by ``reset()``. ``sensor_every`` (default 1:
    the map is updated at every decision, 10 Hz) is how many decisions pass between captures. The
    base arguments (``vehicle``, ``action_mode``, ``yaw_mode``, ``max_offset``,
    ``max_speed``, ``max_yaw_rate``, ``decision_hz``, ``physics_hz``, ``rig``,
    ``depth_method``, ``map_resolution``, ``map_backend``, ``map_window``,
    ``map_window_cell``, ``goal_radius``, ``max_zones``, ``max_obstacles``,
    ``obstacle_history``, ``odometry_noise``, ``reward_weights``, ``terminate_on_intrusion``,
    ``observation``, ``action_frame``, ``anchor``, ``wind``, ``integral_gain``,
    ``render_mode``, ``render_view``, ``render_size``) are documented in the Args of
    ``UavNavEnv.__init__``. ``wind`` (default
    ``None``, calm air) blows a steady wind, gusts and Dryden turbulence on the UAV, through
    drag on its air-relative velocity, e.g. ``wind={"steady": [5, 0, 0], "turbulence":
    {"w20": 5}}``; the controller is never told it, and ``info["scenario"]["wind"]`` (the
    config, its seed and the airframe drag flown) replays it. ``integral_gain`` (default
    ``None``: none) turns on the controller's integral action on the position error.

    ## Version History
    * v1: the camera and the map at every decision (``sensor_every=1``, 10 Hz, was 2), and
      depth cast exactly against the world's solids (``depth_method="auto"``, was the
      renderer). Spaces and rewards are v0's; the paper's Table I is the same to the digit.
    * v0: first release (``gym.make("UavRestrictedArea-v0")`` still makes it: sensing every
      second decision, through PyBullet's renderer). Later additions are keyword arguments
      whose defaults keep v0's spaces, dynamics and rewards: ``observation``,
      ``action_frame``, ``anchor``, ``difficulty``, the reward's ``proximity``,
      ``shaping_gamma`` and ``potential``, and ``wind`` and ``integral_gain`` (both off by
      default, in either version: the same episodes bit for bit).

    >>> import gymnasium as gym
    >>> import uav_nav_env
    >>> env = gym.make("UavRestrictedArea-v1", case="1.2")
    >>> obs, info = env.reset(seed=0)
    >>> obs["zones"][:5].tolist()  # (xmin - x, xmax - x, ymin - y, ymax - y, valid)
    [5.0, 15.0, -4.0, 0.0, 1.0]
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> round(info["sim_time"], 3), terminated
    (0.1, False)
    >>> env.close()
    """

    def __init__(
        self,
        case: str | None = None,
        target: Sequence[float] | None = None,
        zones: Sequence[Sequence[float]] | None = None,
        start: Sequence[float] | None = None,
        difficulty: float | None = None,
        sensor_every: int = 1,
        **kwargs: Any,
    ) -> None:
        super().__init__(sensor_every=sensor_every, **kwargs)
        self.difficulty = 1.0
        if difficulty is not None:
            if case is not None or target is not None or zones is not None:
                raise ValueError(
                    f"difficulty ({difficulty!r}) sets random layouts only; a named case or a "
                    "custom layout has its own (give one or the other)"
                )
            self.set_difficulty(difficulty)
        given = {"target": target, "zones": zones, "start": start}
        self.fixed: RestrictedAreaScenario | None = named_or_custom(
            case, TABLE_I, "Table I", given, ("target", "zones"),
            lambda: RestrictedAreaScenario(
                (0.0, 0.0, 0.0) if start is None else start,  # type: ignore[arg-type]
                target,  # type: ignore[arg-type]
                zones,  # type: ignore[arg-type]
            ),
        )  # fmt: skip
        if self.fixed is not None:
            self._check_scenario(self.fixed, "layout")
        else:
            self._check_random_layouts_fit()
        self.scenario: RestrictedAreaScenario | None = None

    def set_difficulty(self, difficulty: float) -> None:
        """Draw the next random layouts at ``difficulty`` in [0, 1] (a curriculum's lever).

        1 is the default and the paper-like distribution: targets 15-40 m away behind up to
        ``max_zones`` zones of 3-12 m; 0 is a target 9-15 m away behind one 3 m zone (see
        ``scenarios.restricted_area.difficulty_ranges``). Vector envs reach it with
        ``env_method("set_difficulty", d)`` (SB3) or ``call("set_difficulty", d)``.
        """
        difficulty_ranges(scalar(difficulty), self.max_zones)  # validate
        self.difficulty = float(scalar(difficulty))

    def _zone_rects(self) -> tuple[Rect, ...]:
        assert self.scenario is not None
        return self.scenario.zones

    def _check_scenario(self, scenario: RestrictedAreaScenario, what: str) -> None:
        """Refuse a layout this env cannot fly (see the class docstring's Arguments)."""
        check_zones(
            scenario.zones, scenario.start, scenario.target, self.max_zones, self.vehicle.radius,
            what,
        )  # fmt: skip
        self._check_layout_limits(scenario.start, scenario.target, scenario.arena(), what)

    def _check_random_layouts_fit(self) -> None:
        """Refuse a map resolution at which no random layout fits the map."""
        arena = smallest_random_arena()
        problem = map_size_error(arena, self.map_resolution, self.map_backend)
        if problem is not None:
            raise ValueError(
                f"random layouts span at least {arena.size} m, which no map holds at "
                f"map_resolution {self.map_resolution:g} m with map_backend "
                f"{self.map_backend!r}: {problem}"
            )

    def _build_scene(
        self, world: SimWorld, options: dict[str, Any] | None
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], AABB, dict[str, Any]]:
        if options and "scenario" in options:
            try:
                scenario = RestrictedAreaScenario.from_dict(options["scenario"])
            except ValueError as err:
                raise ValueError(f"options['scenario']: {err}") from None
            self._check_scenario(scenario, "replayed scenario")
        elif self.fixed is not None:
            scenario = self.fixed
        else:
            scenario = random_restricted_area(
                self.np_random, self.max_zones, difficulty=self.difficulty
            )
            self._check_scenario(scenario, "random layout")
        self.scenario = scenario
        return scenario.start, scenario.target, scenario.arena(), scenario.to_dict()

    def _zone_observation(self, position: np.ndarray) -> np.ndarray:
        assert self.scenario is not None
        return zone_observation(self.scenario.zones, self.max_zones, position)

    def _zone_distance(self, position: np.ndarray) -> float:
        assert self.scenario is not None
        return zone_distance(self.scenario.zones, position, self.vehicle.radius)

    def _draw(self, canvas: Any) -> None:
        assert self.scenario is not None
        draw_zones(canvas, self.scenario.zones)


def check_zones(
    zones: Sequence[Rect], start: Sequence[float], target: Sequence[float], max_zones: int,
    radius: float, what: str,
) -> None:  # fmt: skip
    """Refuse zones an env cannot observe, or that leave the airframe no room at the ends.

    At most ``max_zones``, every edge within the observation bound, start and target more
    than ``radius + ZONE_CLEARANCE`` from every zone, and a way round the zones grown by that
    much from one to the other (no ring of zones walls either in); ``what`` names the layout
    in messages.
    """
    if len(zones) > max_zones:
        raise ValueError(
            f"{what} has {len(zones)} zones but max_zones is {max_zones}; raise max_zones"
        )
    for n, zone in enumerate(zones):
        for edge, v in zip(("xmin", "xmax", "ymin", "ymax"), zone.as_tuple(), strict=True):
            if not abs(v) <= POSITION_BOUND:
                raise ValueError(
                    f"{what} zones[{n}] {edge} = {v:g} m lies beyond the observation bound "
                    f"of +-{POSITION_BOUND:g} m (POSITION_BOUND)"
                )
    need = radius + ZONE_CLEARANCE
    for n, zone in enumerate(zones):
        for name, p in (("start", start), ("target", target)):
            d = zone.signed_distance(p[0], p[1])
            if d <= need:
                raise ValueError(
                    f"{what} {name} {p} is {d:.3g} m from zones[{n}] {zone.as_tuple()}: the "
                    f"airframe (radius {radius:g} m) would be in the zone there; keep {name} "
                    f"more than {need:g} m (radius + ZONE_CLEARANCE) from every zone"
                )
    # Zones are prisms to the ceiling: a ring of them that closes the target (or the start) in
    # leaves no way round that keeps the airframe out of them.
    grown = [zone.inflate(need) for zone in zones]
    length, _ = shortest_path_around(start[:2], target[:2], grown)
    if not math.isfinite(length):
        raise ValueError(
            f"{what} has no path from the start {tuple(start)} to the target {tuple(target)} "
            f"that keeps the airframe out of the zones: grown by {need:g} m (radius + "
            "ZONE_CLEARANCE), they close one end in; leave a gap between them"
        )


def zone_observation(zones: Sequence[Rect], max_zones: int, position: np.ndarray) -> np.ndarray:
    """The ``zones`` block: per zone its edges relative to the UAV and a valid flag."""
    out = np.zeros((max_zones, 5))
    x, y = float(position[0]), float(position[1])
    for n, z in enumerate(zones):
        out[n] = (z.xmin - x, z.xmax - x, z.ymin - y, z.ymax - y, 1.0)
    return out


def zone_distance(zones: Sequence[Rect], position: np.ndarray, radius: float) -> float:
    """Signed distance from the airframe (a disc of ``radius``) to the nearest zone, m."""
    if not zones:
        return math.inf
    x, y = float(position[0]), float(position[1])
    return min(z.signed_distance(x, y) for z in zones) - radius


def draw_zones(canvas: Any, zones: Sequence[Rect]) -> None:
    """The zones dashed in red, their safety margins in pink, on a top-down canvas."""
    for z in zones:
        canvas.rect(z.xmin, z.xmax, z.ymin, z.ymax, (200, 40, 40), width=2, dash=8)
        m = z.inflate(SAFETY_MARGIN)
        canvas.rect(m.xmin, m.xmax, m.ymin, m.ymax, (235, 170, 170), width=1, dash=4)
