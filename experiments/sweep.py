"""Sweeps: many evaluation episodes or trainings, on a local process pool or a Ray cluster.

A sweep is a list of runs (:class:`Run`). A run is one evaluation episode (an env id, its kwargs,
a policy and its params, a seed or a named case) or one training (an algorithm, a number of
steps, a seed), and it is a pure function of its fields: the same run gives the same figures on
any backend, in any order. The evaluator (``experiments.evaluate``) and the static-obstacle
study (``experiments.static_study``) run their episodes through :func:`sweep`.

Runs come from a YAML file or from the command line (``python -m experiments.sweep --help``,
or ``uav-nav sweep``). A file holds one mapping:

.. code-block:: yaml

    env: UavStaticObstacles-v0        # an env id of the suite
    policy: baseline                  # baseline, random or sb3:PATH
    seeds: 10                         # N (seeds 0..N-1) or a list; or `cases: [wall, ...]`
    seed_start: 0                     # seeds seed_start..seed_start+N-1, or each case's seed
    env_kwargs: {sensor_every: 3}     # passed to gym.make
    policy_kwargs: {}                 # passed to the policy (the baseline's parameters)
    grid:                             # the product of these values, each on top of the above
      env_kwargs.density: [sparse, medium, dense]
      policy_kwargs.step: [0.5, 1.0, 2.0]
    runs:                             # optional: variants, each a mapping over the above
      - {policy: baseline}            # (without 'runs', the above alone)
      - {policy: random}

Each variant's ``env_kwargs`` and ``policy_kwargs`` are merged into the base's; the grid is
taken over every variant. ``experiments/sweeps/`` holds examples, among them the static study.

A training run has ``kind: train`` and a ``train`` mapping (``algo``, ``timesteps``,
``n_envs``, ``config``, ``eval_seeds``): it trains with ``experiments.train`` into
``<results>.runs/<key>/`` and evaluates the final model deterministically on ``eval_seeds``
layouts (seeds 10000, 10001, ...).

Backends:

* ``local`` (the default): ``--workers`` processes on this machine (spawned, so each has its
  own PyBullet client and makes its own envs); one worker runs in this process. Nothing to
  install beyond the package.
* ``ray``: every run is a ``ray.remote`` task with ``num_cpus=1`` on the cluster at
  ``--ray-address`` (or ``RAY_ADDRESS``; with neither, Ray starts a local instance). The
  package's three source trees are shipped to the workers in the job's runtime environment
  (``py_modules``); its dependencies must be installed on the cluster's nodes, or named with
  ``--ray-runtime-env '{"pip": [...]}'``. Needs the ``dist`` extra; the local backend never
  imports Ray.

Results stream into one JSON-lines file (``--out``) as runs finish, one line per run keyed by
the hash of its fields. Started again, a sweep skips the runs the file already holds, so an
interrupted sweep finishes only what is missing; a line cut short by a kill is dropped. The key
is made of the run's fields only: a model file changed in place at the same ``sb3:PATH``, or a
code change, is not noticed, so use a new results file for those. At the end a summary table
groups the runs by any parameters (``--group-by density,step``).

Wall-clock fields (``policy_ms``, ``mapper_ms``, ``wall_s``) are measurements of the machine
that ran the run; every other field is identical whichever backend ran it.
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments._args import check_output_file
from experiments._table import text_table
from uav_nav_env.envs.registration import ENVS

__all__ = [
    "BACKENDS",
    "TIMING_FIELDS",
    "Run",
    "SweepError",
    "execute_run",
    "format_summary",
    "group_summary",
    "load_sweep",
    "main",
    "read_spec",
    "runs_from_spec",
    "sweep",
]

BACKENDS = ("local", "ray")
KINDS = ("evaluate", "train")
TIMING_FIELDS = frozenset({"policy_ms", "mapper_ms", "wall_s", "steps_per_s"})
"""Result fields that measure the machine; every other field is the same on any backend."""
SPEC_KEYS = ("kind", "env", "policy", "seeds", "cases", "seed_start", "env_kwargs",
             "policy_kwargs", "train", "grid", "runs")  # fmt: skip
TRAIN_KEYS = ("algo", "timesteps", "n_envs", "config", "eval_seeds")
PROJECT_PACKAGES = ("uav_nav_env", "policies", "experiments")


class SweepError(ValueError):
    """A malformed sweep: the message names the bad value and what is allowed."""


@dataclass(frozen=True)
class Run:
    """One run of a sweep: an evaluation episode or a training, fully determined by its fields.

    Attributes:
        env: The env id.
        policy: ``baseline``, ``random`` or ``sb3:PATH`` (evaluation runs).
        seed: The episode's seed (the env's reset and the policy's), or the training seed.
        case: A named case of the env (``None``: a random layout from ``seed``).
        env_kwargs: Keyword arguments of ``gym.make``.
        policy_kwargs: Parameters of the policy (the baseline's ``CognitionPolicy``).
        kind: ``evaluate`` or ``train``.
        train: A training run's settings (``algo``, ``timesteps``, ``n_envs``, ``config``,
            ``eval_seeds``).
    """

    env: str
    policy: str = "baseline"
    seed: int = 0
    case: str | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    policy_kwargs: Mapping[str, Any] = field(default_factory=dict)
    kind: str = "evaluate"
    train: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.env not in ENVS:
            raise SweepError(f"unknown env {self.env!r}; choose from {sorted(ENVS)}")
        if self.kind not in KINDS:
            raise SweepError(f"unknown run kind {self.kind!r}; use one of {list(KINDS)}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise SweepError(f"seed must be a non-negative int, got {self.seed!r}")
        for name in ("env_kwargs", "policy_kwargs", "train"):
            value = getattr(self, name)
            if not isinstance(value, Mapping):
                raise SweepError(f"{name} must be a mapping, got {value!r}")
            # Canonical JSON must exist: it is the run's identity in the results file.
            try:
                json.dumps(dict(value), sort_keys=True, allow_nan=False)
            except (TypeError, ValueError) as err:
                raise SweepError(f"{name} must hold plain YAML/JSON values: {err}") from None
        if self.case is not None and not isinstance(self.case, str):
            raise SweepError(f"case must be a case's name (a string), got {self.case!r}")
        if self.kind == "evaluate":
            if not isinstance(self.policy, str) or not (
                self.policy in ("baseline", "random") or self.policy.startswith("sb3:")
            ):
                raise SweepError(
                    f"unknown policy {self.policy!r}; use baseline, random or sb3:PATH"
                )
            if self.train:
                raise SweepError("an evaluation run takes no 'train' settings")
        else:
            bad = sorted(set(self.train) - set(TRAIN_KEYS))
            if bad:
                raise SweepError(f"unknown train settings {bad}; allowed: {list(TRAIN_KEYS)}")
            _check_train_settings(self.train)

    def __hash__(self) -> int:
        return hash(self.key)

    def to_dict(self) -> dict[str, Any]:
        """The run as plain values (the inverse of :meth:`from_dict`)."""
        d: dict[str, Any] = {"kind": self.kind, "env": self.env, "seed": self.seed}
        if self.kind == "evaluate":
            d["policy"] = self.policy
        if self.case is not None:
            d["case"] = self.case
        for name in ("env_kwargs", "policy_kwargs", "train"):
            if getattr(self, name):
                d[name] = dict(getattr(self, name))
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Run:
        """A run from :meth:`to_dict`'s form."""
        allowed = {"kind", "env", "policy", "seed", "case", "env_kwargs", "policy_kwargs",
                   "train"}  # fmt: skip
        bad = sorted(set(d) - allowed)
        if bad:
            raise SweepError(f"unknown run fields {bad}; allowed: {sorted(allowed)}")
        return cls(**{k: v for k, v in d.items()})

    @property
    def key(self) -> str:
        """A stable identity: a hash of the run's canonical JSON."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def params(self) -> dict[str, Any]:
        """The run's parameters by name, for grouping (kwargs by their own names)."""
        out: dict[str, Any] = {"kind": self.kind, "env": self.env, "policy": self.policy,
                               "seed": self.seed, "case": self.case}  # fmt: skip
        for prefix in ("env_kwargs", "policy_kwargs", "train"):
            for k, v in getattr(self, prefix).items():
                out[f"{prefix}.{k}"] = v
                out.setdefault(k, v)
        return out


