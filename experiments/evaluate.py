"""Evaluate any policy on any env: the paper's cases or random seeds, as tables, files and plots.

The episodes and their figures are ``experiments.episodes``' (its docstring lists them); they
run through the sweep engine (``experiments.sweep``: ``--workers`` local processes, or Ray).
This module is the command line, the per-episode table, the summary line and the files.

Plots show the zones dashed and the target as an asterisk (as the paper's Fig. 9), the
obstacles (grey) and the occupied cells of the final map (dots), and the moving obstacles'
paths (orange, with the closest approach dotted, as Figs. 13-17), top-down and in 3-D. Where
the map marked cells occupied, a third figure shows them in 3-D, coloured by height, beside
the true obstacles (``*_map.png``).

``--json OUT`` writes the summary and every episode's figures, with the settings: ``env_kwargs``
as given (``--set env_kwargs.NAME=VALUE``) and ``flown_env_kwargs``, those the episodes' envs
were made with (a saved model's card's ``env_kwargs`` with the given ones on top; ``null``
for a saved model under ``--backend ray``, whose card is read where the episodes run). Each
case is flown once: a case given twice is refused (it would be counted twice).

``--video DIR`` writes an mp4 per episode (``experiments.video``: each episode is flown again
with rendering, which never changes it), in the chase view unless ``--video-view`` says
otherwise. ``--rerun FILE.rrd`` logs every episode to a Rerun recording
(``experiments.rerun_log``, the ``rerun`` extra).

Run ``python -m experiments.evaluate --help`` (or ``uav-nav evaluate --help``).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import numbers
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments._args import (
    check_count,
    check_output_dir,
    check_output_file,
    name_value,
    nested_settings,
)
from experiments._plotting import pyplot, save
from experiments._table import percent, text_table
from experiments.episodes import (
    EpisodeResult,
    check_policy_spec,
    flown_env_kwargs,
    model_env_id,
    model_env_kwargs,
    summary,
)
from experiments.sweep import Run, SweepError, sweep
from experiments.video import (
    VIDEO_SIZE,
    VIEWS,
    check_video_size,
    record_video,
    video_writer_problem,
)
from uav_nav_env.envs.registration import CASES, ENVS, LATEST

__all__ = ["evaluate", "format_table", "main", "save_plots"]

SETTINGS = ("env_kwargs", "policy_kwargs")
"""What ``--set HEAD.NAME=VALUE`` sets, as the sweep's ``--set`` does."""


def evaluate(
    env_id: str, policy_spec: str, cases: Sequence[str] = (), seeds: int = 0,
    seed_start: int = 0, progress: Callable[[str], None] | None = None, *,
    workers: int = 1, backend: str = "local", policy_kwargs: dict[str, Any] | None = None,
    **env_kwargs: Any,
) -> list[EpisodeResult]:  # fmt: skip
    """Run the paper's ``cases`` (seed ``seed_start`` each) or ``seeds`` random layouts.

    ``env_kwargs`` go to ``gym.make`` for every episode, ``policy_kwargs`` to the policy. The
    episodes run through ``experiments.sweep`` (``workers`` local processes, or Ray with
    ``backend="ray"``); the results come back in order, with their paths.

    Raises:
        ValueError: Neither or both of ``cases`` and ``seeds``, a case given twice (it would be
            flown once and counted twice), ``seeds`` not a non-negative int, or a run the
            sweep refuses.
    """
    if isinstance(seeds, bool) or not isinstance(seeds, numbers.Integral) or seeds < 0:
        raise ValueError(f"seeds must be a non-negative int (a number of layouts), got {seeds!r}")
    if bool(cases) == bool(seeds):
        raise ValueError("give either cases or a number of seeds")
    twice = [c for i, c in enumerate(cases) if c in cases[:i]]
    if twice:
        raise ValueError(f"case {twice[0]!r} given twice: each case is flown once")
    common: dict[str, Any] = {"env": env_id, "policy": policy_spec, "env_kwargs": env_kwargs,
              "policy_kwargs": policy_kwargs or {}}  # fmt: skip
    try:
        runs = (
            [Run(seed=seed_start, case=c, **common) for c in cases]
            if cases
            else [Run(seed=s, **common) for s in range(seed_start, seed_start + int(seeds))]
        )
    except SweepError as err:
        raise ValueError(str(err)) from None

    def report(n: int, total: int, run: Run, record: dict[str, Any]) -> None:
        if progress is not None:
            r = record["result"]
            progress(f"[{n}/{total}] {run.label}: {r['end']}, {r['steps']} steps")

    outcomes = sweep(runs, backend=backend, workers=workers, keep_episodes=True,
                     progress=report)  # fmt: skip
    return [o.episode for o in outcomes]


