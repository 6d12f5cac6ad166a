"""The robustness study: the baseline against wind and a vehicle heavier or lighter than its model.

The baseline (``CognitionPolicy``) flies the same ``--seeds`` random layouts of each env
(``UavRestrictedArea-v1``, ``UavStaticObstacles-v1``, ``UavDynamicObstacle-v1``,
``UavNavigation-v1``) under two kinds of disturbance, one at a time:

* **wind**: a steady mean wind of ``--winds`` m/s (0: calm air) with Dryden turbulence of the
  same ``w20`` (at 2 m: intensities 0.198 / 0.198 / 0.1 times the mean speed), horizontal,
  from a direction drawn per seed (the same direction at every speed, so the speeds compare
  the same episodes); the vehicle's nominal mass;
* **mass error**: the flown vehicle ``--masses`` per cent heavier (or lighter) than the model
  its controller is tuned on, in calm air (the scenario's ``vehicle`` factor, replayed).

and each with the controller's integral action off (RotorS's controller) and on
(``integral_gain`` 2 N/(m s), ``--integral``). Figures per (env, disturbance, integral): the
success rate; the minimum clearance, the closest the UAV came to anything it must avoid (a
solid or moving body, ``info["min_clearance"]``, or a restricted zone's edge,
``info["zone_distance"]``), its mean over the episodes and its worst; the tracking error, the
mean distance from the true position to the waypoint the controller tracked at the end of each
step (``info["tracking_error"]``), and its vertical part, the mean true height minus the
waypoint's (``info["tracking_error_z"]``), each averaged over the episodes; and the
collisions. The baseline sets its waypoint a step of up to 1 m per axis ahead at every
decision, so the tracking error is mostly the lag of a vehicle chasing a waypoint it never
reaches (about 1 m in calm air), and its mean depends on how an episode's time splits between
cruising and holding the target. Once at the target's height the baseline's steps are nearly
level, so the vertical part shows a sag below the waypoints (a vehicle heavier than its model)
or a float above them (a lighter one) directly.

Run ``python -m experiments.robustness --help`` (or ``uav-nav robustness --help``).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import re
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments._args import check_count, check_output_dir, check_output_file, comma_list
from experiments._args import number_in as number_arg
from experiments._plotting import pyplot, save
from experiments._table import percent, text_table
from experiments.episodes import make_policy, mean_finite, run_episode
from experiments.sweep.backends import _worker_init
from uav_nav_env.envs.registration import LATEST
from uav_nav_env.sim.wind import MAX_WIND_SPEED
from uav_nav_env.vehicle.randomize import MAX_SPREAD

__all__ = [
    "ENVS",
    "INTEGRAL_GAIN",
    "MASS_ERRORS",
    "WINDS",
    "Cell",
    "Flight",
    "Setting",
    "cells",
    "fly",
    "format_table",
    "main",
    "save_plot",
    "settings",
    "study",
    "wind_config",
]

ENVS = tuple(
    LATEST[name]
    for name in ("UavRestrictedArea", "UavStaticObstacles", "UavDynamicObstacle", "UavNavigation")
)
OLDER_ENVS = ("UavDynamicObstacle-v1", "UavNavigation-v1")
"""Earlier ids ``--envs`` also takes: the ones the README's tables were measured on (v2 of
these draws other random conflicts; the study's disturbances are the same)."""
WINDS = (0.0, 2.5, 5.0, 7.5, 10.0)
"""Mean wind speeds, m/s."""
MASS_ERRORS = (-30.0, -15.0, 0.0, 15.0, 30.0)
"""Flown mass over the controller's model, per cent above it."""
INTEGRAL_GAIN = 2.0
"""The controller's integral gain when its integral action is on, N/(m s) (every axis)."""
TURBULENCE_HEIGHT = 2.0
"""Height the turbulence's scales are taken at, m: the scenarios fly about 2 m up."""


@dataclass(frozen=True)
class Setting:
    """One disturbance of the study: a wind, a mass error, and the integral action."""

    wind: float
    """Mean wind speed, m/s (0: calm air)."""
    mass_error: float
    """Flown mass above the model's, per cent (negative: lighter)."""
    integral: bool
    """Whether the controller integrates its position error."""

    @property
    def label(self) -> str:
        """``wind 5 m/s`` or ``mass +15 %`` (the calm, nominal setting is ``nominal``)."""
        if self.wind > 0:
            return f"wind {self.wind:g} m/s"
        if self.mass_error != 0:
            return f"mass {self.mass_error:+g} %"
        return "nominal"