def _check_train_settings(train: Mapping[str, Any]) -> None:
    """A training run's settings, each of the kind ``experiments.train`` takes."""
    if train.get("algo", "ppo") not in ("ppo", "sac", "td3"):
        raise SweepError(f"unknown algo {train.get('algo')!r}; use ppo, sac or td3")
    for name in ("timesteps", "n_envs", "eval_seeds"):
        value = train.get(name)
        if value is not None and not (
            isinstance(value, int) and not isinstance(value, bool) and value >= 1
        ):
            raise SweepError(f"train.{name} must be a positive int, got {value!r}")
    config = train.get("config")
    if config is not None and not (isinstance(config, str) and config):
        raise SweepError(f"train.config must be the path of a hyperparameter file, got {config!r}")


# --- building runs -------------------------------------------------------------------------


def runs_from_spec(spec: Mapping[str, Any]) -> list[Run]:
    """Expand a sweep mapping (see the module docstring) into its runs, in a fixed order."""
    if not isinstance(spec, Mapping):
        raise SweepError(f"a sweep must be a mapping, got {type(spec).__name__}")
    bad = sorted(set(spec) - set(SPEC_KEYS))
    if bad:
        raise SweepError(f"unknown sweep keys {bad}; allowed: {list(SPEC_KEYS)}")
    base = {k: v for k, v in spec.items() if k not in ("grid", "runs")}
    variants: list[dict[str, Any]] = [{}]
    if spec.get("runs") is not None:
        extra = spec["runs"]
        if not isinstance(extra, list) or not all(isinstance(r, Mapping) for r in extra):
            raise SweepError(f"'runs' must be a list of mappings, got {extra!r}")
        variants = [dict(r) for r in extra]
    grid = spec.get("grid") or {}
    if not isinstance(grid, Mapping):
        raise SweepError(f"'grid' must be a mapping of parameter -> list, got {grid!r}")
    axes: list[tuple[tuple[str, str | None], list[Any]]] = []
    for name, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SweepError(f"grid axis {name!r} must be a non-empty list, got {values!r}")
        head, _, rest = str(name).partition(".")
        if head in ("env_kwargs", "policy_kwargs", "train") and rest:
            axes.append(((head, rest), values))
        elif head in ("env", "policy") and not rest:
            axes.append(((head, None), values))
        else:
            raise SweepError(
                f"grid axis {name!r} must be env, policy, env_kwargs.NAME, policy_kwargs.NAME "
                "or train.NAME"
            )
    runs: list[Run] = []
    for variant in variants:
        merged = _merge(base, variant)
        for combo in itertools.product(*(v for _, v in axes)) if axes else [()]:
            point = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in merged.items()}
            for ((head, sub), _), value in zip(axes, combo, strict=True):
                if sub is None:
                    point[head] = value
                else:
                    point[head] = {**point.get(head, {}), sub: value}
            runs.extend(_expand_seeds(point))
    return runs