COLUMNS = (
    ("label", "case", "{}"),
    ("success", "success", "{}"),
    ("time_s", "time [s]", "{:.1f}"),
    ("path_m", "path [m]", "{:.1f}"),
    ("ratio", "ratio", "{:.3f}"),
    ("min_zone_m", "min zone [m]", "{:.2f}"),
    ("min_separation_m", "min sep [m]", "{:.2f}"),
    ("min_clearance_m", "min clear [m]", "{:.2f}"),
    ("in_zone_s", "in zone [s]", "{:.1f}"),
    ("collision", "collision", "{}"),
    ("max_tilt_deg", "max tilt [deg]", "{:.1f}"),
    ("policy_ms", "policy [ms]", "{:.3f}"),
)


def format_table(results: list[EpisodeResult]) -> str:
    """The per-episode table (one row per case or seed)."""
    # The distances to obstacles only where the env has some (never within reach: inf).
    optional = ("min_separation_m", "min_clearance_m")
    columns = [
        c for c in COLUMNS
        if c[0] not in optional or any(math.isfinite(getattr(r, c[0])) for r in results)
    ]  # fmt: skip
    rows = [[fmt.format(getattr(r, key)) for key, _, fmt in columns] for r in results]
    header = [title for _, title, _ in columns]
    return text_table(header, rows)


