"""One episode of a policy in an env, and its figures.

Everything with a ``predict()`` (the rule-based baseline, a random policy, or a
stable-baselines3 model) flies through :func:`run_episode`, so every agent is measured on equal
terms. Per episode it records the ground-truth path (from ``info``, never shown to the policy)
and computes:

* ``success``: the target reached within the time limit;
* ``time_s``: simulated time to the target (NaN when not reached);
* ``path_m``: length of the flown path, m;
* ``ratio``: path length over the shortest safe path: for restricted areas the one that keeps
  the 2 m margin around every zone (a visibility graph over the extended zones' corners, with
  the climb spread along it); among obstacles the grid-A* path on the ground truth for the
  airframe's radius (0.25 m cells, so slightly long: ratios can dip a little below 1);
  NaN where a scenario has neither (the dynamic obstacle's open field: no shortest path
  around a mover is defined) and for an episode that did not succeed;
* ``min_zone_m``: minimum signed distance from the body to any zone, m (negative: intrusion);
* ``min_separation_m``: minimum distance between the centres of the UAV and a moving obstacle,
  m (inf where there is none);
* ``in_zone_s``: time with the body inside a zone, s;
* ``collision``: the episode ended in a collision or crash;
* ``max_tilt_deg``: largest tilt, deg;
* ``policy_ms``: wall time of one ``predict`` call, ms;
* ``tracking_m``: mean distance from the true position to the waypoint the controller
  tracked, at the end of each step, m (``info["tracking_error"]``; NaN in velocity mode);
* ``tracking_z_m``: the mean of the true height minus the waypoint's, m
  (``info["tracking_error_z"]``; negative: below the waypoints).

A training run of a sweep flies its model here too, with :func:`run_episodes`.

Which episodes count as successes, collisions and intrusions is decided by one rule,
:func:`ending`, that every summary of episodes applies: :func:`summary` here and the sweep's
grouped summary (``experiments.sweep``).
"""

from __future__ import annotations

import json
import math
import time
import zipfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from uav_nav_env.envs.base import layout
from uav_nav_env.geometry.planar import Rect, shortest_path_around
from uav_nav_env.scenarios.restricted_area import SAFETY_MARGIN

__all__ = [
    "POLICIES",
    "Ending",
    "EpisodeResult",
    "Predictor",
    "check_policy_spec",
    "ending",
    "flown_env_kwargs",
    "make_policy",
    "mean_finite",
    "run_episode",
    "run_episodes",
    "shortest_navigation_path",
    "shortest_obstacle_path",
    "shortest_safe_path",
    "summary",
]

Predictor = Any
"""Anything with SB3's ``predict(obs, state, episode_start, deterministic)``."""

POLICIES = ("baseline", "random", "sb3:PATH")


@dataclass
class EpisodeResult:
    """One episode's figures (see the module docstring) and its path."""

    label: str
    seed: int
    success: bool
    time_s: float
    path_m: float
    shortest_m: float
    ratio: float
    min_zone_m: float
    min_separation_m: float
    in_zone_s: float
    collision: bool
    max_tilt_deg: float
    policy_ms: float
    steps: int
    end: str
    scenario: dict[str, Any]
    path: np.ndarray = field(repr=False)
    min_clearance_m: float = math.inf
    """The closest the UAV's body came to any other body (obstacles, movers; not the ground), m."""
    occupied: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    obstacles: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)), repr=False)
    """Moving obstacles' true paths, (steps + 1, M, 3); empty without moving obstacles."""
    tracking_m: float = math.nan
    tracking_z_m: float = math.nan

    def row(self) -> dict[str, Any]:
        """The figures without the paths and map cells, JSON-serialisable."""
        d = asdict(self)
        for key in ("path", "occupied", "obstacles"):
            d.pop(key)
        return d


@dataclass(frozen=True)
class Ending:
    """How one episode ended and what counts against it."""

    end: str
    """``success``, ``collision``, ``intrusion``, ``out_of_arena``, ``time limit`` or ``other``."""
    success: bool
    """The target was reached."""
    collision: bool
    """The episode ended in a collision or a crash."""
    intrusion: bool
    """The body was inside a restricted zone at some time (its minimum zone distance < 0),
    whether or not the episode ended there."""


