"""Behaviour cloning: fit a stable-baselines3 policy to demonstrations (needs ``learn``).

``uav-nav bc --dataset DIR_OR_ID --env ID [--algo ppo] [--config FILE] [--epochs E]
[--batch-size B] [--lr LR] [--val-fraction F] [--value-epochs V] [--seed S] --out MODEL.zip``
(or ``python -m experiments.bc ...``):

* The model is the one ``experiments.train`` would build for the env from the same
  hyperparameter file (default ``experiments/hyperparams/<algo>_learning.yml``, the one
  ``experiments.demos`` reads its env kwargs from): the same policy class, network and env
  kwargs, so ``uav-nav train --init-from MODEL.zip`` fine-tunes it with RL. The dataset
  (``experiments.demos``' Minari dataset: a directory or an id) must hold that env's
  observations and actions; the keys and shapes are checked, and the recorded env kwargs
  against the file's.
* The fit is supervised, on the dataset's (observation, action) pairs, with Adam on
  minibatches; whole episodes are held out for validation (``--val-fraction``), so the
  validation loss measures states of layouts the fit never saw. The policy of the epoch with
  the lowest validation loss is kept (``--keep best``, the default; ``last`` keeps the last).
* PPO's policy is a diagonal Gaussian whose log-std is a free parameter: the loss is the
  actions' negative log-likelihood under the policy's distribution (maximum likelihood). Its
  mean is then the least-squares fit of the actions (the loss is the squared error over the
  variance, plus the log-std), and the log-std settles at the residual's scale, so the
  policy's exploration when RL starts from it matches how well it imitates. SAC's actor
  squashes its Gaussian through tanh, and the baseline's actions sit on the bounds (+-1) for
  much of a flight, where the squashed likelihood is unbounded; its deterministic action
  (and TD3's) is fitted by mean squared error instead, its log-std left to SAC's entropy
  tuning.
* PPO's value net starts untrained otherwise; ``--value-epochs`` (default: ``--epochs``) fit
  it, alone, to the demonstrations' discounted returns at the file's gamma (the baseline's
  values, a start for the fine-tuning's critic). The actor is not touched by that fit.
* The model is saved as an SB3 zip (``uav-nav evaluate --policy sb3:MODEL.zip`` loads it)
  with its card ``MODEL.json`` (the env kwargs the evaluator flies it in, the dataset, the
  loss history and the action errors); its directory is made if missing, and a model or card
  already there is refused, never overwritten. The same arguments fit the same weights.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments._args import check_count, check_output_file
from experiments.episodes import model_card_path
from uav_nav_env.envs.registration import ENVS

__all__ = ["BCResult", "behaviour_clone", "demo_arrays", "main"]

KEEP = ("best", "last")
"""Which epoch's policy the fit keeps: the lowest validation loss's, or the last."""
IGNORED_KWARGS = ("max_episode_steps",)
"""Env kwargs that may differ between the recording and the file (not the spaces or the
policy's task)."""


@dataclass
class BCResult:
    """What a fit did."""

    path: Path
    loss: str
    """``"nll"`` (PPO: the actions' negative log-likelihood) or ``"mse"`` (SAC, TD3)."""
    history: list[dict[str, float]] = field(default_factory=list)
    """Per epoch (0: before the fit): the mean train and validation loss."""
    kept_epoch: int = 0
    """The epoch whose policy was kept (``keep``)."""
    value_history: list[dict[str, float]] = field(default_factory=list)
    """Per value epoch (PPO): the value net's mean squared error, train and validation."""
    action_mae_start: float = math.nan
    """Mean absolute error of the deterministic action on the training pairs, before the fit."""
    action_mae_train: float = math.nan
    """Mean absolute error of the deterministic action on the training pairs."""
    action_mae_val: float = math.nan
    card: dict[str, Any] = field(default_factory=dict)


def demo_arrays(
    dataset: Any, keys: list[str], gamma: float = 0.99
) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray]:
    """The dataset's (observation, action) pairs, flat: ``(obs, actions, episode, returns)``.

    ``obs[k][i]`` is the observation the action ``actions[i]`` was taken on (each episode's
    last observation has no action and is dropped); ``episode[i]`` is its episode's index and
    ``returns[i]`` the discounted return from there (``gamma``).
    """
    obs: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    actions, episode, returns = [], [], []
    for i, ep in enumerate(dataset.iterate_episodes()):
        n = len(ep.actions)
        for k in keys:
            obs[k].append(np.asarray(ep.observations[k][:n], dtype=np.float32))
        actions.append(np.asarray(ep.actions, dtype=np.float32))
        episode.append(np.full(n, i))
        g, ret = 0.0, np.empty(n, dtype=np.float32)
        for t in range(n - 1, -1, -1):
            g = float(ep.rewards[t]) + gamma * g
            ret[t] = g
        returns.append(ret)
    return (
        {k: np.concatenate(v) for k, v in obs.items()},
        np.concatenate(actions),
        np.concatenate(episode),
        np.concatenate(returns),
    )


