"""``CognitionPolicy``: the paper's rule-based cognition as an SB3-style predictor.

It composes the behaviours: space awareness picks the goal, the paper's next-waypoint rule
steps towards it, dynamic avoidance replaces a step that meets a moving obstacle's predicted
box, and static avoidance checks the step against the map window. It reads observations only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from policies.dynamic_avoidance import DynamicAvoidance
from policies.observation import (
    STATE_SIZE,
    TARGET_SIZE,
    ZONE_FIELDS,
    check_observation,
    decode,
    select,
)
from policies.space_awareness import SpaceAwareness, SpaceAwarenessMemory
from policies.static_avoidance import MapWindow, StaticAvoidance, StaticAvoidanceMemory
from policies.waypoints import axis_step, straight_step
from uav_nav_env.geometry.planar import Rect, segment_rect_crossing

__all__ = ["ACTION_FRAMES", "ACTION_MODES", "CognitionPolicy"]

ACTION_MODES = ("waypoint", "velocity")
"""What the policy's action is: a waypoint offset over ``max_offset``, or a velocity over
``max_speed`` (the env's ``action_mode``)."""
ACTION_FRAMES = ("world", "task")
"""The frame of the action's x and y (the env's ``action_frame``)."""

_PARAMETERS = frozenset(
    (
        "step", "max_offset", "margin", "check_distance", "static_avoidance", "map_resolution",
        "window_shape", "obstacle_margin", "dynamic_avoidance", "max_obstacles",
        "obstacle_history", "action_mode", "action_frame", "max_speed", "speed_gain",
    )
)  # fmt: skip
"""The constructor's parameters that ``for_env`` passes through."""


DEFAULT_STEP = 1.0
"""The next-waypoint step, m (``for_env``: at most the env's ``max_offset``)."""


def _is_number(v: object) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)


def _require_configuration(**given: object) -> None:
    """Refuse a construction that lacks what the observation space cannot say, naming for_env."""
    missing = [name for name, v in given.items() if v is None]
    if missing:
        raise ValueError(
            f"CognitionPolicy cannot read {', '.join(missing)} from the observation space; "
            "build the baseline with CognitionPolicy.for_env(env, seed=...), which reads them "
            "from the env's configuration (or pass them explicitly)"
        )


def _positive(name: str, value: object) -> float:
    if not (_is_number(value) and math.isfinite(float(value)) and float(value) > 0):  # type: ignore[arg-type]
        raise ValueError(f"{name} must be a positive number of metres, got {value!r}")
    return float(value)  # type: ignore[arg-type]


def _count(name: str, value: object) -> int:
    if not (isinstance(value, int | np.integer) and not isinstance(value, bool) and value >= 1):
        raise ValueError(f"{name} must be a positive int, got {value!r}")
    return int(value)


def _window_shape(value: object) -> tuple[int, int, int]:
    shape: tuple[object, ...] = ()
    if isinstance(value, Iterable) and not isinstance(value, str | bytes):
        shape = tuple(value)
    if len(shape) != 3 or not all(
        isinstance(n, int | np.integer) and not isinstance(n, bool) and n >= 1 and n % 2 == 1
        for n in shape
    ):
        raise ValueError(f"window_shape must be 3 positive odd ints (nx, ny, nz), got {value!r}")
    nx, ny, nz = (int(n) for n in shape)  # type: ignore[call-overload]
    return (nx, ny, nz)


def _block_sizes(blocks: Mapping[str, spaces.Space[Any]]) -> dict[str, tuple[int, str]]:
    """The sizes of the blocks every policy reads, from the observation space."""
    sizes = {}
    for key, expected, what in (
        ("state", STATE_SIZE, "13 (position, velocity, quaternion, angular velocity)"),
        ("target", TARGET_SIZE, "3 (the target's x, y, z offset)"),
        ("zones", None, "zones x 5"),
    ):
        shape = blocks[key].shape
        size = None if shape is None else int(np.prod(shape))
        if size is None or (size != expected if expected else size % ZONE_FIELDS != 0):
            allowed = f"{expected} values" if expected else f"a multiple of {ZONE_FIELDS} values"
            raise ValueError(
                f"the observation space's {key!r} must hold {allowed}, got shape {shape}"
            )
        if expected is None:
            what = f"{size} ({size // ZONE_FIELDS} zones x {ZONE_FIELDS})"
        sizes[key] = (size, what)
    return sizes