def ending(figures: Mapping[str, Any]) -> Ending:
    """The one rule for what an episode counts as, from its figures.

    ``figures`` is an episode's :meth:`EpisodeResult.row` or a sweep record's ``result`` (the
    same fields); a figure a record lacks counts as absent (no zone: no intrusion).
    """
    success = bool(figures.get("success"))
    return Ending(
        end=str(figures.get("end", "success" if success else "other")),
        success=success,
        collision=bool(figures.get("collision")),
        intrusion=bool(figures.get("min_zone_m", math.inf) < 0),
    )


def shortest_safe_path(scenario: dict[str, Any], start: Sequence[float]) -> float:
    """Length of the shortest path from ``start`` to the target keeping the safety margin."""
    target = scenario["target"]
    rects = [Rect(*z).inflate(SAFETY_MARGIN) for z in scenario.get("zones", [])]
    # A start or target within a margin (a custom layout) is allowed the margin it has.
    usable = [
        r for r in rects
        if not r.contains(start[0], start[1], strict=True)
        and not r.contains(target[0], target[1], strict=True)
    ]  # fmt: skip
    flat, _ = shortest_path_around((start[0], start[1]), (target[0], target[1]), usable)
    return math.hypot(flat, float(target[2]) - float(start[2]))


def shortest_obstacle_path(
    scenario: dict[str, Any], start: Sequence[float], radius: float
) -> float:
    """Length of the shortest path around the obstacles for a body of ``radius``.

    A* on a 0.25 m grid of the ground truth, so a little longer than the true shortest path.
    """
    from uav_nav_env.scenarios.feasibility import GroundTruthGrid, path_length, plan
    from uav_nav_env.scenarios.static_obstacles import StaticObstacleScenario

    s = StaticObstacleScenario.from_dict(scenario)
    grid = GroundTruthGrid(
        s.arena(), 0.25, radius, [(b.center, b.half_extents) for b in s.boxes],
        [(c.center, c.radius, c.height) for c in s.cylinders],
    )  # fmt: skip
    lift = (float(start[0]), float(start[1]), max(float(start[2]), radius + 0.3))
    path = plan(grid, lift, s.target)
    if path is None:
        return math.nan
    return path_length(path) + (lift[2] - float(start[2]))


def shortest_navigation_path(scenario: dict[str, Any], radius: float) -> float:
    """Length of the shortest path around the obstacles that keeps the zones' safety margin.

    The combined env's ground-truth planner (``NavigationScenario.safe_path``) for a body of
    ``radius``, from the scenario's start; on its 0.25 m grid, so a little longer than the
    true shortest path.
    """
    from uav_nav_env.scenarios.feasibility import path_length
    from uav_nav_env.scenarios.navigation import NavigationScenario

    path = NavigationScenario.from_dict(scenario).safe_path(radius)
    return math.nan if path is None else path_length(path)


def model_card_path(model: str | Path) -> Path:
    """Where a saved model's card lies: beside the ``.zip``, as ``.json``.

    The card (``experiments.train`` writes it for the final and the best model) records the
    env the model was trained in, above all its ``env_kwargs``: another observation or action
    space would not fit the model.
    """
    return Path(model).with_suffix(".json")


def _model_card(spec: str) -> tuple[Path, Any] | None:
    """``sb3:PATH``'s model card and what it holds, or None (no card, or not a model)."""
    if not (isinstance(spec, str) and spec.startswith("sb3:") and spec[4:].strip()):
        return None  # no model (an empty path is check_policy_spec's to name)
    card = model_card_path(spec[4:])
    if not card.is_file():
        return None
    try:
        return card, json.loads(card.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"cannot read the model card {str(card)!r}: {err}") from None


def model_env_id(spec: str) -> str | None:
    """The env id ``sb3:PATH``'s model card says it was trained in, or None.

    Raises:
        ValueError: The card exists but cannot be read.
    """
    found = _model_card(spec)
    if found is None or not isinstance(found[1], Mapping):
        return None
    env = found[1].get("env")
    return env if isinstance(env, str) else None