@dataclass(frozen=True)
class Flight:
    """One episode's figures."""

    env: str
    seed: int
    setting: Setting
    success: bool
    end: str
    clearance_m: float
    tracking_m: float
    tracking_z_m: float
    collision: bool


@dataclass(frozen=True)
class Cell:
    """The figures of one (env, setting) over its seeds."""

    env: str
    setting: Setting
    episodes: int
    success_rate: float
    clearance_mean_m: float
    clearance_min_m: float
    tracking_m: float
    tracking_z_m: float
    collisions: int
    failures: tuple[int, ...]


def wind_config(speed: float, seed: int) -> dict[str, Any] | None:
    """The wind of ``speed`` m/s for ``seed``'s episode: steady plus turbulence (``None``: calm).

    The direction is drawn from ``seed`` alone, so every speed blows from the same side.
    """
    if speed == 0:
        return None
    heading = float(np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi))
    steady = [speed * math.cos(heading), speed * math.sin(heading), 0.0]
    return {"steady": steady, "turbulence": {"w20": speed, "height": TURBULENCE_HEIGHT}}


def fly(env_id: str, seed: int, setting: Setting, case: str | None = None) -> Flight:
    """Fly the baseline on ``seed``'s layout (or the named ``case``) under ``setting``."""
    kwargs: dict[str, Any] = {}
    wind = wind_config(setting.wind, seed)
    if wind is not None:
        kwargs["wind"] = wind
    if setting.integral:
        kwargs["integral_gain"] = INTEGRAL_GAIN
    if case is not None:
        kwargs["case"] = case
    env = gym.make(env_id, **kwargs)
    try:
        # The layout and wind the seed draws, flown by a vehicle of the setting's mass.
        _, info = env.reset(seed=seed)
        vehicle = {"mass": 1.0 + setting.mass_error / 100.0}
        options = {"scenario": {**info["scenario"], "vehicle": vehicle}}
        policy = make_policy("baseline", env, seed)
        r = run_episode(env, policy, seed, case or f"seed {seed}", options)
    finally:
        env.close()
    return Flight(
        env=env_id, seed=seed, setting=setting, success=r.success, end=r.end,
        clearance_m=min(r.min_clearance_m, r.min_zone_m), tracking_m=r.tracking_m,
        tracking_z_m=r.tracking_z_m, collision=r.collision,
    )  # fmt: skip


def settings(
    winds: Sequence[float] = WINDS,
    mass_errors: Sequence[float] = MASS_ERRORS,
    integral: Sequence[bool] = (False, True),
) -> list[Setting]:
    """The study's settings: each wind at the nominal mass, each mass error in calm air.

    The calm, nominal setting once (first), whichever lists hold it; per integral action.
    """
    out = []
    for on in integral:
        points = [(0.0, 0.0)]
        points += [(w, 0.0) for w in winds if w != 0]
        points += [(0.0, m) for m in mass_errors if m != 0]
        out += [Setting(w, m, on) for w, m in points]
    return out


def _fly_job(job: tuple[str, int, Setting]) -> Flight:
    return fly(*job)


def _flights(
    jobs: Sequence[tuple[str, int, Setting]], workers: int
) -> Iterator[tuple[int, Flight]]:
    """The jobs' flights in order: in this process, or on ``workers`` spawned processes."""
    if workers == 1:
        for i, job in enumerate(jobs):
            yield i, _fly_job(job)
        return
    context = multiprocessing.get_context("spawn")  # PyBullet clients are per process
    with ProcessPoolExecutor(
        workers, mp_context=context, initializer=_worker_init, initargs=(os.getpid(),)
    ) as pool:
        yield from enumerate(pool.map(_fly_job, jobs))


def study(
    envs: Sequence[str], points: Sequence[Setting], seeds: Sequence[int], workers: int = 1,
    progress: Callable[[str], None] | None = None,
) -> list[Flight]:  # fmt: skip
    """Every env's seeds under every setting; the flights in that order."""
    jobs = [(e, int(s), p) for e in envs for p in points for s in seeds]
    flights = []
    t0 = time.perf_counter()
    for i, f in _flights(jobs, workers):
        flights.append(f)
        if progress is not None:
            integral = "integral" if f.setting.integral else "no integral"
            progress(
                f"[{i + 1}/{len(jobs)}] {f.env} {f.setting.label}, {integral}, seed {f.seed}: "
                f"{f.end} ({time.perf_counter() - t0:.0f} s)"
            )
    return flights


