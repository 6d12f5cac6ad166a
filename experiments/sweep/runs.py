"""One run of a sweep, executed to its end in whatever process calls :func:`execute_run`.

An evaluation run flies one episode (``experiments.episodes``) and adds the map's figures; a
training run trains with ``experiments.train`` and flies the saved model on its evaluation
layouts, here, episode after episode (never through another sweep).
"""

from __future__ import annotations

import json
import math
import shutil
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments.episodes import (
    flown_env_kwargs,
    make_policy,
    run_episode,
    run_episodes,
    summary,
)
from experiments.sweep.spec import Run, SweepError

__all__ = ["EVAL_SEED", "TIMING_FIELDS", "Outcome", "execute_run", "trained_env_kwargs"]

TIMING_FIELDS = frozenset({"policy_ms", "sensing_ms", "wall_s", "steps_per_s"})
"""Result fields that measure the machine; every other field is the same on any backend."""
EVAL_SEED = 10_000
"""First layout a training run's model is evaluated on (seeds EVAL_SEED, EVAL_SEED + 1, ...)."""


@dataclass
class Outcome:
    """What a worker sends back: the stored record and, when asked, the full episode."""

    record: dict[str, Any]
    episode: Any = None


def execute_run(run: Run, keep_episode: bool = False, workdir: str | None = None) -> Outcome:
    """Run one run to its end (in whatever process calls it) and return its figures.

    A training run saves its model in ``workdir/<its key>/``, so it needs a ``workdir``.
    """
    t0 = time.perf_counter()
    if run.kind == "train" and workdir is None:
        raise SweepError("a training run saves its model in a folder: give it the workdir")
    try:
        if run.kind == "train":
            assert workdir is not None
            result = _train_run(run, Path(workdir) / run.key)
            episode = None
        else:
            result, episode = _episode_run(run)
    except (ValueError, TypeError) as err:  # a bad kwarg, case or policy: name the run
        raise SweepError(f"run {json.dumps(run.to_dict())} failed: {err}") from None
    record = {
        "key": run.key, "run": run.to_dict(), "result": _plain(result),
        "wall_s": time.perf_counter() - t0,
    }  # fmt: skip
    return Outcome(record, episode if keep_episode else None)


def _episode_run(run: Run) -> tuple[dict[str, Any], Any]:
    # A saved model flies the env it was trained in (its card's env_kwargs), the run's on top.
    kwargs = flown_env_kwargs(run.policy, run.env_kwargs, run.case)
    env = _SensingTimer(gym.make(run.env, **kwargs))
    try:
        policy = make_policy(run.policy, env, run.seed, **run.policy_kwargs)
        episode = run_episode(env, policy, run.seed, run.label)
        rig = env.unwrapped.rig  # type: ignore[attr-defined]
        captures = env.captures
        row = episode.row()
        row.pop("scenario")
        row["rays"] = int(rig.num_rays)
        row["captures"] = captures
        row["sensing_ms"] = env.seconds / captures * 1e3 if captures else math.nan
    finally:
        env.close()
    return row, episode


def trained_env_kwargs(run: Run, recorded: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The env kwargs a training run's model is evaluated in: its recipe's, the run's on top.

    ``recorded`` is the recipe's ``env_kwargs`` as the training's ``train.json`` records them;
    without it they are read from the run's hyperparameter file (``train.config``, else the
    algorithm's own), as before a training, to check them.

    Raises:
        ValueError: The hyperparameter file is missing or has no such entry, or its
            ``env_kwargs`` is not a mapping.
    """
    if recorded is None:
        from experiments.train import load_hyperparams

        t = dict(run.train)
        config = t.get("config")
        entry = load_hyperparams(t.get("algo", "ppo"), run.env, Path(config) if config else None)
        recorded = entry.get("env_kwargs") or {}
        if not isinstance(recorded, Mapping):
            raise ValueError(f"the recipe's env_kwargs must be a mapping, got {recorded!r}")
    return {**dict(recorded), **run.env_kwargs}


def _train_run(run: Run, out: Path) -> dict[str, Any]:
    from experiments.train import RUN_FILES, train  # needs the 'learn' extra

    if out.is_dir() and any(f.name in RUN_FILES or f.suffix == ".zip" for f in out.iterdir()):
        # A try of this run that the results do not record (it was interrupted): the run is
        # trained afresh in its own folder, which the training refuses while that is there.
        shutil.rmtree(out)
    t = dict(run.train)
    config = t.get("config")
    path = train(
        run.env, t.get("algo", "ppo"), t.get("timesteps"), t.get("n_envs", 1), run.seed, out,
        Path(config) if config else None, progress=False,
    )  # fmt: skip
    record = json.loads((out / "train.json").read_text(encoding="utf-8"))
    n = int(t.get("eval_seeds", 10))
    # The model flies the env it was trained in (the hyperparameter file's env_kwargs, as
    # train.json records them; another observation or action space would not fit it), with
    # the run's own env_kwargs on top.
    env_kwargs = trained_env_kwargs(run, record.get("env_kwargs") or {})
    episodes = run_episodes(
        run.env, f"sb3:{path}", range(EVAL_SEED, EVAL_SEED + n), env_kwargs=env_kwargs
    )
    s = summary(episodes)
    return {
        "model": str(path), "timesteps": record["timesteps"], "wall_s": record["wall_s"],
        "steps_per_s": record["steps_per_s"], "eval_episodes": n,
        "success": s["success_rate"], "collisions": s["collisions"],
        "intrusions": s["intrusions"], "time_s": s["mean_time_s"],
        "min_zone_m": s["min_zone_m"],
    }  # fmt: skip


class _SensingTimer(gym.Wrapper[Any, Any, Any, Any]):
    """Times the captures into the map of the wrapped env's steps.

    A capture is the cameras' cast and the map's insert, one fused call (the envs sense
    through ``sense_into``).
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        self.seconds = 0.0
        self.captures = 0
        base = env.unwrapped
        sense = base._sense  # type: ignore[attr-defined]

        def timed(*args: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return sense(*args)
            finally:
                self.seconds += time.perf_counter() - t0
                self.captures += 1

        base._sense = timed  # type: ignore[attr-defined]

    def reset(self, **kwargs: Any) -> Any:
        out = self.env.reset(**kwargs)
        self.seconds, self.captures = 0.0, 0  # the episode's steps' captures, as before
        return out


def _plain(value: Any) -> Any:
    """JSON-ready values: NumPy scalars and arrays to Python; NaN and inf stay floats."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value