def model_env_kwargs(spec: str) -> dict[str, Any]:
    """The ``env_kwargs`` of ``sb3:PATH``'s model card, or ``{}`` (no card, or not a model).

    Raises:
        ValueError: The card exists but cannot be read, or its ``env_kwargs`` is no mapping.
    """
    found = _model_card(spec)
    if found is None:
        return {}
    card, data = found
    kwargs = data.get("env_kwargs", {}) if isinstance(data, Mapping) else None
    if not isinstance(kwargs, Mapping):
        raise ValueError(
            f"the model card {str(card)!r} must hold a mapping with an 'env_kwargs' mapping"
        )
    return dict(kwargs)


def flown_env_kwargs(
    spec: str, env_kwargs: Mapping[str, Any] | None = None, case: str | None = None
) -> dict[str, Any]:
    """The kwargs an episode of policy ``spec`` makes its env with.

    A saved model's card's ``env_kwargs`` (``model_env_kwargs``), the given ones on top,
    and ``case`` if any.
    """
    kwargs = {**model_env_kwargs(spec), **(env_kwargs or {})}
    if case is not None:
        kwargs["case"] = case
    return kwargs


def make_policy(spec: str, env: gym.Env[Any, Any], seed: int, **params: Any) -> Predictor:
    """``baseline``, ``random`` or ``sb3:PATH`` as an object with SB3's ``predict``.

    ``params`` go to the baseline (``CognitionPolicy``'s parameters, e.g. ``step``); the other
    policies take none.
    """
    if spec == "baseline":
        from policies import CognitionPolicy

        try:
            return CognitionPolicy.for_env(env, seed=seed, **params)
        except TypeError as err:
            raise ValueError(f"bad baseline parameters {sorted(params)}: {err}") from None
    if params:
        raise ValueError(f"policy {spec!r} takes no parameters, got {sorted(params)}")
    if spec == "random":
        return _RandomPolicy(env.action_space, seed)
    if spec.startswith("sb3:"):
        model = _load_sb3(spec[4:])
        _check_observations(model.observation_space, env.observation_space, spec[4:])
        return model
    raise ValueError(f"unknown policy {spec!r}; use baseline, random or sb3:PATH")


class _RandomPolicy:
    def __init__(self, action_space: gym.Space[Any], seed: int) -> None:
        self.space = action_space
        self.space.seed(seed)

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        return self.space.sample(), state


def check_policy_spec(spec: object) -> str:
    """``spec`` as a policy name this evaluator knows, its model file found for ``sb3:PATH``.

    Raises:
        ValueError: Naming the spec and what is allowed (a saved model's path must be a file).
    """
    if not isinstance(spec, str) or not (spec in POLICIES[:2] or spec.startswith("sb3:")):
        raise ValueError(f"unknown policy {spec!r}; use baseline, random or sb3:PATH")
    if spec.startswith("sb3:"):
        path = spec[4:]
        if not path:
            raise ValueError("sb3:PATH needs the path of a saved model, e.g. sb3:models/ppo.zip")
        if Path(path).is_dir():
            raise ValueError(f"{path!r} is a directory, not a saved model (a .zip file)")
        if not Path(path).exists():
            raise ValueError(f"no saved model at {path!r}")
        if not zipfile.is_zipfile(path):
            raise ValueError(f"{path!r} is not a saved model (SB3 saves a .zip file)")
    return spec


def _load_sb3(path: str) -> Predictor:
    try:
        import stable_baselines3 as sb3
    except ImportError as err:
        raise ValueError("sb3:PATH needs stable-baselines3 (the 'learn' extra)") from err
    check_policy_spec(f"sb3:{path}")
    import torch

    # One observation at a time through a small network: more threads only wait on each
    # other (measured here: 0.23 ms a prediction on one thread, 29-31 ms on two with the
    # machine busy). The evaluator's process, or sweep worker, is the model's alone.
    torch.set_num_threads(1)
    errors = []
    for algo in ("PPO", "SAC", "TD3", "A2C", "DDPG"):
        try:
            return getattr(sb3, algo).load(path, device="cpu")
        except Exception as err:  # any failure: try the next algorithm
            errors.append(f"{algo}: {err}")
    raise ValueError(f"could not load {path!r} with any SB3 algorithm: {'; '.join(errors)}")


