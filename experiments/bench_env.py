"""Benchmark of a whole env step: ``env`` section of ``experiments.benchmark``.

``UavRestrictedArea-v1`` case 1.1, driven by the baseline for 150 decisions (15 s) after a reset;
only ``env.step`` is timed, the policy is not.

* ``step_ms``, ``realtime_factor``: the env's defaults (decisions at 10 Hz, 24 physics steps
  each, the front depth camera, cast, and the map update at every decision, 0.2 m map).
* ``step_ms_v0``, ``realtime_factor_v0``: ``UavRestrictedArea-v0``, the first version
  (rendered depth, camera and map every second decision).
* ``step_ms_no_sensor``: physics, control, observation and reward only (a 1-pixel camera), the
  floor under the two. Each ``_no_sensor`` variant flies the actions the baseline took in the
  same env at its defaults, so it is the same flight with the sensing left out (a baseline
  that cannot see the wall would fly into it), and is checked to end where that flight did.
* ``step_ms_static``, ``realtime_factor_static``: ``UavStaticObstacles-v1`` case ``wall`` with
  its defaults (six cube-map cameras of 25 x 25 pixels and 5 m range, cast, with the map
  update at every decision, 0.2 m map).
* ``step_ms_static_random``, ``realtime_factor_static_random``: the same env in random
  medium-density worlds (a different world per repeat): more obstacles in view than the wall.
* ``vector`` section: ``steps_per_s_1`` and ``steps_per_s_2``, env steps per wall second of
  ``gym.make_vec("UavRestrictedArea-v1", vectorization_mode="async")`` with one and two
  forkserver workers (random actions, 200 vector steps after 20 to warm up), and
  ``speedup_2``, their ratio; ``plain_speedup_2``: the same ratio for one and two plain env
  loops in separate processes with no vector env between them, the most the machine gives.
* ``step_ms_dynamic``, ``realtime_factor_dynamic``: ``UavDynamicObstacle-v1`` case 4.1 with
  its defaults (the obstacle multirotor under its own controller, the tracker at 100 Hz, the
  5 m front camera and the map at every decision); ``..._dynamic_random_2``: random
  crossings with two obstacles (a different one per repeat); ``step_ms_dynamic_no_sensor``:
  case 4.1 with a 1-pixel camera (the moving obstacle and the tracker without the sensing).
* ``walk_floor_ms``, ``walk_floor_ms_static``, ``walk_floor_ms_dynamic``: the free-space walks
  alone (``experiments.bench_perception``'s ``walk_only``: OctoMap's stepping and stopping, no
  map) of the scans each decision of the restricted area's, the wall's and case 4.1's timed
  flights takes, every camera, per decision (each ray cut where it leaves the map's region,
  as the map cuts it). ``step_floor_ms`` and ``realtime_factor_floor``
  (and ``_static``, ``_dynamic``): the step without sensing (``step_ms_no_sensor``, the
  1-pixel ``step_ms_static_no_sensor``, ``step_ms_dynamic_no_sensor``) plus that walk, repeat
  by repeat: the most an exact map update ray by ray leaves room for, with the cast and every
  read and write of the map at no cost.
* ``step_ms_navigation``, ``realtime_factor_navigation``: ``UavNavigation-v1`` in random
  layouts at its default (medium) difficulty, a different one per repeat;
  ``navigation_over_parts``: its step over the sum of the base step and what its parts add to
  it, ``static_random + dynamic_no_sensor - no_sensor`` per repeat (the combined env should
  cost no more than its parts; its worlds are not the static env's, so this is a guide).
"""

from __future__ import annotations

import functools
import multiprocessing
import time
from typing import Any

import gymnasium as gym
import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments.bench_common import Metric, time_baseline_flight
from experiments.bench_perception import walk_ends, walk_only
from uav_nav_env.envs.base import UavNavEnv
from uav_nav_env.sensors import DepthCameraConfig

__all__ = ["bench_env", "bench_vector"]

DECISIONS = 150
_PIXEL = DepthCameraConfig(width=1, height=1)
"""A camera that costs nothing: the floor under a scene's sensing."""


