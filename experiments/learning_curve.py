"""The learning curve of a training run: success rate and return against env steps.

``python -m experiments.learning_curve DIR [DIR ...] [--plot PNG] [--window N] [--labels NAME
...] [--offsets STEPS ...]`` reads what
``experiments.train`` wrote under each ``DIR`` (several runs, e.g. PPO and SAC on one env,
share one figure, a colour each):

* ``monitor/<worker>.monitor.csv``: every training episode (return, length, wall time,
  ``is_success``). The workers' episodes are merged in the order they ended, and a step count
  is the sum of the lengths of the episodes ended so far. Training episodes act with the
  policy's exploration noise.
* ``eval/evaluations.npz``: ``EvalCallback``'s deterministic evaluations (each on the same
  validation layouts, from ``experiments.train.VALIDATION_SEED``, so that the figures
  compare).

It prints both curves as a table and plots them (two panels: success rate, return), the
training curve as a moving average over ``--window`` episodes (over all of a run's, and
labelled so, where it has fewer). ``--offsets`` adds env steps to each run's, so that a run
started with ``--init-from`` another's final model continues that one's curve.

A run file that cannot be read (a monitor file without its JSON header or its ``r``, ``l``
and ``t`` columns, a row that is not numbers, a ``train.json`` that is not a JSON mapping, an
``evaluations.npz`` that is not ``EvalCallback``'s) stops the command with an error naming the
file and what is wrong, before anything is printed. ``--plot`` names a ``.png``, ``.pdf`` or
``.svg`` file.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments._args import check_count, check_output_file
from experiments._plotting import plot_format_problem, pyplot, save

__all__ = ["Curve", "eval_curve", "main", "training_curve"]


@dataclass
class Curve:
    """Points of a curve: env steps, success rate and mean return at each."""

    steps: np.ndarray
    success: np.ndarray
    returns: np.ndarray
    window: int | None = None
    """Training episodes each point averages (``None``: the evaluations)."""


def training_curve(directory: Path, window: int = 100) -> Curve:
    """Moving averages over the training episodes of every worker, by env steps.

    Each point averages ``window`` episodes, or all of them where there are fewer (the
    curve's ``window`` says which).

    Raises:
        ValueError: No monitor files, none with an episode, or one that cannot be read as a
            Monitor file (naming it and what is wrong).
    """
    # Read here rather than with SB3's load_results, which merges the same way (each row's t
    # plus its file's t_start, sorted by that time) but needs pandas, a dependency of neither
    # the package nor its 'learn' extra; it also asserts on a file that is not a Monitor log
    # where this names it. The rows are SB3's ResultsWriter's (tests/test_learning_curve.py).
    files = sorted((Path(directory) / "monitor").glob("*.monitor.csv"))
    if not files:
        raise ValueError(f"no monitor files under {str(Path(directory) / 'monitor')!r}")
    episodes = []
    for path in files:
        episodes += _monitor_episodes(path)
    if not episodes:
        raise ValueError(f"the monitor files under {str(directory)!r} hold no episodes")
    episodes.sort()
    lengths = np.array([e[1] for e in episodes])
    returns = np.array([e[2] for e in episodes])
    success = np.array([e[3] for e in episodes], dtype=np.float64)
    w = max(1, min(window, len(episodes)))
    kernel = np.ones(w) / w
    return Curve(
        steps=np.cumsum(lengths)[w - 1 :],
        success=np.convolve(success, kernel, mode="valid"),
        returns=np.convolve(returns, kernel, mode="valid"),
        window=w,
    )


def _monitor_episodes(path: Path) -> list[tuple[float, int, float, bool]]:
    """(end time, length, return, success) of each episode of one Monitor file.

    Raises:
        ValueError: Naming the file and what is wrong: no ``#``-JSON header, a missing column,
            or a row whose figures are not numbers.
    """
    where = str(path)
    try:
        with path.open(encoding="utf-8") as fh:
            header = fh.readline()
            if not header.startswith("#"):
                raise ValueError(f"{where!r} is not a Monitor file")
            try:
                meta = json.loads(header[1:])
            except json.JSONDecodeError as err:
                raise ValueError(
                    f"{where!r} is not a Monitor file: its header is not JSON ({err})"
                ) from None
            t0 = meta.get("t_start", 0.0) if isinstance(meta, dict) else None
            if isinstance(t0, bool) or not isinstance(t0, int | float):
                raise ValueError(f"{where!r} is not a Monitor file: its header holds no "
                                 f"t_start time, got {header[1:].strip()!r}")  # fmt: skip
            reader = csv.DictReader(fh)
            missing = [c for c in ("r", "l", "t") if c not in (reader.fieldnames or [])]
            if missing:
                raise ValueError(
                    f"{where!r} is not a Monitor file: no {', '.join(missing)} column "
                    f"(its columns are {reader.fieldnames or []}; a Monitor file has r, l, t)"
                )
            episodes = []
            for row in reader:
                try:
                    episodes.append((t0 + float(row["t"]), int(row["l"]), float(row["r"]),
                                     row.get("is_success") == "True"))  # fmt: skip
                except (TypeError, ValueError):
                    raise ValueError(
                        f"{where!r}, line {reader.line_num + 1}: expected numbers r, l (an int) "
                        f"and t, got r={row['r']!r}, l={row['l']!r}, t={row['t']!r}"
                    ) from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"cannot read the monitor file {where!r}: {err}") from None
    return episodes


def eval_curve(directory: Path) -> Curve | None:
    """The deterministic evaluations, or ``None`` where there were none.

    Raises:
        ValueError: ``eval/evaluations.npz`` is not ``EvalCallback``'s file (not an npz
            archive, or without its ``timesteps`` and ``results``), naming it and why.
    """
    path = Path(directory) / "eval" / "evaluations.npz"
    if not path.exists():
        return None
    where = f"{str(path)!r} is not EvalCallback's evaluations"
    try:
        data = np.load(path)  # no pickles: an object array or a pickle is refused
    except ValueError:  # numpy reads anything that is neither npz nor npy as a pickle
        raise ValueError(f"{where}: not an npz archive") from None
    except (OSError, EOFError, zipfile.BadZipFile) as err:
        raise ValueError(f"{where}: {err or type(err).__name__}") from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise ValueError(f"{where}: it holds one array, not an npz archive")
    arrays = {}
    with data:
        for key in ("timesteps", "results", "successes"):
            if key not in data:
                continue
            try:
                arrays[key] = data[key]
            except ValueError:  # allow_pickle=False
                raise ValueError(
                    f"{where}: its {key} array holds Python objects, not numbers"
                ) from None
            except (OSError, EOFError, zipfile.BadZipFile) as err:
                raise ValueError(f"{where}: {key}: {err or type(err).__name__}") from None
    missing = [k for k in ("timesteps", "results") if k not in arrays]
    if missing:
        raise ValueError(f"{where}: no {' or '.join(missing)} array")
    steps, results = arrays["timesteps"], arrays["results"]
    if steps.ndim != 1 or results.ndim != 2 or len(results) != len(steps):
        raise ValueError(
            f"{where}: expected timesteps of shape (N,) and results of shape (N, episodes), "
            f"got {steps.shape} and {results.shape}"
        )
    if not (np.issubdtype(steps.dtype, np.number) and np.issubdtype(results.dtype, np.number)):
        raise ValueError(f"{where}: timesteps and results must be numbers, got "
                         f"{steps.dtype} and {results.dtype}")  # fmt: skip
    successes = arrays.get("successes")
    success = (
        successes.mean(axis=1)
        if successes is not None and successes.size and successes.shape == results.shape
        else np.full(len(steps), math.nan)
    )
    return Curve(steps, success, results.mean(axis=1))


def plot(runs: list[tuple[str, Curve, Curve | None]], path: Path, title: str) -> Path | None:
    """Success rate and return against env steps, training and evaluation, of runs.

    Each run is ``(label, training curve, evaluations)``, drawn in a colour of its own, its
    training curve labelled with the episodes its points average.
    """
    plt = pyplot("learning_curve")
    if plt is None:
        return None
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for n, (label, train, evals) in enumerate(runs):
        colour = f"C{n}"
        name = f"{label}: " if len(runs) > 1 else ""
        for ax, values in ((a, train.success), (b, train.returns)):
            ax.plot(train.steps, values, lw=1.2, color=colour,
                    label=f"{name}training (mean of {train.window} episodes)")  # fmt: skip
        if evals is not None:
            for ax, values in ((a, evals.success), (b, evals.returns)):
                ax.plot(evals.steps, values, "o--", ms=3, lw=0.8, color=colour,
                        label=f"{name}evaluation (deterministic)")  # fmt: skip
    a.set(xlabel="env steps", ylabel="success rate", ylim=(-0.02, 1.02))
    b.set(xlabel="env steps", ylabel="episode return")
    fig.suptitle(title)
    for ax in (a, b):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        # 100k, 1.5M: step counts that do not run into each other under the axis.
        ax.xaxis.set_major_formatter(
            lambda x, _: f"{x / 1e6:g}M" if abs(x) >= 1e6 else f"{x / 1e3:g}k" if x else "0"
        )
    return save(fig, path)


def _label(directory: Path) -> tuple[str, str]:
    """(algorithm, env) of a run from its ``train.json``, or the directory's name.

    Raises:
        ValueError: ``train.json`` cannot be read, is not JSON or holds no mapping.
    """
    record = directory / "train.json"
    if not record.exists():
        return directory.name, "?"
    try:
        meta = json.loads(record.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"cannot read the run's record {str(record)!r}: {err}") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"the run's record {str(record)!r} is not JSON: {err}") from None
    if not isinstance(meta, dict):
        raise ValueError(f"the run's record {str(record)!r} must hold a mapping, got "
                         f"{type(meta).__name__}")  # fmt: skip
    return str(meta.get("algo", directory.name)), str(meta.get("env", "?"))


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Print and plot runs' learning curves; returns the process exit status."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.learning_curve",
        description="Success rate and return against env steps of training runs (several "
        "runs share one figure, e.g. PPO and SAC on the same env).",
    )
    parser.add_argument(
        "directories", type=Path, nargs="+", metavar="DIR", help="training runs' --out directories"
    )
    parser.add_argument("--plot", type=Path, metavar="PNG",
                        help="write the figure here (a .png, .pdf or .svg file)")  # fmt: skip
    parser.add_argument(
        "--labels", nargs="+", metavar="NAME",
        help="a name per run, in the order of the directories (default: each run's algorithm)",
    )  # fmt: skip
    parser.add_argument(
        "--offsets", nargs="+", type=int, metavar="STEPS",
        help="env steps to add to each run's, one per directory: a run started with "
        "--init-from another's final model continues where that one stopped",
    )  # fmt: skip
    parser.add_argument("--window", type=int, default=100, help="episodes per training point")
    parser.add_argument("--points", type=int, default=15, help="rows of the printed table")
    args = parser.parse_args(argv)
    check_count(parser, "--window", args.window)
    check_count(parser, "--points", args.points)
    for directory in args.directories:
        if not directory.is_dir():
            what = "is a file" if directory.exists() else "does not exist"
            parser.error(f"directory {str(directory)!r} {what}; give a training run's --out")
    if args.plot is not None:
        problem = None if args.plot.is_dir() else plot_format_problem(args.plot)
        if problem is not None:
            parser.error(f"--plot {str(args.plot)!r} {problem}")
    check_output_file(parser, "--plot", args.plot)
    if args.labels is not None and len(args.labels) != len(args.directories):
        parser.error(
            f"--labels names {len(args.labels)} runs for {len(args.directories)} directories; "
            "give one name per directory"
        )
    offsets = args.offsets if args.offsets is not None else [0] * len(args.directories)
    if len(offsets) != len(args.directories):
        parser.error(
            f"--offsets gives {len(offsets)} offsets for {len(args.directories)} directories; "
            "give one per directory"
        )
    if any(o < 0 for o in offsets):
        parser.error(f"--offsets must be env steps >= 0, got {offsets}")
    read = []
    for directory in args.directories:  # every run is read before any is printed
        try:
            read.append((training_curve(directory, args.window), *_label(directory),
                         eval_curve(directory)))  # fmt: skip
        except ValueError as err:
            parser.error(str(err))
    runs = []
    for n, (directory, (train, algo, env, evals)) in enumerate(
        zip(args.directories, read, strict=True)
    ):
        if offsets[n]:
            train = dataclasses.replace(train, steps=train.steps + offsets[n])
            if evals is not None:
                evals = dataclasses.replace(evals, steps=evals.steps + offsets[n])
        if args.labels is not None:
            algo = args.labels[n]
        runs.append((algo, env, train, evals))
        rows = np.unique(np.linspace(0, len(train.steps) - 1, args.points).astype(int))
        print(f"{algo} on {env} ({directory}): training episodes, mean of {train.window}:")
        print(f"{'env steps':>10}  {'success':>7}  {'return':>7}")
        for i in rows:
            print(f"{train.steps[i]:>10}  {train.success[i]:>7.0%}  {train.returns[i]:>7.1f}")
        if evals is not None:
            print("\ndeterministic evaluations:")
            print(f"{'env steps':>10}  {'success':>7}  {'return':>7}")
            for s, ok, r in zip(evals.steps, evals.success, evals.returns, strict=True):
                print(f"{s:>10}  {ok:>7.0%}  {r:>7.1f}")
        print()
    if args.plot is not None:
        envs = sorted({env for _, env, _, _ in runs if env != "?"}) or ["?"]
        algos = " and ".join(algo for algo, _, _, _ in runs)
        title = f"{algos} on {', '.join(envs)}" if len(runs) == 1 else ", ".join(envs)
        curves = [(algo, train, evals) for algo, _, train, evals in runs]
        written = plot(curves, args.plot, title)
        if written is not None:
            print(f"wrote {written}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
