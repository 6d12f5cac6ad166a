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
  training early at a wall-time budget (the model is saved as at the end), and so does a
  SIGINT or SIGTERM to the trainer (Ctrl-C, ``kill``, a scheduler's or a shell's end;
  recorded as ``interrupted`` in the card). ``--init-from
  MODEL.zip`` starts from a saved model's policy instead of a random one (e.g. behaviour
  cloning's, ``experiments.bc``, built from the same file): every policy parameter is copied,
  for PPO the value net and the log-std too, for SAC the learned entropy coefficient.
  ``--replay-failures P`` makes each training env fly the layouts of its failed episodes
  again, with probability P per reset, until they succeed
  (``experiments.curriculum.ReplayFailures``). An off-policy learner's replay buffer is
  estimated before it is built and refused, by name, if it cannot fit in the memory
  available; every number in the file must be finite.
* The envs are vectorised: ``SubprocVecEnv`` with the forkserver start method for K > 1,
  ``DummyVecEnv`` for K = 1, each wrapped in ``Monitor`` so episode returns and
  ``is_success`` reach the logs.
* The policy is ``MultiInputPolicy`` with ``policies.sb3_features.UavFeatures`` (a 3-D CNN
  over ``local_map``, an MLP over the vectors) for the baseline's observation,
  ``LearningFeatures`` (the same CNN, an MLP over the unit-scale features) for the learning
  observation with a map window, SB3's own extractor for one without, unless the file names
  another extractor.