def cells(flights: Sequence[Flight]) -> list[Cell]:
    """The flights grouped by (env, setting), in the order they first appear."""
    groups: dict[tuple[str, Setting], list[Flight]] = {}
    for f in flights:
        groups.setdefault((f.env, f.setting), []).append(f)
    out = []
    for (env, setting), fs in groups.items():
        clearance = [f.clearance_m for f in fs]
        out.append(
            Cell(
                env=env, setting=setting, episodes=len(fs),
                success_rate=sum(f.success for f in fs) / len(fs),
                clearance_mean_m=float(np.mean(clearance)),
                clearance_min_m=float(np.min(clearance)),
                tracking_m=mean_finite([f.tracking_m for f in fs]),
                tracking_z_m=mean_finite([f.tracking_z_m for f in fs]),
                collisions=sum(f.collision for f in fs),
                failures=tuple(f.seed for f in fs if not f.success),
            )
        )  # fmt: skip
    return out


def format_table(table: Sequence[Cell]) -> str:
    """One row per (env, setting): integral action off, then on, side by side."""
    by = {(c.env, c.setting): c for c in table}
    header = ("env", "setting", "success", "clear mean [m]", "clear min [m]", "tracking [m]",
              "tracking z [m]", "collisions")  # fmt: skip
    rows = []
    for c in table:
        if c.setting.integral and (c.env, Setting(c.setting.wind, c.setting.mass_error,
                                                  False)) in by:  # fmt: skip
            continue  # shown beside the row without it
        pair = [c]
        on = by.get((c.env, Setting(c.setting.wind, c.setting.mass_error, True)))
        if on is not None and not c.setting.integral:
            pair.append(on)

        def both(fmt: str, key: str, cells: list[Cell] = pair) -> str:
            return " / ".join(fmt.format(getattr(x, key)) for x in cells)

        success = " / ".join(percent(x.episodes - len(x.failures), x.episodes) for x in pair)
        rows.append((
            c.env.split("-")[0].removeprefix("Uav"), c.setting.label,
            success, both("{:.2f}", "clearance_mean_m"),
            both("{:.2f}", "clearance_min_m"), both("{:.2f}", "tracking_m"),
            both("{:+.3f}", "tracking_z_m"), both("{}", "collisions"),
        ))  # fmt: skip
    return text_table(header, rows)


def save_plot(table: Sequence[Cell], path: Path) -> Path | None:
    """Success, clearance and tracking errors against wind (top) and mass error (bottom).

    One colour per env; solid without integral action, dashed with it.
    """
    plt = pyplot("robustness")
    if plt is None:
        return None
    path.parent.mkdir(parents=True, exist_ok=True)
    figures = (("success_rate", "success rate"), ("clearance_mean_m", "mean min clearance [m]"),
               ("tracking_m", "tracking error [m]"),
               ("tracking_z_m", "height minus waypoint's [m]"))  # fmt: skip
    fig, axes = plt.subplots(2, len(figures), figsize=(4.2 * len(figures), 7))
    envs = list(dict.fromkeys(c.env for c in table))
    colours = dict(zip(envs, ("tab:blue", "tab:orange", "tab:green", "tab:red"), strict=False))
    for row, (axis, x_label) in enumerate((("wind", "mean wind speed [m/s]"),
                                           ("mass_error", "mass error [%]"))):  # fmt: skip
        for col, (key, title) in enumerate(figures):
            ax = axes[row, col]
            for env in envs:
                for integral in (False, True):
                    other = "mass_error" if axis == "wind" else "wind"
                    line = sorted(
                        (getattr(c.setting, axis), getattr(c, key)) for c in table
                        if c.env == env and c.setting.integral == integral
                        and getattr(c.setting, other) == 0
                    )  # fmt: skip
                    if not line:
                        continue
                    name = env.split("-")[0] + (", integral" if integral else "")
                    ax.plot(*zip(*line, strict=True), marker="o", ms=3, label=name,
                            ls="--" if integral else "-", color=colours.get(env))  # fmt: skip
            ax.set(xlabel=x_label, title=title)
            if key == "success_rate":
                ax.set_ylim(-0.05, 1.05)
            ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    return save(fig, path)