def _merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    bad = sorted(set(over) - set(SPEC_KEYS) - {"grid", "runs"})
    if bad:
        raise SweepError(f"unknown run keys {bad}; allowed: {list(SPEC_KEYS[:-2])}")
    out = dict(base)
    for k, v in over.items():
        if k in ("env_kwargs", "policy_kwargs", "train") and isinstance(v, Mapping):
            out[k] = {**dict(out.get(k) or {}), **v}
        else:
            out[k] = v
    return out


def _expand_seeds(point: Mapping[str, Any]) -> list[Run]:
    if "env" not in point:
        raise SweepError("a sweep needs an 'env' (an env id)")
    for name in ("env_kwargs", "policy_kwargs", "train"):
        if point.get(name) is not None and not isinstance(point[name], Mapping):
            raise SweepError(f"'{name}' must be a mapping, got {point[name]!r}")
    cases, seeds = point.get("cases"), point.get("seeds")
    if cases is not None and seeds is not None:
        raise SweepError("give either 'seeds' or 'cases', not both")
    start = point.get("seed_start")
    if start is not None:
        if not isinstance(start, int) or isinstance(start, bool) or start < 0:
            raise SweepError(f"'seed_start' must be a non-negative int, got {start!r}")
        if isinstance(seeds, list):
            raise SweepError(
                "'seed_start' applies to a count of 'seeds' (seeds seed_start..seed_start+N-1) "
                "or to 'cases' (the seed of each), not to a list of seeds"
            )
    else:
        start = 0
    common = {
        "env": point["env"], "policy": point.get("policy", "baseline"),
        "kind": point.get("kind", "evaluate"), "env_kwargs": dict(point.get("env_kwargs") or {}),
        "policy_kwargs": dict(point.get("policy_kwargs") or {}),
        "train": dict(point.get("train") or {}),
    }  # fmt: skip
    if cases is not None:
        if not isinstance(cases, list) or not cases:
            raise SweepError(f"'cases' must be a non-empty list of names, got {cases!r}")
        _check_cases(common["env"], cases)
        return [Run(seed=start, case=str(c), **common) for c in cases]
    if seeds is None:
        seeds = 1
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            raise SweepError(f"'seeds' must be a positive count or a list, got {seeds!r}")
        chosen = list(range(start, start + seeds))
    elif (
        isinstance(seeds, list)
        and seeds
        and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
    ):
        chosen = [int(s) for s in seeds]
    else:
        raise SweepError(
            f"'seeds' must be a positive count or a non-empty list of ints >= 0, got {seeds!r}"
        )
    return [Run(seed=s, **common) for s in chosen]