def _check_dataset(dataset: Any, env_id: str, env: Any, env_kwargs: Mapping[str, Any],
                   source: str) -> None:  # fmt: skip
    """The dataset holds this env's observations and actions, recorded with these kwargs."""
    from experiments.episodes import _shapes

    want, have = _shapes(env.observation_space), _shapes(dataset.observation_space)
    if want != have:
        differ = (
            [f"it lacks {k}" for k in sorted(set(want) - set(have))]
            + [f"it has {k}, which the env does not" for k in sorted(set(have) - set(want))]
            + [f"{k} is {have[k]} there, {want[k]} in the env"
               for k in sorted(set(want) & set(have)) if want[k] != have[k]]
        )  # fmt: skip
        raise ValueError(
            f"the dataset at {source!r} holds other observations than {env_id} gives with the "
            f"hyperparameter file's env kwargs ({'; '.join(differ)}): record it with "
            "uav-nav demos and the same file"
        )
    if tuple(dataset.action_space.shape or ()) != tuple(env.action_space.shape or ()):
        raise ValueError(
            f"the dataset at {source!r} has actions of shape {dataset.action_space.shape}, "
            f"{env_id}'s are {env.action_space.shape}"
        )
    recording = dataset.storage.metadata.get("recording")
    if not isinstance(recording, Mapping):
        return
    if recording.get("env_id") != env_id:
        raise ValueError(
            f"the dataset at {source!r} was recorded in {recording.get('env_id')!r}, not {env_id!r}"
        )
    recorded = {k: v for k, v in dict(recording.get("env_kwargs") or {}).items()
                if k not in IGNORED_KWARGS}  # fmt: skip
    wanted = {k: v for k, v in env_kwargs.items() if k not in IGNORED_KWARGS}
    differ = sorted(k for k in set(recorded) | set(wanted) if recorded.get(k) != wanted.get(k))
    if differ:
        raise ValueError(
            f"the dataset at {source!r} was recorded with other env kwargs than the "
            f"hyperparameter file's: {', '.join(differ)} differ (recorded "
            f"{ {k: recorded.get(k) for k in differ} }, the file's "
            f"{ {k: wanted.get(k) for k in differ} })"
        )