def _integral_note(integral: Sequence[bool]) -> str:
    """What the table's entries are, for the integral settings flown (off, on, or both)."""
    gain = f"(gain {INTEGRAL_GAIN:g} N/(m s))"
    if len(integral) > 1:
        return f"pairs are integral action off / on {gain}"
    if integral[0]:
        return f"entries are integral action on {gain}"
    return "entries are integral action off"


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.robustness",
        description="The baseline's success, clearance and tracking error against wind and "
        "mass error, with and without the controller's integral action, in every env.",
    )
    parser.add_argument("--seeds", type=int, default=5, help="layouts per setting (default 5)")
    parser.add_argument("--seed-start", type=int, default=0, help="first seed (default 0)")
    parser.add_argument(
        "--envs", type=comma_list(_env_id, "envs"), default=list(ENVS),
        help=f"comma-separated env ids (default: {','.join(ENVS)})",
    )  # fmt: skip
    wind = number_arg(0.0, MAX_WIND_SPEED, "m/s", noun="numbers")
    parser.add_argument(
        "--winds", type=comma_list(wind, "wind speeds"), default=list(WINDS),
        help=f"mean wind speeds in [0, {MAX_WIND_SPEED:g}] m/s, e.g. 0,5,10",
    )  # fmt: skip
    most = 100 * MAX_SPREAD
    mass = number_arg(-most, most, "%", noun="numbers")
    parser.add_argument(
        "--masses", type=comma_list(mass, "mass errors"), default=list(MASS_ERRORS),
        help=f"mass errors in [-{most:g}, {most:g}] %%, e.g. -30,0,30",
    )  # fmt: skip
    parser.add_argument(
        "--integral", choices=("both", "off", "on"), default="both",
        help=f"the controller's integral action (gain {INTEGRAL_GAIN:g} N/(m s)): both "
        "(default), off or on",
    )  # fmt: skip
    parser.add_argument("--workers", type=int, default=1, help="local processes (default 1)")
    parser.add_argument("--json", type=Path, metavar="OUT", help="write the flights and cells")
    parser.add_argument("--plot", type=Path, metavar="PNG", help="write the figure here")
    return parser


def _env_id(text: str) -> str:
    if text not in ENVS + OLDER_ENVS:
        raise argparse.ArgumentTypeError(
            f"unknown env {text!r}; choose from {list(ENVS + OLDER_ENVS)}"
        )
    return text


_NEGATIVE = re.compile(r"-\.?\d")
"""The start of a negative number (``-30,0,30``, ``-.5``), not of an option."""


def _join_negative_values(argv: Sequence[str], option: str = "--masses") -> list[str]:
    """``option VALUE`` as ``option=VALUE`` where VALUE starts with a negative number.

    argparse reads ``--masses -30,0,30`` as ``--masses`` without a value followed by an
    option ``-30,0,30`` (it takes only a plain negative number as a value). ``option`` may be
    abbreviated as argparse allows (``--mass``); a ``--`` ends the options.
    """
    out: list[str] = []
    args = list(argv)
    i = 0
    while i < len(args):
        arg = args[i]
        if arg == "--":
            out += args[i:]
            break
        if (len(arg) > 2 and option.startswith(arg) and i + 1 < len(args)
                and _NEGATIVE.match(args[i + 1])):  # fmt: skip
            out.append(f"{arg}={args[i + 1]}")
            i += 2
            continue
        out.append(arg)
        i += 1
    return out


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Run the study; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(_join_negative_values(sys.argv[1:] if argv is None else argv))
    check_count(parser, "--seeds", args.seeds)
    check_count(parser, "--workers", args.workers)
    if args.seed_start < 0:
        parser.error(f"--seed-start must be a non-negative int, got {args.seed_start}")
    check_output_file(parser, "--json", args.json)
    if args.plot is not None:
        if args.plot.suffix != ".png" or args.plot.is_dir():
            parser.error(f"--plot must name a .png file, got {str(args.plot)!r}")
        check_output_dir(parser, "--plot", args.plot.parent)
    integral = {"both": (False, True), "off": (False,), "on": (True,)}[args.integral]
    points = settings(args.winds, args.masses, integral)
    seeds = range(args.seed_start, args.seed_start + args.seeds)
    t0 = time.perf_counter()
    flights = study(args.envs, points, seeds, args.workers,
                    progress=lambda line: print(line, file=sys.stderr, flush=True))  # fmt: skip
    wall = time.perf_counter() - t0
    table = cells(flights)
    print(format_table(table))
    print(
        f"\n{len(flights)} episodes ({len(args.envs)} envs x {len(points)} settings x "
        f"{args.seeds} seeds) in {wall:.0f} s on {args.workers} worker(s); "
        + _integral_note(integral)
    )
    if args.json is not None:
        doc = {"wall_s": wall, "workers": args.workers, "cells": [asdict(c) for c in table],
               "flights": [asdict(f) for f in flights]}  # fmt: skip
        args.json.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {args.json}")
    if args.plot is not None:
        written = save_plot(table, args.plot)
        if written is not None:
            print(f"wrote {written}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
