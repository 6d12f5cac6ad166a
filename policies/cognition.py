"""``CognitionPolicy``: the paper's rule-based cognition as an SB3-style predictor.

It composes the behaviours: space awareness picks the goal, the paper's next-waypoint rule
steps towards it, dynamic avoidance replaces a step that meets a moving obstacle's predicted
box, and static avoidance checks the step against the map window. It reads observations only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from policies.dynamic_avoidance import DynamicAvoidance
from policies.observation import batch_size, decode, select
from policies.space_awareness import SpaceAwareness, SpaceAwarenessMemory
from policies.static_avoidance import MapWindow, StaticAvoidance, StaticAvoidanceMemory
from policies.waypoints import axis_step, straight_step
from uav_nav_env.geometry.planar import segment_rect_crossing

__all__ = ["CognitionPolicy"]


class CognitionPolicy:
    """The paper's rule-based cognition: space awareness and obstacle avoidance.

    It works from observations alone.

    Args:
        observation_space: The env's observation space (a ``Dict`` with ``state``, ``target``
            and ``zones``).
        action_space: The env's action space, ``Box(-1, 1, (3,))`` in waypoint mode.
        seed: Seed of the random tie-breaks (case 1.1's two equal corners).
        step: Next-waypoint step per axis, m (the paper's configurable step).
        max_offset: The env's ``max_offset``, m: the action is the offset over it.
        margin: Extension of each restricted area's box per axis, m (the paper: 2 m).
        check_distance: Zones farther than this (from their extended box) are not checked, m.
        static_avoidance: Check each move against the ``local_map`` window (section III-C).
            It treats unknown space as blocked, so it needs a rig that sees all round (the
            static-obstacle env's ``surround``); ``for_env`` turns it on for such envs.
        map_resolution: The cell size of the env's map window, m (to place it in the world).
        window_shape: The env's window shape (nx, ny, nz).
        obstacle_margin: Extension of the checked box both ways in each axis, m.
        dynamic_avoidance: Check each move against the tracked moving obstacles (section
            III-D); a no-op where the ``obstacles`` block is all zeros.
        max_obstacles: The env's ``max_obstacles`` (to read the ``obstacles`` block).
        obstacle_history: The env's ``obstacle_history``.

    ``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
    takes one observation or a batch from a vector env; per-env memory is reset where
    ``episode_start`` is true (and at the first call).

    >>> import gymnasium as gym, uav_nav_env
    >>> env = gym.make("UavRestrictedArea-v0", case="1.2")
    >>> policy = CognitionPolicy(env.observation_space, env.action_space, seed=0)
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
        step: float = 1.0,
        max_offset: float = 1.0,
        margin: float = 2.0,
        check_distance: float = 5.0,
        static_avoidance: bool = False,
        map_resolution: float = 0.2,
        window_shape: tuple[int, int, int] = (21, 21, 11),
        obstacle_margin: float = 0.6,
        dynamic_avoidance: bool = True,
        max_obstacles: int = 2,
        obstacle_history: int = 51,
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
        for name, v in (("step", step), ("max_offset", max_offset)):
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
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
        self.map_resolution = float(map_resolution)
        nx, ny, nz = (int(v) for v in window_shape)
        self.window_shape = (nx, ny, nz)
        if static_avoidance:
            n = observation_space.spaces["local_map"].shape
            if n is None or int(np.prod(n)) != int(np.prod(self.window_shape)):
                raise ValueError(
                    f"local_map of shape {n} does not hold a {self.window_shape} window; pass "
                    "the env's window_shape (CognitionPolicy.for_env does)"
                )
        self.dynamic_avoidance = DynamicAvoidance() if dynamic_avoidance else None
        self.obstacle_shape = (int(max_obstacles), int(obstacle_history))
        if dynamic_avoidance:
            block = observation_space.spaces.get("obstacles")
            shape = None if block is None else block.shape
            size = None if shape is None else int(np.prod(shape))
            if size != self.obstacle_shape[0] * self.obstacle_shape[1] * 4:
                raise ValueError(
                    f"obstacles of size {size} does not hold {self.obstacle_shape} tracks of 4; "
                    "pass the env's max_obstacles and obstacle_history (for_env does)"
                )
        self._seed = seed
        self._rngs: list[np.random.Generator] = []
        self._memories: list[SpaceAwarenessMemory] = []
        self._static_memories: list[StaticAvoidanceMemory] = []

    @classmethod
    def for_env(cls, env: Any, seed: int | None = None, **params: Any) -> CognitionPolicy:
        """A policy set up for an env's configuration (its map and sensor, not its state)."""
        base = getattr(env, "unwrapped", env)
        sees_all_round = len(getattr(getattr(base, "rig", None), "cameras", ())) >= 6
        defaults: dict[str, Any] = {
            "max_offset": getattr(base, "max_offset", 1.0),
            "map_resolution": getattr(base, "window_cell", getattr(base, "map_resolution", 0.2)),
            "window_shape": getattr(base, "window_shape", (21, 21, 11)),
            "static_avoidance": sees_all_round,
            "max_obstacles": getattr(base, "max_obstacles", 2),
            "obstacle_history": getattr(base, "obstacle_history", 51),
        }
        defaults.update(params)
        return cls(env.observation_space, env.action_space, seed=seed, **defaults)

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

    def reset(self) -> None:
        """Forget every env's memory (the random streams continue)."""
        for i in range(len(self._memories)):
            self._memories[i] = SpaceAwarenessMemory()

    def act(self, obs: Mapping[str, np.ndarray], i: int = 0) -> np.ndarray:
        """The action for one env's observation."""
        if i >= len(self._memories):
            self._reset_env(i)
        seen = decode(obs)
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
        if self.dynamic_avoidance is not None and "obstacles" in obs:
            flat = np.asarray(obs["obstacles"], dtype=np.float64).reshape(-1)
            m, h = self.obstacle_shape
            if flat.size != m * h * 4:
                raise ValueError(
                    f"obs['obstacles'] has {flat.size} values, expected {m} x {h} x 4; pass the "
                    "env's max_obstacles and obstacle_history"
                )
            tracks = flat.reshape(m, h, 4)
            offset = self.dynamic_avoidance.choose(
                tracks, offset, self.step, seen.target - seen.position
            )
        if self.static_avoidance is not None:
            window = MapWindow.from_observation(
                obs["local_map"], seen.position, self.window_shape, self.map_resolution
            )
            offset = self.static_avoidance.choose(
                window,
                seen.position,
                seen.target,
                offset,
                self.step,
                self._static_memories[i],
                seen.velocity,
            )
        return np.clip(offset / self.max_offset, -1.0, 1.0).astype(np.float32)

    def predict(
        self,
        observation: Mapping[str, np.ndarray],
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3's predictor interface: actions for one observation or a batch."""
        n = batch_size(observation)
        count = 1 if n is None else n
        starts = (
            np.ones(count, dtype=bool)
            if episode_start is None
            else np.asarray(episode_start, dtype=bool).reshape(-1)
        )
        if starts.shape[0] != count:
            raise ValueError(f"episode_start has {starts.shape[0]} entries for {count} envs")
        for i in range(count):
            if i >= len(self._memories) or (episode_start is not None and starts[i]):
                self._reset_env(i)
        if n is None:
            return self.act(observation, 0), state
        return np.stack([self.act(select(observation, i), i) for i in range(n)]), state