def behaviour_clone(
    dataset: str | Path, env_id: str, out: Path, *, algo: str = "ppo",
    config: Path | None = None, epochs: int = 50, batch_size: int = 256, lr: float = 1e-3,
    val_fraction: float = 0.1, value_epochs: int | None = None, seed: int = 0,
    keep: str = "best", progress: bool = False,
) -> BCResult:  # fmt: skip
    """Fit the recipe's policy to the dataset and save it (see the module docstring).

    ``out``'s directory is made if it is missing; an ``out`` (or its card) that exists is
    refused, not overwritten.

    Raises:
        ValueError: An unknown env or algo, a bad count or fraction, an ``out`` or card that
            exists, a dataset that cannot be found, holds no episodes or does not fit the env,
            or anything wrong in the hyperparameter file.
    """
    import gymnasium as gym
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    from experiments.demos import load_demos
    from experiments.train import HYPERPARAMS, load_recipe
    from uav_nav_env._validate import integer, number_in

    if env_id not in ENVS:
        raise ValueError(f"unknown env {env_id!r}; choose from {sorted(ENVS)}")
    epochs = integer("epochs", epochs, 1)
    batch_size = integer("batch_size", batch_size, 1)
    lr = number_in("lr", lr, 0.0, 1.0, open_lo=True)
    val_fraction = number_in("val_fraction", val_fraction, 0.0, 0.9)
    value_epochs = epochs if value_epochs is None else integer("value_epochs", value_epochs, 0)
    seed = integer("seed", seed, 0, 2**32 - 1)
    if keep not in KEEP:
        raise ValueError(f"keep must be one of {list(KEEP)}, got {keep!r}")
    existing = _existing_output(out)
    if existing is not None:
        raise ValueError(f"out {str(out)!r}: {existing}")
    config = config if config is not None else HYPERPARAMS / f"{algo}_learning.yml"
    recipe = load_recipe(env_id, algo, config)
    recipe.complete()
    data = load_demos(dataset)
    if data.total_episodes == 0:
        raise ValueError(
            f"the dataset at {str(dataset)!r} ({data.spec.dataset_id}) holds no episodes: "
            "record it again with uav-nav demos"
        )
    probe = gym.make(env_id, **recipe.env_kwargs)
    try:
        _check_dataset(data, env_id, probe, recipe.env_kwargs, str(dataset))
    finally:
        probe.close()

    torch.set_num_threads(1)
    torch.manual_seed(seed)
    t0 = time.perf_counter()
    env = DummyVecEnv([lambda: gym.make(env_id, **recipe.env_kwargs)])
    try:
        # No replay buffer is needed to clone (SAC's would hold a million observations).
        small = {"buffer_size": 1} if algo in ("sac", "td3") else {}
        model = recipe.make(env, seed, device="cpu", **small)
    finally:
        env.close()
    policy = model.policy
    policy.set_training_mode(True)
    keys = list(model.observation_space.spaces)
    gamma = float(recipe.hyper.get("gamma", 0.99))
    obs, actions, episode, returns = demo_arrays(data, keys, gamma)
    n_episodes = int(episode.max()) + 1
    rng = np.random.default_rng(seed)
    n_val = round(val_fraction * n_episodes) if n_episodes > 1 else 0
    n_val = min(max(n_val, 1 if val_fraction > 0 and n_episodes > 1 else 0), n_episodes - 1)
    held = rng.permutation(n_episodes)[:n_val]
    val_mask = np.isin(episode, held)
    train_idx, val_idx = np.flatnonzero(~val_mask), np.flatnonzero(val_mask)

    def batch(idx: np.ndarray) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        return (
            {k: torch.as_tensor(v[idx]) for k, v in obs.items()},
            torch.as_tensor(actions[idx]),
        )

    if algo == "ppo":
        loss_name = "nll"

        def loss_of(o: dict[str, torch.Tensor], a: torch.Tensor) -> torch.Tensor:
            return -policy.get_distribution(o).log_prob(a).mean()

        def act(o: dict[str, torch.Tensor]) -> torch.Tensor:
            return policy.get_distribution(o).mode()

        params = list(policy.parameters())
    else:
        loss_name = "mse"
        actor = policy.actor

        def loss_of(o: dict[str, torch.Tensor], a: torch.Tensor) -> torch.Tensor:
            return torch.mean((act(o) - a) ** 2)

        def act(o: dict[str, torch.Tensor]) -> torch.Tensor:
            return actor(o, deterministic=True) if algo == "sac" else actor(o)

        params = list(actor.parameters())
    optimizer = torch.optim.Adam(params, lr=lr)
    generator = torch.Generator().manual_seed(seed)

    def mean_loss(idx: np.ndarray, fn: Any) -> float:
        if len(idx) == 0:
            return math.nan
        with torch.no_grad():
            total = sum(
                float(fn(*batch(idx[i : i + 4096]))) * len(idx[i : i + 4096])
                for i in range(0, len(idx), 4096)
            )
        return total / len(idx)

    def mae(idx: np.ndarray) -> float:
        def err(o: dict[str, torch.Tensor], a: torch.Tensor) -> torch.Tensor:
            return torch.mean(torch.abs(torch.clamp(act(o), -1.0, 1.0) - a))

        return mean_loss(idx, err)

    mae_start = mae(train_idx)
    history = [{"epoch": 0, "train": mean_loss(train_idx, loss_of),
                "val": mean_loss(val_idx, loss_of)}]  # fmt: skip
    best = (history[0]["val"], 0, copy.deepcopy(policy.state_dict()))
    for epoch in range(1, epochs + 1):
        order = train_idx[torch.randperm(len(train_idx), generator=generator).numpy()]
        total = 0.0
        for i in range(0, len(order), batch_size):
            idx = order[i : i + batch_size]
            loss = loss_of(*batch(idx))
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += float(loss.detach()) * len(idx)
        history.append({"epoch": epoch, "train": total / len(order),
                        "val": mean_loss(val_idx, loss_of)})  # fmt: skip
        if keep == "best" and history[-1]["val"] < best[0]:
            best = (history[-1]["val"], epoch, copy.deepcopy(policy.state_dict()))
        if progress:
            print(f"epoch {epoch}: train {history[-1]['train']:.4f}, "
                  f"val {history[-1]['val']:.4f}", flush=True)  # fmt: skip
    kept = epochs
    if keep == "best" and len(val_idx) > 0:
        kept = best[1]
        policy.load_state_dict(best[2])
    if algo == "td3":
        policy.actor_target.load_state_dict(policy.actor.state_dict())

    value_history: list[dict[str, float]] = []
    if algo == "ppo" and value_epochs > 0:
        value_history = _fit_values(
            policy, obs, returns, train_idx, val_idx, value_epochs, batch_size, lr, generator
        )

    policy.set_training_mode(False)
    result = BCResult(path=Path(out), loss=loss_name, history=history,
                      kept_epoch=kept, value_history=value_history, action_mae_start=mae_start,
                      action_mae_train=mae(train_idx), action_mae_val=mae(val_idx))  # fmt: skip
    out = Path(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"cannot make the directory of out {str(out)!r}: {err}") from None
    model.save(out)
    recording = data.storage.metadata.get("recording") or {}
    result.card = {
        "env": env_id, "algo": algo, "timesteps": 0, "env_kwargs": recipe.env_kwargs,
        "model": out.name, "seed": seed,
        "hyperparameters": {k: v for k, v in recipe.hyper.items()
                            if isinstance(v, int | float | str | bool)},
        "behaviour_cloning": {
            "dataset": data.spec.dataset_id, "dataset_source": str(dataset),
            "dataset_episodes": n_episodes, "train_episodes": n_episodes - n_val,
            "val_episodes": n_val, "train_pairs": len(train_idx), "val_pairs": len(val_idx),
            "recorded_seeds": recording.get("seeds"),
            "successes_only": recording.get("successes_only"), "loss": loss_name,
            "epochs": epochs, "keep": keep, "kept_epoch": kept, "batch_size": batch_size,
            "lr": lr, "val_fraction": val_fraction,
            "value_epochs": value_epochs if algo == "ppo" else 0, "gamma": gamma,
            "history": history, "value_history": value_history,
            "action_mae_start": mae_start, "action_mae_train": result.action_mae_train,
            "action_mae_val": result.action_mae_val,
            "wall_s": time.perf_counter() - t0,
        },
    }  # fmt: skip
    text = json.dumps(result.card, indent=2, default=float) + "\n"
    model_card_path(out).write_text(text, encoding="utf-8")
    return result


