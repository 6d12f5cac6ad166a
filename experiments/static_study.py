"""The static-obstacle study: waypoint step size x map resolution x obstacle density.

The paper expects a trade-off: "in an open space with fewer obstacles, large waypoint step size
results in faster converging to the target position. However, in a crowded working environment,
a small step size is needed to detect all obstacles"; and "higher map resolution gives a better
representation of the complicated part of the working environment" at a computational cost.
Its own table for this case is missing from our copy, so this study is the reference.

For every (step, resolution, density) the baseline flies the same ``--seeds`` random worlds of
``UavStaticObstacles-v1`` (seeds 0..N-1 per density). The map resolution is the octree's; the
policy sees it through a 0.2 m window (``map_window_cell``), large enough for the step plus the
check margin, so only what the map knows changes with the resolution. The env's default rig
follows the resolution (cube-map faces with rays one cell apart at 2.5 m: 25, 50 and 100 pixels
at 0.2, 0.1 and 0.05 m), so a finer map pays in rays as well as cells. Figures per cell:
success rate, time to target and path length (successful episodes), collisions, policy
milliseconds per decision, rays per capture and sensing milliseconds per capture (the six
cameras' cast and the map's insert, fused). The episodes run through ``experiments.sweep``:
``--workers`` local processes (or ``--backend ray``), and ``--out FILE.jsonl`` streams them to
a file so a study started again flies only what is missing. Timings from parallel runs share
the machine.

Run ``python -m experiments.static_study --help`` (or ``uav-nav static-study --help``).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments._args import (
    check_count,
    check_output_dir,
    check_output_file,
    comma_list,
    name_in,
    number_in,
)
from experiments._plotting import pyplot, save
from experiments._table import percent, text_table
from experiments.sweep import BACKENDS, Run, SweepError, sweep
from uav_nav_env.envs.registration import LATEST
from uav_nav_env.mapping.base import MAX_RESOLUTION, MIN_RESOLUTION, WINDOW_LEVELS
from uav_nav_env.scenarios.static_obstacles import DENSITIES

__all__ = ["StudyCell", "main", "run_cell"]

ENV = LATEST["UavStaticObstacles"]
STEPS = (0.5, 1.0, 2.0)
RESOLUTIONS = (0.05, 0.1, 0.2)
WINDOW_CELL = 0.2
CHECK_ROOM = 1.5
"""Window half extent beyond the step: the check margin plus the velocity drift, m."""


@dataclass
class StudyCell:
    """The figures of one (step, resolution, density) over its seeds."""

    step: float
    resolution: float
    density: str
    episodes: int
    success_rate: float
    time_s: float
    path_m: float
    collisions: int
    policy_ms: float
    rays: int
    sensing_ms: float
    failures: list[int]


def cell_runs(step: float, resolution: float, density: str, seeds: Sequence[int]) -> list[Run]:
    """The sweep runs of one (step, resolution, density): one episode per seed."""
    half = max(2.0, step + CHECK_ROOM)
    env_kwargs = {
        "density": density, "map_resolution": resolution,
        "map_window_cell": max(WINDOW_CELL, resolution), "map_window": [half, half, half],
        "max_offset": max(1.0, step),
    }  # fmt: skip
    return [
        Run(env=ENV, seed=int(s), env_kwargs=env_kwargs, policy_kwargs={"step": step})
        for s in seeds
    ]


def cell_from_records(
    step: float, resolution: float, density: str, records: Sequence[dict[str, Any]]
) -> StudyCell:
    """One setting's figures from its runs' records."""
    res = [r["result"] for r in records]
    ok = [r for r in res if r["success"]]
    captures = sum(r["captures"] for r in res)
    sensing_s = sum(r["sensing_ms"] * r["captures"] for r in res if r["captures"]) / 1e3
    return StudyCell(
        step=step, resolution=resolution, density=density, episodes=len(res),
        success_rate=len(ok) / len(res),
        time_s=float(np.mean([r["time_s"] for r in ok])) if ok else math.nan,
        path_m=float(np.mean([r["path_m"] for r in ok])) if ok else math.nan,
        collisions=sum(bool(r["collision"]) for r in res),
        policy_ms=float(np.mean([r["policy_ms"] for r in res])), rays=int(res[-1]["rays"]),
        sensing_ms=sensing_s / max(captures, 1) * 1e3,
        failures=[int(r["seed"]) for r in res if not r["success"]],
    )  # fmt: skip


def run_cell(step: float, resolution: float, density: str, seeds: Sequence[int]) -> StudyCell:
    """Fly the seeds at one setting of the study, in this process."""
    outcomes = sweep(cell_runs(step, resolution, density, seeds))
    return cell_from_records(step, resolution, density, [o.record for o in outcomes])


def format_table(cells: list[StudyCell]) -> str:
    """One row per setting."""
    header = ("density", "step [m]", "res [m]", "success", "time [s]", "path [m]", "collisions",
              "policy [ms]", "rays", "sensing [ms]")  # fmt: skip
    rows = [
        (c.density, f"{c.step:g}", f"{c.resolution:g}", _success(c), f"{c.time_s:.1f}",
         f"{c.path_m:.1f}", str(c.collisions), f"{c.policy_ms:.2f}", str(c.rays),
         f"{c.sensing_ms:.2f}")
        for c in cells
    ]  # fmt: skip
    return text_table(header, rows)


def _success(c: StudyCell) -> str:
    """The cell's success rate as a per cent (100 % only if every episode succeeded)."""
    return percent(c.episodes - len(c.failures), c.episodes)