* ``EvalCallback`` on a separate env (deterministic actions) records the success rate and
  keeps the best model; ``CheckpointCallback`` saves checkpoints, each with its card (the
  run's record up to it), so that a checkpoint is evaluated as the final model is;
  TensorBoard logs go to ``DIR/tb``; a progress bar shows the run (``--no-progress`` hides
  it).
* Under ``DIR``: the final model ``<algo>_<env id>.zip``, ``best/best_model.zip``,
  ``checkpoints/``, ``eval/evaluations.npz``, ``monitor/<worker>.monitor.csv`` (every training
  episode's return, length, time and ``is_success``) and ``train.json`` (settings, wall time).
  ``python -m experiments.learning_curve DIR`` plots them. The best model's card records the
  steps it was saved at. A ``DIR`` that holds a run already is refused (its files would mix
  with the new run's).
* ``--init-from`` with SAC or TD3 sets ``learning_starts`` to 0: the started policy flies from
  the first step (otherwise those steps would act at random).

The same seed gives the same training, bit for bit (torch runs on one CPU thread). Evaluate a
saved model like the baseline: ``uav-nav evaluate --env ID --policy sb3:DIR/<file>.zip``.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import dataclasses
import difflib
import importlib
import inspect
import json
import math
import signal
import threading
import time
import types
import typing
import warnings
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments._args import check_count, check_output_dir, read_yaml
from experiments.curriculum import (
    DifficultyCurriculum,
    FixedLayouts,
    ReplayFailures,
    curriculum_callback,
)
from experiments.episodes import model_card_path
from uav_nav_env._validate import integer, is_real
from uav_nav_env.envs.registration import ENVS, LATEST

__all__ = [
    "ALGOS",
    "Recipe",
    "check_hyperparams",
    "init_from_model",
    "load_hyperparams",
    "load_recipe",
    "main",
    "parse_policy_kwargs",
    "replay_buffer_bytes",
    "train",
]

ALGOS = ("ppo", "sac", "td3")
VALIDATION_SEED = 50_000
RUN_FILES = frozenset({"train.json", "best", "eval", "checkpoints", "monitor", "tb"})
"""What a training run writes under its folder (beside its ``.zip`` model)."""
"""First seed of the validation layouts the evaluations during training fly (apart from the
seeds evaluations after training use, 0.. and 1000.., and from the training envs' draws)."""
HYPERPARAMS = Path(__file__).with_name("hyperparams")
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "policy_kwargs", "env_kwargs", "noise_type",
            "noise_std")  # fmt: skip
# Keys rl-zoo3 acts on itself (wrappers around the env or the training) that this trainer
# does not implement; passed on, they would reach the algorithm as unknown arguments.
ZOO_ONLY_KEYS = ("normalize", "frame_stack", "env_wrapper", "vec_env_wrapper", "callback",
                 "monitor_kwargs")  # fmt: skip
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
NOISE_TYPES = ("normal", "ornstein-uhlenbeck")
# Module aliases rl-zoo3's eval of policy_kwargs has in scope (``from torch import nn``,
# ``import torch as th``), e.g. ``activation_fn=nn.Tanh``.
_MODULE_ALIASES = {"nn": "torch.nn", "th": "torch"}


def _config_path(algo: str, config: Path | None) -> Path:
    return config if config is not None else HYPERPARAMS / f"{algo}.yml"


def load_hyperparams(algo: str, env_id: str, config: Path | None = None) -> dict[str, Any]:
    """The env's entry of the algorithm's hyperparameter file (rl-zoo3 layout).

    Raises:
        ValueError: If the file is missing, unreadable or not YAML, is not a mapping of env
            ids to entries, or has no entry (a mapping) for ``env_id``.
    """
    path = _config_path(algo, config)
    doc = read_yaml(path, "hyperparameter")
    if not isinstance(doc, dict):
        raise ValueError(
            f"hyperparameter file {str(path)!r} must map env ids to entries (rl-zoo3's "
            f"layout, 'UavRestrictedArea-v0: {{n_envs: 2, ...}}'), got {type(doc).__name__}"
        )
    if env_id not in doc:
        raise ValueError(
            f"{str(path)!r} has no entry for {env_id!r}; it has {sorted(map(str, doc))}"
        )
    if not isinstance(doc[env_id], dict):
        raise ValueError(
            f"{str(path)!r}'s entry for {env_id!r} must be a mapping of hyperparameters, "
            f"got {doc[env_id]!r:.80}"
        )
    return dict(doc[env_id])


TRAINER_PASSES = frozenset(
    ("self", "policy", "env", "seed", "verbose", "tensorboard_log", "policy_kwargs",
     "_init_setup_model")
)  # fmt: skip
"""The algorithm's constructor parameters the trainer sets itself (not from the file)."""


def _did_you_mean(key: str, allowed: list[str]) -> str:
    close = difflib.get_close_matches(key, allowed, n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _yaml_kinds(annotation: Any) -> list[tuple[str, Callable[[Any], bool]]]:
    """What a YAML value may be for a parameter of this annotation: (description, test).

    Only the kinds YAML can write are listed (numbers, strings, lists, mappings, null); a
    callable, a class or an object cannot come from a file. Empty: nothing is checked.
    """
    if annotation is inspect.Parameter.empty or annotation is Any:
        return []
    args = typing.get_args(annotation)
    kinds: list[tuple[str, Callable[[Any], bool]]] = []
    for arg in (
        args
        if isinstance(annotation, types.UnionType) or typing.get_origin(annotation) is typing.Union
        else (annotation,)
    ):
        origin = typing.get_origin(arg) or arg
        if arg is bool:
            kinds.append(("true or false", lambda v: isinstance(v, bool)))
        elif arg is int:
            kinds.append(("an int", lambda v: isinstance(v, int) and not isinstance(v, bool)))
        elif arg is float:
            kinds.append(("a number", is_real))
        elif arg is str:
            kinds.append(("a string", lambda v: isinstance(v, str)))
        elif arg is type(None):
            kinds.append(("null", lambda v: v is None))
        elif origin in (dict, Mapping):
            kinds.append(("a mapping", lambda v: isinstance(v, dict)))
        elif origin in (tuple, list):
            kinds.append(("a list", lambda v: isinstance(v, list | tuple)))
    return kinds


def check_hyperparams(cls: Any, hyper: Mapping[str, Any], where: str) -> None:
    """Refuse keys the algorithm does not take and values of the wrong kind, by name.

    The allowed keys are the algorithm's constructor parameters (``inspect.signature``) less
    those the trainer passes itself; a misspelt key names the close match.
    """
    params = inspect.signature(cls.__init__).parameters
    allowed = sorted(set(params) - TRAINER_PASSES - {"action_noise"})
    for key, value in hyper.items():
        _refuse_non_finite(where, key, value)
        if key in TRAINER_PASSES:
            raise ValueError(
                f"{where}: {key!r} is set by experiments.train itself (--seed, --out and the "
                "policy's own keys); remove it from the file"
            )
        if key == "action_noise":
            raise ValueError(
                f"{where}: give the action noise as noise_type ('normal' or "
                "'ornstein-uhlenbeck') and noise_std, as rl-zoo3 reads them, not action_noise"
            )
        if key not in params:
            raise ValueError(
                f"{where}: unknown {cls.__name__} hyperparameter {key!r}"
                f"{_did_you_mean(key, allowed)} {cls.__name__} takes {allowed} (and "
                f"rl-zoo3's {list(ZOO_KEYS)})"
            )
        kinds = _yaml_kinds(params[key].annotation)
        if kinds and not any(test(value) for _, test in kinds):
            hint = ""
            if isinstance(value, str) and _looks_like_a_float(value):
                if "e" in value.lower() and "." not in value:  # YAML 1.1 floats need a dot
                    hint = f" (YAML reads {value} as a string; write it with a dot, e.g. 3.0e-4)"
                else:  # a number in quotes
                    hint = " (a number in quotes is a string in YAML; write it without quotes)"
            raise ValueError(
                f"{where}: {key} must be {' or '.join(k for k, _ in kinds)}, got {value!r}{hint}"
            )
        if key in _RANGES and is_real(value):
            low, high, closed = _RANGES[key]
            if not ((low <= value) if closed else (low < value)) or value > high:
                interval = f"{'[' if closed else '('}{low}, {high}]"
                raise ValueError(f"{where}: {key} must be in {interval}, got {value!r}")


_RANGES: dict[str, tuple[float, float, bool]] = {
    "gamma": (0.0, 1.0, False), "gae_lambda": (0.0, 1.0, False), "tau": (0.0, 1.0, False),
    "learning_rate": (0.0, math.inf, True), "n_steps": (0, math.inf, False),
    "batch_size": (1, math.inf, False), "n_epochs": (0, math.inf, False),
    "buffer_size": (0, math.inf, False), "clip_range": (0.0, math.inf, False),
}  # fmt: skip
"""Where a number hyperparameter makes sense, (low, high, whether low itself is allowed):
what SB3 checks only when training, or never (a discount of 7 would train without a word).
A learning rate of 0 is allowed: it trains nothing, as a test of a start may want."""


def _refuse_non_finite(where: str, key: str, value: Any) -> None:
    """A number that is inf or NaN, anywhere in ``value`` (lists and mappings too), by name.

    No hyperparameter is meaningful at inf or NaN, and the range checks pass them (``inf >
    inf`` and every comparison with NaN are false): SB3 would start the training and fail in
    torch with the run's folder written.
    """
    if isinstance(value, Mapping):
        for k, v in value.items():
            _refuse_non_finite(where, f"{key}.{k}", v)
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            _refuse_non_finite(where, f"{key}[{i}]", v)
    elif is_real(value) and not math.isfinite(value):
        raise ValueError(f"{where}: {key} must be a finite number, got {value!r}")


def _looks_like_a_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _count(where: str, key: str, value: Any) -> int:
    """A positive whole number from the file (rl-zoo3 takes ``2e5`` written as a float)."""
    if not (is_real(value) and float(value).is_integer() and value >= 1):
        hint = ""
        if isinstance(value, str) and _looks_like_a_float(value):
            hint = f" (YAML reads {value} as a string; write it as a plain int)"
        raise ValueError(f"{where}: {key} must be a positive whole number, got {value!r}{hint}")
    return int(value)


def _check_policy(cls: Any, policy: Any, where: str) -> str:
    if policy != "MultiInputPolicy":
        raise ValueError(
            f"{where}: policy must be 'MultiInputPolicy' (the envs' observations are a Dict; "
            f"{cls.__name__} also names {sorted(set(cls.policy_aliases) - {'MultiInputPolicy'})}, "
            f"which cannot read them), got {policy!r}"
        )
    return policy


def _check_policy_kwargs(
    cls: Any, kwargs: Mapping[str, Any], where: str, default_extractor: type
) -> None:
    """``policy_kwargs`` against the policy's and the features extractor's parameters."""
    policy_cls = cls.policy_aliases["MultiInputPolicy"]
    params = set(inspect.signature(policy_cls.__init__).parameters)
    allowed = sorted(params - {"self", "observation_space", "action_space", "lr_schedule"})
    for key in kwargs:
        if key not in allowed:
            raise ValueError(
                f"{where}: unknown policy_kwargs key {key!r}{_did_you_mean(str(key), allowed)} "
                f"{policy_cls.__name__} takes {allowed}"
            )
    extractor = kwargs.get("features_extractor_class", default_extractor)
    extractor_kwargs = kwargs.get("features_extractor_kwargs")
    if extractor_kwargs is not None and not isinstance(extractor_kwargs, Mapping):
        raise ValueError(
            f"{where}: policy_kwargs' features_extractor_kwargs must be a mapping, got "
            f"{extractor_kwargs!r}"
        )
    if isinstance(extractor, type) and extractor_kwargs:
        taken = set(inspect.signature(extractor).parameters)
        allowed = sorted(taken - {"self", "observation_space"})
        for key in extractor_kwargs:
            if key not in allowed:
                raise ValueError(
                    f"{where}: unknown features_extractor_kwargs key {key!r}"
                    f"{_did_you_mean(str(key), allowed)} {extractor.__name__} takes {allowed}"
                )


def _check_noise(noise_type: Any, noise_std: Any, where: str) -> None:
    if noise_type is None:
        return
    if not isinstance(noise_type, str) or not any(w in noise_type for w in NOISE_TYPES):
        raise ValueError(
            f"{where}: unknown noise_type {noise_type!r}; use one of {list(NOISE_TYPES)}"
        )
    if not (is_real(noise_std) and math.isfinite(noise_std) and noise_std >= 0):
        raise ValueError(
            f"{where}: noise_type {noise_type!r} needs noise_std, a number >= 0, got {noise_std!r}"
        )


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
    for key in SCHEDULE_KEYS:
        value = hyper.get(key)
        if isinstance(value, str) and _looks_like_a_float(value):
            raise ValueError(
                f"{key} must be a number, got the string {value!r} (YAML reads {value} as a "
                "string; write it with a dot, e.g. 3.0e-4)"
            )
    used = [k for k in ZOO_ONLY_KEYS if hyper.get(k) not in (None, False)]
    used += [k for k in SCHEDULE_KEYS if isinstance(hyper.get(k), str)]
    if used:
        raise ValueError(
            f"hyperparameters {used} are rl-zoo3 features experiments.train does not "
            "implement (schedules must be numbers here); train with python -m rl_zoo3.train"
        )
    for key in ZOO_ONLY_KEYS:
        hyper.pop(key, None)


def _stop_workers(env: Any) -> None:
    """End a vector env's worker processes without waiting on them (after an interrupt).

    A ``SubprocVecEnv`` interrupted mid-step may have a worker that died with the interrupt
    or still owes a reply; its ``close()`` would wait on that worker for ever.
    """
    processes = getattr(env, "processes", None)
    if processes is None:
        env.close()
        return
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5)
    env.closed = True


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Within: SIGTERM stops the training as Ctrl-C does (saved, recorded as interrupted).

    A batch scheduler, ``kill`` or the end of a shell sends SIGTERM, whose default would end
    the process with nothing saved since the last checkpoint. Outside the main thread (where
    no signal handler can be set) it does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _make_vec(
    env_id: str, n_envs: int, seed: int | None, env_kwargs: dict[str, Any],
    monitor_dir: Path | None, layouts: list[int] | None = None, replay: float | None = None,
) -> Any:  # fmt: skip
    """Training envs, or (with ``layouts``) an evaluation env cycling through fixed seeds.

    ``replay``: each training env flies its failed episodes' layouts again with this
    probability per reset (``ReplayFailures``).
    """
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if layouts is not None:
        # Built here, not by make_vec_env: that seeds a vector env even without a seed (a
        # random one), and the first reset would pass it through FixedLayouts, so the first
        # evaluation would fly one random layout in place of the first fixed one.
        if n_envs != 1 or monitor_dir is not None:
            raise ValueError("an evaluation env is one env without a monitor file")
        return DummyVecEnv([
            lambda: FixedLayouts(
                Monitor(gym.make(f"uav_nav_env:{env_id}", **env_kwargs),
                        info_keywords=("is_success",)),
                layouts,
            )
        ])  # fmt: skip
    wrapper: Any = None
    wrapper_kwargs: dict[str, Any] | None = None
    if replay is not None:
        wrapper, wrapper_kwargs = ReplayFailures, {"probability": replay}
    # Workers import nothing themselves: the module prefix makes gym.make import the package.
    return make_vec_env(
        f"uav_nav_env:{env_id}", n_envs=n_envs, seed=seed, env_kwargs=env_kwargs,
        vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv,
        vec_env_kwargs={"start_method": "forkserver"} if n_envs > 1 else None,
        monitor_dir=None if monitor_dir is None else str(monitor_dir),
        monitor_kwargs={"info_keywords": ("is_success",)},
        wrapper_class=wrapper, wrapper_kwargs=wrapper_kwargs,
    )  # fmt: skip


@dataclasses.dataclass
class Recipe:
    """An env's entry of a hyperparameter file, checked: what builds the algorithm's model.

    Made by :func:`load_recipe`; :meth:`complete` fills in what only the env can say (the
    features extractor's window, the action noise's size), and :meth:`make` builds the model
    on a vector env, as ``train`` does.
    """

    env_id: str
    algo: str
    cls: Any
    """The SB3 algorithm class."""
    where: str
    """The file and entry, for messages."""
    zoo: dict[str, Any]
    """rl-zoo3's keys (``ZOO_KEYS``) of the entry."""
    hyper: dict[str, Any]
    """The algorithm's keyword arguments."""
    policy_kwargs: dict[str, Any]
    env_kwargs: dict[str, Any]
    file_steps: int
    file_envs: int
    graded: bool = False
    """The env has a difficulty (``set_difficulty``), so a curriculum can grade it."""

    def complete(self) -> None:
        """Probe the env once: the extractor's window shape and the action noise's size.

        Raises:
            ValueError: The env kwargs do not fit the env.
        """
        import gymnasium as gym
        import numpy as np

        from policies.sb3_features import VECTOR_KEYS, LearningFeatures, UavFeatures

        try:
            probe = gym.make(self.env_id, **self.env_kwargs)
        except TypeError as err:  # an unknown keyword
            raise ValueError(
                f"{self.where}: env_kwargs {self.env_kwargs} do not fit {self.env_id}: {err}"
            ) from None
        window_shape = tuple(probe.unwrapped.window_shape)  # type: ignore[attr-defined]
        n_actions = int(np.prod(probe.action_space.shape or (1,)))
        keys = set(probe.observation_space.spaces)  # type: ignore[attr-defined]
        self.graded = hasattr(probe.unwrapped, "set_difficulty")
        probe.close()
        # UavFeatures reads the baseline's raw blocks; the learning observation's features are
        # already at unit scale, and SB3's own extractor (each key flattened) takes them as is,
        # unless the map window is among them (LearningFeatures: a 3-D CNN for it).
        kwargs = self.policy_kwargs
        if {"local_map", *VECTOR_KEYS} <= keys:
            kwargs.setdefault("features_extractor_class", UavFeatures)
        elif "local_map" in keys:
            kwargs.setdefault("features_extractor_class", LearningFeatures)
        if kwargs.get("features_extractor_class") in (UavFeatures, LearningFeatures):
            kwargs.setdefault("features_extractor_kwargs", {"window_shape": window_shape})
        if self.zoo.get("noise_type") is not None:
            self.hyper["action_noise"] = _action_noise(
                self.zoo["noise_type"], self.zoo.get("noise_std"), n_actions
            )
        if self.algo == "td3" and "action_noise" not in self.hyper:
            from stable_baselines3.common.noise import NormalActionNoise

            self.hyper["action_noise"] = NormalActionNoise(
                mean=np.zeros(n_actions), sigma=np.full(n_actions, 0.1)
            )

    def make(self, env: Any, seed: int, **overrides: Any) -> Any:
        """The model on ``env`` (a vector env); ``overrides`` win over the file's keys."""
        return self.cls(
            self.zoo.get("policy", "MultiInputPolicy"), env, seed=seed,
            policy_kwargs=dict(self.policy_kwargs), **{"verbose": 0, **self.hyper, **overrides},
        )  # fmt: skip


def load_recipe(env_id: str, algo: str, config: Path | None = None) -> Recipe:
    """The env's entry of the algorithm's file, every key checked (see the module docstring).

    Raises:
        ValueError: An unknown env or algorithm, or anything wrong in the file, by name.
    """
    from stable_baselines3 import PPO, SAC, TD3

    from policies.sb3_features import UavFeatures

    if env_id not in ENVS:
        raise ValueError(f"unknown env {env_id!r}; choose from {sorted(ENVS)}")
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; choose from {list(ALGOS)}")
    hyper = load_hyperparams(algo, env_id, config)
    where = f"hyperparameter file {str(_config_path(algo, config))!r}, entry {env_id!r}"
    cls = {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]
    zoo = {k: hyper.pop(k) for k in ZOO_KEYS if k in hyper}
    try:
        _refuse_zoo_only(hyper)
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None
    if isinstance(hyper.get("train_freq"), list):
        # rl-zoo3 turns YAML's list ([8, "step"]) into the tuple SB3 takes; so does this.
        hyper["train_freq"] = tuple(hyper["train_freq"])
    check_hyperparams(cls, hyper, where)
    _check_policy(cls, zoo.get("policy", "MultiInputPolicy"), where)
    try:
        policy_kwargs = parse_policy_kwargs(zoo.get("policy_kwargs"))
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None
    for key, value in policy_kwargs.items():
        _refuse_non_finite(where, f"policy_kwargs.{key}", value)
    _check_policy_kwargs(cls, policy_kwargs, where, UavFeatures)
    _check_noise(zoo.get("noise_type"), zoo.get("noise_std"), where)
    # The file's counts are checked even where the arguments override them.
    file_steps = _count(where, "n_timesteps", zoo.get("n_timesteps", 100_000))
    file_envs = _count(where, "n_envs", zoo.get("n_envs", 1))
    env_kwargs = zoo.get("env_kwargs") or {}
    if not isinstance(env_kwargs, Mapping):
        raise ValueError(f"{where}: env_kwargs must be a mapping, got {env_kwargs!r}")
    return Recipe(
        env_id=env_id, algo=algo, cls=cls, where=where, zoo=zoo, hyper=hyper,
        policy_kwargs=policy_kwargs, env_kwargs=dict(env_kwargs), file_steps=file_steps,
        file_envs=file_envs,
    )  # fmt: skip


def replay_buffer_bytes(
    cls: Any, hyper: Mapping[str, Any], observation_space: Any, action_space: Any, n_envs: int
) -> int | None:
    """What an off-policy learner's replay buffer takes, bytes; ``None`` for one without.

    As SB3's ``ReplayBuffer`` and ``DictReplayBuffer`` lay it out: ``buffer_size`` transitions
    (``buffer_size // n_envs`` per env), each the observation (every key in its dtype) twice,
    the observation and the next one (once with ``optimize_memory_usage``), the action
    (float64 stored as float32) and the reward, done and timeout (float32 each).
    """
    import numpy as np

    params = inspect.signature(cls.__init__).parameters
    if "buffer_size" not in params:
        return None
    size = int(hyper.get("buffer_size", params["buffer_size"].default))
    spaces = getattr(observation_space, "spaces", None)
    parts = list(spaces.values()) if isinstance(spaces, Mapping) else [observation_space]
    observation = sum(int(np.prod(s.shape)) * np.dtype(s.dtype).itemsize for s in parts)
    action_dtype = np.dtype(action_space.dtype)
    if action_dtype == np.float64:
        action_dtype = np.dtype(np.float32)
    action = int(np.prod(action_space.shape or (1,))) * action_dtype.itemsize
    copies = 1 if hyper.get("optimize_memory_usage") else 2
    transitions = max(size // n_envs, 1) * n_envs
    return transitions * (copies * observation + action + 3 * 4)


def _check_replay_buffer(recipe: Recipe, probe: Any, n_envs: int) -> None:
    """Refuse a replay buffer larger than the memory this machine has available, by name.

    numpy would refuse the allocation with a raw ``MemoryError`` (or, where it succeeds
    lazily, the machine would swap or the process be killed once the buffer fills).
    """
    import psutil

    need = replay_buffer_bytes(
        recipe.cls, recipe.hyper, probe.observation_space, probe.action_space, n_envs
    )
    if need is None:
        return
    available = psutil.virtual_memory().available
    if need > available:
        size = recipe.hyper.get(
            "buffer_size", inspect.signature(recipe.cls.__init__).parameters["buffer_size"].default
        )
        raise ValueError(
            f"{recipe.where}: buffer_size {size} needs a replay buffer of about "
            f"{need / 2**30:.1f} GiB (each observation stored twice, the observation and the "
            f"next), more than the {available / 2**30:.1f} GiB this machine has available; give "
            "a smaller buffer_size or a smaller observation (e.g. env_kwargs learning_map: "
            "ranges in place of the local_map window)"
        )


def _check_model(
    recipe: Recipe, env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any],
    init_from: Path | str | None,
) -> None:  # fmt: skip
    """Make the recipe's model on ``n_envs`` plain envs (and start it from ``init_from``).

    An off-policy learner's replay buffer is estimated first and refused if it cannot fit in
    the memory available (see :func:`replay_buffer_bytes`).

    Raises:
        ValueError: SB3 refuses the recipe's hyperparameters (naming the file's entry), the
            replay buffer does not fit in memory, or ``init_from`` does not fit.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv

    probe = DummyVecEnv([lambda: gym.make(f"uav_nav_env:{env_id}", **env_kwargs)] * n_envs)
    try:
        _check_replay_buffer(recipe, probe, n_envs)
        try:
            model = recipe.make(probe, seed)
        except (AssertionError, TypeError, RuntimeError, ValueError) as err:
            raise ValueError(f"{recipe.where}: SB3 cannot build {recipe.algo}: {err}") from None
        except MemoryError as err:
            raise ValueError(
                f"{recipe.where}: SB3 cannot build {recipe.algo}: out of memory "
                f"({err or type(err).__name__}); give a smaller buffer_size or a smaller "
                "observation"
            ) from None
        if init_from is not None:
            init_from_model(model, init_from)
    finally:
        probe.close()


def init_from_model(model: Any, path: Path | str) -> None:
    """Start ``model`` from the policy of the saved model at ``path`` (behaviour cloning's).

    Every policy parameter is copied: the actor and, for PPO, the value net (which behaviour
    cloning may have warmed up on the demonstrations' returns) and the action's log-std. So is
    SAC's learned entropy coefficient (``log_ent_coef`` and its optimizer's state, which live
    outside the policy), where both models learn one: otherwise it would restart at the
    file's initial value.

    Raises:
        ValueError: ``path`` is no saved model of the same algorithm, or its policy does not
            fit (other observations, actions or network), naming what differs.
    """
    from experiments.episodes import _check_observations, check_policy_spec

    check_policy_spec(f"sb3:{path}")
    try:
        source = type(model).load(str(path), device="cpu")
    except Exception as err:  # any failure to load as this algorithm
        raise ValueError(
            f"--init-from {str(path)!r} is not a saved {type(model).__name__} model: {err}"
        ) from None
    _check_observations(source.observation_space, model.observation_space, str(path))
    have, want = source.policy.state_dict(), model.policy.state_dict()
    differ = sorted(
        k for k in set(have) | set(want)
        if k not in have or k not in want or have[k].shape != want[k].shape
    )  # fmt: skip
    if differ:
        raise ValueError(
            f"--init-from {str(path)!r}: its policy's parameters do not fit this recipe's "
            f"network ({', '.join(differ[:6])}{', ...' if len(differ) > 6 else ''}); clone "
            "with the same hyperparameter file"
        )
    model.policy.load_state_dict(have)
    learned = getattr(source, "log_ent_coef", None)
    if learned is not None and getattr(model, "log_ent_coef", None) is not None:
        import torch

        with torch.no_grad():
            model.log_ent_coef.copy_(learned.detach().reshape(model.log_ent_coef.shape))
        mine = getattr(model, "ent_coef_optimizer", None)
        theirs = getattr(source, "ent_coef_optimizer", None)
        if mine is not None and theirs is not None:
            mine.load_state_dict(theirs.state_dict())


def train(
    env_id: str, algo: str, timesteps: int | None, n_envs: int | None, seed: int, out: Path,
    config: Path | None = None, eval_freq: int = 10_000, eval_episodes: int = 5,
    progress: bool = True, max_minutes: float | None = None,
    clock: Callable[[], float] = time.perf_counter,
    curriculum: DifficultyCurriculum | None = None, init_from: Path | None = None,
    log_std: float | None = None, replay_failures: float | None = None,
) -> Path:  # fmt: skip
    """Train and save; returns the final model's path (see the module docstring).

    ``max_minutes`` stops the training at the first step after that much wall time (then
    saves as usual); ``train.json`` records the steps done and ``stopped_on_budget``. A run
    stopped so is not reproducible in length, only in what it did up to its stop. ``clock``
    (seconds) is what the budget is measured on. ``curriculum`` raises and lowers the
    training envs' difficulty by their success (envs with ``set_difficulty``); evaluations
    fly the env as configured, on the same ``eval_episodes`` validation layouts each time
    (seeds from ``VALIDATION_SEED``), so the best model is chosen on a stable figure.
    ``init_from`` starts from a saved model's policy (see :func:`init_from_model`), e.g.
    ``experiments.bc``'s, instead of a random one. ``log_std`` then sets every action
    dimension's log-std of a Gaussian policy (PPO's) to that value: a clone's log-std has
    settled at its imitation error, often too small for RL to explore from.
    ``replay_failures`` makes each training env fly the layouts of its failed episodes again
    with that probability per reset (``experiments.curriculum.ReplayFailures``).
    """
    import torch
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CallbackList,
        CheckpointCallback,
        EvalCallback,
    )

    # Everything the file and the arguments say is checked before any env is built.
    recipe = load_recipe(env_id, algo, config)
    steps = integer("timesteps", timesteps, 1) if timesteps is not None else recipe.file_steps
    n = integer("n_envs", n_envs, 1) if n_envs is not None else recipe.file_envs
    integer("seed", seed, 0, 2**32 - 1 - 10_000)  # the eval env's is seed + 10000
    integer("eval_freq", eval_freq, 1)
    integer("eval_episodes", eval_episodes, 1)
    if max_minutes is not None and not (is_real(max_minutes) and max_minutes > 0):
        raise ValueError(f"max_minutes must be positive, got {max_minutes!r}")
    if init_from is not None:
        from experiments.episodes import check_policy_spec

        try:
            check_policy_spec(f"sb3:{init_from}")
        except ValueError as err:
            raise ValueError(f"--init-from: {err}") from None
    if log_std is not None:
        if init_from is None:
            raise ValueError(
                "log_std resets a started policy's exploration: give it with init_from (a "
                "fresh policy's comes from the file's policy_kwargs log_std_init)"
            )
        if algo != "ppo":
            raise ValueError(
                f"log_std is for PPO's Gaussian policy; {algo}'s exploration is its own "
                "(SAC tunes its entropy)"
            )
        if not (is_real(log_std) and -20.0 <= log_std <= 2.0):
            raise ValueError(f"log_std must be a number in [-20, 2], got {log_std!r}")
    if replay_failures is not None and not (
        is_real(replay_failures) and 0.0 < replay_failures <= 1.0
    ):
        raise ValueError(
            f"replay_failures must be a probability in (0, 1], got {replay_failures!r}"
        )
    env_kwargs = recipe.env_kwargs
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out must be a directory, and {str(out)!r} is a file")
    torch.set_num_threads(1)  # deterministic, and no oversubscription beside the workers

    recipe.complete()
    if curriculum is not None and not recipe.graded:
        raise ValueError(f"{env_id} has no difficulty to raise: train it without a curriculum")
    hyper = recipe.hyper
    # A curriculum's first episodes fly its start: the envs are reset before it can set it.
    training_kwargs = env_kwargs if curriculum is None else {
        **env_kwargs, "difficulty": curriculum.start
    }  # fmt: skip
    if curriculum is not None:
        # The training envs are made here first, in this process: kwargs the difficulty
        # clashes with (a density, a case) are named, not a worker's traceback.
        try:
            gym.make(f"uav_nav_env:{env_id}", **training_kwargs).close()
        except (TypeError, ValueError) as err:
            raise ValueError(
                f"{recipe.where}: env_kwargs {env_kwargs} with --curriculum's difficulty "
                f"{curriculum.start} do not fit {env_id}: {err}"
            ) from None
    # The model is made once on plain envs (the training envs' kwargs) first: a
    # hyperparameter SB3 refuses, a replay buffer too large for the memory, or an
    # --init-from that does not fit, is named before anything is written (no empty output
    # folder; an existing run's monitor files would be emptied).
    _check_model(recipe, env_id, n, seed, training_kwargs, init_from)
    held = sorted(
        f.name for f in (out.iterdir() if out.is_dir() else ()) if f.name in RUN_FILES
        or (f.suffix == ".zip" and f.is_file())
    )  # fmt: skip
    if held:
        # Its best model, evaluations, checkpoints and monitor logs would mix with the new
        # run's: a best model the new run never beat would get the new run's card.
        raise ValueError(
            f"out {str(out)!r} holds a training run already ({', '.join(held)}): give a new "
            "folder, or remove that run first"
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"cannot make the output directory {str(out)!r}: {err}") from None

    env = _make_vec(env_id, n, seed, training_kwargs, out / "monitor", replay=replay_failures)
    interrupted = False
    validation = list(range(VALIDATION_SEED, VALIDATION_SEED + eval_episodes))
    eval_env = _make_vec(env_id, 1, None, env_kwargs, None, validation)
    try:
        model = recipe.make(env, seed, tensorboard_log=str(out / "tb"))
        if init_from is not None:
            init_from_model(model, init_from)
            if hasattr(model, "learning_starts"):
                # An off-policy learner acts at random until ``learning_starts``: a started
                # policy flies from the first step, and its transitions fill the buffer.
                model.learning_starts = 0
            if log_std is not None:
                with torch.no_grad():
                    model.policy.log_std.fill_(float(log_std))
        every = max(eval_freq // n, 1)

        def card(done: int, model_name: str, spent: bool, stopped: bool) -> str:
            """The run's record up to ``done`` steps, as ``train.json`` and a model's card."""
            wall = time.perf_counter() - t0
            record = {
                "env": env_id, "algo": algo, "timesteps": done, "requested_timesteps": steps,
                "n_envs": n, "seed": seed, "wall_s": wall, "steps_per_s": done / wall,
                "max_minutes": max_minutes, "stopped_on_budget": spent,
                "interrupted": stopped, "hyperparameters": {
                    k: list(v) if isinstance(v, tuple) else v for k, v in hyper.items()
                    if isinstance(v, int | float | str | bool) or k == "train_freq"
                }, "env_kwargs": env_kwargs, "model": model_name,
                "validation_seeds": validation,
                "init_from": None if init_from is None else str(init_from),
                "log_std": log_std, "replay_failures": replay_failures,
                "curriculum": None if curriculum is None else {
                    "start": curriculum.start, "step": curriculum.step,
                    "raise_at": curriculum.raise_at, "lower_at": curriculum.lower_at,
                    "window": curriculum.window, "history": list(graded_by[0].history),
                },
            }  # fmt: skip
            return json.dumps(record, indent=2) + "\n"

        class CardedCheckpoints(CheckpointCallback):
            """``CheckpointCallback`` that writes each checkpoint's card beside it."""

            def _on_step(self) -> bool:
                if self.n_calls % self.save_freq == 0:
                    super()._on_step()
                    saved = Path(self._checkpoint_path(extension="zip"))
                    text = card(int(self.num_timesteps), saved.name, False, False)
                    model_card_path(saved).write_text(text, encoding="utf-8")
                return True

        class CardNewBest(BaseCallback):
            """Writes the best model's card when the evaluation saves a new best model."""

            def _on_step(self) -> bool:
                best = out / "best" / "best_model.zip"
                text = card(int(self.num_timesteps), best.name, False, False)
                model_card_path(best).write_text(text, encoding="utf-8")
                return True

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
        graded_by = [] if curriculum is None else [curriculum_callback(curriculum)]
        callbacks = CallbackList([
            budget,
            *graded_by,
            EvalCallback(
                eval_env, n_eval_episodes=eval_episodes, eval_freq=every, deterministic=True,
                best_model_save_path=str(out / "best"), log_path=str(out / "eval"), verbose=0,
                callback_on_new_best=CardNewBest(),
            ),
            CardedCheckpoints(save_freq=every, save_path=str(out / "checkpoints"),
                              name_prefix=algo),
        ])  # fmt: skip
        t0 = time.perf_counter()
        with warnings.catch_warnings(), _sigterm_as_interrupt():
            # One eval env in-process beside subprocess workers is intended.
            warnings.filterwarnings("ignore", "Training and eval env are not of the same type")
            try:
                model.learn(total_timesteps=steps, callback=callbacks, progress_bar=progress)
            except KeyboardInterrupt:
                # Stopped by hand or by its surroundings (SIGINT, SIGTERM): saved and
                # recorded as at the end.
                interrupted = True
        path = out / f"{algo}_{env_id}.zip"
        model.save(path)
        # The record and the cards before the workers are closed: after an interrupt a
        # worker may be gone, and closing can then wait on it.
        text = card(int(model.num_timesteps), path.name, budget.spent, interrupted)
        (out / "train.json").write_text(text, encoding="utf-8")
        # Each saved model's card: the env it flies in, read back by the evaluator (the best
        # model's was written when it was saved, with the steps it had then).
        model_card_path(path).write_text(text, encoding="utf-8")
    finally:
        if interrupted:
            _stop_workers(env)
        else:
            env.close()
        eval_env.close()
    return path


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.train",
        description="Train a stable-baselines3 agent on a uav-nav-env env.",
    )
    parser.add_argument("--env", default=LATEST["UavRestrictedArea"], choices=sorted(ENVS))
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
    parser.add_argument("--curriculum", type=_curriculum, metavar="START[,STEP]",
                        help="raise the training envs' difficulty from START by STEP "
                        "(default 0.1) above 70%% success over 100 episodes, lower it "
                        "below 60%%")  # fmt: skip
    parser.add_argument("--init-from", type=Path, metavar="MODEL.zip",
                        help="start from this saved model's policy (e.g. uav-nav bc's), "
                        "built with the same hyperparameter file")  # fmt: skip
    parser.add_argument("--log-std", type=float, metavar="L",
                        help="with --init-from (PPO): set the policy's action log-std to L, "
                        "e.g. a fresh policy's -0.5, so a clone explores again")  # fmt: skip
    parser.add_argument("--replay-failures", type=float, metavar="P",
                        help="each training env flies its failed episodes' layouts again, "
                        "with probability P per reset")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _curriculum(text: str) -> DifficultyCurriculum:
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected START or START,STEP (numbers in [0, 1]), got {text!r}"
        ) from None
    if len(values) not in (1, 2):
        raise argparse.ArgumentTypeError(f"expected START or START,STEP, got {text!r}")
    try:
        return DifficultyCurriculum(start=values[0], step=values[1] if len(values) > 1 else 0.1)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Train; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    if args.seed < 0:
        parser.error(f"--seed must be an int >= 0, got {args.seed}")
    if args.max_minutes is not None and not args.max_minutes > 0:
        parser.error(f"--max-minutes must be a positive number of minutes, got {args.max_minutes}")
    check_output_dir(parser, "--out", args.out)
    for name in ("timesteps", "n_envs", "eval_freq", "eval_episodes"):
        check_count(parser, f"--{name.replace('_', '-')}", getattr(args, name))
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        parser.error("training needs the 'learn' extra: pip install -e '.[learn]'")
    try:
        t0 = time.perf_counter()
        path = train(
            args.env, args.algo, args.timesteps, args.n_envs, args.seed, args.out,
            args.config, args.eval_freq, args.eval_episodes, progress=not args.no_progress,
            max_minutes=args.max_minutes, curriculum=args.curriculum, init_from=args.init_from,
            log_std=args.log_std, replay_failures=args.replay_failures,
        )  # fmt: skip
    except ValueError as err:
        parser.error(str(err))
    print(f"saved {path} ({(time.perf_counter() - t0) / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
