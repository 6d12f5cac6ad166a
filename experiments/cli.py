"""The ``uav-nav`` command line: one entry point for the experiments.

Subcommands hand everything after their name to the experiment's own parser, so
``uav-nav demo --help`` and ``uav-nav benchmark --help`` show each experiment's options:

* ``uav-nav train [...]``: train a stable-baselines3 agent (``experiments.train``).
* ``uav-nav demos [...]``: record the baseline's episodes in a learner's env as a Minari
  dataset (``experiments.demos``).
* ``uav-nav bc [...]``: behaviour cloning of a stable-baselines3 policy on such a dataset
  (``experiments.bc``).
* ``uav-nav learning-curve DIR [...]``: a training run's success rate and return against env
  steps (``experiments.learning_curve``).
* ``uav-nav demo [...]``: fly the standard manoeuvres (``experiments.flight_demo``).
* ``uav-nav evaluate [...]``: evaluate a policy on an env (``experiments.evaluate``).
* ``uav-nav sweep [...]``: run a sweep of episodes or trainings, locally or on Ray
  (``experiments.sweep``).
* ``uav-nav static-study [...]``: the static-obstacle study (``experiments.static_study``).
* ``uav-nav velocity-window [...]``: the obstacle-velocity window study
  (``experiments.velocity_window``).
* ``uav-nav robustness [...]``: the baseline against wind and mass error in every env
  (``experiments.robustness``).
* ``uav-nav map [...]``: fly through a world of boxes and map it (``experiments.mapping_demo``).
* ``uav-nav frames [...]``: a frame of every view of an env, and each view's cost
  (``experiments.frames``).
* ``uav-nav benchmark SECTION [...]``: time the hot paths (``experiments.benchmark``).
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable

__all__ = ["COMMANDS", "main"]

COMMANDS: dict[str, tuple[str, str]] = {
    "evaluate": ("experiments.evaluate", "evaluate a policy on the paper's cases or random seeds"),
    "train": ("experiments.train", "train a stable-baselines3 agent (the 'learn' extra)"),
    "demos": (
        "experiments.demos",
        "record the baseline's episodes in a learner's env as a Minari dataset",
    ),
    "bc": ("experiments.bc", "behaviour cloning of an SB3 policy on a demonstrations dataset"),
    "learning-curve": (
        "experiments.learning_curve",
        "a training run's success rate and return against env steps",
    ),
    "demo": ("experiments.flight_demo", "fly the standard manoeuvres and print tracking figures"),
    "sweep": ("experiments.sweep", "run a sweep of episodes or trainings, locally or on Ray"),
    "static-study": (
        "experiments.static_study",
        "step size x map resolution x density, static obstacles",
    ),
    "velocity-window": (
        "experiments.velocity_window",
        "estimated against true obstacle speed for windows 0.01-1 s",
    ),
    "robustness": (
        "experiments.robustness",
        "the baseline against wind 0-10 m/s and mass error +-30 %% in every env",
    ),
    "map": ("experiments.mapping_demo", "fly through a world of boxes and map it from the sensor"),
    "frames": ("experiments.frames", "write a frame of every view of an env and time each view"),
    "benchmark": ("experiments.benchmark", "time the simulator's hot paths"),
}
"""Subcommand name -> (module with a ``main(argv)``, one-line help)."""


def _entry(module: str) -> Callable[..., int]:
    # Imported on demand so ``uav-nav --help`` does not load PyBullet and Numba.
    return importlib.import_module(module).main


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser: a required subcommand; what follows it is the experiment's."""
    parser = argparse.ArgumentParser(
        prog="uav-nav", description="uav-nav-env experiments: evaluation, demos and benchmarks."
    )
    sub = parser.add_subparsers(title="commands", dest="command", required=True)
    for name, (_, help_text) in COMMANDS.items():
        # No -h of its own: ``uav-nav demo --help`` must reach the experiment's parser.
        sub.add_parser(name, help=help_text, add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``uav-nav``; returns the process exit status."""
    # The subcommand's parser knows no options, so every argument after the subcommand comes
    # back unparsed, in order, and is forwarded as is.
    args, rest = build_parser().parse_known_args(argv)
    module, _ = COMMANDS[args.command]
    return _entry(module)(rest, prog=f"uav-nav {args.command}")


if __name__ == "__main__":
    raise SystemExit(main())
