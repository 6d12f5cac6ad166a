"""Train a stable-baselines3 agent on any env of the suite (needs the ``learn`` extra).

``python -m experiments.train --env ID --algo {ppo,sac,td3} --timesteps N --n-envs K
--seed S --out DIR [--config FILE] [--max-minutes M]`` (or ``uav-nav train ...``):

* Hyperparameters come from ``experiments/hyperparams/<algo>.yml`` (or ``--config``), in
  rl-zoo3's format, so ``python -m rl_zoo3.train -conf`` reads the same files: one entry per
  env id with ``n_envs``, ``n_timesteps``, ``policy``, ``policy_kwargs``, ``env_kwargs`` and
  optionally ``noise_type``/``noise_std`` (action noise, as rl-zoo3 reads them); every other
  key goes to the algorithm. ``policy_kwargs`` is rl-zoo3's Python string, e.g.
  ``"dict(features_extractor_class=get_class_by_name('policies.sb3_features.UavFeatures'),
  net_arch=[128, 128])"``, read here without ``eval`` (see ``parse_policy_kwargs``), or a
  mapping. rl-zoo3's own keys that this trainer does not implement (``normalize``,
  ``frame_stack``, wrappers, callbacks, schedule strings) are refused by name. The command
  line's ``--timesteps`` and ``--n-envs`` win over the file. ``--max-minutes`` ends the
  training early at a wall-time budget (the model is saved as at the end).
* The envs are vectorised: ``SubprocVecEnv`` with the forkserver start method for K > 1,
  ``DummyVecEnv`` for K = 1, each wrapped in ``Monitor`` so episode returns and
  ``is_success`` reach the logs.
* The policy is ``MultiInputPolicy`` with ``policies.sb3_features.UavFeatures`` (a 3-D CNN
  over ``local_map``, an MLP over the vectors) unless the file names another extractor.
* ``EvalCallback`` on a separate env (deterministic actions) records the success rate and
  keeps the best model; ``CheckpointCallback`` saves checkpoints; TensorBoard logs go to
  ``DIR/tb``; a progress bar shows the run (``--no-progress`` hides it).
* Under ``DIR``: the final model ``<algo>_<env id>.zip``, ``best/best_model.zip``,
  ``checkpoints/``, ``eval/evaluations.npz``, ``monitor/<worker>.monitor.csv`` (every training
  episode's return, length, time and ``is_success``) and ``train.json`` (settings, wall time).
  ``python -m experiments.learning_curve DIR`` plots them.

The same seed gives the same training, bit for bit (torch runs on one CPU thread). Evaluate a
saved model like the baseline: ``uav-nav evaluate --env ID --policy sb3:DIR/<file>.zip``.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import json
import time
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import uav_nav_env  # noqa: F401  (registers the envs)
from uav_nav_env.envs.registration import ENVS

__all__ = ["ALGOS", "load_hyperparams", "main", "parse_policy_kwargs", "train"]

ALGOS = ("ppo", "sac", "td3")
HYPERPARAMS = Path(__file__).with_name("hyperparams")
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "policy_kwargs", "env_kwargs", "noise_type",
            "noise_std")  # fmt: skip
# Keys rl-zoo3 acts on itself (wrappers around the env or the training) that this trainer
# does not implement; passed on, they would reach the algorithm as unknown arguments.
ZOO_ONLY_KEYS = ("normalize", "frame_stack", "env_wrapper", "vec_env_wrapper", "callback",
                 "monitor_kwargs")  # fmt: skip
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
# Module aliases rl-zoo3's eval of policy_kwargs has in scope (``from torch import nn``,
# ``import torch as th``), e.g. ``activation_fn=nn.Tanh``.
_MODULE_ALIASES = {"nn": "torch.nn", "th": "torch"}


def load_hyperparams(algo: str, env_id: str, config: Path | None = None) -> dict[str, Any]:
    """The env's entry of the algorithm's hyperparameter file (rl-zoo3 layout)."""
    import yaml

    path = config if config is not None else HYPERPARAMS / f"{algo}.yml"
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"no hyperparameter file {str(path)!r}") from None
    except yaml.YAMLError as err:
        raise ValueError(f"malformed hyperparameter file {str(path)!r}: {err}") from None
    if not isinstance(doc, dict) or env_id not in doc or not isinstance(doc[env_id], dict):
        known = sorted(doc) if isinstance(doc, dict) else []
        raise ValueError(f"{str(path)!r} has no entry for {env_id!r}; it has {known}")
    return dict(doc[env_id])


def parse_policy_kwargs(value: Any) -> dict[str, Any]:
    """``policy_kwargs`` of a hyperparameter entry as a dict: a mapping, or rl-zoo3's string.

    rl-zoo3 ``eval``s the string in its ``exp_manager`` module; this reads the part of Python
    such files use, without ``eval``: literals, lists, tuples, ``{...}``, ``dict(key=...)``,
    ``get_class_by_name("module.Class")`` (imports the module, as rl-zoo3's function does) and
    attributes of ``nn`` (``torch.nn``) and ``th`` (``torch``). Anything else is a
    ``ValueError`` naming the expression.
    """
    if value is None:
        return {}
    if isinstance(value, Mapping):
        return dict(value)
    if not isinstance(value, str):
        raise ValueError(f"policy_kwargs must be a mapping or a string, got {value!r}")
    try:
        tree = ast.parse(value.strip(), mode="eval")
    except SyntaxError as err:
        raise ValueError(f"policy_kwargs {value!r} is not a Python expression: {err.msg}") from None
    result = _evaluate(tree.body)
    if not isinstance(result, dict):
        raise ValueError(f"policy_kwargs {value!r} is not a dict")
    return result


def _evaluate(node: ast.expr) -> Any:
    """The value of one node of a ``policy_kwargs`` string (see ``parse_policy_kwargs``)."""
    if isinstance(node, ast.Constant):
        return node.value
    if (isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd)
            and isinstance(node.operand, ast.Constant)
            and isinstance(node.operand.value, int | float)):  # fmt: skip
        return -node.operand.value if isinstance(node.op, ast.USub) else node.operand.value
    if isinstance(node, ast.List):
        return [_evaluate(item) for item in node.elts]
    if isinstance(node, ast.Tuple):
        return tuple(_evaluate(item) for item in node.elts)
    if isinstance(node, ast.Dict) and all(key is not None for key in node.keys):
        return {_evaluate(k): _evaluate(v) for k, v in zip(node.keys, node.values, strict=True)}  # type: ignore[arg-type]
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        name = node.func.id
        if name == "dict" and not node.args and all(kw.arg for kw in node.keywords):
            return {kw.arg: _evaluate(kw.value) for kw in node.keywords}
        if (name == "get_class_by_name" and not node.keywords and len(node.args) == 1
                and isinstance(node.args[0], ast.Constant)
                and isinstance(node.args[0].value, str)):  # fmt: skip
            return _import_by_name(node.args[0].value)
    if isinstance(node, ast.Attribute):
        parts = _dotted(node)
        if parts and parts[0] in _MODULE_ALIASES and not any(p.startswith("_") for p in parts):
            return _import_by_name(".".join([_MODULE_ALIASES[parts[0]], *parts[1:]]))
    raise ValueError(
        f"policy_kwargs: {ast.unparse(node)!r} is not supported; use literals, dict(...), "
        "get_class_by_name('module.Class'), nn.* or th.*"
    )


def _dotted(node: ast.expr) -> list[str]:
    """``a.b.c`` as ``["a", "b", "c"]``; empty if the node is not a plain dotted name."""
    parts: list[str] = []
    while isinstance(node, ast.Attribute):
        parts.insert(0, node.attr)
        node = node.value
    return [node.id, *parts] if isinstance(node, ast.Name) else []


def _import_by_name(path: str) -> Any:
    """The object at ``package.module.Name`` (as rl-zoo3's ``get_class_by_name``)."""
    module, _, name = path.rpartition(".")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError):
        raise ValueError(f"policy_kwargs names {path!r}, which cannot be imported") from None


def _action_noise(noise_type: Any, noise_std: Any, n_actions: int) -> Any:
    """rl-zoo3's ``noise_type``/``noise_std`` as an action-noise object."""
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    if not isinstance(noise_std, int | float) or isinstance(noise_std, bool):
        raise ValueError(f"noise_type {noise_type!r} needs a numeric noise_std, got {noise_std!r}")
    kinds = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
    for word, cls in kinds.items():  # rl-zoo3 matches by substring too
        if word in str(noise_type):
            return cls(mean=np.zeros(n_actions), sigma=float(noise_std) * np.ones(n_actions))
    raise ValueError(f"unknown noise_type {noise_type!r}; use 'normal' or 'ornstein-uhlenbeck'")


def _refuse_zoo_only(hyper: dict[str, Any]) -> None:
    """A clear error for the rl-zoo3 features this trainer does not implement."""
    used = [k for k in ZOO_ONLY_KEYS if hyper.get(k) not in (None, False)]
    used += [k for k in SCHEDULE_KEYS if isinstance(hyper.get(k), str)]
    if used:
        raise ValueError(
            f"hyperparameters {used} are rl-zoo3 features experiments.train does not "
            "implement (schedules must be numbers here); train with python -m rl_zoo3.train"
        )
    for key in ZOO_ONLY_KEYS:
        hyper.pop(key, None)


def _make_vec(
    env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any], monitor_dir: Path | None
) -> Any:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    # Workers import nothing themselves: the module prefix makes gym.make import the package.
    return make_vec_env(
        f"uav_nav_env:{env_id}", n_envs=n_envs, seed=seed, env_kwargs=env_kwargs,
        vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv,
        vec_env_kwargs={"start_method": "forkserver"} if n_envs > 1 else None,
        monitor_dir=None if monitor_dir is None else str(monitor_dir),
        monitor_kwargs={"info_keywords": ("is_success",)},
    )  # fmt: skip


