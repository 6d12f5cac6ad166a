"""A difficulty curriculum for training, and fixed validation layouts for model selection.

``DifficultyCurriculum`` decides, from the success of the episodes that finished, when to raise
or lower an env's ``difficulty`` (Aerial Gym's rule: raise above 70 % success, lower below
60 %). ``curriculum_callback`` applies it to a stable-baselines3 training through the vector
env's ``env_method("set_difficulty", d)``. ``FixedLayouts`` makes an evaluation env replay the
same seeds at every evaluation, so the best model is chosen on a stable figure rather than on
the luck of newly drawn layouts. ``ReplayFailures`` makes a training env fly the layouts of
its failed episodes again (the replay half of Jiang et al.'s prioritised level replay, 2021),
so that the rare layouts an agent fails in are met more often than the world draws them.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from uav_nav_env._validate import integer, number_in

__all__ = ["DifficultyCurriculum", "FixedLayouts", "ReplayFailures", "curriculum_callback"]


@dataclass
class DifficultyCurriculum:
    """When to change the difficulty, from a moving window of episode outcomes.

    Attributes:
        start: The first difficulty, in [0, 1].
        step: How much one change moves it, in (0, 1].
        raise_at: Raise when the window's success rate is above this.
        lower_at: Lower when it is below this (below ``raise_at``).
        window: Episodes in the window; a change waits for a full window and then clears it,
            so each level is judged on episodes flown at that level.
        difficulty: The current difficulty.
    """

    start: float = 0.0
    step: float = 0.1
    raise_at: float = 0.7
    lower_at: float = 0.6
    window: int = 100
    difficulty: float = field(init=False)
    _outcomes: deque[bool] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.start = number_in("curriculum start", self.start, 0.0, 1.0)
        self.step = number_in("curriculum step", self.step, 0.0, 1.0, open_lo=True)
        self.raise_at = number_in("curriculum raise_at", self.raise_at, 0.0, 1.0)
        self.lower_at = number_in("curriculum lower_at", self.lower_at, 0.0, 1.0)
        if not self.lower_at < self.raise_at:
            raise ValueError(
                f"curriculum lower_at ({self.lower_at}) must be below raise_at ({self.raise_at})"
            )
        self.window = integer("curriculum window", self.window, 1)
        self.difficulty = self.start
        self._outcomes = deque(maxlen=self.window)

    @property
    def success_rate(self) -> float | None:
        """The window's success rate (None before any episode)."""
        if not self._outcomes:
            return None
        return sum(self._outcomes) / len(self._outcomes)

    def record(self, success: bool) -> float | None:
        """Count a finished episode; return the new difficulty if it changed, else None."""
        self._outcomes.append(bool(success))
        if len(self._outcomes) < self.window:
            return None
        rate = self.success_rate
        assert rate is not None
        if rate > self.raise_at and self.difficulty < 1.0:
            new = min(1.0, self.difficulty + self.step)
        elif rate < self.lower_at and self.difficulty > 0.0:
            new = max(0.0, self.difficulty - self.step)
        else:
            return None
        self.difficulty = round(new, 10)
        self._outcomes.clear()
        return self.difficulty


