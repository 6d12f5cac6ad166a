"""A soak of the envs: ``soak`` section of ``experiments.benchmark``.

Each repeat makes, resets, steps and closes the latest version of every registered env
``CYCLES`` times, each cycle ``STEPS`` decisions of random actions, extreme actions (up to
1e6, which the env clips) and the corners of the action box, on random layouts (a new seed
per cycle). It counts what must never happen and measures what must stay flat:

* ``cycles``: env cycles in the repeat (all envs together).
* ``steps``: env steps in the repeat.
* ``nonfinite_obs``: observations holding a NaN or an infinity (must be 0).
* ``outside_space``: observations outside the env's observation space (must be 0).
* ``exceptions``: exceptions raised by make, reset, step or close (must be 0).
* ``rss_growth_mb``: resident memory after the repeat minus before it, MB (a leak grows it
  repeat after repeat; allocator noise stays within a few MB).
* ``cycle_ms``: wall time of one cycle, ms.

Example: ``python -m experiments.benchmark soak --repeats 5`` (about 1500 cycles).
"""

from __future__ import annotations

import gc
import time
from typing import Any

import gymnasium as gym
import numpy as np
import psutil

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments.bench_common import Metric
from uav_nav_env.envs.registration import LATEST

__all__ = ["SoakCounts", "bench_soak", "soak"]

CYCLES = 100
"""Cycles of each env per repeat."""
STEPS = 20
"""Decisions per cycle."""
EXTREME = 1e6
"""The largest action magnitude tried (the action box is [-1, 1]; larger values are clipped)."""


class SoakCounts:
    """What a soak counted: cycles, steps and the things that must never happen."""

    def __init__(self) -> None:
        self.cycles = 0
        self.steps = 0
        self.nonfinite_obs = 0
        self.outside_space = 0
        self.exceptions: list[str] = []

    def observe(self, space: gym.Space[Any], obs: dict[str, np.ndarray]) -> None:
        """Count a bad observation."""
        if not all(np.all(np.isfinite(v)) for v in obs.values()):
            self.nonfinite_obs += 1
        if not space.contains(obs):
            self.outside_space += 1


def _action(rng: np.random.Generator, step: int) -> np.ndarray:
    kind = step % 4
    if kind == 0:
        return rng.uniform(-1.0, 1.0, 3)
    if kind == 1:
        return rng.uniform(-EXTREME, EXTREME, 3)
    if kind == 2:
        return rng.choice([-1.0, 1.0], 3)
    return np.zeros(3)


def soak(
    cycles: int, steps: int, seed: int = 0, env_ids: tuple[str, ...] = tuple(LATEST.values())
) -> SoakCounts:
    """Make, reset, step and close each env ``cycles`` times; count what went wrong."""
    counts = SoakCounts()
    rng = np.random.default_rng(seed)
    for n in range(cycles):
        for env_id in env_ids:
            counts.cycles += 1
            try:
                env = gym.make(env_id)
                try:
                    obs, _ = env.reset(seed=seed * 100_003 + n)
                    counts.observe(env.observation_space, obs)
                    for k in range(steps):
                        obs, _, terminated, truncated, _ = env.step(_action(rng, k))
                        counts.steps += 1
                        counts.observe(env.observation_space, obs)
                        if terminated or truncated:
                            obs, _ = env.reset()
                            counts.observe(env.observation_space, obs)
                finally:
                    env.close()
            except Exception as err:  # counted and reported: a soak must not stop at one
                counts.exceptions.append(f"{env_id} cycle {n}: {type(err).__name__}: {err}")
    return counts


def bench_soak(repeats: int) -> list[Metric]:
    """The soak section: ``repeats`` soaks of ``CYCLES`` cycles per env."""
    names = ("cycles", "steps", "nonfinite_obs", "outside_space", "exceptions")
    metrics = {
        "cycles": Metric("cycles", "count", "env cycles (make, reset, steps, close) per repeat"),
        "steps": Metric("steps", "count", "env steps per repeat"),
        "nonfinite_obs": Metric("nonfinite_obs", "count", "observations with NaN or inf"),
        "outside_space": Metric("outside_space", "count", "observations outside their space"),
        "exceptions": Metric("exceptions", "count", "exceptions from make/reset/step/close"),
        "rss_growth_mb": Metric("rss_growth_mb", "MB", "resident memory growth over a repeat"),
        "cycle_ms": Metric("cycle_ms", "ms", "wall time per env cycle"),
    }
    process = psutil.Process()
    soak(1, STEPS)  # warm up: compile caches, PyBullet, the first allocations
    for r in range(repeats):
        gc.collect()
        before = process.memory_info().rss
        t0 = time.perf_counter()
        counts = soak(CYCLES, STEPS, seed=r + 1)
        wall = time.perf_counter() - t0
        gc.collect()
        for name in names:
            value = getattr(counts, name)
            metrics[name].samples.append(float(len(value) if isinstance(value, list) else value))
        metrics["rss_growth_mb"].samples.append((process.memory_info().rss - before) / 1e6)
        metrics["cycle_ms"].samples.append(1000.0 * wall / counts.cycles)
        for line in counts.exceptions[:5]:
            print(f"  exception: {line}")
    return list(metrics.values())