def train(
    env_id: str, algo: str, timesteps: int | None, n_envs: int | None, seed: int, out: Path,
    config: Path | None = None, eval_freq: int = 10_000, eval_episodes: int = 5,
    progress: bool = True, max_minutes: float | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> Path:  # fmt: skip
    """Train and save; returns the final model's path (see the module docstring).

    ``max_minutes`` stops the training at the first step after that much wall time (then
    saves as usual); ``train.json`` records the steps done and ``stopped_on_budget``. A run
    stopped so is not reproducible in length, only in what it did up to its stop. ``clock``
    (seconds) is what the budget is measured on.
    """
    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CallbackList,
        CheckpointCallback,
        EvalCallback,
    )
    from stable_baselines3.common.noise import NormalActionNoise

    from policies.sb3_features import UavFeatures

    if env_id not in ENVS:
        raise ValueError(f"unknown env {env_id!r}; choose from {sorted(ENVS)}")
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; choose from {list(ALGOS)}")
    hyper = load_hyperparams(algo, env_id, config)
    zoo = {k: hyper.pop(k) for k in ZOO_KEYS if k in hyper}
    _refuse_zoo_only(hyper)
    policy_kwargs = parse_policy_kwargs(zoo.get("policy_kwargs"))
    steps = int(timesteps if timesteps is not None else zoo.get("n_timesteps", 100_000))
    n = int(n_envs if n_envs is not None else zoo.get("n_envs", 1))
    if steps < 1 or n < 1:
        raise ValueError(f"timesteps and n_envs must be positive, got {steps} and {n}")
    if max_minutes is not None and not max_minutes > 0:
        raise ValueError(f"max_minutes must be positive, got {max_minutes!r}")
    env_kwargs = dict(zoo.get("env_kwargs") or {})
    torch.set_num_threads(1)  # deterministic, and no oversubscription beside the workers
    out.mkdir(parents=True, exist_ok=True)

    probe = gym.make(env_id, **env_kwargs)
    window_shape = tuple(probe.unwrapped.window_shape)  # type: ignore[attr-defined]
    n_actions = int(np.prod(probe.action_space.shape or (1,)))
    probe.close()
    policy_kwargs.setdefault("features_extractor_class", UavFeatures)
    if policy_kwargs["features_extractor_class"] is UavFeatures:
        policy_kwargs.setdefault("features_extractor_kwargs", {"window_shape": window_shape})
    if zoo.get("noise_type") is not None:
        hyper["action_noise"] = _action_noise(zoo["noise_type"], zoo.get("noise_std"), n_actions)

    env = _make_vec(env_id, n, seed, env_kwargs, out / "monitor")
    eval_env = _make_vec(env_id, 1, seed + 10_000, env_kwargs, None)
    try:
        cls = {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]
        if algo == "td3" and "action_noise" not in hyper:
            hyper["action_noise"] = NormalActionNoise(
                mean=np.zeros(n_actions), sigma=np.full(n_actions, 0.1)
            )
        model = cls(
            zoo.get("policy", "MultiInputPolicy"), env, seed=seed, verbose=0,
            tensorboard_log=str(out / "tb"), policy_kwargs=policy_kwargs, **hyper,
        )  # fmt: skip
        every = max(eval_freq // n, 1)

        class WallClockBudget(BaseCallback):
            """Stops the training once ``max_minutes`` of wall time have passed."""

            spent = False

            def _on_training_start(self) -> None:
                self.t0 = clock()

            def _on_step(self) -> bool:
                if max_minutes is not None and clock() - self.t0 >= max_minutes * 60:
                    self.spent = True
                return not self.spent

        budget = WallClockBudget()
        callbacks = CallbackList([
            budget,
            EvalCallback(
                eval_env, n_eval_episodes=eval_episodes, eval_freq=every, deterministic=True,
                best_model_save_path=str(out / "best"), log_path=str(out / "eval"), verbose=0,
            ),
            CheckpointCallback(save_freq=every, save_path=str(out / "checkpoints"),
                               name_prefix=algo),
        ])  # fmt: skip
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            # One eval env in-process beside subprocess workers is intended.
            warnings.filterwarnings("ignore", "Training and eval env are not of the same type")
            model.learn(total_timesteps=steps, callback=callbacks, progress_bar=progress)
        wall = time.perf_counter() - t0
        done = int(model.num_timesteps)
        path = out / f"{algo}_{env_id}.zip"
        model.save(path)
    finally:
        env.close()
        eval_env.close()
    record = {
        "env": env_id, "algo": algo, "timesteps": done, "requested_timesteps": steps,
        "n_envs": n, "seed": seed, "wall_s": wall, "steps_per_s": done / wall,
        "max_minutes": max_minutes, "stopped_on_budget": budget.spent, "hyperparameters": {
            k: v for k, v in hyper.items() if isinstance(v, int | float | str | bool)
        }, "env_kwargs": env_kwargs, "model": path.name,
    }  # fmt: skip
    (out / "train.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    return path


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.train",
        description="Train a stable-baselines3 agent on a uav-nav-env env.",
    )
    parser.add_argument("--env", default="UavRestrictedArea-v0", choices=sorted(ENVS))
    parser.add_argument("--algo", default="ppo", choices=ALGOS)
    parser.add_argument("--timesteps", type=int, help="total env steps (default: the file's)")
    parser.add_argument("--n-envs", type=int, help="parallel envs (default: the file's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True, metavar="DIR")
    parser.add_argument("--config", type=Path, metavar="FILE", help="hyperparameter YAML")
    parser.add_argument("--eval-freq", type=int, default=10_000, help="env steps between evals")
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--max-minutes", type=float, metavar="M",
                        help="stop after M minutes of wall time (then save as usual)")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Train; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    for name in ("timesteps", "n_envs"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name.replace('_', '-')} must be a positive count, got {value}")
    if args.eval_freq < 1 or args.eval_episodes < 1:
        parser.error("--eval-freq and --eval-episodes must be positive")
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        parser.error("training needs the 'learn' extra: pip install -e '.[learn]'")
    try:
        t0 = time.perf_counter()
        path = train(
            args.env, args.algo, args.timesteps, args.n_envs, args.seed, args.out,
            args.config, args.eval_freq, args.eval_episodes, progress=not args.no_progress,
            max_minutes=args.max_minutes,
        )  # fmt: skip
    except ValueError as err:
        parser.error(str(err))
    print(f"saved {path} ({(time.perf_counter() - t0) / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
