"""Evaluate any policy on any env: the paper's cases or random seeds, as tables, files and plots.

One evaluator for everything with a ``predict()`` (the rule-based baseline, a random policy,
or a stable-baselines3 model), so every agent is measured on equal terms. Per episode it
records the ground-truth path (from ``info``, never shown to the policy) and computes:

* ``success``: the target reached within the time limit;
* ``time_s``: simulated time to the target (NaN when not reached);
* ``path_m``: length of the flown path, m;
* ``ratio``: path length over the shortest safe path: for restricted areas the one that keeps
  the 2 m margin around every zone (a visibility graph over the extended zones' corners, with
  the climb spread along it); among obstacles the grid-A* path on the ground truth for the
  airframe's radius (0.25 m cells, so slightly long: ratios can dip a little below 1);
* ``min_zone_m``: minimum signed distance from the body to any zone, m (negative: intrusion);
* ``min_separation_m``: minimum distance between the centres of the UAV and a moving obstacle,
  m (inf where there is none; shown only where there is);
* ``in_zone_s``: time with the body inside a zone, s;
* ``collisions``: episodes that ended in a collision or crash;
* ``max_tilt_deg``: largest tilt, deg;
* ``policy_ms``: wall time of one ``predict`` call, ms.

Plots show the zones dashed and the target as an asterisk (as the paper's Fig. 9), the
obstacles (grey) and the occupied cells of the final map (dots), and the moving obstacles'
paths (orange, with the closest approach dotted, as Figs. 13-17), top-down and in 3-D.

Run ``python -m experiments.evaluate --help`` (or ``uav-nav evaluate --help``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments._args import check_count, check_output_dir, check_output_file
from experiments._plotting import pyplot, save
from experiments._table import text_table
from uav_nav_env.envs.registration import ENVS
from uav_nav_env.geometry.planar import Rect, shortest_path_around
from uav_nav_env.scenarios.dynamic_obstacle import TABLE_III
from uav_nav_env.scenarios.restricted_area import SAFETY_MARGIN, TABLE_I
from uav_nav_env.scenarios.static_obstacles import STATIC_CASES

CASES: dict[str, tuple[str, ...]] = {
    "UavRestrictedArea-v0": tuple(TABLE_I),
    "UavStaticObstacles-v0": tuple(STATIC_CASES),
    "UavDynamicObstacle-v0": tuple(TABLE_III),
}
"""The named cases of each env (the paper's Table I for the restricted area)."""

__all__ = ["EpisodeResult", "check_policy_spec", "evaluate", "main", "make_policy", "run_episode"]

Predictor = Any


@dataclass
class EpisodeResult:
    """One episode's figures (see the module docstring) and its path."""

    label: str
    seed: int
    success: bool
    time_s: float
    path_m: float
    shortest_m: float
    ratio: float
    min_zone_m: float
    min_separation_m: float
    in_zone_s: float
    collision: bool
    max_tilt_deg: float
    policy_ms: float
    steps: int
    end: str
    scenario: dict[str, Any]
    path: np.ndarray = field(repr=False)
    occupied: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    obstacles: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)), repr=False)
    """Moving obstacles' true paths, (steps + 1, M, 3); empty without moving obstacles."""

    def row(self) -> dict[str, Any]:
        """The figures without the paths and map cells, JSON-serialisable."""
        d = asdict(self)
        for key in ("path", "occupied", "obstacles"):
            d.pop(key)
        return d


def shortest_safe_path(scenario: dict[str, Any], start: Sequence[float]) -> float:
    """Length of the shortest path from ``start`` to the target keeping the safety margin."""
    target = scenario["target"]
    rects = [Rect(*z).inflate(SAFETY_MARGIN) for z in scenario.get("zones", [])]
    # A start or target within a margin (a custom layout) is allowed the margin it has.
    usable = [
        r for r in rects
        if not r.contains(start[0], start[1], strict=True)
        and not r.contains(target[0], target[1], strict=True)
    ]  # fmt: skip
    flat, _ = shortest_path_around((start[0], start[1]), (target[0], target[1]), usable)
    return math.hypot(flat, float(target[2]) - float(start[2]))


