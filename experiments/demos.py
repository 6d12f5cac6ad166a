"""Record the rule-based baseline's episodes as a Minari dataset, in a learning agent's env.

``uav-nav demos --env ID --episodes N --out DIR [--seed-start S] [--algo ppo] [--config FILE]
[--set env_kwargs.NAME=VALUE ...] [--successes-only] [--dataset-id ID]`` (or ``python -m
experiments.demos ...``; needs the ``learn`` extra, which brings Minari):

* The demonstrations are for pretraining a learning agent, so they are recorded in the env the
  agent learns in: the ``env_kwargs`` of the algorithm's learning hyperparameter entry
  (``experiments/hyperparams/<algo>_learning.yml``, or ``--config``; ``--set`` on top), e.g.
  the learning observation, velocity actions in the task frame and a fixed heading. The
  baseline reads the raw blocks (``state``, ``target``, ``zones``, ...), so the env flies with
  ``observation="both"`` and the dataset keeps only the keys of the learner's observation; the
  two share every value, so the stored observations are exactly what the learner's env gives.
  The baseline acts in the learner's action space (``CognitionPolicy.for_env`` reads the
  env's ``action_mode``, ``action_frame`` and ``max_speed``: in velocity mode its waypoint
  step becomes a velocity by a P-law clipped to ``max_speed``).
* Episode ``k`` flies seed ``S + k`` in an env of its own with a baseline seeded ``S + k``, as
  ``uav-nav evaluate --seeds N --seed-start S`` flies them, so the same arguments record the
  same arrays and the evaluator's figures describe the dataset. All episodes are kept;
  ``--successes-only`` keeps only those that reach the target and flies further seeds until N
  are kept (at most ``2 N + 10`` seeds). Every seed flown must fit in an int64 (Minari's), so
  ``S`` is bounded up front; a write that fails leaves no half-written dataset behind.
* The dataset is Minari's (HDF5): per episode ``observations`` (a dict of the learner's keys,
  one more than the steps), ``actions``, ``rewards``, ``terminations``, ``truncations`` and
  ``infos`` (``INFO_KEYS``, at the reset and after each step), with the episode's seed. Its id
  is ``uav-nav/<env id>/baseline-v0`` (``baseline-successes-v0`` with ``--successes-only``);
  its metadata names the algorithm, the author, the learner's env spec (so
  ``dataset.recover_environment()`` makes the learner's env) and, under ``recording``, the
  env kwargs, the seeds and the outcome. It is written under ``DIR`` (Minari's datasets root
  for the call: nothing goes to ``~/.minari``); load it with ``MINARI_DATASETS_PATH=DIR`` and
  ``minari.load_dataset(id)``, or with :func:`load_demos` (``DIR``, the dataset's directory
  or its id).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import shutil
import time
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments._args import check_count, check_output_dir, name_value, nested_settings
from uav_nav_env.envs.registration import ENVS

__all__ = [
    "INFO_KEYS",
    "DemoRecord",
    "datasets_root",
    "default_dataset_id",
    "learner_env_kwargs",
    "load_demos",
    "main",
    "record_demos",
]

INFO_KEYS = ("is_success", "collision", "intrusion", "out_of_arena", "crash",
             "distance_to_target", "zone_distance", "sim_time", "tilt", "position")  # fmt: skip
"""The ``info`` entries a dataset keeps (every env has them, at the reset and at each step)."""
NAMESPACE = "uav-nav"
ALGORITHM = "CognitionPolicy (the paper's rule-based baseline, policies.cognition)"
AUTHOR = "uav-nav-env developers"
MAX_SEED = 2**63 - 1
"""The largest seed an episode may fly: Minari stores each episode's seed as an int64."""


def seed_limit(episodes: int, successes_only: bool = False) -> int:
    """How many seeds a recording of ``episodes`` may fly (``2 N + 10`` for successes only)."""
    return 2 * episodes + 10 if successes_only else episodes


def max_seed_start(episodes: int, successes_only: bool = False) -> int:
    """The largest ``seed_start`` whose seeds all fit (see ``MAX_SEED``)."""
    return MAX_SEED - (seed_limit(episodes, successes_only) - 1)


