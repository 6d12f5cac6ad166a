"""Fly the standard manoeuvres with each vehicle preset and print how well they are tracked.

The manoeuvres are the ones the flight tests check, and the figures are computed the same way:

* **take-off**: from standing on the ground, a raw step to hover at (0, 0, 2) for 9 s;
* **take-off smooth**: the same climb along a 3 s minimum-jerk reference;
* **5 m x step**: from hover at (0, 0, 2), a raw step to (5, 0, 2) for 10 s;
* **circle**: radius 2 m at 1 m/s around the origin at 2 m, with velocity and acceleration
  feed-forward, two laps (the second is scored);
* **yaw 90 deg**: a 2 s minimum-jerk quarter turn on the spot (and the raw yaw step);
* **far setpoint**: a raw step to (100, 0, 2), which the controller's saturation must turn into
  a level cruise.

Each manoeuvre is a function of the vehicle returning a plain ``dict`` of figures, so other code
can reuse them; ``main`` prints them as one table per vehicle and can save plots.

Run ``python -m experiments.flight_demo --help`` for the options.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments._args import check_output_dir
from experiments._plotting import pyplot, save
from uav_nav_env.control.reference import CircleReference, MinimumJerkMove
from uav_nav_env.flight import FlightLog, FlightSim, Reference
from uav_nav_env.state import Setpoint
from uav_nav_env.vehicle.params import PRESETS

__all__ = [
    "MANOEUVRES",
    "circle",
    "far_setpoint",
    "main",
    "takeoff",
    "takeoff_smooth",
    "x_step",
    "yaw_step",
    "yaw_turn",
]

HOVER = (0.0, 0.0, 2.0)
"""Where every manoeuvre hovers or starts from, m."""

SETTLE_TOLERANCE = 0.03
"""Position error below which a take-off counts as settled, m."""

ARRIVAL_TOLERANCE = 0.1
"""Position error below which the far setpoint counts as reached, m."""

CIRCLE_RADIUS = 2.0
"""Radius of the circle, m."""

CIRCLE_SPEED = 1.0
"""Speed along the circle, m/s."""

Figures = dict[str, float]


def _fly(sim: FlightSim, reference: Reference, duration: float) -> FlightLog:
    try:
        return sim.run(reference, duration)
    finally:
        sim.close()


# -- manoeuvres ------------------------------------------------------------------------------


def _takeoff_figures(log: FlightLog) -> Figures:
    err = log.error_to(HOVER)
    return {
        "settle_time_s": log.settle_time(HOVER, SETTLE_TOLERANCE),
        "overshoot_m": float(np.max(log.position[:, 2]) - HOVER[2]),
        "final_error_m": float(err[-1]),
    }


def takeoff(vehicle: str) -> Figures:
    """Raw step from standing on the ground to hover at 2 m, 9 s.

    Returns:
        ``settle_time_s`` (last time the error was >= 3 cm), ``overshoot_m`` (max z - 2) and
        ``final_error_m``.
    """
    return _takeoff_figures(_fly(FlightSim(vehicle), Setpoint.hold_position(HOVER), 9.0))


def takeoff_smooth(vehicle: str) -> Figures:
    """Take-off along a 3 s minimum-jerk climb from the ground to 2 m, 9 s.

    Returns:
        The same figures as ``takeoff``, against the final hover point.
    """
    sim = FlightSim(vehicle)
    rest = (0.0, 0.0, sim.uav.vehicle.rest_height)
    return _takeoff_figures(_fly(sim, MinimumJerkMove(rest, HOVER, 3.0), 9.0))


def x_step(vehicle: str) -> Figures:
    """Raw 5 m step along x from hover at (0, 0, 2), 10 s.

    Returns:
        ``overshoot_pct`` of the step, ``max_error_after_5s_m``, ``max_tilt_deg`` and
        ``max_altitude_error_m`` (max |z - 2|).
    """
    goal = (5.0, 0.0, 2.0)
    log = _fly(FlightSim.hovering(vehicle), Setpoint.hold_position(goal), 10.0)
    late = log.after(5.0)
    return {
        "overshoot_pct": float((np.max(log.position[:, 0]) - 5.0) / 5.0 * 100.0),
        "max_error_after_5s_m": float(np.max(late.error_to(goal))),
        "max_tilt_deg": float(np.degrees(np.max(log.tilt))),
        "max_altitude_error_m": float(np.max(np.abs(log.position[:, 2] - goal[2]))),
    }


CIRCLE = CircleReference(radius=CIRCLE_RADIUS, speed=CIRCLE_SPEED, center=HOVER)
"""The circle flown by ``circle``: counter-clockwise at hover altitude."""


def _circle_log(vehicle: str) -> FlightLog:
    start = CIRCLE.position(0.0)
    sim = FlightSim.hovering(vehicle, start)
    # Start on the circle already moving along it, so the first lap is not a transient.
    sim.uav.reset(start, rotor_speed=None, velocity=(0.0, CIRCLE_SPEED, 0.0))
    return _fly(sim, CIRCLE, 2.0 * CIRCLE.period)


def _circle_figures(log: FlightLog) -> Figures:
    lap = log.after(CIRCLE.period)
    # Score against the reference at each sample's own time: the log's ``reference`` column is
    # the setpoint in force during the step, one step earlier than the sample.
    ref = np.array([CIRCLE.position(t) for t in lap.time])
    err = np.linalg.norm(lap.position - ref, axis=1)
    return {
        "rms_error_lap2_m": float(np.sqrt(np.mean(err**2))),
        "max_error_lap2_m": float(np.max(err)),
    }


def circle(vehicle: str) -> Figures:
    """Two laps of a 2 m circle at 1 m/s with feed-forward, starting on it at speed.

    Returns:
        ``rms_error_lap2_m`` and ``max_error_lap2_m``: position error over the second lap.
    """
    return _circle_figures(_circle_log(vehicle))


def _yaw_turn_log(vehicle: str) -> FlightLog:
    turn = MinimumJerkMove(HOVER, HOVER, 2.0, 0.0, math.pi / 2)
    return _fly(FlightSim.hovering(vehicle), turn, 6.0)


def _yaw_figures(log: FlightLog) -> Figures:
    return {
        "max_yaw_error_after_3s_deg": float(
            np.max(np.degrees(log.after(3.0).yaw_error(math.pi / 2)))
        ),
        "max_position_error_m": float(np.max(log.error_to(HOVER))),
    }


def yaw_turn(vehicle: str) -> Figures:
    """Quarter turn on the spot along a 2 s minimum-jerk yaw reference, 6 s.

    Returns:
        ``max_yaw_error_after_3s_deg`` and ``max_position_error_m`` (whole flight).
    """
    return _yaw_figures(_yaw_turn_log(vehicle))


def yaw_step(vehicle: str) -> Figures:
    """Raw 90 deg yaw step on the spot, 6 s.

    Returns:
        The same figures as ``yaw_turn``.
    """
    log = _fly(FlightSim.hovering(vehicle), Setpoint.hold_position(HOVER, yaw=math.pi / 2), 6.0)
    return _yaw_figures(log)


def far_setpoint(vehicle: str) -> Figures:
    """Raw step to (100, 0, 2) from hover at (0, 0, 2), 40 s.

    Returns:
        ``max_tilt_deg``, ``max_altitude_error_m``, ``arrival_time_s`` (first time within
        10 cm; NaN if never), ``final_error_m`` and ``any_nan`` (1.0 if any logged state is NaN).
    """
    goal = (100.0, 0.0, 2.0)
    log = _fly(FlightSim.hovering(vehicle), Setpoint.hold_position(goal), 40.0)
    err = log.error_to(goal)
    arrived = np.flatnonzero(err < ARRIVAL_TOLERANCE)
    states = (log.position, log.velocity, log.orientation, log.body_rates)
    return {
        "max_tilt_deg": float(np.degrees(np.max(log.tilt))),
        "max_altitude_error_m": float(np.max(np.abs(log.position[:, 2] - goal[2]))),
        "arrival_time_s": float(log.time[arrived[0]]) if arrived.size else math.nan,
        "final_error_m": float(err[-1]),
        "any_nan": float(any(bool(np.isnan(a).any()) for a in states)),
    }


MANOEUVRES: dict[str, Callable[[str], Figures]] = {
    "take-off": takeoff,
    "take-off smooth": takeoff_smooth,
    "5 m x step": x_step,
    "circle": circle,
    "yaw 90 deg (smooth)": yaw_turn,
    "yaw 90 deg (raw step)": yaw_step,
    "far setpoint": far_setpoint,
}
"""Every manoeuvre by the name the table prints, in the order it prints them."""


# -- output ----------------------------------------------------------------------------------


def _format(value: float) -> str:
    if math.isnan(value):
        return "nan"
    if value != 0.0 and abs(value) < 1e-3:
        # Tiny figures (an overshoot of 1e-10 m) would otherwise print as a bare "-0.0000".
        return f"{value:.2e}"
    return f"{value:.4f}" if abs(value) < 100 else f"{value:.1f}"


def print_table(vehicle: str, results: dict[str, Figures], seconds: float) -> None:
    """Print one vehicle's figures, one row per (manoeuvre, figure)."""
    rows = [(m, k, _format(v)) for m, figs in results.items() for k, v in figs.items()]
    widths = [max(len(r[i]) for r in [("manoeuvre", "figure", "value"), *rows]) for i in range(3)]
    print(f"\n{vehicle} ({seconds:.1f} s wall)")
    header = ("manoeuvre", "figure", "value")
    print(f"{header[0]:<{widths[0]}}  {header[1]:<{widths[1]}}  {header[2]:>{widths[2]}}")
    print("-" * (sum(widths) + 4))
    last = None
    for manoeuvre, figure, value in rows:
        name = manoeuvre if manoeuvre != last else ""
        last = manoeuvre
        print(f"{name:<{widths[0]}}  {figure:<{widths[1]}}  {value:>{widths[2]}}")


