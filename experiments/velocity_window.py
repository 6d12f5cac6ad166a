"""The velocity-window study: the obstacle's estimated speed against its true speed.

The paper estimates a moving obstacle's velocity from its displacement over a window ``t`` and
chose ``t = 0.04 s``. It saw large overestimates of the maximum speed below 0.035 s, which it
put down to the processing time: with a window shorter than the time the system needs to
update the obstacle's position, the displacement and the time it is divided by no longer
match. It saw underestimates above about 0.5 s, because the obstacle accelerates and slows
between its intermediate waypoints.

Here an obstacle multirotor flies the paper's kind of path (16 m through waypoints 1 m apart,
``obstacle_speed`` 1 m/s) under its own controller, tracked at 100 Hz on 240 Hz physics.
Every 0.1 s (each decision) its velocity is estimated from the tracker's samples for each
window, by two estimators:

* ``timestamped``: the policy's own (``policies.dynamic_avoidance.estimate_obstacles``). The
  newest sample against the one closest to ``t`` older, divided by their true time
  difference.
* ``nominal``: a model of the paper's setting. The position held now minus the position held
  ``t`` ago (the newest sample at least ``t`` old), divided by the nominal ``t``. When the
  positions update less often than ``t``, the two are often the same sample (estimate 0) and
  otherwise a whole update interval apart (estimate ``v T / t``, an overestimate).

And under four tracker conditions: ideal (100 Hz), 2 cm position noise, 50 ms latency, and
positions updated only every 35 ms (the paper's processing time, about 28.6 Hz). Figures per
(estimator, condition, window): the largest estimated speed over the largest true speed, the
mean ratio of estimated to true speed while the obstacle moves (true speed above
:func:`moving_threshold`: 0.2 m/s, or half the cruise speed ``--speed`` where that is less),
and the RMS error of the velocity vector against the true velocity *now*, while it moves.

Run ``python -m experiments.velocity_window --help`` (or ``uav-nav velocity-window --help``).
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from experiments._args import check_output_dir, check_output_file
from experiments._plotting import pyplot, save
from policies.dynamic_avoidance import estimate_obstacles
from uav_nav_env.envs.dynamic_obstacle import MovingObstacle
from uav_nav_env.scenarios.dynamic_obstacle import ObstaclePath
from uav_nav_env.sensors.tracker import ObstacleTracker, TrackerConfig
from uav_nav_env.sim import SimWorld

__all__ = ["CONDITIONS", "WINDOWS", "WindowResult", "fly", "main", "moving_threshold", "study"]

WINDOWS = (0.01, 0.02, 0.03, 0.035, 0.04, 0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0)
"""Estimation windows, s."""
CONDITIONS: dict[str, TrackerConfig] = {
    "ideal": TrackerConfig(history=160),
    "noise 2 cm": TrackerConfig(noise_std=0.02, history=160),
    "latency 50 ms": TrackerConfig(latency=0.05, history=160),
    "updates every 35 ms": TrackerConfig(rate_hz=1 / 0.035, history=60),
}
"""Tracker settings compared (160 samples at 100 Hz: 1.6 s, more than the widest window)."""
ESTIMATORS = ("timestamped", "nominal")
MOVING = 0.2
"""Speeds above this count as moving, m/s (or above half the cruise speed, if less)."""


@dataclass(frozen=True)
class WindowResult:
    """The figures of one estimator, tracker condition and window."""

    estimator: str
    condition: str
    window: float
    max_ratio: float
    mean_ratio: float
    rms_error: float


@dataclass(frozen=True)
class Flight:
    """Tracker windows and true velocities at each decision time of one flight."""

    blocks: list[np.ndarray]
    true_velocity: np.ndarray


def fly(config: TrackerConfig, speed: float = 1.0, seed: int = 0, duration: float = 22.0) -> Flight:
    """Fly the obstacle and record, every 0.1 s, its tracker block and its true velocity."""
    world = SimWorld()
    try:
        path = ObstaclePath((-8.0, 0.0, 2.0), (8.0, 0.0, 2.0))
        obstacle = MovingObstacle(world, path, "firefly", speed)
        rng = np.random.default_rng(seed) if config.noise_std > 0 else None
        tracker = ObstacleTracker(1, config, rng)
        blocks, truth = [], []
        per_decision = round(0.1 / world.dt)
        for n in range(round(duration / world.dt)):
            p = obstacle.position()
            tracker.observe(world.time, [p])
            obstacle.act(p)
            world.step()
            if (n + 1) % per_decision == 0:
                blocks.append(tracker.window(world.time, (0.0, 0.0, 0.0)))
                truth.append(world.velocity(obstacle.body)[0])
        return Flight(blocks, np.asarray(truth))
    finally:
        world.close()


def _nominal(block: np.ndarray, window: float) -> np.ndarray:
    """The position held now minus the one held ``window`` ago, over ``window`` itself.

    The position held ``window`` ago is the newest sample at least that old (ages count from
    now, not from the newest sample): the newest itself while it is older than the window.
    """
    rows = block[0][np.any(block[0] != 0.0, axis=1)]
    older = np.nonzero(rows[:, 3] >= window - 1e-9)[0]
    if len(older) == 0:
        return np.zeros(3)
    return (rows[0, :3] - rows[older[0], :3]) / window


def moving_threshold(speed: float) -> float:
    """The true speed above which the obstacle counts as moving, m/s, at cruise ``speed``.

    ``MOVING`` (0.2 m/s), or half the cruise speed where that is less: an obstacle cruising
    at 0.1 m/s never passes 0.2 m/s, and its mean ratio and RMS error would average nothing.
    """
    return min(MOVING, 0.5 * speed)


def study(speed: float = 1.0) -> list[WindowResult]:
    """Every estimator, condition and window over one flight per condition.

    The mean ratio and the RMS error are taken while the obstacle moves (true speed above
    :func:`moving_threshold` of ``speed``).
    """
    results = []
    for condition, config in CONDITIONS.items():
        flight = fly(config, speed)
        true_speed = np.linalg.norm(flight.true_velocity, axis=1)
        moving = true_speed > moving_threshold(speed)
        for estimator in ESTIMATORS:
            for window in WINDOWS:
                if estimator == "timestamped":
                    est = np.array(
                        [estimate_obstacles(b, window)[0].velocity for b in flight.blocks]
                    )
                else:
                    est = np.array([_nominal(b, window) for b in flight.blocks])
                est_speed = np.linalg.norm(est, axis=1)
                error = np.linalg.norm(est - flight.true_velocity, axis=1)
                results.append(
                    WindowResult(
                        estimator, condition, window,
                        max_ratio=float(est_speed.max() / true_speed.max()),
                        mean_ratio=float(np.mean(est_speed[moving] / true_speed[moving])),
                        rms_error=float(np.sqrt(np.mean(error[moving] ** 2))),
                    )
                )  # fmt: skip
    return results


def format_table(results: list[WindowResult]) -> str:
    """One row per window; per (estimator, condition) the max ratio, mean ratio and RMS error."""
    keys = [(e, c) for e in ESTIMATORS for c in CONDITIONS]
    by = {(r.estimator, r.condition, r.window): r for r in results}
    lines = []
    for e, c in keys:
        lines.append(f"{e}, {c}")
        lines.append("  window [s]   max est/true   mean est/true   RMS error [m/s]")
        for w in WINDOWS:
            r = by[(e, c, w)]
            lines.append(
                f"  {w:10.3f}   {r.max_ratio:12.2f}   {r.mean_ratio:13.2f}   {r.rms_error:15.3f}"
            )
    return "\n".join(lines)


def save_plot(results: list[WindowResult], directory: Path) -> Path | None:
    """Max and mean estimated-to-true speed against the window, log x, per estimator."""
    plt = pyplot("velocity_window")
    if plt is None:
        return None
    directory.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, estimator in zip(axes, ESTIMATORS, strict=True):
        for condition in CONDITIONS:
            rows = [r for r in results if r.estimator == estimator and r.condition == condition]
            w = [r.window for r in rows]
            line = ax.plot(w, [r.max_ratio for r in rows], marker="o", label=f"{condition}, max")
            ax.plot(w, [r.mean_ratio for r in rows], ls="--", color=line[0].get_color(),
                    label=f"{condition}, mean")  # fmt: skip
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axvline(0.04, color="grey", lw=0.8, ls=":")
        ax.set(xscale="log", xlabel="window t [s]", title=f"{estimator} estimator")
        ax.set_ylim(0.0, 3.0)
    axes[0].set_ylabel("estimated / true speed")
    axes[1].legend(fontsize=7)
    return save(fig, directory / "velocity_window.png")


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.velocity_window",
        description="Estimated against true obstacle speed for velocity windows 0.01-1 s.",
    )
    parser.add_argument("--speed", type=float, default=1.0,
                        help="obstacle cruise speed in [0.1, 5] m/s (default 1); the mean "
                        "ratio and RMS error count the times its true speed is above 0.2 "
                        "m/s, or half this speed if less")  # fmt: skip
    parser.add_argument("--json", type=Path, metavar="OUT")
    parser.add_argument("--plots", type=Path, metavar="DIR", help="write the plot here")
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Run the study; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    if not (math.isfinite(args.speed) and 0.1 <= args.speed <= 5.0):
        parser.error(f"--speed must be in [0.1, 5] m/s, got {args.speed}")
    check_output_file(parser, "--json", args.json)
    check_output_dir(parser, "--plots", args.plots)
    results = study(args.speed)
    print(format_table(results))
    if args.json is not None:
        args.json.write_text(json.dumps([asdict(r) for r in results], indent=2) + "\n")
        print(f"wrote {args.json}")
    if args.plots is not None:
        path = save_plot(results, args.plots)
        if path is not None:
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