def _end(env: gym.Env) -> tuple[float, ...]:
    """Where a flight ended: the UAV's true position and orientation."""
    u = env.unwrapped
    assert isinstance(u, UavNavEnv) and u.world is not None and u.uav is not None
    pos, orn = u.world.pose(u.uav.body)
    return (*pos, *orn)


@functools.lru_cache(maxsize=64)
def _sensed_flight(
    env_id: str, case: str | None, seed: int
) -> tuple[tuple[np.ndarray, ...], tuple[float, ...]]:
    """The baseline's actions in ``env_id`` at its defaults, and where that flight ended."""
    layout: dict[str, Any] = {} if case is None else {"case": case}
    env = gym.make(env_id, **layout)
    actions: list[np.ndarray] = []
    try:
        time_baseline_flight(env, DECISIONS, seed, record=actions)
        return tuple(actions), _end(env)
    finally:
        env.close()


def _time_episode(
    kwargs: dict[str, Any],
    env_id: str = "UavRestrictedArea-v1",
    case: str | None = "1.1",
    seed: int = 0,
    replay: bool = False,
) -> tuple[float, float]:
    """(wall seconds in env.step, simulated seconds) over one timed run.

    ``replay``: fly the actions of the baseline's flight in the env at its defaults instead
    of the baseline (an env that senses less, whose baseline would fly another way, flies the
    same flight), and check that it ends where that flight did.
    """
    layout: dict[str, Any] = {} if case is None else {"case": case}
    actions, end = _sensed_flight(env_id, case, seed) if replay else (None, None)
    env = gym.make(env_id, **layout, **kwargs)
    try:
        wall, _, info = time_baseline_flight(env, DECISIONS, seed, actions=actions)
        if end is not None and _end(env) != end:
            raise RuntimeError(
                f"{env_id} {case or 'random'} with {kwargs} did not fly the flight it replays "
                f"(it ended at {_end(env)}, not {end})"
            )
        return wall, float(info["sim_time"])
    finally:
        env.close()


def _flight_scans(
    env_id: str, case: str, seed: int = 0
) -> tuple[list[list[tuple[np.ndarray, np.ndarray]]], float]:  # fmt: skip
    """The scans of ``_time_episode``'s flight, per decision: each camera's origin and ray ends.

    The baseline flies the env as when timed; after each step the rig captures from the pose
    the env sensed from (the defaults sense at every decision, without noise, so these are
    the env's own scans), each ray cut where it leaves the map's region, as the map cuts it.
    Returns them and the map's resolution.
    """
    env = gym.make(env_id, case=case)
    u = env.unwrapped
    assert isinstance(u, UavNavEnv)
    if u.sensor_every != 1:
        raise ValueError(f"{env_id} senses every {u.sensor_every} decisions; the floor needs 1")
    scans = []

    def capture() -> None:
        assert u.world is not None and u.uav is not None and u.map is not None
        pos, orn = u.world.pose(u.uav.body)
        clouds = u.rig.capture(u.world, pos, orn, u._sensor_exclude())
        region = u.map.mapped_bounds
        scans.append([(np.asarray(c.origin, np.float64), walk_ends(c, region)) for c in clouds])

    try:
        time_baseline_flight(env, DECISIONS, seed, after_step=capture)
        return scans, float(u.map_resolution)
    finally:
        env.close()


def _walk_floor_ms(scans: list[list[tuple[np.ndarray, np.ndarray]]], res: float) -> float:
    """Mean wall time per decision of the decisions' walks with no map, ms."""
    walk_only(*scans[0][0], res)  # compile or load
    t0 = time.perf_counter()
    for decision in scans:
        for origin, ends in decision:
            walk_only(origin, ends, res)
    return (time.perf_counter() - t0) / len(scans) * 1e3