@dataclass(frozen=True)
class _PlotLogs:
    takeoff: FlightLog
    x_step: FlightLog
    circle: FlightLog
    yaw: FlightLog


def _plot_logs(vehicle: str) -> _PlotLogs:
    # Flown again rather than kept from the table run, so the manoeuvre functions stay dict-only.
    return _PlotLogs(
        takeoff=_fly(FlightSim(vehicle), Setpoint.hold_position(HOVER), 9.0),
        x_step=_fly(FlightSim.hovering(vehicle), Setpoint.hold_position((5.0, 0.0, 2.0)), 10.0),
        circle=_circle_log(vehicle),
        yaw=_yaw_turn_log(vehicle),
    )


def save_plot(vehicle: str, directory: Path) -> Path | None:
    """Save take-off, x step, circle and yaw plots for ``vehicle`` as one PNG.

    Returns:
        The file written, or ``None`` if matplotlib is not installed.
    """
    plt = pyplot()
    if plt is None:
        return None
    logs = _plot_logs(vehicle)
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    ax[0, 0].plot(logs.takeoff.time, logs.takeoff.position[:, 2])
    ax[0, 0].axhline(HOVER[2], color="k", lw=0.8, ls="--")
    ax[0, 0].set(title="take-off", xlabel="t [s]", ylabel="z [m]")
    ax[0, 1].plot(logs.x_step.time, logs.x_step.position[:, 0])
    ax[0, 1].axhline(5.0, color="k", lw=0.8, ls="--")
    ax[0, 1].set(title="5 m x step", xlabel="t [s]", ylabel="x [m]")
    a = np.linspace(0.0, 2.0 * math.pi, 361)
    ax[1, 0].plot(CIRCLE_RADIUS * np.cos(a), CIRCLE_RADIUS * np.sin(a), "k--", lw=0.8)
    ax[1, 0].plot(logs.circle.position[:, 0], logs.circle.position[:, 1])
    ax[1, 0].set(title="circle (2 laps)", xlabel="x [m]", ylabel="y [m]", aspect="equal")
    ax[1, 1].plot(logs.yaw.time, np.degrees(logs.yaw.yaw))
    ax[1, 1].axhline(90.0, color="k", lw=0.8, ls="--")
    ax[1, 1].set(title="yaw 90 deg (smooth)", xlabel="t [s]", ylabel="yaw [deg]")
    for a_ in ax.flat:
        a_.grid(True, alpha=0.3)
    fig.suptitle(vehicle)
    fig.tight_layout()
    directory.mkdir(parents=True, exist_ok=True)
    return save(fig, directory / f"flight_{vehicle}.png", tight=False)