def curriculum_callback(curriculum: DifficultyCurriculum, verbose: int = 0) -> Any:
    """An SB3 callback that applies ``curriculum`` to the training envs.

    Episode ends are read from the ``infos`` of each step (``Monitor``'s ``episode`` entry,
    with ``is_success``); each change goes to every training env through
    ``env_method("set_difficulty", d)``, is logged as ``curriculum/difficulty`` and recorded
    in the callback's ``history`` as (timestep, difficulty). Needs stable-baselines3.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class CurriculumCallback(BaseCallback):
        def __init__(self) -> None:
            super().__init__(verbose)
            self.curriculum = curriculum
            self.history: list[tuple[int, float]] = []

        def _on_training_start(self) -> None:
            self._apply(self.curriculum.difficulty)

        def _on_step(self) -> bool:
            for info in self.locals.get("infos", ()):
                if "episode" in info:
                    changed = self.curriculum.record(bool(info.get("is_success", False)))
                    if changed is not None:
                        self._apply(changed)
            self.logger.record("curriculum/difficulty", self.curriculum.difficulty)
            return True

        def _apply(self, difficulty: float) -> None:
            self.training_env.env_method("set_difficulty", difficulty)
            self.history.append((int(self.num_timesteps), difficulty))
            if self.verbose:
                print(f"curriculum: difficulty {difficulty:.2f} at {self.num_timesteps} steps")

    return CurriculumCallback()


class FixedLayouts(gym.Wrapper[Any, Any, Any, Any]):
    """Resets cycle through fixed seeds, so every evaluation flies the same layouts.

    A reset without a seed takes the next of ``seeds`` (from the first again after the last);
    an explicit seed is passed through. With ``n_eval_episodes = len(seeds)`` each evaluation
    of SB3's ``EvalCallback`` sees exactly these layouts.
    """

    def __init__(self, env: gym.Env[Any, Any], seeds: Sequence[int]) -> None:
        super().__init__(env)
        if not seeds:
            raise ValueError("FixedLayouts needs at least one seed")
        self.seeds = [integer(f"seeds[{i}]", s, 0) for i, s in enumerate(seeds)]
        self._next = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        """Reset with the next fixed seed (or the one given)."""
        if seed is None:
            seed = self.seeds[self._next % len(self.seeds)]
            self._next += 1
        return self.env.reset(seed=seed, options=options)


class ReplayFailures(gym.Wrapper[Any, Any, Any, Any]):
    """Training resets that fly the layouts of failed episodes again.

    Every reset without a seed picks the layout's seed itself: with ``probability`` one of
    the failed layouts' seeds (drawn uniformly), otherwise a fresh one. An episode on a
    fresh layout that ends (terminated or truncated) without ``info["is_success"]`` puts its
    seed on the list, which keeps the newest ``capacity``; a failed layout leaves the list
    when it is flown again with success. In an env with a difficulty (``set_difficulty``, a
    curriculum's lever) a seed's layout depends on it too: a replay is drawn at the
    difficulty the failed episode was, and the env's own is restored after it. An explicit
    seed is flown as given and restarts the wrapper's own draws from it, so a vector env
    seeded as usual trains the same way every time.

    Attributes:
        replays: How many resets flew a failed layout again.
        failed: The failed layouts' seeds waiting to be flown again, oldest first.
    """

    def __init__(self, env: gym.Env[Any, Any], probability: float, capacity: int = 256) -> None:
        super().__init__(env)
        self.probability = number_in("replay probability", probability, 0.0, 1.0)
        self.capacity = integer("replay capacity", capacity, 1)
        self.failed: list[int] = []
        self.replays = 0
        self._rng = np.random.default_rng()
        self._layout: int | None = None
        self._replaying = False
        self._drawn_at: float | None = None
        self._difficulty_of: dict[int, float] = {}
        """The difficulty each failed layout was drawn at (envs with one)."""

    def _difficulty(self) -> float | None:
        base = self.env.unwrapped
        value = getattr(base, "difficulty", None) if hasattr(base, "set_difficulty") else None
        return None if value is None else float(value)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        """Reset on a failed layout (with ``probability``), a fresh one, or the one given."""
        self._replaying = False
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            layout = seed
        elif self.failed and self._rng.random() < self.probability:
            layout = self.failed[int(self._rng.integers(len(self.failed)))]
            self._replaying = True
            self.replays += 1
        else:
            layout = int(self._rng.integers(2**31 - 1))
        self._layout = layout
        now = self._drawn_at = self._difficulty()
        then = self._difficulty_of.get(layout) if self._replaying else None
        if then is None or now is None or then == now:
            return self.env.reset(seed=layout, options=options)
        base: Any = self.env.unwrapped
        base.set_difficulty(then)
        self._drawn_at = then
        try:
            return self.env.reset(seed=layout, options=options)
        finally:
            base.set_difficulty(now)

    def step(self, action: Any) -> Any:
        """Step; a failure keeps its layout for replays, a replay's success drops it."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if (terminated or truncated) and self._layout is not None:
            success = bool(info.get("is_success", False))
            if self._replaying and success and self._layout in self.failed:
                self.failed.remove(self._layout)
                if self._layout not in self.failed:
                    self._difficulty_of.pop(self._layout, None)
            elif not self._replaying and not success:
                self.failed.append(self._layout)
                if self._drawn_at is not None:
                    self._difficulty_of[self._layout] = self._drawn_at
                for dropped in self.failed[: -self.capacity]:
                    self._difficulty_of.pop(dropped, None)
                del self.failed[: -self.capacity]
            self._layout = None
        return obs, reward, terminated, truncated, info