def learner_env_kwargs(
    env_id: str, algo: str = "ppo", config: Path | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> dict[str, Any]:  # fmt: skip
    """The learner's env kwargs: the ``env_kwargs`` of the algorithm's learning entry.

    ``config`` defaults to ``experiments/hyperparams/<algo>_learning.yml``; ``overrides`` go
    on top.

    Raises:
        ValueError: The file is missing or has no entry for ``env_id`` (naming both), or its
            ``env_kwargs`` is not a mapping.
    """
    from experiments.train import HYPERPARAMS, load_hyperparams

    path = config if config is not None else HYPERPARAMS / f"{algo}_learning.yml"
    kwargs = load_hyperparams(algo, env_id, path).get("env_kwargs") or {}
    if not isinstance(kwargs, Mapping):
        raise ValueError(
            f"hyperparameter file {str(path)!r}, entry {env_id!r}: env_kwargs must be a mapping, "
            f"got {kwargs!r}"
        )
    return {**kwargs, **dict(overrides or {})}


def default_dataset_id(env_id: str, successes_only: bool = False) -> str:
    """``uav-nav/<env id>/baseline-v0`` (``baseline-successes-v0`` for successes only)."""
    return f"{NAMESPACE}/{env_id}/baseline{'-successes' if successes_only else ''}-v0"


@contextlib.contextmanager
def datasets_root(root: Path | str) -> Iterator[Path]:
    """Minari's datasets root (``MINARI_DATASETS_PATH``) set to ``root`` for the block."""
    before = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(Path(root).resolve())
    try:
        yield Path(root)
    finally:
        if before is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = before


@dataclass
class DemoRecord:
    """What a recording did."""

    dataset_id: str
    path: Path
    episodes: int
    steps: int
    seeds: list[int]
    skipped: list[int] = field(default_factory=list)
    """Seeds flown and left out (failures, with ``successes_only``)."""
    successes: int = 0
    wall_s: float = 0.0


def _import_minari() -> Any:
    try:
        import minari
    except ImportError as err:
        raise ValueError(
            "demonstrations need Minari (the 'learn' extra): pip install -e '.[learn]'"
        ) from err
    return minari


def _episode(
    env_id: str, fly_kwargs: Mapping[str, Any], keys: Sequence[str], seed: int,
    policy_kwargs: Mapping[str, Any],
) -> tuple[Any, bool]:  # fmt: skip
    """Fly one baseline episode; returns its Minari episode buffer and whether it succeeded."""
    import gymnasium as gym
    from minari.data_collector import EpisodeBuffer

    from policies import CognitionPolicy

    env = gym.make(env_id, **fly_kwargs)
    try:
        policy = CognitionPolicy.for_env(env, seed=seed, **policy_kwargs)
        obs, info = env.reset(seed=seed)
        observations = {k: [obs[k]] for k in keys}
        infos: dict[str, list[Any]] = {k: [info[k]] for k in INFO_KEYS}
        actions, rewards, terminations, truncations = [], [], [], []
        terminated = truncated = False
        start = True
        while not (terminated or truncated):
            action, _ = policy.predict(obs, episode_start=np.array([start]))
            start = False
            obs, reward, terminated, truncated, info = env.step(action)
            for k in keys:
                observations[k].append(obs[k])
            for k in INFO_KEYS:
                infos[k].append(info[k])
            actions.append(np.asarray(action, dtype=np.float32))
            rewards.append(float(reward))
            terminations.append(bool(terminated))
            truncations.append(bool(truncated))
    finally:
        env.close()
    buffer = EpisodeBuffer(
        seed=seed,
        observations={k: np.stack(v) for k, v in observations.items()},
        actions=np.stack(actions),
        rewards=rewards,
        terminations=terminations,
        truncations=truncations,
        infos={k: np.asarray(v) for k, v in infos.items()},
    )
    return buffer, bool(info["is_success"])


def record_demos(
    env_id: str, episodes: int, out: Path, *, seed_start: int = 0, algo: str = "ppo",
    config: Path | None = None, env_kwargs: Mapping[str, Any] | None = None,
    policy_kwargs: Mapping[str, Any] | None = None, successes_only: bool = False,
    dataset_id: str | None = None, progress: bool = False,
) -> DemoRecord:  # fmt: skip
    """Record the baseline's episodes in the learner's env as a Minari dataset under ``out``.

    ``env_kwargs`` go on top of the learner's (see :func:`learner_env_kwargs`);
    ``policy_kwargs`` go to ``CognitionPolicy.for_env``. See the module docstring.

    Raises:
        ValueError: An unknown env, a count or seed out of range, a bad dataset id or one that
            exists under ``out``, env kwargs that do not fit the env, an observation without
            the raw blocks the baseline reads, or too few successes.
    """
    import gymnasium as gym

    from uav_nav_env._validate import integer

    minari = _import_minari()
    from minari.dataset.minari_dataset import parse_dataset_id

    if env_id not in ENVS:
        raise ValueError(f"unknown env {env_id!r}; choose from {sorted(ENVS)}")
    episodes = integer("episodes", episodes, 1)
    # Every seed flown is stored as an int64: a larger one fails only at the write.
    seed_start = integer("seed_start", seed_start, 0, max_seed_start(episodes, successes_only))
    kwargs = learner_env_kwargs(env_id, algo, config, env_kwargs)
    dataset_id = dataset_id or default_dataset_id(env_id, successes_only)
    try:
        parse_dataset_id(dataset_id)
    except (ValueError, TypeError):  # Minari raises TypeError for an id without a version
        raise ValueError(
            f"dataset id {dataset_id!r} is not (namespace/)name-vN, e.g. "
            f"{default_dataset_id(env_id)!r}"
        ) from None
    out = Path(out)
    if (out / dataset_id).exists():
        raise ValueError(f"a dataset {dataset_id!r} exists under {str(out)!r} already")
    try:
        learner = gym.make(env_id, **kwargs)
    except TypeError as err:  # an unknown keyword
        raise ValueError(f"env_kwargs {kwargs} do not fit {env_id}: {err}") from None
    except RuntimeError as err:  # e.g. render_mode="human" without a display
        raise ValueError(f"{env_id}: {err}") from None
    try:
        spec = learner.spec
        observation_space, action_space = learner.observation_space, learner.action_space
        keys = list(observation_space.spaces)  # type: ignore[attr-defined]
        mode = learner.unwrapped.observation_mode  # type: ignore[attr-defined]
    finally:
        learner.close()
    # The baseline reads the raw blocks: a learning observation flies as "both".
    fly_kwargs = {**kwargs, "observation": "both"} if mode == "learning" else dict(kwargs)
    seeds: list[int] = []
    skipped: list[int] = []
    buffers: list[Any] = []
    successes, steps = 0, 0
    limit = seed_limit(episodes, successes_only)
    t0 = time.perf_counter()
    for seed in range(seed_start, seed_start + limit):
        if len(buffers) == episodes:
            break
        buffer, success = _episode(env_id, fly_kwargs, keys, seed, dict(policy_kwargs or {}))
        successes += success
        if successes_only and not success:
            skipped.append(seed)
            continue
        buffers.append(dataclasses.replace(buffer, id=len(buffers)))  # Minari's sequential ids
        seeds.append(seed)
        steps += len(buffer.rewards)
        if progress:
            print(f"seed {seed}: {'success' if success else 'failure'}, "
                  f"{len(buffer.rewards)} steps", flush=True)  # fmt: skip
    if len(buffers) < episodes:
        raise ValueError(
            f"only {len(buffers)} of {limit} episodes (seeds {seed_start}-"
            f"{seed_start + limit - 1}) reached the target; {episodes} were asked"
        )
    recording = {
        "env_id": env_id, "env_kwargs": kwargs, "flown_observation": fly_kwargs.get(
            "observation", "baseline"), "algo": algo, "policy_kwargs": dict(policy_kwargs or {}),
        "seed_start": seed_start, "seeds": seeds, "successes_only": successes_only,
        "skipped_seeds": skipped, "successes": int(successes),
        "flown": len(seeds) + len(skipped),
    }  # fmt: skip
    description = (
        f"The rule-based baseline (CognitionPolicy) flying {env_id} in a learning agent's "
        f"configuration (env kwargs {kwargs}), seeds from {seed_start}; the observations are "
        f"the learner's keys {keys}, the actions the learner's ({mode} observation, "
        f"{kwargs.get('action_mode', 'waypoint')} actions). "
        + ("Successful episodes only." if successes_only else "Every episode flown.")
    )
    # What the write makes: removed again if it fails, so that a half-written dataset (no
    # episodes) neither blocks a rerun nor loads as one.
    made = _first_missing(out / dataset_id)
    try:
        with datasets_root(out), warnings.catch_warnings():
            # No code permalink or e-mail is recorded (the recording block names the code's
            # settings); the learner's env is the evaluation env.
            warnings.filterwarnings("ignore", "`code_permalink` is set to None")
            warnings.filterwarnings("ignore", "`author_email` is set to None")
            dataset = minari.create_dataset_from_buffers(
                dataset_id, buffers, env=spec, eval_env=spec, algorithm_name=ALGORITHM,
                author=AUTHOR, description=description, observation_space=observation_space,
                action_space=action_space, data_format="hdf5", jpeg_encoding=False,
                requirements=["uav-nav-env"],
            )  # fmt: skip
            dataset.storage.update_metadata({"recording": recording})
    except BaseException:
        if made is not None:
            shutil.rmtree(made, ignore_errors=True)
        raise
    return DemoRecord(
        dataset_id=dataset_id, path=out / dataset_id, episodes=len(buffers), steps=steps,
        seeds=seeds, skipped=skipped, successes=int(successes),
        wall_s=time.perf_counter() - t0,
    )  # fmt: skip


def _first_missing(path: Path) -> Path | None:
    """The outermost of ``path`` and its parents that does not exist (``None``: it exists)."""
    missing = None
    for p in (path, *path.parents):
        if p.exists():
            break
        missing = p
    return missing


def _dataset_dirs(root: Path) -> list[Path]:
    """Every dataset under a Minari datasets root (directories holding ``data/metadata.json``)."""
    return sorted(p.parent.parent for p in root.rglob("data/metadata.json"))


def load_demos(source: str | Path) -> Any:
    """A ``MinariDataset`` from a directory, or from its id.

    ``source`` is a datasets root holding one dataset (``uav-nav demos --out``), a dataset's
    directory (or its ``data``), or a dataset id (under ``MINARI_DATASETS_PATH``).

    Raises:
        ValueError: Nothing of the kind at ``source``, or a root with several datasets (naming
            their ids).
    """
    minari = _import_minari()
    from minari.dataset.minari_dataset import MinariDataset

    path = Path(source)
    if path.is_dir():
        if (path / "metadata.json").is_file():
            return MinariDataset(path)
        if (path / "data" / "metadata.json").is_file():
            return MinariDataset(path / "data")
        found = _dataset_dirs(path)
        if len(found) == 1:
            return MinariDataset(found[0] / "data")
        if not found:
            raise ValueError(f"no Minari dataset under {str(path)!r}")
        ids = [p.relative_to(path).as_posix() for p in found]
        raise ValueError(
            f"{str(path)!r} holds {len(found)} datasets {ids}; give one's directory, e.g. "
            f"{str(found[0])!r}"
        )
    if path.exists():
        raise ValueError(f"{str(path)!r} is a file, not a Minari dataset (a directory or an id)")
    try:
        return minari.load_dataset(str(source))
    except (FileNotFoundError, ValueError):
        raise ValueError(
            f"no dataset {str(source)!r}: not a directory, and no dataset of that id under "
            f"MINARI_DATASETS_PATH ({os.environ.get('MINARI_DATASETS_PATH', '~/.minari')})"
        ) from None


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.demos",
        description="Record the baseline's episodes in a learner's env as a Minari dataset.",
    )
    parser.add_argument("--env", required=True, choices=sorted(ENVS))
    parser.add_argument("--episodes", type=int, required=True, metavar="N")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR",
                        help="Minari datasets root to write under")  # fmt: skip
    parser.add_argument("--seed-start", type=int, default=0, metavar="S")
    parser.add_argument("--algo", default="ppo", choices=("ppo", "sac", "td3"),
                        help="whose learning entry gives the env kwargs (default ppo)")  # fmt: skip
    parser.add_argument("--config", type=Path, metavar="FILE",
                        help="hyperparameter YAML (default: <algo>_learning.yml)")  # fmt: skip
    parser.add_argument("--set", type=name_value, action="append", default=[],
                        metavar="HEAD.NAME=VALUE",
                        help="env_kwargs.NAME=VALUE (over the file's) or policy_kwargs.NAME="
                        "VALUE (the baseline's), VALUE read as YAML; repeatable")  # fmt: skip
    parser.add_argument("--successes-only", action="store_true",
                        help="keep only episodes that reach the target")  # fmt: skip
    parser.add_argument("--dataset-id", metavar="ID", help="default: uav-nav/<env>/baseline-v0")
    parser.add_argument("--progress", action="store_true", help="print each episode")
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Record; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    check_count(parser, "--episodes", args.episodes)
    if args.seed_start < 0:
        parser.error(f"--seed-start must be an int >= 0, got {args.seed_start}")
    most = max_seed_start(args.episodes, args.successes_only)
    if args.seed_start > most:
        last = seed_limit(args.episodes, args.successes_only) - 1
        flown = f"seeds S to S + {last} may be flown" if last else "seed S is flown"
        parser.error(f"--seed-start must be an int in [0, {most}] ({flown}, and Minari stores "
                     f"each seed as an int64), got {args.seed_start}")  # fmt: skip
    check_output_dir(parser, "--out", args.out)
    try:
        settings = nested_settings(args.set, ("env_kwargs", "policy_kwargs"))
        record = record_demos(
            args.env, args.episodes, args.out, seed_start=args.seed_start, algo=args.algo,
            config=args.config, env_kwargs=settings.get("env_kwargs"),
            policy_kwargs=settings.get("policy_kwargs"), successes_only=args.successes_only,
            dataset_id=args.dataset_id, progress=args.progress,
        )  # fmt: skip
    except (ValueError, TypeError) as err:  # TypeError: a parameter the policy has not
        parser.error(str(err))
    print(
        f"saved {record.dataset_id} under {args.out}: {record.episodes} episodes, "
        f"{record.steps} steps, {record.successes} of {len(record.seeds) + len(record.skipped)} "
        f"flown reached the target ({record.wall_s:.1f} s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