def fly_all(vehicle: str) -> dict[str, Figures]:
    """Every manoeuvre's figures for ``vehicle``, keyed by manoeuvre name."""
    return {name: fly(vehicle) for name, fly in MANOEUVRES.items()}


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser.

    Args:
        prog: Program name to show; ``uav-nav demo`` passes its own.
    """
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.flight_demo",
        description="Fly the standard manoeuvres and print tracking figures per vehicle.",
    )
    parser.add_argument(
        "--vehicle",
        choices=[*sorted(PRESETS), "all"],
        default="all",
        help="vehicle preset to fly (default: all)",
    )
    parser.add_argument(
        "--plot",
        type=Path,
        metavar="DIR",
        help="save one PNG per vehicle in DIR (needs matplotlib, the 'viz' extra)",
    )
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Run the demo; returns the process exit status.

    Args:
        argv: Command-line arguments; ``None`` reads ``sys.argv``.
        prog: Program name for usage and error messages.
    """
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    check_output_dir(parser, "--plot", args.plot)
    vehicles = sorted(PRESETS) if args.vehicle == "all" else [args.vehicle]
    for vehicle in vehicles:
        t0 = time.perf_counter()
        results = fly_all(vehicle)
        print_table(vehicle, results, time.perf_counter() - t0)
    if args.plot is not None:
        for vehicle in vehicles:
            path = save_plot(vehicle, args.plot)
            if path is None:
                print("\nmatplotlib is not installed (it is in the 'viz' extra); no plots saved.")
                break
            print(f"saved {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