def _floors(repeats: int, by_name: dict[str, list[float]]) -> list[Metric]:
    """The walk floors and the step floors over them (see the module docstring)."""
    metrics = []
    flights = (
        ("", "UavRestrictedArea-v1", "1.1", "step_ms_no_sensor"),
        ("_static", "UavStaticObstacles-v1", "wall", "step_ms_static_no_sensor"),
        ("_dynamic", "UavDynamicObstacle-v1", "4.1", "step_ms_dynamic_no_sensor"),
    )
    for suffix, env_id, case, base in flights:
        scans, res = _flight_scans(env_id, case)
        walk = Metric(f"walk_floor_ms{suffix}", "ms", f"{env_id} {case}: its scans' walks alone")
        walk.samples = [_walk_floor_ms(scans, res) for _ in range(repeats)]
        step = Metric(f"step_floor_ms{suffix}", "ms", f"{base} plus walk_floor_ms{suffix}")
        step.samples = [a + b for a, b in zip(by_name[base], walk.samples, strict=True)]
        rtf = Metric(f"realtime_factor_floor{suffix}", "x", f"the real-time factor at {step.name}")
        rtf.samples = [100.0 / ms for ms in step.samples]
        metrics += [walk, step, rtf]
    return metrics


def bench_env(repeats: int) -> list[Metric]:
    """Time env steps of every env (see the module docstring for the variants)."""
    variants: dict[str, tuple[str, dict[str, Any]]] = {
        "": ("UavRestrictedArea-v1", {}),
        "_v0": ("UavRestrictedArea-v0", {}),
        "_no_sensor": ("UavRestrictedArea-v1", {"rig": [_PIXEL]}),
    }
    metrics = []
    _time_episode({})  # compile or load every kernel first
    _time_episode({}, "UavRestrictedArea-v0")
    for suffix, (env_id, kwargs) in variants.items():
        what = f"env.step, {env_id} case 1.1, {kwargs or 'defaults'}"
        step = Metric(f"step_ms{suffix}", "ms", what)
        rtf = Metric(f"realtime_factor{suffix}", "x", "simulated s per wall s in env.step")
        for _ in range(repeats):
            wall, simulated = _time_episode(kwargs, env_id, replay=suffix == "_no_sensor")
            step.samples.append(wall / (simulated * 10.0) * 1e3)
            rtf.samples.append(simulated / wall)
        metrics += [step, rtf] if suffix != "_no_sensor" else [step]
    scenes: tuple[tuple[str, str, str | None, dict[str, Any], str], ...] = (
        ("static", "UavStaticObstacles-v1", "wall", {}, "wall"),
        ("static_random", "UavStaticObstacles-v1", None, {}, "random medium worlds"),
        ("static_no_sensor", "UavStaticObstacles-v1", "wall", {"rig": [_PIXEL]},
         "wall, a 1-pixel camera"),
        ("dynamic", "UavDynamicObstacle-v1", "4.1", {}, "case 4.1"),
        ("dynamic_random_2", "UavDynamicObstacle-v1", None, {"num_obstacles": 2},
         "random crossings, two obstacles"),
        ("dynamic_no_sensor", "UavDynamicObstacle-v1", "4.1", {"rig": [_PIXEL]},
         "case 4.1, a 1-pixel camera"),
        ("navigation", "UavNavigation-v1", None, {}, "random medium layouts"),
    )  # fmt: skip
    for name, env_id, case, kwargs, title in scenes:
        step = Metric(f"step_ms_{name}", "ms", f"env.step, {env_id} {title}")
        rtf = Metric(f"realtime_factor_{name}", "x", "simulated s per wall s in env.step")
        for n in range(repeats):  # a different random world per repeat
            wall, simulated = _time_episode(
                kwargs, env_id, case, seed=n + 1, replay=name.endswith("_no_sensor")
            )
            step.samples.append(wall / (simulated * 10.0) * 1e3)
            rtf.samples.append(simulated / wall)
        metrics += [step] if name.endswith("_no_sensor") else [step, rtf]
    by_name = {m.name: m.samples for m in metrics}
    metrics += _floors(repeats, by_name)
    parts = Metric(
        "navigation_over_parts", "x",
        "UavNavigation step over the base step plus what the static and dynamic parts add",
    )  # fmt: skip
    for nav, static, dynamic, floor in zip(
        by_name["step_ms_navigation"], by_name["step_ms_static_random"],
        by_name["step_ms_dynamic_no_sensor"], by_name["step_ms_no_sensor"], strict=True,
    ):  # fmt: skip
        parts.samples.append(nav / (static + dynamic - floor))
    return [*metrics, parts]