def _check_cases(env_id: str, cases: Sequence[Any]) -> None:
    from experiments.evaluate import CASES

    known = CASES.get(env_id, ())
    for c in cases:
        if c not in known:
            raise SweepError(f"unknown case {c!r} for {env_id}; its cases are {sorted(known)}")


def read_spec(path: Path) -> dict[str, Any]:
    """The mapping in a sweep file (YAML, or JSON, which is YAML)."""
    import yaml

    try:
        doc = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"no sweep file {str(path)!r}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise SweepError(f"cannot read sweep file {str(path)!r}: {err}") from None
    except yaml.YAMLError as err:
        raise SweepError(f"malformed sweep file {str(path)!r}: {err}") from None
    if not isinstance(doc, dict):
        raise SweepError(f"sweep file {str(path)!r} must hold a mapping, got {doc!r}")
    return doc


def load_sweep(path: Path) -> list[Run]:
    """The runs of a sweep file."""
    return runs_from_spec(read_spec(path))


# --- running one run ------------------------------------------------------------------------


@dataclass
class Outcome:
    """What a worker sends back: the stored record and, when asked, the full episode."""

    record: dict[str, Any]
    episode: Any = None


def execute_run(run: Run, keep_episode: bool = False, workdir: str | None = None) -> Outcome:
    """Run one run to its end (in whatever process calls it) and return its figures."""
    t0 = time.perf_counter()
    try:
        if run.kind == "train":
            result = _train_run(run, Path(workdir or ".") / run.key)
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
    from experiments.evaluate import make_policy, run_episode

    kwargs = dict(run.env_kwargs)
    if run.case is not None:
        kwargs["case"] = run.case
    env = _InsertTimer(gym.make(run.env, **kwargs))
    try:
        policy = make_policy(run.policy, env, run.seed, **run.policy_kwargs)
        label = run.case if run.case is not None else f"seed {run.seed}"
        episode = run_episode(env, policy, run.seed, label)
        rig = env.unwrapped.rig  # type: ignore[attr-defined]
        captures = env.scans / max(len(rig.cameras), 1)
        row = episode.row()
        row.pop("scenario")
        row["rays"] = int(rig.num_rays)
        row["captures"] = round(captures)
        row["mapper_ms"] = env.seconds / captures * 1e3 if captures else math.nan
    finally:
        env.close()
    return row, episode


def _train_run(run: Run, out: Path) -> dict[str, Any]:
    from experiments.evaluate import evaluate, summary
    from experiments.train import train

    t = dict(run.train)
    config = t.get("config")
    path = train(
        run.env, t.get("algo", "ppo"), t.get("timesteps"), t.get("n_envs", 1), run.seed, out,
        Path(config) if config else None, progress=False,
    )  # fmt: skip
    record = json.loads((out / "train.json").read_text(encoding="utf-8"))
    n = int(t.get("eval_seeds", 10))
    s = summary(evaluate(run.env, f"sb3:{path}", seeds=n, seed_start=10_000, **run.env_kwargs))
    return {
        "model": str(path), "timesteps": record["timesteps"], "wall_s": record["wall_s"],
        "steps_per_s": record["steps_per_s"], "eval_episodes": n,
        "success": s["success_rate"], "collisions": s["collisions"],
        "intrusions": s["intrusions"], "time_s": s["mean_time_s"],
        "min_zone_m": s["min_zone_m"],
    }  # fmt: skip