def save_heatmaps(cells: list[StudyCell], directory: Path) -> list[Path]:
    """Success rate and time to target over step x resolution, one panel per density."""
    plt = pyplot("static_study")
    if plt is None:
        return []
    directory.mkdir(parents=True, exist_ok=True)
    densities = sorted({c.density for c in cells}, key=lambda d: DENSITIES.get(d, 0.0))
    steps = sorted({c.step for c in cells})
    resolutions = sorted({c.resolution for c in cells})
    written = []
    for key, title, fmt in (
        ("success_rate", "success rate", _success),
        ("time_s", "time to target [s]", lambda c: f"{c.time_s:.1f}"),
    ):
        fig, axes = plt.subplots(
            1, len(densities), figsize=(4.2 * len(densities), 3.8), squeeze=False
        )
        for ax, d in zip(axes[0], densities, strict=True):
            grid = np.full((len(steps), len(resolutions)), np.nan)
            texts = np.full(grid.shape, "-", dtype=object)
            for c in cells:
                if c.density == d:
                    at = steps.index(c.step), resolutions.index(c.resolution)
                    grid[at] = getattr(c, key)
                    texts[at] = "-" if math.isnan(grid[at]) else fmt(c)
            rate = key == "success_rate"
            im = ax.imshow(grid, origin="lower", cmap="viridis" if rate else "magma_r",
                           vmin=0.0 if rate else None, vmax=1.0 if rate else None)  # fmt: skip
            for (i, j), v in np.ndenumerate(grid):
                ax.text(j, i, texts[i, j], ha="center", va="center",
                        color="w" if key == "success_rate" and v < 0.6 else "k")  # fmt: skip
            ax.set(xticks=range(len(resolutions)), xticklabels=[f"{r:g}" for r in resolutions],
                   yticks=range(len(steps)), yticklabels=[f"{s:g}" for s in steps],
                   xlabel="map resolution [m]", ylabel="step [m]")  # fmt: skip
            ax.set_title(f"{d}: {title}")
            fig.colorbar(im, ax=ax, shrink=0.8)
        written.append(save(fig, directory / f"static_study_{key}.png"))
    return written


MAX_STEP = 5.0
"""Largest step of the study, m: the window grows with it (a 5 m step sees a 13 m cube)."""