def _shapes(space: gym.Space[Any]) -> dict[str, tuple[int, ...]]:
    """Each observation key's shape (the one key ``""`` for a space that is not a Dict)."""
    if isinstance(space, gym.spaces.Dict):
        return {str(k): tuple(s.shape or ()) for k, s in space.spaces.items()}
    return {"": tuple(space.shape or ())}


def _check_observations(model: gym.Space[Any], env: gym.Space[Any], path: str) -> None:
    """A saved model reads the env's observations: the same keys, each of the same shape.

    Only what ``predict`` needs is compared (bounds may differ between layouts).

    Raises:
        ValueError: Naming the keys and shapes that differ.
    """
    want, have = _shapes(model), _shapes(env)
    if want == have:
        return
    lacks = sorted(set(want) - set(have))
    unseen = sorted(set(have) - set(want))
    resized = sorted(k for k in set(want) & set(have) if want[k] != have[k])
    differ = (
        ([f"the env lacks {', '.join(lacks)}"] if lacks else [])
        + ([f"the model never saw {', '.join(unseen)}"] if unseen else [])
        + [f"{k or 'the observation'} is {have[k]} here, {want[k]} for the model" for k in resized]
    )
    raise ValueError(
        f"the model at {path!r} was trained on other observations than this env gives "
        f"({'; '.join(differ)}): make the env with the env kwargs the model was trained with"
    )


def run_episode(
    env: gym.Env[Any, Any], policy: Predictor, seed: int, label: str,
    options: dict[str, Any] | None = None,
) -> EpisodeResult:  # fmt: skip
    """Run one episode to its end and compute its figures."""
    obs, info = env.reset(seed=seed, options=options)
    scenario = info["scenario"]
    dt = 1.0 / env.unwrapped.decision_hz  # type: ignore[attr-defined]
    path = [info["position"]]
    min_zone, in_zone, max_tilt, policy_s, steps = info["zone_distance"], 0.0, info["tilt"], 0.0, 0
    min_sep = info.get("obstacle_distance", math.inf)
    min_clear = info.get("min_clearance", math.inf)
    tracking, tracking_z = [], []
    movers = [info["obstacle_positions"]] if "obstacle_positions" in info else []
    start = True
    terminated = truncated = False
    while not (terminated or truncated):
        t0 = time.perf_counter()
        action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        policy_s += time.perf_counter() - t0
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        path.append(info["position"])
        min_zone = min(min_zone, info["zone_distance"])
        min_sep = min(min_sep, info.get("obstacle_distance", math.inf))
        min_clear = min(min_clear, info.get("min_clearance", math.inf))
        # No waypoint is tracked in velocity mode: the env reports no tracking error there.
        tracking.append(info.get("tracking_error", math.nan))
        tracking_z.append(info.get("tracking_error_z", math.nan))
        if movers:
            movers.append(info["obstacle_positions"])
        in_zone += dt if info["intrusion"] else 0.0
        max_tilt = max(max_tilt, info["tilt"])
    p = np.asarray(path)
    occupied = _occupied_cells(env)
    length = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    shape = layout(scenario)  # without the wind and the vehicle it was flown with
    if "zones" in shape and "boxes" in shape:
        radius = float(env.unwrapped.vehicle.radius)  # type: ignore[attr-defined]
        shortest = shortest_navigation_path(shape, radius)
    elif "zones" in shape:
        shortest = shortest_safe_path(shape, p[0])
    elif "boxes" in shape:
        radius = float(env.unwrapped.vehicle.radius)  # type: ignore[attr-defined]
        shortest = shortest_obstacle_path(shape, p[0], radius)
    else:
        shortest = math.nan
    success = bool(info["is_success"])
    # Why it ended: a terminated episode by its events, one cut short by the time limit so,
    # whatever the last step's flags (an env may let the UAV stay in a zone).
    end = (
        next(
            (k for k in ("is_success", "collision", "intrusion", "out_of_arena") if info.get(k)),
            "other",
        )
        if terminated
        else "time limit"
    )
    return EpisodeResult(
        label=label, seed=seed, success=success, time_s=info["sim_time"] if success else math.nan,
        path_m=length, shortest_m=shortest, ratio=length / shortest if success else math.nan,
        min_zone_m=float(min_zone), min_separation_m=float(min_sep), in_zone_s=in_zone,
        collision=bool(info["collision"]),
        max_tilt_deg=math.degrees(max_tilt), policy_ms=policy_s / max(steps, 1) * 1e3,
        steps=steps, end="success" if end == "is_success" else end, scenario=scenario, path=p,
        occupied=occupied, min_clearance_m=float(min_clear),
        obstacles=(
            np.asarray(movers, dtype=np.float64) if movers else np.zeros((0, 0, 3))
        ),
        tracking_m=mean_finite(tracking),
        tracking_z_m=mean_finite(tracking_z),
    )  # fmt: skip