def shortest_obstacle_path(
    scenario: dict[str, Any], start: Sequence[float], radius: float
) -> float:
    """Length of the shortest path around the obstacles for a body of ``radius``.

    A* on a 0.25 m grid of the ground truth, so a little longer than the true shortest path.
    """
    from uav_nav_env.scenarios.feasibility import GroundTruthGrid, path_length, plan
    from uav_nav_env.scenarios.static_obstacles import StaticObstacleScenario

    s = StaticObstacleScenario.from_dict(scenario)
    grid = GroundTruthGrid(
        s.arena(), 0.25, radius, [(b.center, b.half_extents) for b in s.boxes],
        [(c.center, c.radius, c.height) for c in s.cylinders],
    )  # fmt: skip
    lift = (float(start[0]), float(start[1]), max(float(start[2]), radius + 0.3))
    path = plan(grid, lift, s.target)
    if path is None:
        return math.nan
    return path_length(path) + (lift[2] - float(start[2]))


def make_policy(spec: str, env: gym.Env[Any, Any], seed: int, **params: Any) -> Predictor:
    """``baseline``, ``random`` or ``sb3:PATH`` as an object with SB3's ``predict``.

    ``params`` go to the baseline (``CognitionPolicy``'s parameters, e.g. ``step``); the other
    policies take none.
    """
    if spec == "baseline":
        from policies import CognitionPolicy

        try:
            return CognitionPolicy.for_env(env, seed=seed, **params)
        except TypeError as err:
            raise ValueError(f"bad baseline parameters {sorted(params)}: {err}") from None
    if params:
        raise ValueError(f"policy {spec!r} takes no parameters, got {sorted(params)}")
    if spec == "random":
        return _RandomPolicy(env.action_space, seed)
    if spec.startswith("sb3:"):
        return _load_sb3(spec[4:])
    raise ValueError(f"unknown policy {spec!r}; use baseline, random or sb3:PATH")


class _RandomPolicy:
    def __init__(self, action_space: gym.Space[Any], seed: int) -> None:
        self.space = action_space
        self.space.seed(seed)

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        return self.space.sample(), state


POLICIES = ("baseline", "random", "sb3:PATH")


def check_policy_spec(spec: object) -> str:
    """``spec`` as a policy name this evaluator knows, its model file found for ``sb3:PATH``.

    Raises:
        ValueError: Naming the spec and what is allowed (a saved model's path must be a file).
    """
    if not isinstance(spec, str) or not (spec in POLICIES[:2] or spec.startswith("sb3:")):
        raise ValueError(f"unknown policy {spec!r}; use baseline, random or sb3:PATH")
    if spec.startswith("sb3:"):
        path = spec[4:]
        if not path:
            raise ValueError("sb3:PATH needs the path of a saved model, e.g. sb3:models/ppo.zip")
        if Path(path).is_dir():
            raise ValueError(f"{path!r} is a directory, not a saved model (a .zip file)")
        if not Path(path).exists():
            raise ValueError(f"no saved model at {path!r}")
        if not zipfile.is_zipfile(path):
            raise ValueError(f"{path!r} is not a saved model (SB3 saves a .zip file)")
    return spec


def _load_sb3(path: str) -> Predictor:
    try:
        import stable_baselines3 as sb3
    except ImportError as err:
        raise ValueError("sb3:PATH needs stable-baselines3 (the 'learn' extra)") from err
    check_policy_spec(f"sb3:{path}")
    errors = []
    for algo in ("PPO", "SAC", "TD3", "A2C", "DDPG"):
        try:
            return getattr(sb3, algo).load(path, device="cpu")
        except Exception as err:  # any failure: try the next algorithm
            errors.append(f"{algo}: {err}")
    raise ValueError(f"could not load {path!r} with any SB3 algorithm: {'; '.join(errors)}")


