"""What a sweep is made of: runs, and the mappings (YAML files) that expand into them.

A run (:class:`Run`) is one evaluation episode or one training, a pure function of its fields;
:func:`runs_from_spec` expands a sweep mapping (its format is in ``experiments.sweep``'s
docstring) into its runs, in a fixed order, and refuses a malformed one naming the bad value.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from experiments._args import read_yaml
from uav_nav_env.envs.registration import CASES, ENVS

__all__ = [
    "KINDS",
    "SPEC_KEYS",
    "TRAIN_KEYS",
    "Run",
    "SweepError",
    "load_sweep",
    "read_spec",
    "runs_from_spec",
]

KINDS = ("evaluate", "train")
SPEC_KEYS = ("kind", "env", "policy", "seeds", "cases", "seed_start", "env_kwargs",
             "policy_kwargs", "train", "grid", "runs")  # fmt: skip
TRAIN_KEYS = ("algo", "timesteps", "n_envs", "config", "eval_seeds")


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
            if self.policy_kwargs and self.policy != "baseline":
                # Only the baseline has parameters: the run would fail when reached.
                raise SweepError(
                    f"policy {self.policy!r} takes no parameters (policy_kwargs are the "
                    f"baseline's), got {dict(self.policy_kwargs)}"
                )
        else:
            # A training run trains the algorithm on random layouts: what only an evaluation
            # takes would be ignored, so it is refused.
            given = {
                "policy": self.policy != "baseline",
                "policy_kwargs": bool(self.policy_kwargs),
                "case": self.case is not None,
            }
            ignored = [name for name, there in given.items() if there]
            if ignored:
                raise SweepError(
                    f"a training run takes no {', '.join(ignored)} (they set evaluation runs); "
                    "give the algorithm in 'train'"
                )
            bad = sorted(set(self.train) - set(TRAIN_KEYS))
            if bad:
                raise SweepError(f"unknown train settings {bad}; allowed: {list(TRAIN_KEYS)}")
            _check_train_settings(self.train)

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other: object) -> bool:
        # By key, as the hash: {"step": 1} and {"step": 1.0} compare equal as dicts but are
        # two runs to the results file.
        return isinstance(other, Run) and self.key == other.key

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
    def label(self) -> str:
        """The run's case, or ``seed N`` for a random layout."""
        return self.case if self.case is not None else f"seed {self.seed}"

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


def runs_from_spec(spec: Mapping[str, Any]) -> list[Run]:
    """Expand a sweep mapping (see the module docstring) into its runs, in a fixed order."""
    if not isinstance(spec, Mapping):
        raise SweepError(f"a sweep must be a mapping, got {type(spec).__name__}")
    bad = sorted(set(spec) - set(SPEC_KEYS))
    if bad:
        raise SweepError(f"unknown sweep keys {bad}; allowed: {list(SPEC_KEYS)}")
    base = {k: v for k, v in spec.items() if k not in ("grid", "runs")}
    for name in ("env_kwargs", "policy_kwargs", "train"):
        if name in base and base[name] is None:
            base[name] = {}  # the key written with nothing after it
        elif name in base and not isinstance(base[name], Mapping):
            raise SweepError(f"'{name}' must be a mapping, got {base[name]!r}")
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
    # A run given twice (a seed, case or env repeated) would be run once and counted twice.
    seen: dict[str, Run] = {}
    for run in runs:
        if run.key in seen:
            raise SweepError(f"the sweep holds the same run twice: {run.to_dict()}")
        seen[run.key] = run
    return runs


def _merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    # A variant is one run setting: a grid or runs of its own would be dropped unseen.
    bad = sorted(set(over) - set(SPEC_KEYS[:-2]))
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
    known = CASES.get(env_id, ())
    for c in cases:
        if c not in known:
            hint = " (case names are strings: quote them, '1.1')" if not isinstance(c, str) else ""
            raise SweepError(
                f"unknown case {c!r} for {env_id}; its cases are {sorted(known)}{hint}"
            )


def read_spec(path: Path) -> dict[str, Any]:
    """The mapping in a sweep file (YAML, or JSON, which is YAML)."""
    try:
        doc = read_yaml(path, "sweep")
    except ValueError as err:
        raise SweepError(str(err)) from None
    if not isinstance(doc, dict):
        raise SweepError(f"sweep file {str(path)!r} must hold a mapping, got {doc!r}")
    return doc


def load_sweep(path: Path) -> list[Run]:
    """The runs of a sweep file."""
    return runs_from_spec(read_spec(path))