def _existing_output(out: str | Path) -> str | None:
    """Why ``out`` may not be written (the model or its card exists already), or ``None``."""
    model, card = Path(out), model_card_path(out)
    has_model, has_card = (p.exists() or p.is_symlink() for p in (model, card))
    if not (has_model or has_card):
        return None
    what = (
        f"the model and its card {str(card)!r} exist" if has_model and has_card
        else "the model exists" if has_model else f"its card {str(card)!r} exists"
    )  # fmt: skip
    them = "them" if has_model and has_card else "it"
    return f"{what} already: give a new name, or remove {them} first"


def _fit_values(
    policy: Any, obs: dict[str, np.ndarray], returns: np.ndarray, train_idx: np.ndarray,
    val_idx: np.ndarray, epochs: int, batch_size: int, lr: float, generator: Any,
) -> list[dict[str, float]]:  # fmt: skip
    """Fit PPO's value net alone (its own layers, not the actor's) to the returns."""
    import torch

    params = [*policy.mlp_extractor.value_net.parameters(), *policy.value_net.parameters()]
    if not policy.share_features_extractor:
        params += list(policy.vf_features_extractor.parameters())
    optimizer = torch.optim.Adam(params, lr=lr)
    target = torch.as_tensor(returns)

    def loss_of(idx: np.ndarray) -> torch.Tensor:
        o = {k: torch.as_tensor(v[idx]) for k, v in obs.items()}
        return torch.mean((policy.predict_values(o).flatten() - target[idx]) ** 2)

    def mean(idx: np.ndarray) -> float:
        if len(idx) == 0:
            return math.nan
        with torch.no_grad():
            return sum(float(loss_of(idx[i : i + 4096])) * len(idx[i : i + 4096])
                       for i in range(0, len(idx), 4096)) / len(idx)  # fmt: skip

    history = [{"epoch": 0, "train": mean(train_idx), "val": mean(val_idx)}]
    for epoch in range(1, epochs + 1):
        order = train_idx[torch.randperm(len(train_idx), generator=generator).numpy()]
        for i in range(0, len(order), batch_size):
            loss = loss_of(order[i : i + batch_size])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        history.append({"epoch": epoch, "train": mean(train_idx), "val": mean(val_idx)})
    return history


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.bc",
        description="Behaviour cloning: fit an SB3 policy to a demonstrations dataset.",
    )
    parser.add_argument("--dataset", required=True, metavar="DIR_OR_ID",
                        help="a Minari dataset: uav-nav demos' --out, its directory, or its id "
                        "(under MINARI_DATASETS_PATH)")  # fmt: skip
    parser.add_argument("--env", required=True, choices=sorted(ENVS))
    parser.add_argument("--algo", default="ppo", choices=("ppo", "sac", "td3"))
    parser.add_argument("--config", type=Path, metavar="FILE",
                        help="hyperparameter YAML (default: <algo>_learning.yml)")  # fmt: skip
    parser.add_argument("--epochs", type=int, default=50)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--lr", type=float, default=1e-3)
    parser.add_argument("--val-fraction", type=float, default=0.1,
                        help="share of the episodes held out (default 0.1)")  # fmt: skip
    parser.add_argument("--value-epochs", type=int, metavar="V",
                        help="PPO: epochs of the value fit (default: --epochs)")  # fmt: skip
    parser.add_argument("--keep", choices=KEEP, default="best",
                        help="keep the epoch of the lowest validation loss (default) or the "
                        "last")  # fmt: skip
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True, metavar="MODEL.zip",
                        help="where the model goes (its card beside it, MODEL.json); its "
                        "directory is made if missing, an existing model is not "
                        "overwritten")  # fmt: skip
    parser.add_argument("--progress", action="store_true", help="print each epoch's losses")
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Clone; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    for name in ("epochs", "batch_size"):
        check_count(parser, f"--{name.replace('_', '-')}", getattr(args, name))
    if args.value_epochs is not None and args.value_epochs < 0:
        parser.error(f"--value-epochs must be an int >= 0, got {args.value_epochs}")
    if args.value_epochs and args.algo != "ppo":
        parser.error(f"--value-epochs fits PPO's value head; --algo {args.algo} has none")
    if args.seed < 0:
        parser.error(f"--seed must be an int >= 0, got {args.seed}")
    if not (math.isfinite(args.lr) and args.lr > 0):
        parser.error(f"--lr must be a positive number, got {args.lr}")
    if not 0 <= args.val_fraction <= 0.9:
        parser.error(f"--val-fraction must be in [0, 0.9], got {args.val_fraction}")
    if args.out.suffix != ".zip":
        parser.error(f"--out {str(args.out)!r} must name a .zip file (SB3 saves one)")
    check_output_file(parser, "--out", args.out, make_parent=True)
    existing = _existing_output(args.out)
    if existing is not None:
        parser.error(f"--out {str(args.out)!r}: {existing}")
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        parser.error("behaviour cloning needs the 'learn' extra: pip install -e '.[learn]'")
    try:
        result = behaviour_clone(
            args.dataset, args.env, args.out, algo=args.algo, config=args.config,
            epochs=args.epochs, batch_size=args.batch_size, lr=args.lr,
            val_fraction=args.val_fraction, value_epochs=args.value_epochs, seed=args.seed,
            keep=args.keep, progress=args.progress,
        )  # fmt: skip
    except ValueError as err:
        parser.error(str(err))
    first, last = result.history[0], result.history[result.kept_epoch]
    print(
        f"saved {result.path}, epoch {result.kept_epoch} ({result.loss} loss: train "
        f"{first['train']:.4f} -> {last['train']:.4f}, validation {first['val']:.4f} -> "
        f"{last['val']:.4f}; action "
        f"error {result.action_mae_train:.4f} train, {result.action_mae_val:.4f} validation)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
