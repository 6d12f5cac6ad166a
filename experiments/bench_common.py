"""What every benchmark section shares: the metric record and the timer."""

from __future__ import annotations

import gc
import statistics
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from policies import CognitionPolicy

__all__ = ["MIN_REPEATS", "Metric", "no_gc", "time_call"]

MIN_REPEATS = 5
"""Fewest repeats a median is taken over."""


@dataclass
class Metric:
    """One benchmark figure: a sample per repeat.

    Attributes:
        name: Key in the table and the JSON output.
        unit: Unit of every sample.
        description: One line saying what one sample measures.
        samples: One value per repeat.
    """

    name: str
    unit: str
    description: str
    samples: list[float] = field(default_factory=list)

    @property
    def median(self) -> float:
        """Median over the repeats."""
        return statistics.median(self.samples)

    def summary(self) -> dict[str, Any]:
        """Median, minimum, maximum, repeat count, unit and description, for the JSON output."""
        return {
            "median": self.median,
            "min": min(self.samples),
            "max": max(self.samples),
            "repeats": len(self.samples),
            "unit": self.unit,
            "description": self.description,
        }


@contextmanager
def no_gc() -> Iterator[None]:
    """Pause the garbage collector for the block (after one collection)."""
    # A collection in the middle of one repeat would show up as a spurious outlier.
    enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def time_baseline_flight(
    env: Any, decisions: int, seed: int = 0, after_step: Callable[[], None] | None = None,
    actions: Sequence[np.ndarray] | None = None, record: list[np.ndarray] | None = None,
) -> tuple[float, int, dict]:  # fmt: skip
    """The baseline flying ``env`` from ``reset(seed=seed)`` for up to ``decisions`` steps.

    Returns (wall seconds inside ``env.step`` only, steps flown, the last step's ``info``);
    the policy's time is not counted, nor ``after_step``'s (called after each step), and the
    garbage collector is paused. The caller closes the env.

    ``record``: a list the baseline's actions are appended to. ``actions``: a recorded flight's
    actions, flown instead of the baseline's (all of them, unless the episode ends first):
    the same flight in an env that senses differently, whose baseline would fly otherwise.
    """
    policy = CognitionPolicy.for_env(env, seed=seed) if actions is None else None
    obs, info = env.reset(seed=seed)
    wall, steps = 0.0, 0
    if actions is not None:
        decisions = len(actions)
    with no_gc():
        for n in range(decisions):
            if policy is None:
                assert actions is not None
                action = actions[n]
            else:
                action, _ = policy.predict(obs)
            if record is not None:
                record.append(np.array(action, copy=True))
            t0 = time.perf_counter()
            obs, _, terminated, truncated, info = env.step(action)
            wall += time.perf_counter() - t0
            steps += 1
            if after_step is not None:
                after_step()
            if terminated or truncated:
                break
    return wall, steps, info


def time_call(fn: Callable[[], None]) -> float:
    """Wall time of one ``fn()`` call, s, with the garbage collector paused."""
    with no_gc():
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0