VECTOR_STEPS = 200


def _vector_rate(num_envs: int, context: str) -> float:
    """Env steps per wall second of an async vector env of ``num_envs`` workers."""
    vec = gym.make_vec(
        "UavRestrictedArea-v1", num_envs=num_envs, vectorization_mode="async",
        vector_kwargs={"context": context},
    )  # fmt: skip
    try:
        vec.reset(seed=0)
        rng = np.random.default_rng(0)
        actions = rng.uniform(-1, 1, size=(VECTOR_STEPS, num_envs, 3)).astype(np.float32)
        for a in actions[:20]:  # the workers load their kernels
            vec.step(a)
        t0 = time.perf_counter()
        for a in actions:
            vec.step(a)
        return VECTOR_STEPS * num_envs / (time.perf_counter() - t0)
    finally:
        vec.close()


def _plain_steps(seed: int) -> float:
    """In a worker: wall seconds for ``VECTOR_STEPS`` steps of a plain env (no vector env)."""
    env = gym.make("uav_nav_env:UavRestrictedArea-v1")
    try:
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        actions = rng.uniform(-1, 1, size=(VECTOR_STEPS + 20, 3)).astype(np.float32)
        t0 = 0.0
        for n, a in enumerate(actions):
            if n == 20:
                t0 = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        return time.perf_counter() - t0
    finally:
        env.close()


def _plain_rate(processes: int, context: str) -> float:
    """Env steps per wall second of ``processes`` independent env loops side by side."""
    ctx = multiprocessing.get_context(context)
    with ctx.Pool(processes) as pool:
        walls = pool.map(_plain_steps, range(processes))
    return VECTOR_STEPS * processes / max(walls)


def bench_vector(repeats: int, context: str = "forkserver") -> list[Metric]:
    """Env steps per second through async ``gym.make_vec`` with one and two workers.

    Also the machine's own ceiling: two plain env loops side by side, no vector env.
    """
    rates = {n: Metric(f"steps_per_s_{n}", "1/s", f"env steps per s, {n} async worker(s)")
             for n in (1, 2)}  # fmt: skip
    speedup = Metric("speedup_2", "x", "two workers' steps per s over one worker's")
    ceiling = Metric(
        "plain_speedup_2", "x", "two independent env processes over one (the machine's ceiling)"
    )
    for _ in range(repeats):
        one, two = _vector_rate(1, context), _vector_rate(2, context)
        rates[1].samples.append(one)
        rates[2].samples.append(two)
        speedup.samples.append(two / one)
        ceiling.samples.append(_plain_rate(2, context) / _plain_rate(1, context))
    return [rates[1], rates[2], speedup, ceiling]


SWEEP_EPISODES = 32


def bench_sweep(repeats: int, episodes: int = SWEEP_EPISODES) -> list[Metric]:
    """Wall time of a sweep of ``episodes`` baseline episodes with one and two local workers.

    The episodes are ``UavRestrictedArea-v1`` seeds 0..episodes-1 through
    ``experiments.sweep`` (one worker runs in this process; two are spawned processes, their
    start-up included, as a user's sweep pays it).
    """
    from experiments.sweep import Run, sweep

    runs = [Run(env="UavRestrictedArea-v1", seed=s) for s in range(episodes)]
    sweep(runs[:1])  # this process loads its kernels once, as a worker does
    walls = {
        n: Metric(f"sweep_{episodes}_workers_{n}_s", "s", f"{episodes} episodes, {n} worker(s)")
        for n in (1, 2)
    }
    speedup = Metric("sweep_speedup_2", "x", "one worker's wall time over two workers'")
    for _ in range(repeats):
        t0 = time.perf_counter()
        sweep(runs, workers=1)
        one = time.perf_counter() - t0
        t0 = time.perf_counter()
        sweep(runs, workers=2)
        two = time.perf_counter() - t0
        walls[1].samples.append(one)
        walls[2].samples.append(two)
        speedup.samples.append(one / two)
    return [walls[1], walls[2], speedup]