ZONE_KEEP = 0.8
"""The static avoidance's moves end at least this far (horizontally, m) from every zone, or no
nearer than they start: the airframe's radius (0.315 m for the firefly) and the controller's
overshoot of a 1 m step. Its alternatives know the map, not the zones; the composed policy
keeps them out."""


def _towards_a_zone(p: np.ndarray, zones: Sequence[Rect]) -> Callable[[np.ndarray], bool]:
    """A test of waypoint offsets from ``p``: whether one moves too near a zone.

    Too near: it ends nearer a zone than ``ZONE_KEEP`` and than ``p`` is, or its straight
    segment cuts into one.
    """
    here = (float(p[0]), float(p[1]))
    start = min(z.signed_distance(*here) for z in zones)

    def refuse(offset: np.ndarray) -> bool:
        end = (here[0] + float(offset[0]), here[1] + float(offset[1]))
        d = min(z.signed_distance(*end) for z in zones)
        return d < min(ZONE_KEEP, start) or any(segment_rect_crossing(here, end, z) for z in zones)

    return refuse


def _any_of(tests: Sequence[Callable[[np.ndarray], bool]]) -> Callable[[np.ndarray], bool]:
    """A test that refuses an offset when any of ``tests`` does."""
    return lambda offset: any(t(offset) for t in tests)


