"""The sweep itself: runs executed on a backend, their records streamed into a results file.

Runs the file already holds are not run again; their outcomes come from the file.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
from tqdm import tqdm

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments.episodes import flown_env_kwargs
from experiments.sweep.backends import BACKENDS, run_local, run_on_ray
from experiments.sweep.runs import Outcome, trained_env_kwargs
from experiments.sweep.spec import Run, SweepError
from experiments.sweep.store import ResultsFile

__all__ = ["sweep"]

Progress = Callable[[int, int, Run, dict[str, Any]], None]
"""A progress callback: ``(runs done, runs in all, the run just done, its record)``."""


def sweep(
    runs: Sequence[Run],
    *,
    backend: str = "local",
    workers: int = 1,
    out: Path | None = None,
    keep_episodes: bool = False,
    progress: bool | Progress = False,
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
    workdir = None
    if any(r.kind == "train" for r in todo):
        if out is None:
            raise SweepError(
                "training runs save their models in a folder beside the results file "
                "(<results>.runs/): give the results file (out, --out)"
            )
        workdir = str(_claim_workdir(Path(out)))
    if backend == "local":
        stream = run_local(todo, workers, keep_episodes, workdir)
    else:
        stream = run_on_ray(todo, keep_episodes, workdir, ray_address, ray_env)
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


WORKDIR_OWNER = ".results"
"""The file in a training sweep's model folder naming the results file it belongs to."""


def _claim_workdir(out: Path) -> Path:
    """The training runs' folder of the results file ``out`` (``<out without suffix>.runs``).

    Two results files with the same stem (``ppo`` and ``ppo.jsonl``) would share it, and one
    sweep would take the other's interrupted trainings for its own: the folder names its
    results file, and another's is refused.
    """
    results = out.resolve()
    workdir = results.with_suffix(".runs")
    owner = workdir / WORKDIR_OWNER
    if owner.is_file():
        held = owner.read_text(encoding="utf-8").strip()
        if held != str(results):
            raise SweepError(
                f"{str(workdir)!r} holds the trainings of the results file {held!r}, not of "
                f"{str(results)!r}: give the results file another name"
            )
        return workdir
    try:
        workdir.mkdir(parents=True, exist_ok=True)
        owner.write_text(f"{results}\n", encoding="utf-8")
    except OSError as err:
        raise SweepError(f"cannot make the trainings' folder {str(workdir)!r}: {err}") from None
    return workdir


def _precheck(runs: Sequence[Run]) -> None:
    """Make each distinct env of the runs once, so a bad kwarg fails before any run.

    A saved model's env is its card's kwargs with the run's on top, as the run makes it. A
    training run's model is evaluated, after its training, in its recipe's env_kwargs with
    the run's on top: that env is made here too, so that a bad run kwarg is named before
    hours of training, not after them.
    """
    seen: set[str] = set()
    for run in runs:
        if run.kind == "train":
            try:
                kwargs = trained_env_kwargs(run)
            except ValueError as err:  # its hyperparameter file
                raise SweepError(f"run {json.dumps(run.to_dict())} failed: {err}") from None
        else:
            kwargs = flown_env_kwargs(run.policy, run.env_kwargs, run.case)
        ident = json.dumps([run.env, kwargs], sort_keys=True, default=repr)
        if ident in seen:
            continue
        seen.add(ident)
        try:
            gym.make(run.env, **kwargs).close()
        except (ValueError, TypeError, RuntimeError) as err:  # RuntimeError: no display
            raise SweepError(f"run {json.dumps(run.to_dict())} failed: {err}") from None


class _Progress:
    """A progress bar on stderr (``spec`` True), a callback, or nothing (``spec`` False)."""

    def __init__(self, spec: bool | Progress, total: int, already: int) -> None:
        self.callback = spec if callable(spec) else None
        self.total, self.done = total, already
        self.bar = (
            tqdm(total=total, initial=already, unit="run", file=sys.stderr)
            if spec is True
            else None
        )

    def __call__(self, run: Run, record: dict[str, Any]) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
        if self.callback is not None:
            self.callback(self.done, self.total, run, record)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