def run_episode(
    env: gym.Env[Any, Any], policy: Predictor, seed: int, label: str,
    options: dict[str, Any] | None = None,
) -> EpisodeResult:  # fmt: skip
    """Run one episode to its end and compute its figures."""
    obs, info = env.reset(seed=seed, options=options)
    scenario = info["scenario"]
    dt = 1.0 / env.unwrapped.decision_hz  # type: ignore[attr-defined]
    path = [info["position"]]
    min_zone, in_zone, max_tilt, policy_s, steps = info["zone_distance"], 0.0, info["tilt"], 0.0, 0
    min_sep = info.get("obstacle_distance", math.inf)
    movers = [info["obstacle_positions"]] if "obstacle_positions" in info else []
    start = True
    terminated = truncated = False
    while not (terminated or truncated):
        t0 = time.perf_counter()
        action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        policy_s += time.perf_counter() - t0
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        path.append(info["position"])
        min_zone = min(min_zone, info["zone_distance"])
        min_sep = min(min_sep, info.get("obstacle_distance", math.inf))
        if movers:
            movers.append(info["obstacle_positions"])
        in_zone += dt if info["intrusion"] else 0.0
        max_tilt = max(max_tilt, info["tilt"])
    p = np.asarray(path)
    occupied = _occupied_cells(env)
    length = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    if "zones" in scenario:
        shortest = shortest_safe_path(scenario, p[0])
    elif "boxes" in scenario:
        radius = float(env.unwrapped.vehicle.radius)  # type: ignore[attr-defined]
        shortest = shortest_obstacle_path(scenario, p[0], radius)
    else:
        shortest = math.nan
    success = bool(info["is_success"])
    end = next(
        (k for k in ("is_success", "collision", "intrusion", "out_of_arena") if info.get(k)),
        "time limit" if truncated else "other",
    )
    return EpisodeResult(
        label=label, seed=seed, success=success, time_s=info["sim_time"] if success else math.nan,
        path_m=length, shortest_m=shortest, ratio=length / shortest if success else math.nan,
        min_zone_m=float(min_zone), min_separation_m=float(min_sep), in_zone_s=in_zone,
        collision=bool(info["collision"]),
        max_tilt_deg=math.degrees(max_tilt), policy_ms=policy_s / max(steps, 1) * 1e3,
        steps=steps, end="success" if end == "is_success" else end, scenario=scenario, path=p,
        occupied=occupied,
        obstacles=(
            np.asarray(movers, dtype=np.float64) if movers else np.zeros((0, 0, 3))
        ),
    )  # fmt: skip


def _occupied_cells(env: gym.Env[Any, Any], limit: int = 20_000) -> np.ndarray:
    """Centres of the occupied cells of the env's final map above the ground (for plots)."""
    m = getattr(env.unwrapped, "map", None)
    if m is None:
        return np.zeros((0, 3))
    idx, values = m.known_cells()
    centers = m.cell_centers(idx[values >= m.model.log_occupancy])
    centers = centers[centers[:, 2] > m.resolution]
    return centers[:: max(1, math.ceil(len(centers) / limit))]


def evaluate(
    env_id: str, policy_spec: str, cases: Sequence[str] = (), seeds: int = 0,
    seed_start: int = 0, progress: Callable[[str], None] | None = None, *,
    workers: int = 1, backend: str = "local", policy_kwargs: dict[str, Any] | None = None,
    **env_kwargs: Any,
) -> list[EpisodeResult]:  # fmt: skip
    """Run the paper's ``cases`` (seed ``seed_start`` each) or ``seeds`` random layouts.

    The episodes run through ``experiments.sweep`` (``workers`` local processes, or Ray with
    ``backend="ray"``); the results come back in order, with their paths.
    """
    from experiments.sweep import Run, SweepError, sweep

    if bool(cases) == bool(seeds):
        raise ValueError("give either cases or a number of seeds")
    common: dict[str, Any] = {"env": env_id, "policy": policy_spec, "env_kwargs": env_kwargs,
              "policy_kwargs": policy_kwargs or {}}  # fmt: skip
    try:
        runs = (
            [Run(seed=seed_start, case=c, **common) for c in cases]
            if cases
            else [Run(seed=s, **common) for s in range(seed_start, seed_start + seeds)]
        )
    except SweepError as err:
        raise ValueError(str(err)) from None

    def report(n: int, total: int, run: Run, record: dict[str, Any]) -> None:
        if progress is not None:
            label = run.case if run.case is not None else f"seed {run.seed}"
            r = record["result"]
            progress(f"[{n}/{total}] {label}: {r['end']}, {r['steps']} steps")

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
    ("in_zone_s", "in zone [s]", "{:.1f}"),
    ("collision", "collision", "{}"),
    ("max_tilt_deg", "max tilt [deg]", "{:.1f}"),
    ("policy_ms", "policy [ms]", "{:.3f}"),
)


def format_table(results: list[EpisodeResult]) -> str:
    """The per-episode table (one row per case or seed)."""
    columns = [
        c for c in COLUMNS
        if c[0] != "min_separation_m" or any(math.isfinite(r.min_separation_m) for r in results)
    ]  # fmt: skip
    rows = [[fmt.format(getattr(r, key)) for key, _, fmt in columns] for r in results]
    header = [title for _, title, _ in columns]
    return text_table(header, rows)


