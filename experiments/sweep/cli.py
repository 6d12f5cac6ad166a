"""The sweep's command line (``python -m experiments.sweep``, ``uav-nav sweep``)."""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments._args import check_output_file, name_value, nested_settings
from experiments.episodes import check_policy_spec
from experiments.sweep.backends import BACKENDS
from experiments.sweep.engine import sweep
from experiments.sweep.spec import Run, SweepError, read_spec, runs_from_spec
from experiments.sweep.summary import format_summary, group_summary
from uav_nav_env.envs.registration import ENVS

__all__ = ["build_parser", "main"]

SETTINGS = ("env_kwargs", "policy_kwargs", "train")
"""What ``--set HEAD.NAME=VALUE`` sets on every run."""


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
    parser.add_argument(
        "--set", type=name_value, action="append", default=[], metavar="NAME=VALUE",
        help="env_kwargs.X=V, policy_kwargs.X=V or train.X=V on every run (V read as YAML; "
        "repeat for more)",
    )  # fmt: skip
    parser.add_argument(
        "--grid", type=name_value, action="append", default=[], metavar="NAME=[..]",
        help="a grid axis, e.g. env_kwargs.density=[sparse,dense]",
    )  # fmt: skip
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
    # Seeds or cases from the command line replace the file's, whichever it had.
    for given, other in (("seeds", "cases"), ("cases", "seeds")):
        if getattr(args, given) is not None and getattr(args, other) is None:
            spec.pop(other, None)
    try:
        settings = nested_settings(args.set, SETTINGS)
    except ValueError as err:
        raise SweepError(str(err)) from None
    for head, values in settings.items():
        spec[head] = {**dict(spec.get(head) or {}), **values}
    _refuse_shadowed(spec, args, settings)
    if args.grid:
        grid = dict(spec.get("grid") or {})
        for name, value in args.grid:
            grid[name] = value if isinstance(value, list) else [value]
        spec["grid"] = grid
    return spec


def _refuse_shadowed(
    spec: dict[str, Any], args: argparse.Namespace, settings: dict[str, dict[str, Any]]
) -> None:
    """Refuse a command-line setting that the file's ``runs`` or ``grid`` set run by run.

    They are laid over the file's top level, where the command line writes: the setting
    would be lost in every run they set it for.
    """
    given = [n for n in ("env", "policy", "seeds", "seed_start", "cases")
             if getattr(args, n) is not None]  # fmt: skip
    given += [f"{head}.{name}" for head, values in settings.items() for name in values]
    runs, axes = spec.get("runs"), spec.get("grid")
    variants: list[Any] = runs if isinstance(runs, list) else []
    grid: dict[str, Any] = axes if isinstance(axes, dict) else {}
    for name in given:
        flag = f"--set {name}" if "." in name else f"--{name.replace('_', '-')}"
        if name in grid:
            raise SweepError(f"{flag}: the file's grid sets {name} run by run; change the grid")
        for v in variants:
            if isinstance(v, dict) and _sets(v, name):
                raise SweepError(
                    f"{flag}: the file's runs set {name} for a run ({v}); change it there"
                )


def _sets(variant: dict[str, Any], name: str) -> bool:
    """Whether a variant sets ``name``.

    ``head.sub`` inside its mapping; seeds and cases, one choice, set each other.
    """
    head, _, sub = name.partition(".")
    if sub:
        inner = variant.get(head)
        return isinstance(inner, dict) and sub in inner
    if head in ("seeds", "cases"):
        return "seeds" in variant or "cases" in variant
    return head in variant


def _check_models(runs: Sequence[Run]) -> None:
    """Every ``sb3:PATH`` of the evaluation runs names a saved model here."""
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
    if args.backend == "ray" and args.workers != 1:
        parser.error("--workers sets local processes; Ray spreads the runs over its cluster")
    group_by = [g.strip() for g in args.group_by.split(",")] if args.group_by.strip() else []
    if not all(group_by):
        parser.error(f"--group-by must be parameter names, comma-separated, with no empty "
                     f"items, got {args.group_by!r}")  # fmt: skip
    check_output_file(parser, "--out", args.out)
    try:
        runs = runs_from_spec(_spec_from_args(args))
        if args.backend == "local":  # Ray's workers may see other files than this machine
            _check_models(runs)
        # A group needs the parameter in every run (the summary groups every record).
        names = set.intersection(*(set(r.params()) for r in runs)) if runs else set()
        unknown = [g for g in group_by if g not in names]
        if unknown:  # before any run, not after the whole sweep
            raise SweepError(f"cannot group by {unknown}; every run has {sorted(names)}")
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