class _InsertTimer(gym.Wrapper[Any, Any, Any, Any]):
    """Times every map insert of the wrapped env (its map is new at every reset)."""

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        self.seconds = 0.0
        self.scans = 0

    def reset(self, **kwargs: Any) -> Any:
        out = self.env.reset(**kwargs)
        self.seconds, self.scans = 0.0, 0
        occupancy = self.env.unwrapped.map  # type: ignore[attr-defined]
        insert = occupancy.insert

        def timed(cloud: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return insert(cloud)
            finally:
                self.seconds += time.perf_counter() - t0
                self.scans += 1

        occupancy.insert = timed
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


# --- the results file -------------------------------------------------------------------------


class ResultsFile:
    """A JSON-lines file of records, one per finished run, appended as runs finish."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise SweepError(f"directory {str(self.path.parent)!r} does not exist")
        if self.path.is_dir():
            raise SweepError(f"results file {str(self.path)!r} is a directory; give a file name")

    def load(self) -> dict[str, dict[str, Any]]:
        """The records already there, by key; a last line cut short by a kill is dropped."""
        if not self.path.exists():
            return {}
        raw = self.path.read_bytes()
        done: dict[str, dict[str, Any]] = {}
        lines = raw.splitlines(keepends=True)
        keep = 0
        for line in lines:
            if not line.endswith(b"\n"):
                break  # a partial write: drop it (and make the file end at the last record)
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                raise SweepError(
                    f"{str(self.path)!r} is not a sweep results file (line {keep + 1})"
                ) from None
            if not isinstance(record, dict) or "key" not in record or "result" not in record:
                raise SweepError(f"{str(self.path)!r} line {keep + 1} is not a sweep record")
            done[record["key"]] = record
            keep += 1
        good = sum(len(x) for x in lines[:keep])
        if good != len(raw):
            with self.path.open("r+b") as fh:
                fh.truncate(good)
        return done

    def append(self, record: Mapping[str, Any]) -> None:
        """Add one record as one line (one write, flushed)."""
        line = json.dumps(record, sort_keys=True, allow_nan=True) + "\n"
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())


# --- backends ----------------------------------------------------------------------------------


def _worker_init(parent: int) -> None:
    """In a local worker: one math thread, and exit as soon as the sweep's process is gone.

    Each worker is one of ``--workers`` processes on the machine's cores, so libraries that
    read ``OMP_NUM_THREADS`` (torch, for a learned policy) get one thread, as Ray gives its
    ``num_cpus=1`` tasks. Without the watch, a worker whose sweep was killed flies on to the
    end of its run with nobody to report to.
    """
    os.environ.setdefault("OMP_NUM_THREADS", "1")

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _local(
    runs: Sequence[Run], workers: int, keep: bool, workdir: str | None
) -> Iterator[tuple[int, Outcome]]:
    if workers == 1:
        for i, run in enumerate(runs):
            yield i, execute_run(run, keep, workdir)
        return
    context = multiprocessing.get_context("spawn")  # PyBullet clients are per process
    with ProcessPoolExecutor(
        workers, mp_context=context, initializer=_worker_init, initargs=(os.getpid(),)
    ) as pool:
        futures: dict[Future[Outcome], int] = {
            pool.submit(execute_run, run, keep, workdir): i for i, run in enumerate(runs)
        }
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in sorted(done, key=futures.__getitem__):
                    yield futures[f], f.result()
        finally:
            for f in pending:
                f.cancel()


def ray_runtime_env(extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The runtime environment that ships the package's source trees to Ray's workers."""
    import importlib

    modules = [str(Path(importlib.import_module(p).__file__ or "").parent)
               for p in PROJECT_PACKAGES]  # fmt: skip
    env: dict[str, Any] = {"py_modules": modules, "excludes": ["__pycache__", "*.pyc"]}
    for k, v in (extra or {}).items():
        env[k] = v
    return env


def _ray(
    runs: Sequence[Run], keep: bool, workdir: str | None, address: str | None,
    runtime_env: Mapping[str, Any] | None,
) -> Iterator[tuple[int, Outcome]]:  # fmt: skip
    try:
        import ray
    except ImportError:
        raise SweepError("--backend ray needs Ray: pip install -e '.[dist]'") from None
    # Local directories can only be shipped at the job level, so the package goes with
    # ray.init; a caller that started Ray itself gives its own runtime environment.
    owned = not ray.is_initialized()
    if owned:
        target = address or os.environ.get("RAY_ADDRESS") or None
        ray.init(address=target, runtime_env=ray_runtime_env(runtime_env), log_to_driver=False,
                 include_dashboard=False)  # fmt: skip
    elif address or runtime_env:
        raise SweepError(
            "Ray is already initialised in this process: its address and runtime environment "
            "apply; do not give ray_address or ray_env"
        )
    # By reference to the importable module (not ``__main__``), so workers import it.
    import importlib

    target_fn = importlib.import_module("experiments.sweep").execute_run
    task = ray.remote(num_cpus=1)(target_fn)
    refs = {task.remote(run, keep, workdir): i for i, run in enumerate(runs)}
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    outcome = ray.get(ref)
                except ray.exceptions.RayTaskError as err:
                    cause = err.as_instanceof_cause()
                    if isinstance(cause, SweepError):
                        raise SweepError(str(cause).splitlines()[-1]) from None
                    raise
                yield refs[ref], outcome
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if owned:
            ray.shutdown()


# --- the sweep ----------------------------------------------------------------------------------


def sweep(
    runs: Sequence[Run],
    *,
    backend: str = "local",
    workers: int = 1,
    out: Path | None = None,
    keep_episodes: bool = False,
    progress: bool | Callable[[int, int, Run, dict[str, Any]], None] = False,
    ray_address: str | None = None,
    ray_env: Mapping[str, Any] | None = None,
) -> list[Outcome]:
    """Run ``runs``; returns their outcomes in the order of ``runs``.

    Args:
        runs: The runs (duplicates run once).
        backend: ``local`` or ``ray``.
        workers: Local processes (``local`` only; 1 runs in this process).
        out: A JSON-lines results file: records stream into it, and runs it already holds
            are not run again (their outcomes come from the file, without episodes).
        keep_episodes: Also return each evaluation run's full ``EpisodeResult`` (paths and
            maps, for plots); not stored in ``out``.
        progress: ``True`` for a progress bar on stderr, or a callback
            ``(done, total, run, record)``.
        ray_address: The Ray cluster's address (default ``RAY_ADDRESS``, else a local Ray).
        ray_env: Entries added to the runtime environment of Ray's tasks.
    """
    if backend not in BACKENDS:
        raise SweepError(f"unknown backend {backend!r}; use one of {list(BACKENDS)}")
    if not isinstance(workers, int) or workers < 1:
        raise SweepError(f"workers must be a positive int, got {workers!r}")
    unique = list({r.key: r for r in runs}.values())
    store = ResultsFile(out) if out is not None else None
    done = store.load() if store is not None else {}
    outcomes: dict[str, Outcome] = {
        r.key: Outcome(done[r.key]) for r in unique if r.key in done
    }  # fmt: skip
    todo = [r for r in unique if r.key not in outcomes]
    _precheck(todo)
    workdir = str(Path(out).with_suffix(".runs").resolve()) if out is not None else None
    if backend == "local":
        stream = _local(todo, workers, keep_episodes, workdir)
    else:
        stream = _ray(todo, keep_episodes, workdir, ray_address, ray_env)
    report = _Progress(progress, len(unique), len(outcomes))
    try:
        for i, outcome in stream:
            if store is not None:
                store.append(outcome.record)
            outcomes[todo[i].key] = outcome
            report(todo[i], outcome.record)
    finally:
        report.close()
    return [outcomes[r.key] for r in runs]


def _precheck(runs: Sequence[Run]) -> None:
    """Make each distinct env of the evaluation runs once, so a bad kwarg fails before any run."""
    seen: set[str] = set()
    for run in runs:
        if run.kind != "evaluate":
            continue
        kwargs = dict(run.env_kwargs)
        if run.case is not None:
            kwargs["case"] = run.case
        ident = json.dumps([run.env, kwargs], sort_keys=True)
        if ident in seen:
            continue
        seen.add(ident)
        try:
            gym.make(run.env, **kwargs).close()
        except (ValueError, TypeError) as err:
            raise SweepError(f"run {json.dumps(run.to_dict())} failed: {err}") from None


class _Progress:
    def __init__(self, spec: Any, total: int, already: int) -> None:
        self.callback = spec if callable(spec) else None
        self.total, self.done = total, already
        self.bar = None
        if spec is True:
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, initial=already, unit="run", file=sys.stderr)
            except ImportError:
                self.bar = None
                self.callback = self._line

    def _line(self, done: int, total: int, run: Run, record: dict[str, Any]) -> None:
        end = record["result"].get("end", "done")
        print(f"[{done}/{total}] {run.env} {_label(run)}: {end}", file=sys.stderr, flush=True)

    def __call__(self, run: Run, record: dict[str, Any]) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
        if self.callback is not None:
            self.callback(self.done, self.total, run, record)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _label(run: Run) -> str:
    return run.case if run.case is not None else f"seed {run.seed}"