def _check_window_reach(policy: CognitionPolicy, env: Any) -> None:
    """Refuse an env's map window too small for the static avoidance's checked boxes.

    The box of a full step reaches ``step + obstacle_margin`` from the UAV on every axis (up
    and down too), and any part of it beyond the window counts as blocked: in a smaller
    window every move is blocked and the UAV never takes off.
    """
    assert policy.static_avoidance is not None
    need = policy.step + policy.static_avoidance.margin
    # The window holds n // 2 cells on each side of the UAV's cell, wherever in it the UAV is.
    reach = tuple(n // 2 * policy.map_resolution for n in policy.window_shape)
    if min(reach) < need - 1e-9:
        given = getattr(env, "map_window", None)
        half = "" if given is None else f" (map_window={tuple(given)!r})"
        raise ValueError(
            f"the env's map window{half} reaches {tuple(round(r, 6) for r in reach)} m from "
            f"the UAV ({policy.window_shape} cells of {policy.map_resolution:g} m); the "
            f"baseline's checked boxes need at least step + obstacle_margin = "
            f"{policy.step:g} + {policy.static_avoidance.margin:g} = {need:g} m on every axis: "
            f"make the env with map_window=({need:g}, {need:g}, {need:g}) or larger (or give "
            "a smaller step or obstacle_margin)"
        )


class CognitionPolicy:
    """The paper's rule-based cognition: space awareness and obstacle avoidance.

    It works from observations alone. Build it with :meth:`for_env`, the one way that is right
    in every env: the observation space cannot tell the policy the env's action scale, how
    the map window is laid out (cell size, 3-D shape) or whether the rig sees all round, and
    ``for_env`` reads those from the env's configuration (never from its state). The
    constructor takes them explicitly, for observations made by hand; left out where the
    observation space has the block they describe, it refuses and names ``for_env``.

    Args:
        observation_space: The env's observation space (a ``Dict`` with ``state``, ``target``
            and ``zones``).
        action_space: The env's action space, ``Box(-1, 1, (3,))`` in waypoint mode.
        seed: Seed of the random tie-breaks (case 1.1's two equal corners).
        step: Next-waypoint step per axis, m (the paper's configurable step).
        max_offset: The env's ``max_offset``, m: the action is the offset over it. Required.
        margin: Extension of each restricted area's box per axis, m (the paper: 2 m).
        check_distance: Zones farther than this (from their extended box) are not checked, m.
        static_avoidance: Check each move against the ``local_map`` window (section III-C).
            It treats unknown space as blocked, so it needs a rig that sees all round (the
            static-obstacle env's ``surround``). Required where the space has ``local_map``.
        map_resolution: The cell size of the env's map window, m (to place it in the world).
            Required with static avoidance.
        window_shape: The env's window shape (nx, ny, nz). Required with static avoidance.
        obstacle_margin: Extension of the checked box both ways in each axis, m.
        dynamic_avoidance: Check each move against the tracked moving obstacles (section
            III-D); a no-op where the ``obstacles`` block is all zeros.
        max_obstacles: The env's ``max_obstacles`` (to read the ``obstacles`` block). Required
            with dynamic avoidance where the space has ``obstacles``.
        obstacle_history: The env's ``obstacle_history``. Required likewise.
        action_mode: The env's ``action_mode``: ``"waypoint"`` (the paper's; the action is
            the next waypoint's offset over ``max_offset``) or ``"velocity"`` (the same
            offset, as a velocity: ``speed_gain`` times the offset, its length clipped to
            ``max_speed``, over ``max_speed``).
        action_frame: The env's ``action_frame``: ``"world"``, or ``"task"`` (the action's x
            and y in the episode's task frame, x along the bearing from the start to the
            target, read from the episode's first observation).
        max_speed: The env's ``max_speed``, m/s. Required in velocity mode.
        speed_gain: Velocity per metre of waypoint offset, 1/s, in velocity mode (a P-law;
            the default is about the firefly controller's position over velocity gain, the
            speed a waypoint 1 m ahead settles at).

    ``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
    takes one observation or a batch from a vector env; per-env memory is reset where
    ``episode_start`` is true (and at the first call).

    >>> import gymnasium as gym, uav_nav_env
    >>> env = gym.make("UavRestrictedArea-v1", case="1.2")
    >>> policy = CognitionPolicy.for_env(env, seed=0)
    >>> obs, _ = env.reset(seed=0)
    >>> action, _ = policy.predict(obs)
    >>> action.tolist()  # climb, and head for the corner of the extended zone at (3, 2)
    [1.0, 1.0, 1.0]
    >>> env.close()
    """

    def __init__(
        self,
        observation_space: spaces.Space[Any],
        action_space: spaces.Space[Any],
        seed: int | None = None,
        step: float = DEFAULT_STEP,
        max_offset: float | None = None,
        margin: float = 2.0,
        check_distance: float = 5.0,
        static_avoidance: bool | None = None,
        map_resolution: float | None = None,
        window_shape: tuple[int, int, int] | None = None,
        obstacle_margin: float = 0.6,
        dynamic_avoidance: bool = True,
        max_obstacles: int | None = None,
        obstacle_history: int | None = None,
        action_mode: str = "waypoint",
        action_frame: str = "world",
        max_speed: float | None = None,
        speed_gain: float = 1.25,
    ) -> None:
        if not isinstance(observation_space, spaces.Dict) or not {
            "state",
            "target",
            "zones",
        } <= set(observation_space.spaces):
            raise ValueError(
                "CognitionPolicy needs a Dict observation space with 'state', 'target' and "
                f"'zones', got {observation_space}"
            )
        if not (isinstance(action_space, spaces.Box) and action_space.shape == (3,)):
            raise ValueError(
                f"CognitionPolicy needs a Box action space of shape (3,), got {action_space}"
            )
        blocks = observation_space.spaces
        sizes = _block_sizes(blocks)
        if seed is not None and not (
            isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0
        ):
            raise ValueError(f"seed must be None or an int >= 0, got {seed!r}")
        if not (static_avoidance is None or isinstance(static_avoidance, bool | np.bool_)):
            raise ValueError(
                f"static_avoidance must be True, False or None, got {static_avoidance!r}"
            )
        if not isinstance(dynamic_avoidance, bool | np.bool_):
            raise ValueError(f"dynamic_avoidance must be True or False, got {dynamic_avoidance!r}")
        margin_ok = _is_number(obstacle_margin) and math.isfinite(obstacle_margin)
        if not (margin_ok and obstacle_margin >= 0):
            raise ValueError(
                f"obstacle_margin must be a finite number of metres >= 0, got {obstacle_margin!r}"
            )
        _require_configuration(
            max_offset=max_offset,
            static_avoidance=static_avoidance if "local_map" in blocks else False,
            map_resolution=map_resolution if static_avoidance else 1.0,
            window_shape=window_shape if static_avoidance else (1, 1, 1),
            max_obstacles=max_obstacles if dynamic_avoidance and "obstacles" in blocks else 1,
            obstacle_history=(
                obstacle_history if dynamic_avoidance and "obstacles" in blocks else 1
            ),
        )
        assert max_offset is not None
        for name, mode, allowed in (("action_mode", action_mode, ACTION_MODES),
                                    ("action_frame", action_frame, ACTION_FRAMES)):  # fmt: skip
            if not (isinstance(mode, str) and mode in allowed):
                raise ValueError(f"{name} must be one of {list(allowed)}, got {mode!r}")
        self.action_mode = action_mode
        self.action_frame = action_frame
        self.max_speed = 0.0
        self.speed_gain = 0.0
        if action_mode == "velocity":
            _require_configuration(max_speed=max_speed)
            if not (_is_number(max_speed) and math.isfinite(max_speed) and max_speed > 0):  # type: ignore[arg-type,operator]
                raise ValueError(f"max_speed must be a positive number of m/s, got {max_speed!r}")
            if not (_is_number(speed_gain) and math.isfinite(speed_gain) and speed_gain > 0):
                raise ValueError(f"speed_gain must be a positive number of 1/s, got {speed_gain!r}")
            self.max_speed = float(max_speed)  # type: ignore[arg-type]
            self.speed_gain = float(speed_gain)
        for name, v in (("step", step), ("max_offset", max_offset)):
            if not (_is_number(v) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number of metres, got {v!r}")
        if step > max_offset:
            raise ValueError(f"step ({step} m) cannot exceed the env's max_offset ({max_offset} m)")
        self.observation_space = observation_space
        self.action_space = action_space
        self.step = float(step)
        self.max_offset = float(max_offset)
        self.space_awareness = SpaceAwareness(margin=margin, check_distance=check_distance)
        self.static_avoidance = (
            StaticAvoidance(margin=obstacle_margin) if static_avoidance else None
        )
        self.map_resolution = 0.0
        self.window_shape = (0, 0, 0)
        if static_avoidance:
            assert map_resolution is not None and window_shape is not None
            self.map_resolution = _positive("map_resolution", map_resolution)
            self.window_shape = _window_shape(window_shape)
            n = blocks["local_map"].shape if "local_map" in blocks else None
            if n is None or int(np.prod(n)) != int(np.prod(self.window_shape)):
                raise ValueError(
                    f"local_map of shape {n} does not hold a {self.window_shape} window; pass "
                    "the env's window_shape (CognitionPolicy.for_env does)"
                )
        self.dynamic_avoidance = DynamicAvoidance() if dynamic_avoidance else None
        self.obstacle_shape = (0, 0)
        if dynamic_avoidance and "obstacles" in blocks:
            m = _count("max_obstacles", max_obstacles)
            h = _count("obstacle_history", obstacle_history)
            self.obstacle_shape = (m, h)
            shape = blocks["obstacles"].shape
            size = None if shape is None else int(np.prod(shape))
            if size != m * h * 4:
                raise ValueError(
                    f"obstacles of size {size} does not hold {self.obstacle_shape} tracks of 4; "
                    "pass the env's max_obstacles and obstacle_history (for_env does)"
                )
        if self.static_avoidance is not None:
            nx, ny, nz = self.window_shape
            sizes["local_map"] = (nx * ny * nz, f"{nx * ny * nz} (the {nx} x {ny} x {nz} window)")
        if self.obstacle_shape != (0, 0):
            m, h = self.obstacle_shape
            sizes["obstacles"] = (
                m * h * 4,
                f"{m} x {h} x 4 = {m * h * 4} (max_obstacles x obstacle_history x 4)",
            )
        self._sizes = sizes
        """Each observation key the policy reads: its values per env and what they are."""
        self._seed = seed
        self._rngs: list[np.random.Generator] = []
        self._memories: list[SpaceAwarenessMemory] = []
        self._static_memories: list[StaticAvoidanceMemory] = []
        self._task_yaws: list[float | None] = []
        """Each env's task-frame heading, read from its episode's first observation."""

    @classmethod
    def for_env(cls, env: Any, seed: int | None = None, **params: Any) -> CognitionPolicy:
        """The baseline set up for an env's configuration (its map and sensor, not its state).

        Args:
            env: A UAV navigation env, as ``gym.make`` returns it (wrapped or not).
            seed: Seed of the random tie-breaks.
            **params: Any of the constructor's parameters, to override what the env gives
                (``step``, ``margin``, ``obstacle_margin``, say). ``step`` defaults to the
                constructor's 1 m, or the env's ``max_offset`` where that is less.

        Raises:
            ValueError: With static avoidance, if the env's map window reaches less than
                ``step + obstacle_margin`` from the UAV on an axis (the checked box of a
                full step would always be blocked), naming ``map_window`` and that minimum.
        """
        base = getattr(env, "unwrapped", env)
        if not all(hasattr(base, a) for a in ("observation_space", "action_space", "rig")):
            raise TypeError(
                "CognitionPolicy.for_env needs a UAV navigation env, as gym.make returns it "
                f"(for example gym.make('UavRestrictedArea-v1')), got {env!r}"
            )
        if base.action_mode == "waypoint" and getattr(base, "anchor", "position") != "position":
            raise ValueError(
                "the baseline's waypoints are offsets from the measured position; this env's "
                f"anchor is {base.anchor!r} (make it with anchor='position')"
            )
        if getattr(base, "map_frame", "world") != "world":
            raise ValueError(
                f"the baseline reads world-aligned map windows; this env's map_frame is "
                f"{base.map_frame!r} (make it with map_frame='world')"
            )
        unknown = sorted(set(params) - _PARAMETERS)
        if unknown:
            raise TypeError(
                f"unknown CognitionPolicy parameters {unknown}; allowed: {sorted(_PARAMETERS)}"
            )
        defaults: dict[str, Any] = {
            # The constructor's step, unless the env's actions reach less far.
            "step": min(DEFAULT_STEP, float(base.max_offset)),
            "max_offset": base.max_offset,
            "map_resolution": base.window_cell,
            "window_shape": base.window_shape,
            "static_avoidance": base.rig.sees_all_round,
            "max_obstacles": base.max_obstacles,
            "obstacle_history": base.obstacle_history,
            "action_mode": base.action_mode,
            "action_frame": base.action_frame,
            "max_speed": base.max_speed,
        }
        defaults.update(params)
        policy = cls(env.observation_space, env.action_space, seed=seed, **defaults)
        if policy.static_avoidance is not None:
            _check_window_reach(policy, base)
        return policy

    def _reset_env(self, i: int) -> None:
        while len(self._static_memories) <= i:
            self._static_memories.append(StaticAvoidanceMemory())
        self._static_memories[i] = StaticAvoidanceMemory()
        while len(self._memories) <= i:
            self._memories.append(SpaceAwarenessMemory())
            # One stream per env index, all from the policy's seed.
            seq = np.random.SeedSequence(self._seed, spawn_key=(len(self._rngs),))
            self._rngs.append(np.random.default_rng(seq))
        self._memories[i] = SpaceAwarenessMemory()
        while len(self._task_yaws) <= i:
            self._task_yaws.append(None)
        self._task_yaws[i] = None

    def reset(self) -> None:
        """Forget every env's memory, as a new episode does (the random streams continue)."""
        for i in range(len(self._memories)):
            self._reset_env(i)

    def act(self, obs: Mapping[str, np.ndarray], i: int = 0) -> np.ndarray:
        """The action for one env's observation (``i``: the env's index, for its memory)."""
        if check_observation(obs, self._sizes) is not None:
            raise ValueError(
                "act takes one env's observation, got a batch (obs['state'] has shape "
                f"{np.shape(obs['state'])}); use predict for a vector env's batch"
            )
        if not (isinstance(i, int | np.integer) and not isinstance(i, bool) and i >= 0):
            raise ValueError(f"i must be an env index (an int >= 0), got {i!r}")
        return self._act(obs, int(i))

    def _act(self, obs: Mapping[str, np.ndarray], i: int) -> np.ndarray:
        if i >= len(self._memories):
            self._reset_env(i)
        seen = decode(obs, check=False)
        goal = self.space_awareness.goal(
            seen.position, seen.target, seen.zones, self._memories[i], self._rngs[i]
        )
        offset = axis_step(seen.position, goal, self.step)
        # The paper checks the next waypoint too: if the per-axis step would cut into an
        # extended box, step straight towards the goal instead.
        p, q = tuple(seen.position[:2]), tuple((seen.position + offset)[:2])
        boxes = [self.space_awareness.extended(z, seen.target) for z in seen.zones]
        if any(
            segment_rect_crossing(p, q, b.inflate(-self.space_awareness.tolerance)) for b in boxes
        ):
            offset = straight_step(seen.position, goal, self.step)
        movers: Callable[[np.ndarray], bool] | None = None
        if self.dynamic_avoidance is not None and self.obstacle_shape != (0, 0):
            m, h = self.obstacle_shape
            tracks = np.asarray(obs["obstacles"], dtype=np.float64).reshape(m, h, 4)
            offset = self.dynamic_avoidance.choose(
                tracks, offset, self.step, seen.target - seen.position, float(seen.position[2])
            )
            movers = self.dynamic_avoidance.conflict_test(tracks)
        if self.static_avoidance is not None:
            window = MapWindow.from_observation(
                obs["local_map"], seen.position, self.window_shape, self.map_resolution
            )
            # The priorities: the moving obstacles first, then the map, then the zones' detour.
            # Its alternatives head for the goal space awareness chose (the target, or a
            # corner of a zone's box on the detour), so a way round a box stays on the detour;
            # it takes no move towards a zone within ZONE_KEEP of it, nor into a moving
            # obstacle's predicted box.
            refusals = [
                r for r in (
                    _towards_a_zone(seen.position, seen.zones) if seen.zones else None, movers
                ) if r is not None
            ]  # fmt: skip
            offset = self.static_avoidance.choose(
                window,
                seen.position,
                seen.target,
                offset,
                self.step,
                self._static_memories[i],
                seen.velocity,
                _any_of(refusals) if refusals else None,
                goal,
            )
        if self.action_frame == "task":
            offset = self._to_task_frame(offset, seen.target - seen.position, i)
            # Turned into the task frame, a step can reach past the action's range on one
            # axis (a diagonal one, along it): shortened as a whole, it keeps the direction
            # the checks above approved, where clipping each axis would turn it.
            if self.action_mode == "waypoint":
                reach = float(np.max(np.abs(offset))) / self.max_offset
                if reach > 1.0:
                    offset = offset / reach
        if self.action_mode == "velocity":
            velocity = self.speed_gain * offset
            speed = float(np.linalg.norm(velocity))
            if speed > self.max_speed:
                velocity = velocity * (self.max_speed / speed)
            return np.clip(velocity / self.max_speed, -1.0, 1.0).astype(np.float32)
        return np.clip(offset / self.max_offset, -1.0, 1.0).astype(np.float32)

    def _to_task_frame(self, offset: np.ndarray, to_target: np.ndarray, i: int) -> np.ndarray:
        """A world-frame offset in the episode's task frame (x along the start's bearing).

        The env fixes the frame at reset, from the bearing of the target seen from the start;
        the episode's first observation shows the same bearing.
        """
        yaw = self._task_yaws[i]
        if yaw is None:
            yaw = self._task_yaws[i] = math.atan2(float(to_target[1]), float(to_target[0]))
        c, s = math.cos(yaw), math.sin(yaw)
        x, y = float(offset[0]), float(offset[1])
        return np.array([c * x + s * y, -s * x + c * y, float(offset[2])])

    def predict(
        self,
        observation: Mapping[str, np.ndarray],
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3's predictor interface: actions for one observation or a batch.

        Raises:
            ValueError: If a block the policy reads is missing, not numbers, of the wrong
                size, not finite, or batched for another number of envs than the rest.
        """
        n = check_observation(observation, self._sizes)
        count = 1 if n is None else n
        if episode_start is None:
            starts = np.ones(count, dtype=bool)
        else:
            given = np.asarray(episode_start)
            if given.dtype.kind not in "bui":  # "no" would read as True
                raise ValueError(
                    f"episode_start must be booleans (or 0/1), one per env, got {episode_start!r}"
                )
            starts = given.astype(bool).reshape(-1)
        if starts.shape[0] != count:
            raise ValueError(f"episode_start has {starts.shape[0]} entries for {count} envs")
        for i in range(count):
            if i >= len(self._memories) or (episode_start is not None and starts[i]):
                self._reset_env(i)
        if n is None:
            return self._act(observation, 0), state
        return np.stack([self._act(select(observation, i), i) for i in range(n)]), state