def mean_finite(values: Sequence[float]) -> float:
    """The mean of the finite values, NaN when there is none."""
    finite = [v for v in values if math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def _occupied_cells(env: gym.Env[Any, Any], limit: int = 20_000) -> np.ndarray:
    """Centres of the occupied cells of the env's final map above the ground (for plots)."""
    m = getattr(env.unwrapped, "map", None)
    if m is None:
        return np.zeros((0, 3))
    idx, values = m.known_cells()
    centers = m.cell_centers(idx[values >= m.model.log_occupancy])
    centers = centers[centers[:, 2] > m.resolution]
    return centers[:: max(1, math.ceil(len(centers) / limit))]


def run_episodes(
    env_id: str, policy_spec: str, seeds: Iterable[int], *,
    env_kwargs: Mapping[str, Any] | None = None, policy_kwargs: Mapping[str, Any] | None = None,
) -> list[EpisodeResult]:  # fmt: skip
    """Fly ``policy_spec`` on the random layouts of ``seeds``, in this process, in order.

    Each episode has an env of its own (``gym.make(env_id, **env_kwargs)``) and a policy made
    for it with the episode's seed, as a sweep's evaluation run has.
    """
    results = []
    for seed in seeds:
        env = gym.make(env_id, **dict(env_kwargs or {}))
        try:
            policy = make_policy(policy_spec, env, seed, **dict(policy_kwargs or {}))
            results.append(run_episode(env, policy, seed, f"seed {seed}"))
        finally:
            env.close()
    return results


def summary(results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """Success rate, intrusions, collisions and means over the episodes; failures by seed.

    Successes, collisions and intrusions are counted by :func:`ending`.
    """
    ends = [ending(r.row()) for r in results]
    ok = [r for r, e in zip(results, ends, strict=True) if e.success]
    return {
        "episodes": len(results),
        "success_rate": len(ok) / len(results) if results else math.nan,
        "intrusions": sum(e.intrusion for e in ends),
        "collisions": sum(e.collision for e in ends),
        "mean_ratio": float(np.mean([r.ratio for r in ok])) if ok else math.nan,
        "max_ratio": float(np.max([r.ratio for r in ok])) if ok else math.nan,
        "mean_time_s": float(np.mean([r.time_s for r in ok])) if ok else math.nan,
        "min_zone_m": float(min(r.min_zone_m for r in results)) if results else math.nan,
        "min_separation_m": (
            float(min(r.min_separation_m for r in results)) if results else math.nan
        ),
        "min_clearance_m": (
            float(min(r.min_clearance_m for r in results)) if results else math.nan
        ),
        "median_min_clearance_m": (
            float(np.median([r.min_clearance_m for r in results])) if results else math.nan
        ),
        "failures": [
            {"label": r.label, "seed": r.seed, "end": e.end}
            for r, e in zip(results, ends, strict=True)
            if not e.success
        ],
    }