# --- summaries ---------------------------------------------------------------------------------


def group_summary(
    records: Iterable[Mapping[str, Any]], group_by: Sequence[str] = ()
) -> list[dict[str, Any]]:
    """One row per distinct value of the ``group_by`` parameters, in first-seen order."""
    groups: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for rec in records:
        params = Run.from_dict(rec["run"]).params()
        for name in group_by:
            if name not in params:
                raise SweepError(f"cannot group by {name!r}; the runs have {sorted(params)}")
        key = tuple(json.dumps(params[name], sort_keys=True) for name in group_by)
        groups.setdefault(key, []).append(rec)
    rows = []
    for key, recs in groups.items():
        res = [r["result"] for r in recs]
        ok = [r for r in res if r.get("success")]
        row: dict[str, Any] = {n: json.loads(v) for n, v in zip(group_by, key, strict=True)}
        row["runs"] = len(recs)
        row["success"] = len(ok) / len(res)
        row["collisions"] = sum(bool(r.get("collision") or r.get("collisions")) for r in res)
        row["intrusions"] = sum(
            (r.get("min_zone_m", math.inf) < 0) or bool(r.get("intrusions")) for r in res
        )
        row["time_s"] = _mean([r.get("time_s", math.nan) for r in ok])
        row["ratio"] = _mean([r.get("ratio", math.nan) for r in ok])
        row["min_zone_m"] = min((r.get("min_zone_m", math.inf) for r in res), default=math.inf)
        row["min_sep_m"] = min((r.get("min_separation_m", math.inf) for r in res), default=math.inf)
        row["wall_s"] = float(sum(r["wall_s"] for r in recs))
        ends: dict[str, int] = {}
        for r in res:
            if "end" in r and r["end"] != "success":
                ends[r["end"]] = ends.get(r["end"], 0) + 1
        row["failures"] = ", ".join(f"{k} {v}" for k, v in sorted(ends.items())) or "-"
        rows.append(row)
    return rows