def save_plots(results: list[EpisodeResult], directory: Path, title: str) -> list[Path]:
    """Top-down and 3-D trajectory plots per episode, and one figure of all of them."""
    plt = pyplot("evaluate")
    if plt is None:
        return []
    directory.mkdir(parents=True, exist_ok=True)
    written = []

    def top_down(ax: Any, r: EpisodeResult) -> None:
        for z in r.scenario.get("zones", []):
            xmin, xmax, ymin, ymax = z
            ax.plot([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin], "k--", lw=1)
        from matplotlib.patches import Circle, Rectangle

        for (cx, cy, _), (hx, hy, _) in r.scenario.get("boxes", []):
            ax.add_patch(Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color="0.6", alpha=0.6))
        for (cx, cy, _), radius, _ in r.scenario.get("cylinders", []):
            ax.add_patch(Circle((cx, cy), radius, color="0.4", alpha=0.7))
        if len(r.occupied):
            ax.scatter(r.occupied[:, 0], r.occupied[:, 1], s=0.3, c="k", alpha=0.3, lw=0)
        ax.plot(r.path[:, 0], r.path[:, 1], "-", lw=1.6, color="tab:blue")
        if r.obstacles.size:
            # The moving obstacles' paths (as the paper's Figs. 13-17), and where the UAV and
            # the nearest one came closest.
            for m in range(r.obstacles.shape[1]):
                ax.plot(r.obstacles[:, m, 0], r.obstacles[:, m, 1], "-", lw=1.4,
                        color="tab:orange")  # fmt: skip
                ax.plot(*r.obstacles[0, m, :2], "o", ms=4, color="tab:orange")
            gaps = np.linalg.norm(r.obstacles - r.path[:, None, :], axis=2)
            k, j = (int(v) for v in np.unravel_index(int(np.argmin(gaps)), gaps.shape))
            ax.plot([r.path[k, 0], r.obstacles[k, j, 0]], [r.path[k, 1], r.obstacles[k, j, 1]],
                    ":", color="k", lw=1)  # fmt: skip
        tx, ty, _ = r.scenario["target"]
        ax.plot([tx], [ty], "*", ms=12, color="tab:red")
        ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal",
               title=f"{r.label}: {r.end}, ratio {r.ratio:.3f}")  # fmt: skip
        ax.grid(True, alpha=0.3)

    for r in results:
        slug = r.label.replace(" ", "_").replace(".", "_")
        fig, ax = plt.subplots(figsize=(6, 5))
        top_down(ax, r)
        written.append(save(fig, directory / f"{title}_{slug}_xy.png"))
        fig = plt.figure(figsize=(7, 5))
        ax3 = fig.add_subplot(projection="3d")
        ax3.plot(r.path[:, 0], r.path[:, 1], r.path[:, 2], lw=1.5)
        for m in range(r.obstacles.shape[1] if r.obstacles.size else 0):
            o = r.obstacles[:, m]
            ax3.plot(o[:, 0], o[:, 1], o[:, 2], lw=1.3, color="tab:orange")
        if len(r.occupied):
            o = r.occupied[:: max(1, len(r.occupied) // 4000)]
            ax3.scatter(o[:, 0], o[:, 1], o[:, 2], s=0.5, c="0.3", alpha=0.3, lw=0)
        for z in r.scenario.get("zones", []):
            xmin, xmax, ymin, ymax = z
            top = max(3.0, float(r.path[:, 2].max()) + 1.0)
            for x, y in ((xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)):
                ax3.plot([x, x], [y, y], [0, top], "k--", lw=0.8)
            ax3.plot(
                [xmin, xmax, xmax, xmin, xmin],
                [ymin, ymin, ymax, ymax, ymin],
                [top] * 5,
                "k--",
                lw=0.8,
            )
        tx, ty, tz = r.scenario["target"]
        ax3.scatter([tx], [ty], [tz], marker="*", s=120, color="tab:red")
        ax3.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title=f"{r.label} (3-D)")
        written.append(save(fig, directory / f"{title}_{slug}_3d.png"))
        if len(r.occupied):
            written.append(save_map_figure(r, directory / f"{title}_{slug}_map.png"))
    if 1 < len(results) <= 9:
        cols = 2 if len(results) <= 4 else 3
        rows = math.ceil(len(results) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(6 * cols, 4.6 * rows), squeeze=False)
        for ax, r in zip(axes.flat, results, strict=False):
            top_down(ax, r)
        for ax in list(axes.flat)[len(results) :]:
            ax.axis("off")
        written.append(save(fig, directory / f"{title}_all.png"))
    return written


def save_map_figure(r: EpisodeResult, path: Path) -> Path:
    """The cells the map marked occupied (3-D, coloured by height) beside the true obstacles."""
    plt = pyplot()
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(12, 5.2))
    cells = r.occupied
    boxes = r.scenario.get("boxes", [])
    cylinders = r.scenario.get("cylinders", [])
    # The same box on both panels: the obstacles, the path and the map's cells.
    parts = [r.path, cells]
    for (cx, cy, cz), (hx, hy, hz) in boxes:
        parts.append(np.array([[cx - hx, cy - hy, cz - hz], [cx + hx, cy + hy, cz + hz]]))
    for (cx, cy, cz), radius, height in cylinders:
        parts.append(np.array([[cx - radius, cy - radius, cz - height / 2],
                               [cx + radius, cy + radius, cz + height / 2]]))  # fmt: skip
    every = np.concatenate(parts)
    lo, hi = every.min(axis=0), every.max(axis=0)
    lo[2] = 0.0
    top = float(max(hi[2], 1.0))
    axes = []
    for n, name in enumerate(("the map's occupied cells", "the true obstacles")):
        ax = fig.add_subplot(1, 2, n + 1, projection="3d")
        ax.plot(r.path[:, 0], r.path[:, 1], r.path[:, 2], lw=1.6, color="tab:blue")
        tx, ty, tz = r.scenario["target"]
        ax.scatter([tx], [ty], [tz], marker="*", s=120, color="tab:red")
        ax.set(
            xlim=(lo[0], hi[0]),
            ylim=(lo[1], hi[1]),
            zlim=(0.0, top),
            xlabel="x [m]",
            ylabel="y [m]",
            zlabel="z [m]",
            title=f"{r.label}: {name}",
        )
        ax.set_box_aspect((hi[0] - lo[0], hi[1] - lo[1], top))  # fmt: skip
        axes.append(ax)
    shown = cells[:: max(1, len(cells) // 15000)]
    dots = axes[0].scatter(shown[:, 0], shown[:, 1], shown[:, 2], c=shown[:, 2], cmap="viridis",
                           vmin=0.0, vmax=top, s=2.0, lw=0, depthshade=False)  # fmt: skip
    fig.colorbar(dots, ax=axes[0], shrink=0.6, pad=0.14, label="cell height [m]")
    faces = []
    for (cx, cy, cz), (hx, hy, hz) in boxes:
        x0, x1, y0, y1, z0, z1 = cx - hx, cx + hx, cy - hy, cy + hy, cz - hz, cz + hz
        corners = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                            [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]])  # fmt: skip
        for quad in ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6),
                     (3, 0, 4, 7)):  # fmt: skip
            faces.append(corners[list(quad)])
    for (cx, cy, cz), radius, height in cylinders:
        a = np.linspace(0.0, 2.0 * np.pi, 25)
        z0, z1 = cz - height / 2, cz + height / 2
        for a0, a1 in itertools.pairwise(a):
            x = cx + radius * np.cos([a0, a1, a1, a0])
            y = cy + radius * np.sin([a0, a1, a1, a0])
            faces.append(np.stack([x, y, [z0, z0, z1, z1]], axis=1))
    if faces:
        axes[1].add_collection3d(Poly3DCollection(faces, facecolor="0.65", edgecolor="0.4",
                                                  linewidths=0.2, alpha=0.9))  # fmt: skip
    return save(fig, path)


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.evaluate",
        description="Evaluate a policy on an env over the paper's cases or random seeds.",
    )
    parser.add_argument(
        "--env", default=None, choices=sorted(ENVS),
        help=f"the env (default: a saved model's card's, else {LATEST['UavRestrictedArea']})",
    )  # fmt: skip
    parser.add_argument("--policy", default="baseline", help="baseline, random or sb3:PATH")
    which = parser.add_mutually_exclusive_group()
    which.add_argument(
        "--cases", nargs="+", metavar="C",
        help=f"paper cases, e.g. {' '.join(CASES[LATEST['UavRestrictedArea']])} (each once)",
    )  # fmt: skip
    which.add_argument("--seeds", type=int, metavar="N", help="N random layouts (seeds 0..N-1)")
    parser.add_argument("--seed-start", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--workers", type=int, default=1, help="local processes (default 1)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="where the episodes run (see experiments.sweep)")  # fmt: skip
    parser.add_argument(
        "--set", type=name_value, action="append", default=[], metavar="NAME=VALUE",
        help="env_kwargs.NAME=VALUE goes to gym.make for every episode (an agent trained with "
        "env kwargs is evaluated with them, e.g. --set env_kwargs.observation=learning --set "
        "env_kwargs.action_mode=velocity); policy_kwargs.NAME=VALUE to the policy (the "
        "baseline's parameters, e.g. policy_kwargs.step=1.0). VALUE is read as YAML (3, "
        "velocity, [1, 2], {a: 1}); repeat for more, as uav-nav sweep's --set",
    )  # fmt: skip
    parser.add_argument("--json", type=Path, metavar="OUT",
                        help="write results and summary, with the env kwargs given "
                        "(env_kwargs) and those the episodes flew in (flown_env_kwargs: a "
                        "saved model's card's, the given ones on top)")  # fmt: skip
    parser.add_argument("--csv", type=Path, metavar="OUT", help="write one row per episode")
    parser.add_argument("--plots", type=Path, metavar="DIR", help="write trajectory plots here")
    parser.add_argument("--video", type=Path, metavar="DIR",
                        help="write an mp4 per episode here (each episode flown again with "
                        "rendering, which never changes it)")  # fmt: skip
    parser.add_argument("--video-view", choices=VIEWS,
                        help="the videos' view (default chase; with --video)")  # fmt: skip
    parser.add_argument("--video-size", type=int, nargs=2, metavar=("W", "H"),
                        help=f"the videos' frame size, pixels, even (default "
                        f"{VIDEO_SIZE[0]} {VIDEO_SIZE[1]}; with --video)")  # fmt: skip
    parser.add_argument(
        "--rerun",
        type=Path,
        metavar="FILE.rrd",
        help="log every episode to a Rerun recording (the 'rerun' extra)",
    )
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Run the evaluation; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    try:
        trained_in = model_env_id(args.policy)
    except ValueError as err:
        parser.error(str(err))
    if args.env is None:
        # A saved model flies the env its card says it was trained in.
        args.env = trained_in if trained_in in ENVS else LATEST["UavRestrictedArea"]
    elif trained_in is not None and trained_in != args.env:
        print(
            f"note: the model card says {args.policy} was trained in {trained_in}; flying it "
            f"in {args.env}",
            file=sys.stderr,
        )
    known = CASES.get(args.env, ())
    cases = args.cases if args.cases else ([] if args.seeds else list(known))
    check_count(parser, "--seeds", args.seeds)
    check_count(parser, "--workers", args.workers)
    if args.backend == "ray" and args.workers != 1:
        parser.error("--workers sets local processes; Ray spreads the episodes over its cluster")
    if args.seed_start < 0:
        parser.error(f"--seed-start must be a non-negative int, got {args.seed_start}")
    for i, c in enumerate(cases):
        if c not in known:
            parser.error(f"unknown case {c!r} for {args.env}; its cases are {sorted(known)}")
        if c in cases[:i]:
            parser.error(f"--cases: {c!r} given twice; give each case once")
    try:
        settings = nested_settings(args.set, SETTINGS)
    except ValueError as err:
        parser.error(str(err))
    env_kwargs, policy_kwargs = settings.get("env_kwargs", {}), settings.get("policy_kwargs", {})
    # A Ray cluster's workers may see other files than this machine: the model is looked for
    # here only when the runs are.
    if args.backend == "local" or not args.policy.startswith("sb3:"):
        try:
            check_policy_spec(args.policy)
        except ValueError as err:
            parser.error(f"--policy {args.policy!r}: {err}")
    if (args.video is not None or args.rerun is not None) and args.backend != "local":
        try:  # the videos and the recording fly the episodes again on this machine
            check_policy_spec(args.policy)
        except ValueError as err:
            parser.error(f"--video and --rerun fly the episodes again here: --policy "
                         f"{args.policy!r}: {err}")  # fmt: skip
    check_output_file(parser, "--json", args.json)
    check_output_file(parser, "--csv", args.csv)
    outputs = [(o, getattr(args, o[2:])) for o in ("--json", "--csv", "--rerun")]
    outputs = [(o, p) for o, p in outputs if p is not None]
    for i, (option, path) in enumerate(outputs):
        for other, earlier in outputs[:i]:
            if path.resolve() == earlier.resolve():
                parser.error(f"{other} and {option} name the same file {str(path)!r}: give "
                             "each its own file")  # fmt: skip
    if args.video is None:
        named = [f"--video-{n}" for n in ("view", "size") if getattr(args, f"video_{n}")]
        if named:
            parser.error(f"{' and '.join(named)} set the videos: give them with --video DIR")
    view = args.video_view or "chase"
    size = tuple(args.video_size or VIDEO_SIZE)
    check_output_dir(parser, "--plots", args.plots)
    check_output_dir(parser, "--video", args.video)
    if args.video is not None:
        problem = video_writer_problem()
        if problem is not None:
            parser.error(f"--video: {problem}")
        try:
            check_video_size(size)
        except ValueError:
            w, h = size
            parser.error(f"--video-size must be two even ints in [16, 4096], got {w} {h}")
    if args.rerun is not None:
        check_output_file(parser, "--rerun", args.rerun)
        from experiments.rerun_log import rerun_problem

        problem = rerun_problem()
        if problem is not None:
            parser.error(f"--rerun: {problem}")
    try:
        results = evaluate(
            args.env, args.policy, cases, args.seeds or 0, args.seed_start,
            progress=lambda line: print(line, file=sys.stderr, flush=True),
            workers=args.workers, backend=args.backend, policy_kwargs=policy_kwargs,
            **env_kwargs,
        )  # fmt: skip
    except (ValueError, RuntimeError) as err:  # RuntimeError: render_mode="human", no display
        parser.error(str(err))
    if cases:
        title = "table_I" if args.env.startswith("UavRestrictedArea-") else "cases"
    else:
        title = f"seeds_{args.seed_start}_{args.seed_start + len(results) - 1}"
    given = "".join(f", {head} {json.dumps(v)}" for head, v in settings.items())
    carded = model_env_kwargs(args.policy) if args.backend == "local" else {}
    if carded:
        given += f", env_kwargs from the model card {json.dumps(carded)}"
    # What the episodes' envs were made with (as the sweep makes them): unknown here for a
    # saved model whose card the Ray workers read.
    flown = (
        flown_env_kwargs(args.policy, env_kwargs)
        if args.backend == "local" or not args.policy.startswith("sb3:")
        else None
    )
    print(f"\n{args.env}, policy {args.policy}{given}\n")
    print(format_table(results))
    s = summary(results)
    print(
        f"\nsuccess {percent(s['episodes'] - len(s['failures']), s['episodes'])} of "
        f"{s['episodes']}, intrusions {s['intrusions']}, "
        f"collisions {s['collisions']}, ratio mean {s['mean_ratio']:.3f} max {s['max_ratio']:.3f}, "
        f"mean time {s['mean_time_s']:.1f} s, min zone distance {s['min_zone_m']:.2f} m"
        + "".join(
            f", {name} {s[key]:.2f} m"
            for key, name in (
                ("min_separation_m", "min separation"),
                ("min_clearance_m", "min clearance"),
            )
            if math.isfinite(s[key])
        )
    )
    for f in s["failures"]:
        print(f"  failed: {f['label']} (seed {f['seed']}): {f['end']}")
    if args.json is not None:
        doc = {"env": args.env, "policy": args.policy, "env_kwargs": env_kwargs,
               "flown_env_kwargs": flown, "policy_kwargs": policy_kwargs, "summary": s,
               "episodes": [r.row() for r in results]}  # fmt: skip
        args.json.write_text(json.dumps(doc, indent=2, default=_jsonable) + "\n", encoding="utf-8")
        print(f"wrote {args.json}")
    if args.csv is not None:
        with args.csv.open("w", newline="", encoding="utf-8") as fh:
            rows = [r.row() for r in results]
            writer = csv.DictWriter(fh, fieldnames=[k for k in rows[0] if k != "scenario"])
            writer.writeheader()
            for row in rows:
                row.pop("scenario")
                writer.writerow(row)
        print(f"wrote {args.csv}")
    if args.plots is not None:
        for path in save_plots(results, args.plots, title):
            print(f"wrote {path}")
    labels = cases or [None] * len(results)
    if args.video is not None:
        for r, case in zip(results, labels, strict=True):
            slug = r.label.replace(" ", "_").replace(".", "_")
            path = record_video(
                r, args.env, args.policy, args.video / f"{title}_{slug}.mp4", case=case,
                view=view, size=size, env_kwargs=env_kwargs,
                policy_kwargs=policy_kwargs,
            )  # fmt: skip
            print(f"wrote {path}")
    if args.rerun is not None:
        from experiments.rerun_log import log_episodes

        log_episodes(args.rerun, [(r, case) for r, case in zip(results, labels, strict=True)],
                     args.env, args.policy, env_kwargs=env_kwargs,
                     policy_kwargs=policy_kwargs)  # fmt: skip
        print(f"wrote {args.rerun}")
    return 0


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())
