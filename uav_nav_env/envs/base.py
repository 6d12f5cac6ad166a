"""The one base every scenario env shares: it owns ``reset()`` and ``step()`` and their order.

One step: action -> setpoint -> physics substeps (controller, rotor model, PyBullet, moving
bodies) -> sensors -> map update -> observation -> named reward terms -> termination. A scenario
subclass supplies its scene, its scenario observation (zones, obstacle tracks), and its extra
reward terms and termination reasons; it never touches the loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, ClassVar, TypeVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from uav_nav_env._validate import (
    boolean,
    check_keys,
    choice,
    finite_triple,
    integer,
    is_real,
    is_sequence,
    non_negative_number,
    number_in,
    positive_number,
    scalar,
)
from uav_nav_env.control import LeeController
from uav_nav_env.control.gains import LeeGains, gains_for
from uav_nav_env.envs import learning_obs
from uav_nav_env.envs.topdown import Canvas
from uav_nav_env.envs.views import (
    MAX_RENDER_SIZE,
    MIN_RENDER_SIZE,
    TRAIL_RGB,
    VIEWS,
    Camera,
    chase_camera,
    compose,
    overview_camera,
    world_points,
)
from uav_nav_env.flight import Multirotor, wind_vehicle
from uav_nav_env.geometry import AABB, wrap_angle
from uav_nav_env.geometry.planar import Rect
from uav_nav_env.geometry.rotations import quat_to_rotation_matrix, tilt_angle
from uav_nav_env.mapping import OccupancyMap, make_map, map_size_error
from uav_nav_env.mapping.base import (
    MAX_RESOLUTION,
    MIN_RESOLUTION,
    WINDOW_LEVELS,
)
from uav_nav_env.mapping.sensing import sense_into
from uav_nav_env.sensors import (
    DepthCameraConfig,
    Odometry,
    OdometryNoise,
    PointCloud,
    SensorRig,
)
from uav_nav_env.sensors.depth_camera import DEPTH_METHODS
from uav_nav_env.sensors.tracker import MAX_HISTORY
from uav_nav_env.sim import SimConfig, SimWorld
from uav_nav_env.sim.wind import Wind, WindConfig
from uav_nav_env.sim.world import display_problem
from uav_nav_env.state import Setpoint, VehicleState
from uav_nav_env.vehicle import VehicleParams, get_vehicle
from uav_nav_env.vehicle.randomize import (
    NOISES,
    VehicleRandomization,
    apply_factors,
    check_factors,
    noise_generators,
    odometry_noise,
)

__all__ = [
    "ACTION_FRAMES",
    "ACTION_MODES",
    "ANCHORS",
    "BASELINE_KEYS",
    "LEARNING_KEYS",
    "MAP_FRAMES",
    "MAX_OBSTACLES",
    "MAX_OBSTACLE_HISTORY",
    "MAX_OFFSET",
    "MAX_WINDOW_CELLS",
    "MAX_ZONES",
    "OBSERVATIONS",
    "POSITION_BOUND",
    "POTENTIALS",
    "RENDER_VIEWS",
    "RUN_CONDITIONS",
    "YAW_MODES",
    "RewardWeights",
    "StepEvents",
    "UavNavEnv",
    "layout",
    "map_cells",
    "named_or_custom",
]

T = TypeVar("T")

ACTION_MODES = ("waypoint", "velocity")
YAW_MODES = ("travel", "fixed")
OBSERVATIONS = ("baseline", "learning", "both")
"""What the observation holds: the raw blocks the baseline reads, the features for learning
(``uav_nav_env.envs.learning_obs``), or both."""
ACTION_FRAMES = ("world", "task")
"""The frame of an action's x and y: the world's, or the episode's task frame (x towards the
target as seen from the start)."""
LEARNING_MAPS = ("window", "ranges", "both")
"""How a learning observation shows the map where the obstacles are known only through it:
the ``local_map`` window, the ``map_ranges`` readings, or both."""
MAP_FRAMES = ("world", "task")
"""The ``local_map`` window's axes: the world's, or the task frame's (see ``map_frame``)."""
ANCHORS = ("position", "setpoint")
"""Where a waypoint offset starts: the measured position, or the last waypoint (a zero action
then holds it)."""
SENSOR_SEEDS = "sensor_seeds"
"""The ``info["scenario"]`` key recording the seeds of the episode's sensor noise streams."""
RUN_CONDITIONS = ("wind", "vehicle", SENSOR_SEEDS)
"""Keys the base env adds to a scenario's layout in ``info["scenario"]``: the wind flown, the
vehicle's drawn factors and noise, and the seeds of its own sensor noise (``layout`` takes them
out again)."""
BASELINE_KEYS = ("state", "target", "local_map", "zones", "obstacles")
LEARNING_KEYS = ("goal", "velocity", "arena", "zone_ranges", "nearest_zones", "movers",
                 "prev_action")  # fmt: skip

POSITION_BOUND = 1000.0
"""Bound of every position-like observation, m (arenas are far smaller)."""
VELOCITY_BOUND = 50.0
"""Bound of the velocity observations, m/s."""
MAX_BRAKING = 20.0
"""Largest ``braking`` deceleration, m/s^2."""
BRAKING_REACTION = 0.9
"""Seconds a braked velocity command allows before braking starts at the default 10 Hz: a
decision (0.1 s) and the velocity controller's lag (the firefly, flown head-on at a wall at
2 m/s with ``braking=2``, stops 0.14 m from it at 0.9 s; at 0.3 s it hits it). At slower
decision rates a command is held longer, and the reaction grows by as much."""
BRAKING_DECISION = 0.1
"""The decision period ``BRAKING_REACTION`` holds (10 Hz), s."""
BRAKING_MARGIN = 0.1
"""How far short of its radius from a blocked cell a braked UAV means to stop, m."""
RATE_BOUND = 50.0
"""Bound of the body-rate observations, rad/s."""
CRASH_TILT = math.pi / 2
"""Tilt beyond which the vehicle counts as crashed, rad."""
TAKEOFF_HEIGHT = 0.1
"""Height above its resting height at which the vehicle counts as airborne, m."""