def _mean(values: Sequence[float]) -> float:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def format_summary(rows: Sequence[Mapping[str, Any]]) -> str:
    """The grouped summary as a text table."""
    if not rows:
        return "(no runs)"
    fmt = {"success": "{:.0%}", "time_s": "{:.1f}", "ratio": "{:.3f}", "min_zone_m": "{:.2f}",
           "min_sep_m": "{:.2f}", "wall_s": "{:.0f}"}  # fmt: skip
    columns = [c for c in rows[0] if not (c in ("min_zone_m", "min_sep_m", "ratio") and all(
        not math.isfinite(r[c]) for r in rows))]  # fmt: skip
    text = [[fmt.get(c, "{}").format(r[c]) for c in columns] for r in rows]
    return text_table(columns, text)


# --- command line ------------------------------------------------------------------------------


def _kv(text: str) -> tuple[str, Any]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    import yaml

    try:
        return name, yaml.safe_load(value)
    except yaml.YAMLError:
        raise argparse.ArgumentTypeError(f"bad value in {text!r}") from None


def _json_mapping(text: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise argparse.ArgumentTypeError(f"not JSON ({err}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return value


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.sweep",
        description="Run a sweep of evaluation episodes or trainings, locally or on Ray.",
    )
    parser.add_argument("file", nargs="?", type=Path, help="a sweep YAML file")
    parser.add_argument("--env", choices=sorted(ENVS), help="env id (without a file)")
    parser.add_argument("--policy", help="baseline, random or sb3:PATH")
    parser.add_argument("--seeds", type=int, metavar="N",
                        help="N seeds per grid point: S..S+N-1 (S: --seed-start)")  # fmt: skip
    parser.add_argument("--seed-start", type=int, metavar="S",
                        help="first seed of --seeds, or the seed of each of --cases, as "
                        "uav-nav evaluate takes it (default 0)")  # fmt: skip
    parser.add_argument("--cases", nargs="+", metavar="C", help="named cases instead of seeds")
    parser.add_argument("--set", type=_kv, action="append", default=[], metavar="NAME=VALUE",
                        help="env_kwargs.X=V or policy_kwargs.X=V on every run")  # fmt: skip
    parser.add_argument("--grid", type=_kv, action="append", default=[], metavar="NAME=[..]",
                        help="a grid axis, e.g. env_kwargs.density=[sparse,dense]")  # fmt: skip
    parser.add_argument("--backend", choices=BACKENDS, default="local")
    parser.add_argument("--workers", type=int, default=1, help="local processes (default 1)")
    parser.add_argument("--ray-address", help="Ray cluster address (default: RAY_ADDRESS)")
    parser.add_argument(
        "--ray-runtime-env", type=_json_mapping, metavar="JSON",
        help="added to the runtime environment, e.g. '{\"pip\": [...]}'",
    )  # fmt: skip
    parser.add_argument("--out", type=Path, metavar="FILE.jsonl",
                        help="results file; a sweep started again skips what it holds")  # fmt: skip
    parser.add_argument("--group-by", default="", metavar="A,B", help="summary groups")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _spec_from_args(args: argparse.Namespace) -> dict[str, Any]:
    spec: dict[str, Any] = read_spec(args.file) if args.file is not None else {}
    for name in ("env", "policy", "seeds", "seed_start", "cases"):
        if getattr(args, name) is not None:
            spec[name] = getattr(args, name)
    for name, value in args.set:
        head, _, sub = name.partition(".")
        if head not in ("env_kwargs", "policy_kwargs", "train") or not sub:
            raise SweepError(f"--set {name!r}: use env_kwargs.NAME, policy_kwargs.NAME or "
                             "train.NAME")  # fmt: skip
        spec[head] = {**dict(spec.get(head) or {}), sub: value}
    if args.grid:
        grid = dict(spec.get("grid") or {})
        for name, value in args.grid:
            grid[name] = value if isinstance(value, list) else [value]
        spec["grid"] = grid
    return spec


def _check_models(runs: Sequence[Run]) -> None:
    """Every ``sb3:PATH`` of the evaluation runs names a saved model here."""
    from experiments.evaluate import check_policy_spec

    for policy in sorted({r.policy for r in runs if r.kind == "evaluate"}):
        try:
            check_policy_spec(policy)
        except ValueError as err:
            raise SweepError(f"policy {policy!r}: {err}") from None


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Run a sweep; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers must be a positive count, got {args.workers}")
    if args.seeds is not None and args.seeds < 1:
        parser.error(f"--seeds must be a positive count, got {args.seeds}")
    if args.seed_start is not None and args.seed_start < 0:
        parser.error(f"--seed-start must be a non-negative int, got {args.seed_start}")
    if args.backend == "local" and (args.ray_address or args.ray_runtime_env):
        parser.error("--ray-address and --ray-runtime-env need --backend ray")
    group_by = [g.strip() for g in args.group_by.split(",")] if args.group_by.strip() else []
    if not all(group_by):
        parser.error(f"--group-by must be parameter names, comma-separated, with no empty "
                     f"items, got {args.group_by!r}")  # fmt: skip
    check_output_file(parser, "--out", args.out)
    try:
        runs = runs_from_spec(_spec_from_args(args))
        if args.backend == "local":  # Ray's workers may see other files than this machine
            _check_models(runs)
        names = set().union(*(r.params() for r in runs))
        unknown = [g for g in group_by if g not in names]
        if unknown:  # before any run, not after the whole sweep
            raise SweepError(f"cannot group by {unknown}; the runs have {sorted(names)}")
        t0 = time.perf_counter()
        outcomes = sweep(
            runs, backend=args.backend, workers=args.workers, out=args.out,
            progress=not args.no_progress, ray_address=args.ray_address,
            ray_env=args.ray_runtime_env,
        )  # fmt: skip
        rows = group_summary([o.record for o in outcomes], group_by)
    except SweepError as err:
        parser.error(str(err))
    print(f"\n{len(outcomes)} runs, {time.perf_counter() - t0:.0f} s ({args.backend})\n")
    print(format_summary(rows))
    if args.out is not None:
        print(f"\nresults in {args.out}")
    return 0


if __name__ == "__main__":
    # Run the importable module's main, so workers unpickle runs as experiments.sweep's.
    from experiments import sweep as _module

    raise SystemExit(_module.main())
