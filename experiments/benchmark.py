"""Wall-clock benchmarks of the simulator's hot paths: flight, sensing and mapping.

These are benchmark figures for comparing machines and changes, not tests: nothing here asserts
a speed, and the numbers vary with the machine, its load and the library versions (recorded in
the output alongside them).

Each metric is timed ``--repeats`` times (at least 5, 7 by default) and reported as the median,
with the minimum and maximum to show the spread. Timing uses ``time.perf_counter``; every kernel
is called once before timing so Numba's compile (or cache load) is not counted, and the garbage
collector is paused while a repeat runs so a collection does not land in one repeat only.

Sections (``python -m experiments.benchmark SECTION``):

``flight``
    One vehicle hovering at (0, 0, 2) with ideal odometry, physics and control at 240 Hz:

    * ``controller_us``: one ``LeeController.update`` call from plain tuples, near hover.
    * ``rotor_model_us``: one ``RotorModel.step`` call (motor lag plus rotor wrench).
    * ``pybullet_step_us``: one ``SimWorld.step`` plus the pose and velocity reads, no control;
      the PyBullet share of a substep.
    * ``substep_us``: one physics substep of the closed loop, ``Multirotor.act`` (odometry,
      controller, rotor model, applying the wrench) plus ``SimWorld.step``.
    * ``substep_wind_us``: the same substep in ``BENCH_WIND`` (a 5 m/s steady wind, gusts
      and Dryden turbulence, with the preset's airframe drag), timed in the same repeats.
    * ``wind_sample_us``: one ``Wind.sample`` call of ``BENCH_WIND``, the wind's share.
    * ``realtime_factor``: simulated seconds per wall second over a 10 s hover of
      ``FlightSim.step`` calls (no logging, unlike ``FlightSim.run``).

``sensor`` and ``mapping``
    The depth camera and the occupancy map; see ``experiments.bench_perception``.

``env``
    A whole ``env.step`` of every env; see ``experiments.bench_env``.

``vector``
    Env steps per second through an async vector env with one and two workers; see
    ``experiments.bench_env``.

``sweep``
    Wall time of a 32-episode evaluation sweep (``experiments.sweep``) with one and two local
    workers, and the speed-up; see ``experiments.bench_env``.

``world``
    An env step against the world's size: ``UavStaticObstacles-v1`` sensing every third
    decision by ray casting, the baseline flying the same lane through a 4 m grid of 25, 100,
    400 and 1600 pillars, and ``UavDynamicObstacle-v1`` with 1, 2, 4 and 8 moving obstacles,
    with each count's ratio to the smallest; see ``experiments.bench_world``.

``soak``
    Thousands of env cycles (make, reset, random and extreme actions, close) over the latest
    version of every env,
    counting non-finite observations, observations outside their space and exceptions, and
    the memory growth; see ``experiments.bench_soak``.

Options: ``--json PATH`` also writes the figures as JSON (medians at the top level, the spread
under ``details``, the machine under ``machine``); ``--repeats N``; ``--vehicle NAME`` (the
``flight`` section's vehicle; refused for the others, which fly the envs' own).

Example:
    ``python -m experiments.benchmark flight --json bench.json``
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from experiments._args import check_output_file
from experiments.bench_common import MIN_REPEATS, Metric, no_gc, time_call
from experiments.bench_env import bench_env, bench_sweep, bench_vector
from experiments.bench_perception import bench_mapping, bench_sensor
from experiments.bench_soak import bench_soak
from experiments.bench_world import bench_world
from uav_nav_env.control.lee import LeeController
from uav_nav_env.flight import FlightSim
from uav_nav_env.sim.wind import Wind, WindConfig
from uav_nav_env.state import Setpoint
from uav_nav_env.vehicle.params import PRESETS, get_vehicle
from uav_nav_env.vehicle.rotor_model import RotorModel

__all__ = ["SECTIONS", "Metric", "bench_flight", "machine_info", "main"]

HOVER = (0.0, 0.0, 2.0)
"""Where the flight benchmarks hover, m."""

KERNEL_CALLS = 20_000
"""Calls per repeat for the controller and rotor model (each is ~microseconds)."""

SUBSTEPS = 2_400
"""Physics steps per repeat for the loop benchmarks: 10 s at 240 Hz."""

FREE_FALL_CHUNK = 60
"""Uncontrolled steps between re-placing the body in ``pybullet_step_us`` (0.25 s, ~0.3 m)."""

BENCH_WIND = {
    "steady": [5.0, 0.0, 0.0],
    "gusts": {"amplitude": 2.0, "duration": 2.0, "interval": 5.0},
    "turbulence": {"w20": 5.0},
    "seed": 0,
}
"""The wind of ``substep_wind_us``: every part on."""


# -- flight ----------------------------------------------------------------------------------


def _near_hover() -> tuple[
    tuple[float, float, float],
    tuple[float, float, float],
    tuple[float, float, float, float],
    tuple[float, float, float],
]:
    """A state slightly off the hover setpoint, so no branch of the controller is trivial."""
    tilt = 0.02  # rad about a skewed axis
    ax, ay = 0.6, 0.8
    s = math.sin(0.5 * tilt)
    q = (ax * s, ay * s, 0.01, math.sqrt(1.0 - (s * s + 0.01 * 0.01)))
    return (0.03, -0.02, 2.01), (0.05, 0.02, -0.01), q, (0.01, -0.02, 0.005)


def bench_flight(vehicle: str, repeats: int) -> list[Metric]:
    """Time the flight stack's hot paths for one vehicle.

    Args:
        vehicle: Vehicle preset name.
        repeats: Repeats per metric.

    Returns:
        The metrics, each with ``repeats`` samples.
    """
    params = get_vehicle(vehicle)
    controller_us = Metric("controller_us", "us", "LeeController.update, one call")
    rotor_us = Metric("rotor_model_us", "us", "RotorModel.step, one call")
    pybullet_us = Metric("pybullet_step_us", "us", "SimWorld.step + pose + velocity reads")
    substep_us = Metric("substep_us", "us", "Multirotor.act + SimWorld.step, one substep")
    substep_wind_us = Metric(
        "substep_wind_us", "us", "the same substep in steady wind, gusts and turbulence"
    )
    wind_us = Metric("wind_sample_us", "us", "Wind.sample, one call (all parts on)")
    rtf = Metric("realtime_factor", "x", "simulated s per wall s, 10 s hover via FlightSim.step")

    # Controller and rotor model on their own, outside any world.
    controller = LeeController(params)
    setpoint = Setpoint.hold_position(HOVER)
    p, v, q, w = _near_hover()
    update = controller.update
    update(setpoint, p, v, q, w)  # compile or load the kernel before timing

    def run_controller() -> None:
        for _ in range(KERNEL_CALLS):
            update(setpoint, p, v, q, w)

    rotors = RotorModel(params, 1.0 / 240.0)
    refs = np.full(params.num_rotors, params.hover_rotor_speed)
    world_w = (0.01, -0.02, 0.005)
    rotors.reset(params.hover_rotor_speed)
    rotors.step(refs, q, v, world_w)

    def run_rotors() -> None:
        step = rotors.step
        for _ in range(KERNEL_CALLS):
            step(refs, q, v, world_w)

    for _ in range(repeats):
        controller_us.samples.append(time_call(run_controller) / KERNEL_CALLS * 1e6)
        rotor_us.samples.append(time_call(run_rotors) / KERNEL_CALLS * 1e6)

    wind_config = WindConfig.of(BENCH_WIND)
    assert wind_config is not None
    wind = Wind(wind_config, 0, 1.0 / 240.0)

    def run_wind() -> None:
        sample = wind.sample
        for _ in range(KERNEL_CALLS):
            sample()

    run_wind()
    for _ in range(repeats):
        wind.reset()
        wind_us.samples.append(time_call(run_wind) / KERNEL_CALLS * 1e6)

    sim = FlightSim.hovering(vehicle, HOVER)
    windy = FlightSim.hovering(vehicle, HOVER, wind=BENCH_WIND)
    try:
        world, uav, body = sim.world, sim.uav, sim.uav.body
        windy_uav, windy_world = windy.uav, windy.world

        def run_pybullet() -> float:
            # Uncontrolled, the body falls: re-place it every chunk (untimed) so every timed
            # step is free flight above the ground, as in the closed loop.
            total = 0.0
            with no_gc():
                for _ in range(SUBSTEPS // FREE_FALL_CHUNK):
                    world.set_pose(body, HOVER)
                    t0 = time.perf_counter()
                    for _ in range(FREE_FALL_CHUNK):
                        world.step()
                        world.pose(body)
                        world.velocity(body)
                    total += time.perf_counter() - t0
            return total

        def run_substeps() -> None:
            act, step = uav.act, world.step
            for _ in range(SUBSTEPS):
                act(setpoint)
                step()

        def run_windy_substeps() -> None:
            act, step = windy_uav.act, windy_world.step
            for _ in range(SUBSTEPS):
                act(setpoint)
                step()

        def run_sim() -> None:
            step = sim.step
            for _ in range(SUBSTEPS):
                step(setpoint)

        run_pybullet()
        uav.reset(HOVER, rotor_speed=None)
        run_substeps()  # warm up every kernel on the loop's path
        run_windy_substeps()
        n_pybullet = (SUBSTEPS // FREE_FALL_CHUNK) * FREE_FALL_CHUNK
        simulated = SUBSTEPS * world.dt
        for _ in range(repeats):
            pybullet_us.samples.append(run_pybullet() / n_pybullet * 1e6)
            uav.reset(HOVER, rotor_speed=None)
            substep_us.samples.append(time_call(run_substeps) / SUBSTEPS * 1e6)
            windy_uav.reset(HOVER, rotor_speed=None)
            assert windy_uav.wind is not None
            windy_uav.wind.reset()
            substep_wind_us.samples.append(time_call(run_windy_substeps) / SUBSTEPS * 1e6)
            uav.reset(HOVER, rotor_speed=None)
            rtf.samples.append(simulated / time_call(run_sim))
    finally:
        sim.close()
        windy.close()
    return [controller_us, rotor_us, wind_us, pybullet_us, substep_us, substep_wind_us, rtf]


SECTIONS: dict[str, Callable[[argparse.Namespace], list[Metric]]] = {
    "flight": lambda args: bench_flight(args.vehicle, args.repeats),
    "sensor": lambda args: bench_sensor(args.repeats),
    "mapping": lambda args: bench_mapping(args.repeats),
    "env": lambda args: bench_env(args.repeats),
    "vector": lambda args: bench_vector(args.repeats),
    "sweep": lambda args: bench_sweep(args.repeats),
    "soak": lambda args: bench_soak(args.repeats),
    "world": lambda args: bench_world(args.repeats),
}
"""Benchmark sections by name; each takes the parsed arguments and returns its metrics."""


# -- output ----------------------------------------------------------------------------------


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


def machine_info() -> dict[str, Any]:
    """The interpreter, platform, CPU count and library versions the figures were taken on."""
    return {
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
        "numpy": _version("numpy"),
        "pybullet": _version("pybullet"),
        "numba": _version("numba"),
        "octomap-python": _version("octomap-python"),
        "uav-nav-env": _version("uav-nav-env"),
    }


def print_table(title: str, metrics: list[Metric]) -> None:
    """Print the metrics as a table of median, min and max."""
    print(title)
    width = max(18, *(len(m.name) for m in metrics))
    print(f"{'metric':<{width}} {'median':>10} {'min':>10} {'max':>10}  unit")
    print("-" * (width + 40))
    for m in metrics:
        lo, hi = min(m.samples), max(m.samples)
        print(f"{m.name:<{width}} {m.median:>10.3f} {lo:>10.3f} {hi:>10.3f}  {m.unit}")


def to_json(section: str, args: argparse.Namespace, metrics: list[Metric]) -> dict[str, Any]:
    """The JSON document: medians at the top level, then ``details`` and ``machine``."""
    doc: dict[str, Any] = {m.name: float(m.median) for m in metrics}
    doc["section"] = section
    if args.vehicle is not None:  # the flight section's; the others fly the envs' own
        doc["vehicle"] = args.vehicle
    doc["repeats"] = args.repeats
    doc["details"] = {m.name: m.summary() for m in metrics}
    doc["machine"] = machine_info()
    return doc


def _repeats(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if n < MIN_REPEATS:
        raise argparse.ArgumentTypeError(f"must be at least {MIN_REPEATS}, got {n}")
    return n


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser.

    Args:
        prog: Program name to show; ``uav-nav benchmark`` passes its own.
    """
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.benchmark",
        description="Time the simulator's hot paths (benchmark figures, not tests).",
    )
    parser.add_argument("section", choices=sorted(SECTIONS), help="what to benchmark")
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write the figures here")
    parser.add_argument(
        "--repeats",
        type=_repeats,
        default=7,
        metavar="N",
        help=f"repeats per metric, at least {MIN_REPEATS} (default: 7)",
    )
    parser.add_argument(
        "--vehicle",
        choices=sorted(PRESETS),
        default=None,
        help="vehicle preset of the flight section (default: firefly); the other sections fly "
        "the envs' own vehicle",
    )
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Run one benchmark section; returns the process exit status.

    Args:
        argv: Command-line arguments; ``None`` reads ``sys.argv``.
        prog: Program name for usage and error messages.
    """
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    # Refuse an unwritable destination before spending the run, not after.
    check_output_file(parser, "--json", args.json)
    if args.vehicle is not None and args.section != "flight":
        parser.error(
            f"--vehicle sets the flight section's vehicle; {args.section} flies the envs' own "
            "(the firefly)"
        )
    if args.section == "flight" and args.vehicle is None:
        args.vehicle = "firefly"
    metrics = SECTIONS[args.section](args)
    flown = f"{args.vehicle}, " if args.vehicle is not None else ""
    print_table(f"{args.section} ({flown}{args.repeats} repeats)", metrics)
    if args.json is not None:
        doc = to_json(args.section, args, metrics)
        text = json.dumps(doc, indent=2, allow_nan=False)
        try:
            args.json.write_text(text + "\n", encoding="utf-8")
        except OSError as exc:
            print(f"benchmark: cannot write {args.json}: {exc}", file=sys.stderr)
            return 1
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