# Sizes: each sets the size of an observation block or of the map, so each has a bound that
# keeps an env within memory (a typo such as max_zones=10**9 asked NumPy for 18.6 GiB).
MAX_ZONES = 64
"""Most restricted zones an observation holds (5 floats each)."""
MAX_OBSTACLES = 16
"""Most moving obstacles an observation tracks."""
MAX_OBSTACLE_HISTORY = MAX_HISTORY
"""Most timestamped positions kept per tracked obstacle (4 floats each): the tracker's bound."""
MAX_WINDOW_CELLS = 2**20
"""Most cells of the ``local_map`` window (1 M float32, 4 MiB per observation)."""
MAX_OFFSET = 100.0
"""Largest waypoint offset per decision, m (larger than any arena's scale)."""
MIN_DECISION_HZ = 0.1
"""Slowest decision rate, Hz (one step of 10 s; slower ones are thousands of substeps)."""
RENDER_VIEWS = VIEWS
"""What ``render()`` shows (``render_view``): ``"chase"`` (a 3-D view from behind the UAV),
``"overview"`` (the whole layout in 3-D) or ``"top"`` (the top-down map)."""
TARGET_RGBA = (1.0, 0.75, 0.05, 1.0)
"""The target marker's colour in the 3-D views (gold)."""
ZONE_RGBA = (0.86, 0.12, 0.12, 0.25)
"""The zones' volumes in the GUI window (translucent red)."""


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the named reward terms (each term is reported in ``info``).

    Attributes:
        progress: Per metre of distance to the target gained (potential-based shaping).
        goal: Bonus on reaching the target.
        intrusion: Penalty per step with the body inside a restricted zone.
        collision: Penalty on a collision or crash.
        out_of_arena: Penalty on leaving the arena (an episode end like a collision; without
            it, leaving would be a free way out of the time penalty).
        time: Penalty per step.
        smoothness: Penalty per unit squared change of the action between steps.
        proximity: Penalty per step at a zone's edge, falling linearly to 0 at
            ``proximity_margin`` from it (the airframe's distance; 0 turns it off).
        proximity_margin: How far from a zone the proximity cost reaches, m (the baseline
            keeps the paper's 2 m).
        clearance: Penalty per step at contact with another body (an obstacle, a moving
            multirotor; not the ground), falling linearly to 0 at ``clearance_margin`` (the
            true distance between the bodies, the ``min_clearance`` of ``info``; 0 turns it
            off). A risk priced before the collision: the collision penalty alone lets a fast
            pass close by pay.
        clearance_margin: How far from another body the clearance cost reaches, m.
        shaping_gamma: The discount of the progress shaping, in (0, 1]: the term is
            ``progress * (shaping_gamma * Phi(d') - Phi(d))`` with ``Phi = -potential(d)``,
            potential-based (Ng et al.) when it equals the training gamma. 1 with the
            ``"linear"`` potential is the distance gained, ``d - d'``.
        potential: ``"linear"`` (``d``, m) or ``"log"`` (``log(1 + d)``). With a
            ``shaping_gamma`` below 1, standing still earns ``(1 - shaping_gamma) *
            progress * potential(d)`` per step; the log potential keeps that below a small
            ``time`` penalty at every distance (``progress_hover_bound`` says how small).
    """

    progress: float = 1.0
    goal: float = 10.0
    intrusion: float = 10.0
    collision: float = 10.0
    out_of_arena: float = 10.0
    time: float = 0.01
    smoothness: float = 0.01
    proximity: float = 0.0
    proximity_margin: float = 2.0
    clearance: float = 0.0
    clearance_margin: float = 0.5
    shaping_gamma: float = 1.0
    potential: str = "linear"

    def __post_init__(self) -> None:
        for name in _WEIGHT_NAMES:
            value = non_negative_number(f"reward_weights {name}", getattr(self, name))
            object.__setattr__(self, name, value)
        gamma = number_in(
            "reward_weights shaping_gamma", self.shaping_gamma, 0.0, 1.0, open_lo=True
        )
        object.__setattr__(self, "shaping_gamma", gamma)
        choice("reward_weights potential", self.potential, POTENTIALS)

    def potential_of(self, distance: float) -> float:
        """``potential(d)``: the shaping's measure of the distance to the target."""
        return distance if self.potential == "linear" else math.log1p(distance)

    def progress_hover_bound(self, distance: float) -> float:
        """What standing still at ``distance`` earns per step from the progress shaping."""
        return (1.0 - self.shaping_gamma) * self.progress * self.potential_of(distance)

    @classmethod
    def of(cls, value: object) -> RewardWeights:
        """Weights from a ``RewardWeights``, a mapping of some of its fields, or ``None``.

        A mapping (what a config file gives) is checked by name: an unknown name is refused,
        a missing one keeps its default. ``None`` is the defaults.
        """
        if value is None:
            return cls()
        if isinstance(value, RewardWeights):
            return value
        if isinstance(value, Mapping):
            check_keys(value, _FIELD_NAMES, (), "reward_weights")
            return cls(**value)
        raise ValueError(
            f"reward_weights must be a RewardWeights, a mapping of its fields "
            f"{list(_FIELD_NAMES)} or None, got {value!r}"
        )


_WEIGHT_NAMES = (
    "progress", "goal", "intrusion", "collision", "out_of_arena", "time", "smoothness",
    "proximity", "proximity_margin", "clearance", "clearance_margin",
)  # fmt: skip
_FIELD_NAMES = (*_WEIGHT_NAMES, "shaping_gamma", "potential")
POTENTIALS = ("linear", "log")
"""Forms of the progress shaping's potential (``RewardWeights.potential``)."""


@dataclass(frozen=True)
class StepEvents:
    """What happened in a step, from ground truth: the input to rewards and termination."""

    success: bool
    collision: bool
    crash: bool
    out_of_arena: bool
    intrusion: bool
    distance: float
    zone_distance: float
    position: tuple[float, float, float]
    tilt: float
    clearance: float
    """From the UAV's body to the nearest other body, m (not the ground; inf beyond 10 m)."""


def layout(scenario: Mapping[str, Any]) -> dict[str, Any]:
    """``info["scenario"]`` without the run's conditions (``RUN_CONDITIONS``): the layout alone.

    What the scenario classes' ``from_dict`` read.
    """
    return {k: v for k, v in scenario.items() if k not in RUN_CONDITIONS}


def _window_offsets(shape: Sequence[int], cell: float) -> np.ndarray:
    """(N, 3) offsets of a window's cell centres from its middle cell's, C order over x, y, z."""
    axes = [(np.arange(n) - n // 2) * cell for n in shape]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.ascontiguousarray(np.stack([g.reshape(-1) for g in grid], axis=1))


SENSOR_STREAMS = ("depth", "odometry", "tracker")
"""The noise streams seeded per episode from ``np_random`` when an env's own settings add noise
(``odometry_noise``, cameras with ``noise_std``, ``track_noise``); a randomisation's noise has
its own recorded ``noise_seed``."""


def _sensor_seeds(value: object, name: str) -> dict[str, int]:
    """A replayed scenario's ``sensor_seeds``: a mapping of ``SENSOR_STREAMS`` to seeds."""
    data = check_keys(value, SENSOR_STREAMS, (), name)
    return {k: integer(f"{name}[{k!r}]", v, 0) for k, v in data.items()}


def named_or_custom(
    case: str | None,
    cases: Mapping[str, T],
    label: str,
    given: Mapping[str, object],
    required: Sequence[str],
    build: Callable[[], T],
) -> T | None:
    """The fixed layout of an env: a named ``case``, a custom one, or ``None`` (random).

    Args:
        case: The case name asked for, or ``None``.
        cases: The named cases.
        label: How the error names the collection of cases ("Table I", say).
        given: The custom layout's arguments by name (``None``: not given).
        required: Which of them a custom layout needs.
        build: Builds the custom layout (it validates its own values).
    """
    names = " and ".join(given)
    if case is not None:
        if any(v is not None for v in given.values()):
            raise ValueError(f"give either case or {names}, not both")
        if not isinstance(case, str) or case not in cases:
            raise ValueError(f"unknown case {case!r}; {label} has {sorted(cases)}")
        return cases[case]
    if all(v is None for v in given.values()):
        return None
    missing = [k for k in required if given[k] is None]
    if missing:
        raise ValueError(f"a custom layout needs {' and '.join(required)}; missing {missing}")
    return build()


def map_cells(arena: AABB, resolution: float) -> int:
    """Leaf cells a map of ``arena`` at ``resolution`` spans, counted as the map counts them.

    The mapped region is the arena grown outward to whole cells, its low corner to a multiple
    of ``2**WINDOW_LEVELS`` cells (see ``OccupancyMap``); counted here without allocating.
    """
    inv = 1.0 / resolution
    cells = 1
    for lo, hi in zip(arena.lo, arena.hi, strict=True):
        k_lo = (math.floor(lo * inv) >> WINDOW_LEVELS) << WINDOW_LEVELS
        cells *= max(math.ceil(hi * inv) - k_lo, 1)
    return cells


class UavNavEnv(gym.Env[dict[str, np.ndarray], np.ndarray]):
    """Base of the UAV navigation envs (see the module docstring for the step order).

    Subclasses implement ``_build_scene``, ``_zone_observation`` (and may override
    ``_obstacle_observation``, ``_zone_distance``, ``_extra_terms``, ``_draw``).

    ``metadata["render_fps"]`` is the instance's ``decision_hz``: one rendered frame per step
    (the class keeps the default rate, 10). ``reset(options=...)`` takes only the keys in
    ``reset_options`` and refuses any other by name.

    Events, from ground truth: collisions are checked after every physics substep; intrusion
    into a restricted zone and leaving the arena (or a non-finite pose) at the end of every
    step and, when a step is longer than 0.1 s (``decision_hz`` below 10), also after every
    0.1 s of flight within it (in whole physics steps), so that a slow decision rate cannot
    carry the UAV through a zone or out and back in unseen; ``info["zone_distance"]`` is then
    the smallest over the step's checks. Success (``goal_radius``) is the pose at the end of
    the step alone. A step always flies its whole decision period: what happened within it
    ends the episode at that step's end.

    Copies: before the first ``reset()`` and after ``close()`` an env copies and pickles like
    any object, and a copy is independent. In between it holds a live PyBullet client, which
    no copy can share, so ``copy.deepcopy`` and ``pickle`` raise ``TypeError``; make a new env
    (``gym.make(env.spec)``, or the same constructor arguments) and replay the episode with
    ``reset(options={"scenario": info["scenario"]})``.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}  # noqa: RUF012 (Gymnasium's)
    reset_options: ClassVar[tuple[str, ...]] = ("scenario",)
    """The keys ``reset(options=...)`` accepts."""

    def __init__(
        self,
        *,
        vehicle: str = "firefly",
        action_mode: str = "waypoint",
        yaw_mode: str = "travel",
        max_offset: float = 1.0,
        max_speed: float = 2.0,
        max_yaw_rate: float = math.pi,
        decision_hz: float = 10.0,
        physics_hz: float = 240.0,
        rig: str | Sequence[DepthCameraConfig] = "front",
        depth_method: str = "auto",
        sensor_every: int = 1,
        map_resolution: float = 0.2,
        map_backend: str = "octree",
        map_window: tuple[float, float, float] | None = None,
        map_window_cell: float | None = None,
        map_frame: str = "world",
        learning_map: str = "both",
        goal_radius: float = 0.3,
        max_zones: int = 4,
        max_obstacles: int = 2,
        obstacle_history: int = 51,
        odometry_noise: OdometryNoise | None = None,
        reward_weights: RewardWeights | None = None,
        terminate_on_intrusion: bool = True,
        observation: str = "baseline",
        action_frame: str = "world",
        anchor: str = "position",
        braking: float | None = None,
        wind: WindConfig | Mapping[str, Any] | None = None,
        integral_gain: float | Sequence[float] | None = None,
        randomize: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        render_view: str = "chase",
        render_size: int | tuple[int, int] = (480, 480),
    ) -> None:
        """Check every argument and build the spaces; the world is made at ``reset()``.

        Args:
            vehicle: ``"firefly"`` or ``"hummingbird"`` (RotorS presets), or ``VehicleParams``.
            action_mode: ``"waypoint"`` (offsets) or ``"velocity"``.
            yaw_mode: ``"travel"`` (face the direction of travel) or ``"fixed"``.
            max_offset: Waypoint offset per unit action, m, in (0, 100] (``MAX_OFFSET``).
            max_speed: Velocity per unit action, m/s, in (0, 50] (the observation's bound).
            max_yaw_rate: Fastest heading change, rad/s, in (0, 50].
            decision_hz: Steps per simulated second, Hz, in [0.1, physics_hz], dividing
                ``physics_hz`` (10 Hz: 24 physics steps per decision at 240 Hz). Below 10 Hz
                the zones and the arena are checked every 0.1 s within a step too (see the
                class docstring).
            physics_hz: Physics rate, Hz, in [10, 10000] (see ``SimConfig``).
            rig: A rig preset name (``"front"``, ``"surround"``) or a list of
                ``DepthCameraConfig``.
            depth_method: How the rig senses depth: ``"raycast"`` (exact casts against the
                world's boxes, cylinders and spheres, compiled), ``"render"`` (PyBullet's
                tiny renderer, for any shape) or ``"auto"`` (the cast wherever the world is
                all primitives, as every world of these envs is).
            sensor_every: Capture every this many decisions, an int >= 1.
            map_resolution: Map cell size, m, in [0.01, 5].
            map_backend: ``"octree"`` or ``"octomap"``.
            map_window: Half extents (x, y, z) of the ``local_map`` window, m (positive);
                ``None``: (max_offset + 1, max_offset + 1, 1). At most ``MAX_WINDOW_CELLS``
                (1 M) window cells.
            map_window_cell: Window cell size, m: the map resolution times 1, 2, 4, 8 or 16
                (``None``: the map resolution).
            map_frame: ``"world"`` (the window's axes are the world's, its cells the map's)
                or ``"task"`` (its x and y axes those of the task frame, as the learning
                features and task-frame actions are: each window cell holds the label of the
                map cell under its centre; needs ``map_window_cell`` at the map resolution).
                The baseline reads world windows.
            learning_map: What a learning observation holds of the map, in the envs whose
                obstacles are known only through it (``UavStaticObstacles``,
                ``UavNavigation``): ``"window"`` (``local_map``), ``"ranges"``
                (``map_ranges``: how far 34 rays in the task frame run through cells the map
                knows free, out to 4 m; see ``learning_obs.map_ranges``) or ``"both"``.
            goal_radius: Distance to the target that counts as reached, m (positive).
            max_zones: Zones the observation holds, an int in [1, 64] (``MAX_ZONES``).
            max_obstacles: Obstacles the observation tracks, an int in [1, 16]
                (``MAX_OBSTACLES``).
            obstacle_history: Positions kept per obstacle, an int in [1, 1000]
                (``MAX_OBSTACLE_HISTORY``).
            odometry_noise: An ``OdometryNoise``, or ``None`` for the paper's ideal odometry.
            reward_weights: A ``RewardWeights``, a mapping of some of its field names (what a
                config file gives; unknown names are refused, missing ones keep their
                defaults), or ``None`` for the defaults.
            terminate_on_intrusion: ``True`` or ``False`` (a string such as ``"no"`` is refused).
            observation: ``"baseline"`` (the raw blocks the rule-based baseline reads),
                ``"learning"`` (features for learning agents, plus ``local_map`` where the
                scenario's obstacles are mapped) or ``"both"``; see the env docstring.
            action_frame: ``"world"`` or ``"task"`` (the action's x and y in the episode's
                task frame, x towards the target as seen from the start).
            anchor: Where a waypoint offset starts, ``"position"`` (the measured position)
                or ``"setpoint"`` (the last waypoint, so a zero action holds it; the waypoint
                is kept within ``max_offset`` of the measured position per axis), with
                ``action_mode="waypoint"``.
            braking: ``None`` (the default: velocity actions are flown as given) or a
                deceleration, m/s^2, in (0, 20], with ``action_mode="velocity"``: each velocity
                command is capped, along each of the 34 directions of the map's range
                readings (``learning_obs.map_ray_directions``, in the task frame) and along
                the command's own and the measured velocity's directions, to the
                speed from which the UAV, braking at this rate after ``BRAKING_REACTION``
                seconds (more below 10 Hz decisions, by the longer hold), stops
                ``BRAKING_MARGIN`` short of its radius from the first cell the map does not
                know free in that direction (unknown counts as blocked, as for the readings
                and the baseline). It reads only the map the sensors wrote, so a policy stays
                on equal terms; components away from an obstacle are not limited
                (``learning_obs.brake_velocity``), but near a wall the readings slanted
                towards it cap part of a command along it too (2 m/s along a wall 0.4 m off
                flies at about 1.5 m/s).
            wind: ``None`` (calm air, the default) or the wind the UAV flies in: a
                ``WindConfig`` or a mapping with any of the keys ``steady`` ([vx, vy, vz]
                m/s, world frame, at most 30 m/s), ``gusts`` ({``amplitude`` m/s, ``duration``
                s, ``interval`` s}: 1-cosine gusts at random times), ``turbulence``
                ({``w20`` m/s, optional ``height`` m and ``airspeed`` m/s}: Dryden
                turbulence), ``airframe_drag`` ([cx, cy, cz] N/(m/s)^2; default: the
                vehicle's, else the preset's estimate in ``AIRFRAME_DRAG``) and ``seed`` (an
                int >= 0; default: drawn from the env's generator at each reset, after
                everything else it draws, so a layout, its vehicle and its sensor noise are
                the same with and without wind). See
                ``uav_nav_env.sim.wind``. The rotors and the airframe meet the air-relative
                velocity; the controller is never told the wind. The config, with the seed
                and the drag it used, is ``info["scenario"]["wind"]``, and a replayed
                scenario's ``wind`` is flown instead of this one (a scenario without one
                flies this). Moving obstacles are not blown about.
            integral_gain: ``None`` or 0 (the default: RotorS's controller, no integral
                action), or the position controller's integral gain, N/(m s), one number
                for every axis or 3 (x, y, z), each >= 0 and below the stability limit
                ``position gain * velocity gain / mass`` (18 for the firefly, 12 for the
                hummingbird): see ``LeeController``. 2 removes a 5 m/s wind's offset within
                about 4 s (firefly).
            randomize: ``None`` (the default: the nominal vehicle) or domain randomisation of the
                flown vehicle: a mapping of ``uav_nav_env.vehicle.randomize.RANDOMIZABLE`` names
                (``mass``, ``inertia``, ``motor_constant``, ``moment_constant``,
                ``motor_time_constant``) to relative half-widths in [0, 0.5]; each episode draws
                factors uniform in ``[1 - w, 1 + w]`` (drawn after the layout and the odometry
                noise's stream, which are the same without it, and before the depth noise's stream
                and the wind's seed) and flies the scaled vehicle while the controller keeps the
                nominal model. It may also draw the sensors' noise
                (``uav_nav_env.vehicle.randomize.NOISES``): ``depth_noise`` (m, at most 0.5),
                ``position_noise`` (m, 1), ``velocity_noise`` (m/s, 1), ``attitude_noise`` (rad,
                0.1) and ``body_rate_noise`` (rad/s, 1), each a range ``(lo, hi)`` the episode's std
                is drawn uniform in. The drawn ``depth_noise`` is every camera's ``noise_std`` (its
                ``noise_quadratic`` kept); the drawn odometry stds replace ``odometry_noise``'s (the
                others kept), and the odometry noise is in what the controller and the observation
                see, never in the physics. The factors, the stds and the noise's seed
                (``noise_seed``) are ``info["scenario"]["vehicle"]``; a replayed scenario's are
                flown instead.
            render_mode: ``None``, ``"rgb_array"`` (``render()`` returns a frame, headless) or
                ``"human"`` (PyBullet's GUI window shows the world, with the target, the zones
                as translucent volumes and the trail, following ``render_view``; it needs a
                display: without one the constructor raises ``RuntimeError``; one such env per
                process). Rendering changes nothing the sensors see, nor the episode.
            render_view: What a frame shows, one of ``RENDER_VIEWS``: ``"chase"`` (3-D,
                from behind and above the UAV, the default), ``"overview"`` (3-D, the whole
                layout from above its south side) or ``"top"`` (the top-down map: zones, the
                obstacles, the map's occupied cells near the UAV's height, the path). 3-D frames
                come from PyBullet's tiny renderer (CPU, no display); ``camera()`` gives the
                view's camera, ``project()`` the pixel of a world point.
            render_size: A frame's size, pixels: ``(width, height)``, or one int for a
                square, each in [16, 4096] (and the GUI window's size).

        Raises:
            ValueError: Any argument of the wrong kind (numbers are never strings, ``None``
                or ``bool``; a NumPy scalar is a number) or outside its range, naming the
                argument, the value and what is allowed.
        """
        super().__init__()
        # A 0-d array is a number too (NumPy scalars already are).
        max_offset, max_speed, max_yaw_rate, decision_hz, physics_hz, goal_radius = (
            scalar(v)
            for v in (max_offset, max_speed, max_yaw_rate, decision_hz, physics_hz, goal_radius)
        )
        map_resolution, map_window_cell = scalar(map_resolution), scalar(map_window_cell)
        max_zones, max_obstacles = scalar(max_zones), scalar(max_obstacles)
        obstacle_history, sensor_every = scalar(obstacle_history), scalar(sensor_every)
        self.vehicle = get_vehicle(vehicle)
        self.action_mode = choice("action_mode", action_mode, ACTION_MODES)
        self.yaw_mode = choice("yaw_mode", yaw_mode, YAW_MODES)
        self.max_offset = number_in("max_offset", max_offset, 0.0, MAX_OFFSET, "m", open_lo=True)
        self.max_speed = number_in("max_speed", max_speed, 0.0, VELOCITY_BOUND, "m/s", open_lo=True)
        self.max_yaw_rate = number_in(
            "max_yaw_rate", max_yaw_rate, 0.0, RATE_BOUND, "rad/s", open_lo=True
        )
        self.sim_config = SimConfig(physics_hz=physics_hz)
        hz = self.sim_config.physics_hz
        self.decision_hz = number_in("decision_hz", decision_hz, MIN_DECISION_HZ, hz, "Hz")
        self.substeps = round(hz / self.decision_hz)
        if abs(self.substeps / hz - 1 / self.decision_hz) > 1e-9:
            raise ValueError(
                f"physics_hz ({hz:g}) must be a whole multiple of decision_hz "
                f"({self.decision_hz:g}); {hz / self.decision_hz:.4g} physics steps per decision"
            )
        # One frame per decision: a video recorded from render() plays in real time.
        self.metadata = {**self.metadata, "render_fps": self.decision_hz}
        self.goal_radius = positive_number("goal_radius", goal_radius)
        self.max_zones = integer("max_zones", max_zones, 1, MAX_ZONES)
        self.max_obstacles = integer("max_obstacles", max_obstacles, 1, MAX_OBSTACLES)
        self.obstacle_history = integer(
            "obstacle_history", obstacle_history, 1, MAX_OBSTACLE_HISTORY
        )
        self.sensor_every = integer("sensor_every", sensor_every, 1)
        if render_mode is not None and not (
            isinstance(render_mode, str) and render_mode in self.metadata["render_modes"]
        ):
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.render_view = render_view
        self.render_size = _render_size(render_size)
        if render_mode == "human":
            problem = display_problem()
            if problem is not None:
                raise RuntimeError(f"render_mode='human' opens PyBullet's window: {problem}")
        # The rig the vehicle carries this episode: the nominal one, or with the depth noise
        # randomize drew for the episode.
        self.rig = SensorRig(rig)
        self._nominal_rig = self.rig
        self._depth_rng: np.random.Generator | None = None
        self._capture_rng: np.random.Generator | None = None
        self.depth_method = choice("depth_method", depth_method, DEPTH_METHODS)
        self.map_resolution = number_in(
            "map_resolution", map_resolution, MIN_RESOLUTION, MAX_RESOLUTION, "m"
        )
        self.map_backend = map_backend
        make_map(((0, 0, 0), (1, 1, 1)), self.map_resolution, map_backend)  # validate early
        self._init_window(map_window, map_window_cell)
        self.map_frame = choice("map_frame", map_frame, MAP_FRAMES)
        if self.map_frame == "task" and self.window_level != 0:
            raise ValueError(
                f"map_frame 'task' samples the map's own cells: map_window_cell must be the map "
                f"resolution ({self.map_resolution:g} m), got {self.window_cell:g} m"
            )
        self.learning_map = choice("learning_map", learning_map, LEARNING_MAPS)
        self._map_ray_offsets, self._map_ray_distances = learning_obs.map_ray_offsets(
            0.0, self.map_resolution
        )
        self._map_ray_units = learning_obs.map_ray_directions(0.0)
        self._window_offsets = (
            _window_offsets(self.window_shape, self.window_cell)
            if self.map_frame == "task"
            else np.zeros((0, 3))
        )
        if odometry_noise is not None and not isinstance(odometry_noise, OdometryNoise):
            raise ValueError(
                f"odometry_noise must be an OdometryNoise or None, got {odometry_noise!r}"
            )
        self.odometry_noise = odometry_noise
        self.weights = RewardWeights.of(reward_weights)
        self.terminate_on_intrusion = boolean("terminate_on_intrusion", terminate_on_intrusion)
        self.observation_mode = choice("observation", observation, OBSERVATIONS)
        self.action_frame = choice("action_frame", action_frame, ACTION_FRAMES)
        self.anchor = choice("anchor", anchor, ANCHORS)
        if self.anchor != "position" and self.action_mode != "waypoint":
            raise ValueError(
                f"anchor places waypoint offsets: anchor={self.anchor!r} needs "
                f"action_mode='waypoint', got action_mode={self.action_mode!r}"
            )
        self.braking = self._check_braking(braking)
        self.wind_config = WindConfig.of(wind, "wind")
        self.gains = self._check_integral_gain(integral_gain)
        self.randomization = VehicleRandomization.of(randomize, "randomize")

        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        n_window = int(np.prod(self.window_shape))
        p, v, r = POSITION_BOUND, VELOCITY_BOUND, RATE_BOUND
        state_lo = np.array([-p] * 3 + [-v] * 3 + [-1.0] * 4 + [-r] * 3, dtype=np.float32)
        boxes = {
            "state": spaces.Box(state_lo, -state_lo, dtype=np.float32),
            "target": spaces.Box(-p, p, shape=(3,), dtype=np.float32),
            "local_map": spaces.Box(-1.0, 1.0, shape=(n_window,), dtype=np.float32),
            "zones": spaces.Box(-p, p, shape=(self.max_zones * 5,), dtype=np.float32),
            "obstacles": spaces.Box(
                -p, p, shape=(self.max_obstacles * self.obstacle_history * 4,),
                dtype=np.float32,
            ),
            **_learning_boxes(self.max_zones, self.max_obstacles),
        }  # fmt: skip
        self.observation_space = spaces.Dict(  # type: ignore[assignment]
            {k: boxes[k] for k in self._observation_keys()}
        )
        self._obs_boxes: dict[str, spaces.Box] = boxes
        self._task_yaw = 0.0
        self._anchor = np.zeros(3)
        self.world: SimWorld | None = None
        self.uav: Multirotor | None = None
        self.map: OccupancyMap | None = None
        self.arena: AABB | None = None
        self.target = np.zeros(3)
        self._prev_action = np.zeros(3, dtype=np.float32)
        self._prev_distance = 0.0
        self._airborne = False
        self._trail: list[tuple[float, float, float]] = []
        self._state: VehicleState | None = None
        self._steps = 0
        self._decor: dict[str, list[int]] | None = None  # the views' decorations, made on demand
        self._gui_trail = 0  # trail points drawn in the GUI window so far
        self._gui_clock = 0.0
        # The waypoint the controller tracked in the last step (waypoint mode).
        self._tracked: tuple[float, float, float] | None = None

    def _check_integral_gain(self, value: object) -> LeeGains | None:
        """The controller's gains with ``integral_gain``, or ``None`` for RotorS's (no integral)."""
        value = scalar(value)
        if value is None or (is_real(value) and value == 0):
            return None
        allowed = "None, a number >= 0 or 3 numbers >= 0 (x, y, z), N/(m s)"
        if is_real(value):
            triple = (float(value),) * 3  # type: ignore[arg-type]
        elif is_sequence(value):
            triple = finite_triple("integral_gain", value)
        else:
            raise ValueError(f"integral_gain must be {allowed}, got {value!r}")
        if not all(math.isfinite(k) and k >= 0 for k in triple):
            raise ValueError(f"integral_gain must be {allowed}, got {value!r}")
        try:
            base = gains_for(self.vehicle)
        except ValueError as error:
            raise ValueError(f"integral_gain: {error}") from None
        m = self.vehicle.mass
        for axis, k, kp, kv in zip("xyz", triple, base.position, base.velocity, strict=True):
            limit = kp * kv / m
            if k >= limit:
                raise ValueError(
                    f"integral_gain {axis} = {k:g} N/(m s) would make the position loop "
                    f"unstable: it must be below position gain * velocity gain / mass = "
                    f"{kp:g} * {kv:g} / {m:g} = {limit:.3g} for the {self.vehicle.name}"
                )
        return replace(base, integral=triple)

    def _init_window(self, map_window: object, map_window_cell: object) -> None:
        """Check and set the ``local_map`` window: its half extents, cell and shape."""
        if map_window is None:
            h = self.max_offset + 1.0
            half = (h, h, 1.0)
            source = f"the default map_window (max_offset + 1 = {h:g} m, 1 m up)"
            remedy = "a smaller max_offset, an explicit map_window or a coarser map_window_cell"
        else:
            half = finite_triple("map_window", map_window)
            if min(half) <= 0:
                raise ValueError(
                    f"map_window must be 3 positive half extents (x, y, z), m, got {map_window!r}"
                )
            source = f"map_window {half} m"
            remedy = "a smaller map_window or a coarser map_window_cell"
        # The window may be coarser than the map (a power-of-two multiple of its cells), so
        # fine maps keep a compact observation.
        cell = (
            self.map_resolution
            if map_window_cell is None
            else positive_number("map_window_cell", map_window_cell)
        )
        ratio = cell / self.map_resolution
        level = round(math.log2(ratio)) if ratio >= 1 else -1
        if not (0 <= level <= WINDOW_LEVELS and abs(ratio - 2**level) < 1e-6):
            raise ValueError(
                f"map_window_cell must be the map resolution ({self.map_resolution} m) times "
                f"1, 2, 4, 8 or 16, got {map_window_cell!r}"
            )
        shape = tuple(2 * math.ceil(v / cell - 1e-9) + 1 for v in half)
        cells = shape[0] * shape[1] * shape[2]
        if cells > MAX_WINDOW_CELLS:
            raise ValueError(
                f"{source} at {cell:g} m cells is {shape[0]} x {shape[1]} x {shape[2]} = "
                f"{cells:.3g} cells, more than the {MAX_WINDOW_CELLS} a local_map window may "
                f"have (MAX_WINDOW_CELLS); give {remedy}"
            )
        self.map_window = tuple(float(v) for v in half)
        """The window's half extents, m, as given (or the default)."""
        self.window_level = level
        self.window_cell = cell
        self.window_shape = shape

    def _check_layout_limits(
        self,
        start: tuple[float, float, float],
        target: tuple[float, float, float],
        arena: AABB,
        what: str = "layout",
    ) -> None:
        """Refuse a layout that the observation, the map or the task cannot hold.

        Scenario envs call it for a fixed layout at construction (so ``gym.make`` refuses it,
        not the first ``reset()``), and ``reset()`` calls it for every layout.

        Args:
            start: Where the vehicle stands (its feet), m.
            target: The target, m.
            arena: The region the episode may use (what the map covers).
            what: How the error names the layout ("layout", "replayed scenario", ...).

        Raises:
            ValueError: A coordinate or the arena lies beyond the observation bound
                (``POSITION_BOUND``), the arena spans more than the map may hold
                (``map_size_error`` at ``map_resolution``), or the start is within ``goal_radius``
                of the target (the episode would succeed at once).
        """
        bound = POSITION_BOUND
        for name, point in (("start", start), ("target", target)):
            for axis, v in zip("xyz", point, strict=True):
                if not abs(v) <= bound:
                    raise ValueError(
                        f"{what} {name} {tuple(point)} has {axis} = {v:g} m, beyond the "
                        f"observation bound of +-{bound:g} m (POSITION_BOUND)"
                    )
        if not all(abs(v) <= bound for v in (*arena.lo, *arena.hi)):
            raise ValueError(
                f"{what}'s arena {arena.lo} to {arena.hi} m (the layout plus its margin) "
                f"reaches beyond the observation bound of +-{bound:g} m (POSITION_BOUND); "
                "move the layout towards the origin"
            )
        if not all(size <= bound for size in arena.size):
            raise ValueError(
                f"{what}'s arena spans {arena.size} m, more than the {bound:g} m (POSITION_BOUND) "
                "that the relative observations (target, zones) can hold; make it smaller"
            )
        cog = (start[0], start[1], start[2] + self.vehicle.rest_height)
        near = min(math.dist(start, target), math.dist(cog, target))
        if near <= self.goal_radius:
            raise ValueError(
                f"{what} target {tuple(target)} is {near:.3g} m from the start {tuple(start)}, "
                f"within goal_radius ({self.goal_radius:g} m): the episode would succeed "
                "before the first step; move the target or lower goal_radius"
            )
        problem = map_size_error(arena, self.map_resolution, self.map_backend)
        if problem is not None:
            raise ValueError(f"{what}'s {problem} (map_resolution, map_backend)")

    # -- hooks for scenarios -------------------------------------------------------------------

    def _build_scene(
        self, world: SimWorld, options: dict[str, Any] | None
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], AABB, dict[str, Any]]:
        """Add the scenario's bodies; return (start, target, arena, JSON-serialisable scenario)."""
        raise NotImplementedError

    def _zone_observation(self, position: np.ndarray) -> np.ndarray:
        """(max_zones, 5) zone block relative to ``position``."""
        return np.zeros((self.max_zones, 5))

    def _obstacle_observation(self, position: np.ndarray) -> np.ndarray:
        """(max_obstacles, obstacle_history, 4) obstacle tracks relative to ``position``."""
        return np.zeros((self.max_obstacles, self.obstacle_history, 4))

    def _zone_distance(self, position: np.ndarray) -> float:
        """Signed horizontal distance from the body to the nearest zone, m (inf: none)."""
        return math.inf

    def _zone_rects(self) -> tuple[Rect, ...]:
        """The episode's known restricted zones, world frame (for the learning features)."""
        return ()

    maps_obstacles: ClassVar[bool] = False
    """Whether the scenario's obstacles are known only through the map (the learning
    observation then keeps ``local_map``)."""

    def _observation_keys(self) -> tuple[str, ...]:
        """The keys of this env's observation, in order."""
        maps: tuple[str, ...] = ()
        if self.maps_obstacles:
            maps = {"window": ("local_map",), "ranges": ("map_ranges",)}.get(
                self.learning_map, ("local_map", "map_ranges")
            )
        learning = (*LEARNING_KEYS, *maps)
        if self.observation_mode == "baseline":
            return BASELINE_KEYS
        if self.observation_mode == "learning":
            return learning
        return (*BASELINE_KEYS, *(k for k in learning if k not in BASELINE_KEYS))

    def _advance_scene(self, dt: float) -> None:
        """Move the scenario's moving bodies by one physics step (before it is taken)."""

    def _observe_scene(self) -> None:
        """Read the scene after a physics step (before the collision check), for its sensors."""

    def _sensor_exclude(self) -> tuple[int, ...]:
        """Bodies the depth cameras never see: the UAV itself, and tracked moving obstacles."""
        assert self.uav is not None
        return (self.uav.body,)

    def _extra_info(self) -> dict[str, Any]:
        """Scenario metrics for ``info`` (ground truth, never in the observation)."""
        return {}

    def _draw(self, canvas: Any) -> None:
        """Draw the scenario on the top-down canvas."""

    # -- Gymnasium API -------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode; ``info["scenario"]`` replays it via ``options={"scenario": ...}``.

        Args:
            seed: ``None`` or an int >= 0 (a NumPy integer too).
            options: ``None`` or a mapping of keys from ``reset_options``.

        Raises:
            ValueError: ``seed`` is not an int >= 0, ``options`` is not a mapping or has a
                key not in ``reset_options``, or the scenario (replayed, or drawn at random)
                is one the env cannot hold (see ``_check_layout_limits``). After a refused reset the
                env needs a new ``reset()`` before ``step()``.
        """
        options = self._check_options(options)
        if seed is not None:
            seed = integer("seed", seed, 0)
        options, replay_has_wind, replayed_wind = self._take_replayed(
            options, "wind", WindConfig.of
        )
        options, _, replayed_factors = self._take_replayed(options, "vehicle", check_factors)
        options, _, replayed_seeds = self._take_replayed(options, SENSOR_SEEDS, _sensor_seeds)
        self._replayed_seeds: dict[str, int] = replayed_seeds or {}
        self._sensor_seeds: dict[str, int] = {}
        # A reset that fails below leaves no half-built episode for step() to run.
        self.uav, self._state = None, None
        super().reset(seed=seed)
        if self.world is None:
            self.world = SimWorld(
                self.sim_config, gui=self.render_mode == "human", window_size=self.render_size
            )
        else:
            self.world.reset()
        self._decor, self._gui_trail = None, 0  # the reset removed them
        start, target, arena, scenario = self._build_scene(self.world, options)
        self._check_layout_limits(
            finite_triple("start", start), finite_triple("target", target), arena, "scenario"
        )
        self.arena, self.target = arena, np.asarray(target, dtype=np.float64)
        feet = np.asarray(start, dtype=np.float64)
        cog = feet + np.array([0.0, 0.0, self.vehicle.rest_height])
        yaw = math.atan2(self.target[1] - cog[1], self.target[0] - cog[0])
        # The episode's streams, each drawn after the ones before it, so that a later one
        # never changes an earlier one: the odometry noise, the vehicle's factors, the depth
        # noise, the wind (a layout, its vehicle and its sensor noise are the same with and
        # without wind).
        noise_rng = None
        if self.odometry_noise is not None:
            noise_rng = np.random.default_rng(self._stream_seed("odometry"))
        factors = replayed_factors
        if factors is None and self.randomization is not None:
            factors = self.randomization.draw(self.np_random)
        noise, rig, depth_rng = self.odometry_noise, self._nominal_rig, None
        if factors is not None and any(k in factors for k in NOISES):
            # The sensors' noise from the recorded seed, so a replay senses the same.
            depth_rng, odometry_rng = noise_generators(factors)
            noise = odometry_noise(noise, factors)
            if noise is not self.odometry_noise:  # some odometry std drawn
                noise_rng = odometry_rng
            if "depth_noise" in factors:
                rig = self._noisy_rig(factors["depth_noise"])
        self.rig = rig
        if depth_rng is None and self._rig_noisy(rig):
            # Noise in the rig's own configs: a generator of the env's.
            depth_rng = np.random.default_rng(self._stream_seed("depth"))
        wind_config = replayed_wind if replay_has_wind else self.wind_config
        vehicle, wind = self.vehicle, None
        if wind_config is not None:
            wind_config, vehicle = self._resolve_wind(wind_config)  # drawn last of all
            assert wind_config.seed is not None
            wind = Wind(wind_config, wind_config.seed, self.sim_config.dt)
            scenario = {**scenario, "wind": wind_config.to_dict()}
        flown = vehicle
        if factors is not None:
            flown = apply_factors(vehicle, factors)
            scenario = {**scenario, "vehicle": factors}
        self._depth_rng = depth_rng
        # ``capture()``'s own depth noise: the episode's stream jumped far ahead (``jumped``
        # leaves the stream itself alone), apart from every draw the sensing makes.
        self._capture_rng = None
        if depth_rng is not None:
            bits: Any = depth_rng.bit_generator  # a PCG64, which jumps
            self._capture_rng = np.random.Generator(bits.jumped())
        if self._sensor_seeds:
            scenario = {**scenario, SENSOR_SEEDS: dict(self._sensor_seeds)}
        odometry = Odometry(noise, noise_rng)
        # The controller keeps the nominal model; the body and rotors are the flown vehicle's.
        controller = LeeController(
            vehicle, self.gains, gravity=self.sim_config.gravity, period=self.sim_config.dt
        )
        self.uav = Multirotor(self.world, flown, cog, yaw, controller, odometry, wind=wind)
        self.uav.reset(cog, yaw, rotor_speed=None)
        self.map = make_map(arena, self.map_resolution, self.map_backend)
        self._setpoint_yaw = yaw
        self._task_yaw = yaw
        spaces_ = self.observation_space.spaces  # type: ignore[attr-defined]
        if self.braking is not None or "map_ranges" in spaces_:
            self._map_ray_units = learning_obs.map_ray_directions(yaw)
            self._map_ray_offsets = learning_obs.ray_offsets(
                self._map_ray_units, self._map_ray_distances
            )
        self._anchor = cog.copy()
        self._airborne = False
        self._prev_action = np.zeros(3, dtype=np.float32)
        self._steps = 0
        self._tracked = None
        self._state = self.uav.state()
        pos, orn = self.world.pose(self.uav.body)
        self._sense(pos, orn)
        events = self._events(pos, orn, collision=False)
        self._prev_distance = events.distance
        self._trail = [events.position]
        info = self._info(events, {})
        info["scenario"] = scenario
        if self.render_mode == "human":
            self.render()
        return self._observation(self._state), info

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """One decision period: see the module docstring for the order.

        Raises:
            RuntimeError: Before ``reset()`` (or after a refused one).
            ValueError: ``action`` is not 3 finite real numbers of shape (3,) (a list or an
                array of floats or ints; values outside [-1, 1] are clipped).
        """
        if self.uav is None or self.world is None:
            raise RuntimeError("call reset() before step()")
        act = self._check_action(action)
        setpoint = self._setpoint(act)
        self._tracked = setpoint.position if self.action_mode == "waypoint" else None
        collision = False
        world, uav, body = self.world, self.uav, self.uav.body
        n = self.substeps
        # Below 10 Hz decisions the zones and the arena are also checked every ``every``
        # substeps within the step (0: the end of the step only, as at the default rate).
        every = self._check_every(world.dt)
        checks: tuple[float, bool, bool] | None = None
        for i in range(1, n + 1):
            uav.act(setpoint)
            self._advance_scene(world.dt)
            world.step()
            self._observe_scene()
            collision = collision or self._collided(body)
            if every and i % every == 0 and i < n:  # the end of the step is checked below
                checks = self._check_pose(body, checks)
        self._state = state = uav.state()
        pos, orn = world.pose(body)
        self._steps += 1
        if self._steps % self.sensor_every == 0:
            self._sense(pos, orn)
        events = self._events(pos, orn, collision, checks)
        self._trail.append(events.position)
        terms = self._reward_terms(events, act)
        reward = float(sum(terms.values()))
        terminated = bool(
            events.success or events.collision or events.crash or events.out_of_arena
            or (events.intrusion and self.terminate_on_intrusion)
        )  # fmt: skip
        self._prev_action = act
        self._prev_distance = events.distance
        if self.render_mode == "human":
            self.render()
        return self._observation(state), reward, terminated, False, self._info(events, terms)

    def render(self) -> np.ndarray | None:
        """The current frame of ``render_view``, or ``None`` in ``"human"`` mode.

        ``"rgb_array"``: a ``(height, width, 3)`` uint8 frame of ``render_size``. ``"human"``:
        the GUI window is brought up to date (its camera follows ``render_view``) at most
        ``render_fps`` times a second of wall time; ``step()`` and ``reset()`` call it.

        Raises:
            RuntimeError: Before ``reset()``.
        """
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human'"
            )
            return None
        if self.arena is None or self.world is None or self.uav is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "human":
            self._render_window()
            return None
        if self.render_view == "top":
            return self._top_canvas().image
        camera = self.camera()
        self._decorations()
        w, h = self.render_size
        rgb, depth = self.world.render_image(camera.view_matrix(), camera.projection_matrix(), w, h)
        return compose(
            rgb, depth, camera, self.arena, self._zone_rects(), self._zone_top(),
            trail=np.asarray(self._trail), lines=[*self._view_lines(), self._target_pole()],
        )  # fmt: skip

    def _target_pole(self) -> tuple[np.ndarray, tuple[int, int, int]]:
        """A gold line from the ground up to the target, so the views show where it stands."""
        t = self.target
        return np.array([[t[0], t[1], 0.0], [t[0], t[1], t[2]]]), (230, 170, 10)

    @property
    def render_view(self) -> str:
        """What ``render()`` shows, one of ``RENDER_VIEWS``; it may be changed at any time."""
        return self._render_view

    @render_view.setter
    def render_view(self, view: str) -> None:
        self._render_view = choice("render_view", view, RENDER_VIEWS)

    def capture(self, rng: np.random.Generator | None = None) -> list[PointCloud]:
        """The rig's point clouds from the UAV's true pose now; it changes nothing.

        What a capture would put in the map: the same cameras, exclusions and depth method.
        A noisy rig's depth noise comes from ``rng``, or without one from a generator of the
        episode's own for captures, never from the sensing's stream: the episode is the same,
        bit for bit, with or without captures, and replaying it with the same captures gives
        the same noise.

        Args:
            rng: ``None`` or a NumPy ``Generator`` for the depth noise (an ideal rig draws
                nothing from it).

        Raises:
            ValueError: ``rng`` is neither ``None`` nor a NumPy ``Generator``.
            RuntimeError: Before ``reset()``.
        """
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be None or a numpy.random.Generator, got {rng!r}")
        if self.world is None or self.uav is None:
            raise RuntimeError("call reset() before capture()")
        if rng is None:
            rng = self._capture_rng
        pos, orn = self.world.pose(self.uav.body)
        return self.rig.capture(
            self.world, pos, orn, self._sensor_exclude(), rng=rng, method=self.depth_method
        )

    def camera(self, view: str | None = None) -> Camera:
        """The camera of a 3-D view now, at ``render_size``.

        Args:
            view: ``"chase"`` or ``"overview"``; ``None``: ``render_view``.

        Raises:
            ValueError: ``view`` is not a 3-D view (``"top"`` is a map: see ``project``).
            RuntimeError: Before ``reset()``.
        """
        view = self.render_view if view is None else choice("view", view, RENDER_VIEWS)
        if view == "top":
            raise ValueError(
                "the 'top' view is a 2-D map, not a camera; project() gives its pixels, and "
                "camera() takes 'chase' or 'overview'"
            )
        if self.arena is None or self.world is None or self.uav is None:
            raise RuntimeError("call reset() before camera()")
        w, h = self.render_size
        far = 2.0 * float(np.linalg.norm(self.arena.size)) + 50.0
        if view == "chase":
            pos, orn = self.world.pose(self.uav.body)
            heading = quat_to_rotation_matrix(orn)[:, 0]
            yaw = math.atan2(heading[1], heading[0])
            # Nearer where a solid stands between the UAV and the chase eye.
            return chase_camera(
                pos, yaw, w, h, far=far, world=self.world, exclude=[self.uav.body]
            )  # fmt: skip
        return overview_camera(self._view_region(), w, h)

    def project(self, points: Sequence[Sequence[float]] | np.ndarray,
                view: str | None = None) -> np.ndarray:  # fmt: skip
        """(N, 2) pixel ``(column, row)`` of each world point (m) in a frame rendered now.

        Pixel ``(c, r)`` of the frame shows what lies at ``(c, r)``; in a 3-D view a point
        behind the camera gets NaN.

        Args:
            points: (N, 3) world points, m.
            view: Any of ``RENDER_VIEWS``; ``None``: ``render_view``.

        Raises:
            ValueError: ``points`` is not a finite ``(N, 3)`` array (naming its shape), or
                ``view`` is not one of ``RENDER_VIEWS``.
            RuntimeError: Before ``reset()``.
        """
        p = world_points(points)
        view = self.render_view if view is None else choice("view", view, RENDER_VIEWS)
        if self.arena is None or self.world is None or self.uav is None:
            raise RuntimeError("call reset() before project()")
        if view == "top":
            canvas = self._top_canvas(draw=False)
            return np.array([canvas.to_pixel(x, y) for x, y in p[:, :2].tolist()]).reshape(-1, 2)
        uvz = self.camera(view).project(p)
        uv = uvz[:, :2].copy()
        uv[uvz[:, 2] <= 0.0] = np.nan
        return uv

    def _top_canvas(self, draw: bool = True) -> Canvas:
        """The top-down map, drawn unless ``draw`` is false."""
        assert self.arena is not None
        lo, hi = self.arena.lo, self.arena.hi
        canvas = Canvas(*self.render_size, (lo[0], hi[0], lo[1], hi[1]))
        if not draw:
            return canvas
        self._draw(canvas)
        if len(self._trail) > 1:
            canvas.polyline([p[:2] for p in self._trail], TRAIL_RGB, width=2)
        canvas.marker(tuple(self.target[:2]), (0, 0, 0), size_px=11, kind="asterisk")
        x, y, _ = self._trail[-1]
        canvas.circle((x, y), self.vehicle.radius, TRAIL_RGB)
        return canvas

    def _zone_top(self) -> float:
        """Height of the zones' volumes in the views, m: the arena's ceiling."""
        assert self.arena is not None
        return float(self.arena.hi[2])

    def _view_points(self) -> list[Sequence[float]]:
        """Points the overview must show besides the arena, the zones and static obstacles, m."""
        target = self.target.tolist()
        return [self._trail[0] if self._trail else target, target]

    def _view_lines(self) -> list[tuple[np.ndarray, tuple[int, int, int]]]:
        """Extra depth-tested polylines for the 3-D views (a scenario's paths, say)."""
        return []

    def _view_region(self) -> AABB:
        """What the overview frames: the arena, from the ground to its ceiling.

        The arena is where the episode flies (leaving it ends the episode), so the UAV stays
        in view for the whole episode, and the box is the same all episode long: the camera
        stands still (the top view maps the same box). It is grown, if need be, to the
        start, target, zones, static obstacles and the scenario's points (``_view_points``);
        they lie inside the arena in every registered env.
        """
        assert self.arena is not None and self.world is not None
        pts = [np.asarray(self.arena.lo, dtype=np.float64), np.asarray(self.arena.hi)]
        pts += [np.asarray(p, dtype=np.float64) for p in self._view_points()]
        for z in self._zone_rects():
            pts += [np.array([z.xmin, z.ymin, 0.0]), np.array([z.xmax, z.ymax, 0.0])]
        solids = self.world.solid_bounds()
        if solids is not None:
            pts += [np.asarray(solids[0]), np.asarray(solids[1])]
        p = np.stack(pts)
        lo, hi = p.min(axis=0), p.max(axis=0)
        lo[2] = 0.0  # the ground: the UAV never flies below it
        hi[2] = max(float(hi[2]), 2.0)
        return AABB(tuple(lo.tolist()), tuple(hi.tolist()))

    def _decorations(self) -> dict[str, list[int]]:
        """The target marker (and, in the GUI window, the zones' volumes), made once an episode.

        They are visual-only bodies that no sensor sees (``SimWorld.add_decoration``).
        """
        assert self.world is not None
        if self._decor is None:
            world = self.world
            radius = max(0.5 * self.goal_radius, 0.1)
            target = tuple(self.target.tolist())
            decor = {"target": [world.add_decoration("sphere", target, TARGET_RGBA,
                                                     radius=radius)]}  # fmt: skip
            if world.gui:  # the tiny renderer draws them opaque: compose() tints them instead
                top = self._zone_top()
                decor["zones"] = [
                    world.add_decoration(
                        "box", ((z.xmin + z.xmax) / 2, (z.ymin + z.ymax) / 2, top / 2),
                        ZONE_RGBA, half_extents=((z.xmax - z.xmin) / 2, (z.ymax - z.ymin) / 2,
                                                 top / 2),
                    )
                    for z in self._zone_rects()
                ]  # fmt: skip
            self._decor = decor
        return self._decor

    def _render_window(self) -> None:
        """Bring the GUI window up to date: decorations, the trail's new part, the camera."""
        import time

        assert self.world is not None and self.uav is not None and self.arena is not None
        world = self.world
        self._decorations()
        trail = self._trail
        colour = tuple(c / 255 for c in TRAIL_RGB)
        for a, b in zip(trail[max(self._gui_trail - 1, 0) : -1],
                        trail[max(self._gui_trail, 1) :], strict=True):  # fmt: skip
            world.gui_line(a, b, colour)
        self._gui_trail = len(trail)
        if self.render_view == "top":
            lo, hi = np.asarray(self.arena.lo), np.asarray(self.arena.hi)
            centre = ((lo + hi) / 2.0) * np.array([1.0, 1.0, 0.0])
            span = float(max(hi[0] - lo[0], hi[1] - lo[1]))
            world.set_gui_camera(centre, 1.2 * span, 0.0, -89.9)
        else:
            cam = self.camera()
            d = np.subtract(cam.target, cam.eye)
            yaw = math.degrees(math.atan2(d[1], d[0])) - 90.0
            pitch = math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
            world.set_gui_camera(cam.target, float(np.linalg.norm(d)), yaw, pitch)
        # At most render_fps frames a second, so the window plays at the decision rate.
        wait = self._gui_clock + 1.0 / float(self.metadata["render_fps"]) - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        self._gui_clock = time.perf_counter()

    def close(self) -> None:
        """Release the PyBullet client; closing twice is fine."""
        if self.world is not None:
            self.world.close()
        self.world, self.uav, self.map = None, None, None

    def __getstate__(self) -> dict[str, Any]:
        # pickle, copy.copy and copy.deepcopy (through gym.make's wrappers too) all come here.
        if self.world is not None:
            name = self.spec.id if self.spec is not None else type(self).__name__
            raise TypeError(
                f"{name} ({type(self).__name__}) cannot be copied or pickled after reset(): "
                "it holds a live PyBullet client, which a copy would share (closing either "
                "would disconnect both). Make a new env instead, gym.make(env.spec) or the "
                "same constructor arguments, and replay the episode with "
                "reset(options={'scenario': info['scenario']}); an env copies fine before "
                "its first reset() and after close()"
            )
        return self.__dict__.copy()

    # -- the loop's parts ----------------------------------------------------------------------

    @staticmethod
    def _take_replayed(
        options: dict[str, Any] | None, key: str, read: Callable[[object, str], Any]
    ) -> tuple[dict[str, Any] | None, bool, Any]:
        """A replayed scenario's ``key`` taken out (the scene never sees it) and read.

        Returns the options without it, whether the scenario had it, and ``read(value,
        name)``'s reading of it; a value ``read`` refuses raises with the options' prefix.
        """
        scenario = options.get("scenario") if options else None
        if not (isinstance(scenario, Mapping) and key in scenario):
            return options, False, None
        rest = {k: v for k, v in scenario.items() if k != key}
        try:
            value = read(scenario[key], f"replayed scenario {key}")
        except ValueError as err:
            raise ValueError(f"options['scenario']: {err}") from None
        return {**(options or {}), "scenario": rest}, True, value

    def _stream_seed(self, name: str) -> int:
        """The seed of one sensor noise stream of this episode (``SENSOR_STREAMS``).

        A replayed scenario's recorded seed, else one drawn from ``np_random``; either is
        recorded in ``info["scenario"]["sensor_seeds"]``, so that a replay senses alike.
        """
        seed = self._replayed_seeds.get(name)
        if seed is None:
            seed = int(self.np_random.integers(2**63))
        self._sensor_seeds[name] = seed
        return seed

    def _resolve_wind(self, config: WindConfig) -> tuple[WindConfig, VehicleParams]:
        """The episode's wind with its seed and airframe drag filled in, and the vehicle."""
        seed = config.seed
        if seed is None:
            seed = int(self.np_random.integers(2**63))
        vehicle = wind_vehicle(self.vehicle, config)
        return replace(config, seed=seed, airframe_drag=vehicle.airframe_drag), vehicle

    def _check_options(self, options: object) -> dict[str, Any] | None:
        """``options`` as a dict, refused unless a mapping of keys from ``reset_options``."""
        if options is None:
            return None
        if not isinstance(options, Mapping):
            raise ValueError(
                f"options must be a mapping such as {{'scenario': info['scenario']}}, "
                f"got {type(options).__name__} {options!r}"
            )
        unknown = [k for k in options if k not in self.reset_options]
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {unknown}; {type(self).__name__} takes "
                f"{list(self.reset_options)}"
            )
        return dict(options)

    def _check_action(self, action: object) -> np.ndarray:
        """``action`` as float32 in the box: 3 finite real numbers, shape (3,), clipped."""
        try:
            a = np.asarray(action)
        except (TypeError, ValueError):  # a ragged list
            a = np.asarray(None)
        if a.dtype.kind == "O" and a.shape == (3,) and all(is_real(v) for v in a):
            for i, v in enumerate(a):  # Python ints beyond int64, say
                try:
                    float(v)
                except OverflowError:
                    raise ValueError(
                        f"action must be finite, got an integer of {int(v).bit_length()} bits "
                        f"at action[{i}], beyond a float's range (action: 3 finite real "
                        "numbers, shape (3,))"
                    ) from None
            a = a.astype(np.float64)
        if a.dtype.kind not in "fiu":
            # Strings, None, objects, bools and complex numbers are not real numbers: numpy
            # would parse "0.5" and drop an imaginary part with only a warning.
            raise ValueError(
                f"action must be 3 real numbers (shape (3,), float or int), got {action!r}"
                + (f" of dtype {a.dtype}" if a.dtype.kind in "bc" else "")
            )
        if a.shape != (3,):
            raise ValueError(
                f"action must have shape (3,), the action space's, got shape {a.shape}: {action!r}"
            )
        a = a.astype(np.float64)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        # Finite out-of-range actions are clipped to the box, as the docstring says.
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    def _setpoint(self, action: np.ndarray) -> Setpoint:
        # The offset is from where odometry put the UAV in the observation the policy acted on.
        assert self._state is not None
        p = np.asarray(self._state.position)
        command = action.astype(np.float64)
        if self.action_frame == "task":
            command = learning_obs.from_frame(command, self._task_yaw)
        if self.action_mode == "waypoint":
            offset = command * self.max_offset
            if self.anchor == "setpoint":
                # From the last waypoint, kept within max_offset of where the UAV is, so a
                # blocked vehicle's waypoint does not run away from it: per axis of the frame
                # the actions are in (the task frame's turn with the layout, not the world's).
                reach = self.max_offset
                if self.action_frame == "task":
                    ahead = learning_obs.to_frame(self._anchor + offset - p, self._task_yaw)
                    offset = learning_obs.from_frame(np.clip(ahead, -reach, reach), self._task_yaw)
                else:
                    offset = np.clip(self._anchor + offset, p - reach, p + reach) - p
                self._anchor = p + offset
            direction = offset[:2]
        else:
            velocity = command * self.max_speed
            if self.braking is not None:
                velocity = self._braked(velocity, p)
            direction = velocity[:2]
        if self.yaw_mode == "travel" and float(np.hypot(*direction)) > 0.05:
            # Turn towards the direction of travel at a bounded rate: a heading step near
            # 180 deg sits on the geometric controller's attitude-error singularity (the paper
            # notes the controller needs attitude errors below 90 deg).
            wanted = math.atan2(direction[1], direction[0])
            turn = wrap_angle(wanted - self._setpoint_yaw)
            limit = self.max_yaw_rate / self.decision_hz
            self._setpoint_yaw += max(-limit, min(limit, turn))
        yaw = wrap_angle(self._setpoint_yaw)
        if self.action_mode == "waypoint":
            return Setpoint.hold_position(tuple(p + offset), yaw=yaw)
        return Setpoint.track_velocity(tuple(velocity), yaw=yaw)

    def _braked(self, velocity: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``velocity`` capped so that the UAV can stop short of what the map does not know free.

        The directions: the map readings' 34, and those of the command and of the UAV's
        measured velocity (an obstacle between the readings' rays is then still met).
        """
        assert self.map is not None and self.braking is not None and self._state is not None
        own = [
            v / speed
            for v in (velocity, np.asarray(self._state.velocity, dtype=np.float64))
            if (speed := float(np.linalg.norm(v))) > 1e-3
        ]
        directions = np.vstack([self._map_ray_units, *own])
        distances = self._map_ray_distances
        offsets = self._map_ray_offsets  # the readings' rays, made at reset
        if own:
            offsets = np.vstack([offsets, learning_obs.ray_offsets(np.array(own), distances)])
        labels = self.map.labels_at(p + offsets)
        room = learning_obs.free_reach(labels, distances) - self.vehicle.radius - BRAKING_MARGIN
        # A command holds for a decision: longer than the reaction's 0.1 s below 10 Hz.
        reaction = BRAKING_REACTION + max(0.0, 1.0 / self.decision_hz - BRAKING_DECISION)
        caps = learning_obs.braking_speeds(room, self.braking, reaction)
        return learning_obs.brake_velocity(velocity, directions, caps)

    def _check_braking(self, braking: object) -> float | None:
        if braking is None:
            return None
        value = number_in("braking", scalar(braking), 0.0, MAX_BRAKING, "m/s^2", open_lo=True)
        if self.action_mode != "velocity":
            raise ValueError(
                f"braking caps velocity actions: it needs action_mode='velocity', got "
                f"action_mode={self.action_mode!r} with braking={value:g}"
            )
        return value

    def _sense(self, pos: Sequence[float], orn: Sequence[float]) -> None:
        assert self.world is not None and self.uav is not None and self.map is not None
        sense_into(
            self.map, self.rig, self.world, pos, orn, exclude=self._sensor_exclude(),
            rng=self._depth_rng, method=self.depth_method,
        )  # fmt: skip

    @staticmethod
    def _rig_noisy(rig: SensorRig) -> bool:
        """Whether any camera of ``rig`` adds depth noise."""
        return any(c.noise_std > 0 or c.noise_quadratic > 0 for c in rig.configs)

    def _noisy_rig(self, std: float) -> SensorRig:
        """The nominal rig with every camera's ``noise_std`` at ``std`` (kept while it is)."""
        if self.rig is not self._nominal_rig and self.rig.configs[0].noise_std == std:
            return self.rig
        return SensorRig([c.with_changes(noise_std=std) for c in self._nominal_rig.configs])

    def _collided(self, body: int) -> bool:
        assert self.world is not None
        if not self._airborne:
            z = self.world.pose(body)[0][2]
            self._airborne = z > self.vehicle.rest_height + TAKEOFF_HEIGHT
        ground = self.world.ground_id
        return any(o != ground or self._airborne for o in self.world.touching_ids(body))

    _CHECK_PERIOD: ClassVar[float] = 0.1
    """Longest flight within a step between two checks of the zones and the arena, s."""

    def _check_every(self, dt: float) -> int:
        """Substeps between the checks of the zones and the arena within a step (0: none).

        Every ``_CHECK_PERIOD`` (0.1 s) of flight, in whole physics steps (at least 1), when
        a step holds more substeps than that (decisions below 10 Hz); otherwise 0: a step is
        checked once, at its end (the default 10 Hz: 24 substeps at 240 Hz, one check).
        """
        every = max(1, round(self._CHECK_PERIOD / dt))
        return every if self.substeps > every else 0

    def _check_pose(
        self, body: int, checks: tuple[float, bool, bool] | None
    ) -> tuple[float, bool, bool]:
        """``checks`` with the true pose after this physics step added (mid-step).

        ``checks``: ``None`` (no check yet), or the smallest zone distance so far, whether
        the body was ever outside the arena, and whether its pose was ever non-finite.
        """
        assert self.arena is not None and self.world is not None
        pos, orn = self.world.pose(body)
        p = np.asarray(pos, dtype=np.float64)
        finite = bool(np.all(np.isfinite(p))) and all(math.isfinite(v) for v in orn)
        zone = self._zone_distance(p) if finite else math.inf
        left = not (finite and self.arena.contains(pos))
        if checks is None:
            return zone, left, not finite
        return min(checks[0], zone), checks[1] or left, checks[2] or not finite

    def _events(
        self,
        pos: Sequence[float],
        orn: Sequence[float],
        collision: bool,
        checks: tuple[float, bool, bool] | None = None,
    ) -> StepEvents:
        """What the step did, from the true pose after it (and ``checks`` within it).

        ``checks``: what the step's checks within it found (``_check_pose``; ``step()`` makes
        them below 10 Hz decisions), or ``None``: none. Intrusion and leaving the arena then
        count at any check, ``zone_distance`` is the smallest over the checks and the end, and
        a non-finite pose at any check is a crash (and out of the arena, as at the end).
        Success, the distance, the tilt and the clearance are the end's alone.
        """
        p = np.asarray(pos, dtype=np.float64)
        distance = float(np.linalg.norm(self.target - p))
        finite = bool(np.all(np.isfinite(p))) and all(math.isfinite(v) for v in orn)
        tilt = tilt_angle(orn)
        crash = not finite or tilt > CRASH_TILT
        zone_distance = self._zone_distance(p)
        assert self.arena is not None and self.world is not None and self.uav is not None
        out_of_arena = not (finite and self.arena.contains(tuple(p.tolist())))
        if checks is not None:
            if checks[0] < zone_distance:
                zone_distance = checks[0]
            out_of_arena = out_of_arena or checks[1]
            crash = crash or checks[2]
        return StepEvents(
            success=finite and distance <= self.goal_radius,
            collision=collision,
            crash=crash,
            out_of_arena=out_of_arena,
            intrusion=zone_distance < 0.0,
            distance=distance if finite else math.inf,
            zone_distance=zone_distance,
            position=(float(p[0]), float(p[1]), float(p[2])),
            tilt=tilt,
            clearance=self.world.clearance(self.uav.body),
        )

    def _reward_terms(self, events: StepEvents, action: np.ndarray) -> dict[str, float]:
        w = self.weights
        progress = 0.0
        if math.isfinite(events.distance):
            before, after = w.potential_of(self._prev_distance), w.potential_of(events.distance)
            progress = before - w.shaping_gamma * after  # gamma Phi' - Phi, Phi = -potential
        change = action - self._prev_action
        near = 0.0
        if w.proximity > 0.0 and w.proximity_margin > 0.0 and math.isfinite(events.zone_distance):
            near = max(0.0, 1.0 - max(events.zone_distance, 0.0) / w.proximity_margin)
        close = 0.0
        if w.clearance > 0.0 and w.clearance_margin > 0.0:
            close = max(0.0, 1.0 - events.clearance / w.clearance_margin)
        return {
            "reward_progress": w.progress * progress,
            "reward_proximity": -w.proximity * near,
            "reward_clearance": -w.clearance * close,
            "reward_goal": w.goal if events.success else 0.0,
            "reward_intrusion": -w.intrusion if events.intrusion else 0.0,
            "reward_collision": -w.collision if (events.collision or events.crash) else 0.0,
            "reward_out_of_arena": -w.out_of_arena if events.out_of_arena else 0.0,
            "reward_time": -w.time,
            "reward_smoothness": -w.smoothness * float(change @ change),
        }

    def _observation(self, state: VehicleState) -> dict[str, np.ndarray]:
        assert self.map is not None
        p = np.asarray(state.position, dtype=np.float64)
        keys = self.observation_space.spaces  # type: ignore[attr-defined]
        obs: dict[str, np.ndarray] = {}
        tracks = None
        if "state" in keys:
            obs["state"] = state.as_array()
            obs["target"] = self.target - p
            obs["zones"] = self._zone_observation(p).reshape(-1)
            tracks = self._obstacle_observation(p)
            obs["obstacles"] = tracks.reshape(-1)
        if "goal" in keys:
            if tracks is None:
                tracks = self._obstacle_observation(p)
            obs.update(self._learning_features(state, p, tracks))
        # Keep every value inside its box; a non-finite state ends the episode (a crash).
        space = self._obs_boxes
        out = {
            key: np.clip(np.nan_to_num(v, nan=0.0), space[key].low, space[key].high).astype(
                np.float32
            )
            for key, v in obs.items()
        }
        if "map_ranges" in keys:
            labels = self.map.labels_at(p + self._map_ray_offsets)
            out["map_ranges"] = learning_obs.map_ranges(labels, self._map_ray_distances).astype(
                np.float32
            )
        if "local_map" in keys:
            if self.map_frame == "task":
                # The window's cell centres turned with the task frame about the centre of
                # the cell holding the UAV (so at a task yaw of 0 it is the world window).
                res = self.map.resolution
                mid = (np.floor(p / res) + 0.5) * res
                c, s = math.cos(self._task_yaw), math.sin(self._task_yaw)
                d = self._window_offsets
                points = np.empty_like(d)
                points[:, 0] = mid[0] + c * d[:, 0] - s * d[:, 1]
                points[:, 1] = mid[1] + s * d[:, 0] + c * d[:, 1]
                points[:, 2] = mid[2] + d[:, 2]
                out["local_map"] = self.map.labels_at(points).astype(np.float32)
            else:
                window = self.map.window(p, self.window_shape, self.window_level)
                out["local_map"] = window.reshape(-1).astype(np.float32)
        return {k: out[k] for k in keys}

    def _learning_features(
        self, state: VehicleState, p: np.ndarray, tracks: np.ndarray
    ) -> dict[str, np.ndarray]:
        """The learning observation's features (see ``uav_nav_env.envs.learning_obs``)."""
        assert self.arena is not None
        yaw, zones, radius = self._task_yaw, self._zone_rects(), self.vehicle.radius
        velocity = np.asarray(state.velocity, dtype=np.float64)
        return {
            "goal": learning_obs.goal_features(self.target - p, yaw),
            "velocity": learning_obs.to_frame(velocity, yaw) / self.max_speed,
            "arena": learning_obs.arena_ranges(p, self.arena, yaw),
            "zone_ranges": learning_obs.zone_ranges(p, zones, yaw, radius),
            "nearest_zones": learning_obs.nearest_zones(
                p, zones, yaw, radius, self.max_zones
            ).reshape(-1),
            "movers": learning_obs.obstacle_features(tracks, yaw, self.max_speed).reshape(-1),
            "prev_action": self._prev_action.astype(np.float64),
        }

    def _tracking_errors(self, position: Sequence[float]) -> dict[str, float]:
        """``tracking_error`` and ``tracking_error_z`` of the last step (NaN: no waypoint yet).

        In velocity mode there are no waypoints: the keys are left out (a NaN at every step
        would make two equal steps' infos unequal, NaN != NaN, as gymnasium's ``check_env``
        compares them).
        """
        if self.action_mode != "waypoint":
            return {}
        if self._tracked is None:
            return {"tracking_error": math.nan, "tracking_error_z": math.nan}
        return {
            "tracking_error": math.dist(position, self._tracked),
            "tracking_error_z": position[2] - self._tracked[2],
        }

    def _info(self, events: StepEvents, terms: dict[str, float]) -> dict[str, Any]:
        assert self.world is not None and self.uav is not None
        info: dict[str, Any] = {
            "sim_time": self.world.time,
            "distance_to_target": events.distance,
            "zone_distance": events.zone_distance,
            "intrusion": events.intrusion,
            "collision": events.collision or events.crash,
            "crash": events.crash,
            "out_of_arena": events.out_of_arena,
            "min_clearance": events.clearance,
            "is_success": events.success,
            # Ground truth for metrics only; never part of the observation.
            "position": events.position,
            "tilt": events.tilt,
            **self._tracking_errors(events.position),
        }
        info.update(self._extra_info())
        info.update(terms)
        return info


def _render_size(value: object) -> tuple[int, int]:
    """``render_size`` as (width, height): one int for a square, or two ints."""
    allowed = (
        f"an int or (width, height), pixels, each an int in [{MIN_RENDER_SIZE}, {MAX_RENDER_SIZE}]"
    )
    value = scalar(value)
    pair = (value, value) if not is_sequence(value) else tuple(value)
    if len(pair) != 2:
        raise ValueError(f"render_size must be {allowed}, got {value!r}")
    try:
        return (
            integer("render_size width", pair[0], MIN_RENDER_SIZE, MAX_RENDER_SIZE),
            integer("render_size height", pair[1], MIN_RENDER_SIZE, MAX_RENDER_SIZE),
        )
    except ValueError:
        raise ValueError(f"render_size must be {allowed}, got {value!r}") from None


def _learning_boxes(max_zones: int, max_obstacles: int) -> dict[str, spaces.Box]:
    """The learning features' boxes (their meanings: ``uav_nav_env.envs.learning_obs``)."""
    lo = learning_obs

    def box(low: float, high: float, n: int) -> spaces.Box:
        return spaces.Box(low, high, shape=(n,), dtype=np.float32)

    return {
        "goal": box(-1.0, 1.5, 5),
        "velocity": box(-3.0, 3.0, 3),
        "arena": box(0.0, 1.0, lo.WALL_RAYS + 2),
        "zone_ranges": box(0.0, 1.0, lo.ZONE_RAYS),
        "nearest_zones": box(-3.0, 3.0, max_zones * lo.NEAREST_ZONE_FIELDS),
        "movers": box(-3.0, 3.0, max_obstacles * lo.OBSTACLE_FIELDS),
        "prev_action": box(-1.0, 1.0, 3),
        "map_ranges": box(0.0, 1.0, lo.MAP_RAYS),
    }