def summary(results: list[EpisodeResult]) -> dict[str, Any]:
    """Success rate, intrusions, collisions and means over the episodes; failures by seed."""
    ok = [r for r in results if r.success]
    return {
        "episodes": len(results),
        "success_rate": len(ok) / len(results) if results else math.nan,
        "intrusions": sum(r.min_zone_m < 0 for r in results),
        "collisions": sum(r.collision for r in results),
        "mean_ratio": float(np.mean([r.ratio for r in ok])) if ok else math.nan,
        "max_ratio": float(np.max([r.ratio for r in ok])) if ok else math.nan,
        "mean_time_s": float(np.mean([r.time_s for r in ok])) if ok else math.nan,
        "min_zone_m": float(min(r.min_zone_m for r in results)) if results else math.nan,
        "min_separation_m": (
            float(min(r.min_separation_m for r in results)) if results else math.nan
        ),
        "failures": [
            {"label": r.label, "seed": r.seed, "end": r.end} for r in results if not r.success
        ],
    }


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


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.evaluate",
        description="Evaluate a policy on an env over the paper's cases or random seeds.",
    )
    parser.add_argument("--env", default="UavRestrictedArea-v0", choices=sorted(ENVS))
    parser.add_argument("--policy", default="baseline", help="baseline, random or sb3:PATH")
    which = parser.add_mutually_exclusive_group()
    which.add_argument(
        "--cases", nargs="+", metavar="C", help=f"paper cases, e.g. {' '.join(TABLE_I)}"
    )
    which.add_argument("--seeds", type=int, metavar="N", help="N random layouts (seeds 0..N-1)")
    parser.add_argument("--seed-start", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--workers", type=int, default=1, help="local processes (default 1)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="where the episodes run (see experiments.sweep)")  # fmt: skip
    parser.add_argument("--json", type=Path, metavar="OUT", help="write results and summary")
    parser.add_argument("--csv", type=Path, metavar="OUT", help="write one row per episode")
    parser.add_argument("--plots", type=Path, metavar="DIR", help="write trajectory plots here")
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Run the evaluation; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    known = CASES.get(args.env, ())
    cases = args.cases if args.cases else ([] if args.seeds else list(known))
    check_count(parser, "--seeds", args.seeds)
    check_count(parser, "--workers", args.workers)
    if args.seed_start < 0:
        parser.error(f"--seed-start must be a non-negative int, got {args.seed_start}")
    for c in cases:
        if c not in known:
            parser.error(f"unknown case {c!r} for {args.env}; its cases are {sorted(known)}")
    # A Ray cluster's workers may see other files than this machine: the model is looked for
    # here only when the runs are.
    if args.backend == "local" or not args.policy.startswith("sb3:"):
        try:
            check_policy_spec(args.policy)
        except ValueError as err:
            parser.error(f"--policy {args.policy!r}: {err}")
    check_output_file(parser, "--json", args.json)
    check_output_file(parser, "--csv", args.csv)
    check_output_dir(parser, "--plots", args.plots)
    try:
        results = evaluate(
            args.env, args.policy, cases, args.seeds or 0, args.seed_start,
            progress=lambda line: print(line, file=sys.stderr, flush=True),
            workers=args.workers, backend=args.backend,
        )  # fmt: skip
    except ValueError as err:
        parser.error(str(err))
    if cases:
        title = "table_I" if args.env == "UavRestrictedArea-v0" else "cases"
    else:
        title = f"seeds_{args.seed_start}_{args.seed_start + len(results) - 1}"
    print(f"\n{args.env}, policy {args.policy}\n")
    print(format_table(results))
    s = summary(results)
    print(
        f"\nsuccess {s['success_rate']:.0%} of {s['episodes']}, intrusions {s['intrusions']}, "
        f"collisions {s['collisions']}, ratio mean {s['mean_ratio']:.3f} max {s['max_ratio']:.3f}, "
        f"min zone distance {s['min_zone_m']:.2f} m"
        + (
            f", min separation {s['min_separation_m']:.2f} m"
            if math.isfinite(s["min_separation_m"])
            else ""
        )
    )
    for f in s["failures"]:
        print(f"  failed: {f['label']} (seed {f['seed']}): {f['end']}")
    if args.json is not None:
        doc = {"env": args.env, "policy": args.policy, "summary": s,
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
    return 0


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())