def _resolution(text: str) -> float:
    res = number_in(MIN_RESOLUTION, MAX_RESOLUTION, "m", noun="numbers")(text)
    ratio = max(WINDOW_CELL, res) / res
    if not any(abs(ratio - 2**k) < 1e-6 for k in range(WINDOW_LEVELS + 1)):
        raise argparse.ArgumentTypeError(
            f"resolution {text} m does not divide the {WINDOW_CELL} m window cell by 1, 2, 4, 8 "
            f"or 16; use one of 0.2, 0.1, 0.05, 0.025, 0.0125 or one above {WINDOW_CELL}"
        )
    return res


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.static_study",
        description="Step size x map resolution x density for the static-obstacle baseline.",
    )
    parser.add_argument("--seeds", type=int, default=5, help="worlds per setting (default 5)")
    step = number_in(0.0, MAX_STEP, "m", open_lo=True, noun="numbers")
    parser.add_argument(
        "--steps", type=comma_list(step, "steps"), default=list(STEPS),
        help=f"waypoint steps in (0, {MAX_STEP:g}] m, e.g. 0.5,1,2",
    )  # fmt: skip
    parser.add_argument(
        "--resolutions", type=comma_list(_resolution, "map resolutions"),
        default=list(RESOLUTIONS), help="map cell sizes, m, e.g. 0.05,0.1,0.2",
    )  # fmt: skip
    parser.add_argument(
        "--densities", type=comma_list(name_in(DENSITIES, "density"), "densities"),
        default=["sparse", "medium", "dense"],
        help=f"comma-separated, of {', '.join(sorted(DENSITIES))}",
    )  # fmt: skip
    parser.add_argument(
        "--workers",
        "--jobs",
        dest="workers",
        type=int,
        default=1,
        help="local processes flying episodes in parallel (default 1)",
    )
    parser.add_argument("--backend", choices=BACKENDS, default="local",
                        help="where the episodes run (see experiments.sweep)")  # fmt: skip
    parser.add_argument("--out", type=Path, metavar="FILE.jsonl",
                        help="stream episodes here; a study started again skips them")  # fmt: skip
    parser.add_argument("--json", type=Path, metavar="OUT")
    parser.add_argument("--csv", type=Path, metavar="OUT")
    parser.add_argument("--plots", type=Path, metavar="DIR", help="write the heatmaps here")
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Run the study; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    densities = args.densities
    check_count(parser, "--seeds", args.seeds)
    check_count(parser, "--workers", args.workers)
    for option, path in (("--out", args.out), ("--json", args.json), ("--csv", args.csv)):
        check_output_file(parser, option, path)
    check_output_dir(parser, "--plots", args.plots)
    grid = list(itertools.product(densities, args.steps, args.resolutions))
    t0 = time.perf_counter()
    seeds = range(args.seeds)
    per_cell = {point: cell_runs(point[1], point[2], point[0], seeds) for point in grid}
    runs = [r for rs in per_cell.values() for r in rs]
    left = {point: len(rs) for point, rs in per_cell.items()}
    finished: list[tuple[str, float, float]] = []

    def report(n: int, total: int, run: Run, record: dict[str, Any]) -> None:
        kw = run.env_kwargs
        point = (kw["density"], float(run.policy_kwargs["step"]), float(kw["map_resolution"]))
        left[point] -= 1
        if left[point] == 0:
            finished.append(point)
            print(f"[{len(finished)}/{len(grid)}] {point[0]} step {point[1]:g} res "
                  f"{point[2]:g} done ({n}/{total} episodes, {time.perf_counter() - t0:.0f} s)",
                  file=sys.stderr, flush=True)  # fmt: skip

    try:
        outcomes = sweep(runs, backend=args.backend, workers=args.workers, out=args.out,
                         progress=report)  # fmt: skip
    except SweepError as err:
        parser.error(str(err))
    by_key = {o.record["key"]: o.record for o in outcomes}
    cells = [
        cell_from_records(step, res, d, [by_key[r.key] for r in per_cell[(d, step, res)]])
        for d, step, res in grid
    ]
    print(format_table(cells))
    if args.json is not None:
        args.json.write_text(
            json.dumps([asdict(c) for c in cells], indent=2) + "\n", encoding="utf-8"
        )
        print(f"wrote {args.json}")
    if args.csv is not None:
        with args.csv.open("w", newline="", encoding="utf-8") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(asdict(cells[0])))
            writer.writeheader()
            for c in cells:
                writer.writerow(asdict(c))
        print(f"wrote {args.csv}")
    if args.plots is not None:
        for path in save_heatmaps(cells, args.plots):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
