"""Fly a mapping flight through the world of boxes and report what the map learned.

The firefly starts hovering at (0.5, 0, 1) and flies five minimum-jerk legs between the boxes
of ``experiments.mapping_scene``, facing its direction of travel. Every 0.1 s (the decision
rate the envs use) the sensor rig captures, its carrier excluded, and each camera's cloud goes
into the occupancy map, which starts all unknown. At the end the demo prints:

* the flight: simulated and wall time, scans, the wall time per capture and per insert;
* the map: known, free and occupied cells; the occupied precision against the boxes and the
  ground; the recall of the surfaces in view against exact ray casts;
* with ``--plot DIR``: a top-down slice of the map at flight height with the path (PNG) and
  the map as an OctoMap ``.bt`` file.

Run ``python -m experiments.mapping_demo --help`` for the options.
"""

from __future__ import annotations

import argparse
import itertools
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments._args import check_output_dir, number_in
from experiments._plotting import pyplot, save
from experiments.mapping_scene import ARENA, add_boxes, occupied_precision, surface_recall
from uav_nav_env.control.reference import MinimumJerkMove
from uav_nav_env.flight import FlightSim
from uav_nav_env.geometry import AABB
from uav_nav_env.mapping import BACKENDS, OccupancyMap, make_map
from uav_nav_env.mapping.base import MAX_RESOLUTION, MIN_RESOLUTION
from uav_nav_env.sensors import RIG_PRESETS, SensorRig

__all__ = ["MappingFlight", "fly_and_map", "main"]

WAYPOINTS = (
    (0.5, 0.0, 1.0),
    (3.0, 0.0, 1.2),
    (6.0, 0.4, 1.5),
    (8.6, -0.4, 1.5),
    (10.5, 0.6, 1.3),
    (10.5, -2.5, 1.3),
)
"""The mapping flight's corners, m; every leg clears the boxes by more than a metre."""

LEG_SECONDS = 4.0
"""Duration of each minimum-jerk leg, s."""

SCAN_PERIOD = 0.1
"""Time between captures, s."""


@dataclass
class MappingFlight:
    """What a mapping flight produced."""

    map: OccupancyMap
    boxes: tuple[AABB, ...]
    path: np.ndarray
    sim_seconds: float
    wall_seconds: float
    scans: int
    capture_ms: float
    insert_ms: float
    precision: float
    recall: float
    truth_cells: int


def _legs() -> list[MinimumJerkMove]:
    legs, yaw, t0 = [], 0.0, 0.0
    for a, b in itertools.pairwise(WAYPOINTS):
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        legs.append(MinimumJerkMove(a, b, LEG_SECONDS, yaw, heading, t0))
        yaw, t0 = heading, t0 + LEG_SECONDS
    return legs


def fly_and_map(
    rig: str = "front", backend: str = "octree", resolution: float = 0.1
) -> MappingFlight:
    """Fly the mapping flight and build the map; see the module docstring."""
    sim = FlightSim.hovering("firefly", WAYPOINTS[0])
    try:
        boxes = add_boxes(sim.world)
        sensors = SensorRig(rig)
        occupancy = make_map(ARENA, resolution, backend=backend)
        legs = _legs()
        steps_per_scan = round(SCAN_PERIOD / sim.world.dt)
        total = len(legs) * LEG_SECONDS
        path, views = [], []
        capture_s = insert_s = 0.0
        scans = 0
        t_start = time.perf_counter()
        step = 0
        while sim.time < total:
            leg = legs[min(int(sim.time // LEG_SECONDS), len(legs) - 1)]
            sim.step(leg(sim.time))
            step += 1
            if step % steps_per_scan:
                continue
            kin = sim.world.kinematics(sim.uav.body)
            path.append(kin.position)
            t0 = time.perf_counter()
            clouds = sensors.capture(sim.world, kin.position, kin.orientation, (sim.uav.body,))
            t1 = time.perf_counter()
            for cloud in clouds:
                occupancy.insert(cloud)
            t2 = time.perf_counter()
            capture_s, insert_s, scans = capture_s + t1 - t0, insert_s + t2 - t1, scans + 1
            views += [cam.pose(kin.position, kin.orientation) for cam in sensors.cameras]
        wall = time.perf_counter() - t_start
        recall, truth = (0.0, 0)
        if len(sensors.cameras) == 1:
            recall, truth = surface_recall(occupancy, sim.world, views, sensors.cameras[0])
        return MappingFlight(
            map=occupancy, boxes=boxes, path=np.asarray(path), sim_seconds=sim.time,
            wall_seconds=wall, scans=scans, capture_ms=capture_s / scans * 1e3,
            insert_ms=insert_s / scans * 1e3, precision=occupied_precision(occupancy, boxes),
            recall=recall, truth_cells=truth,
        )  # fmt: skip
    finally:
        sim.close()


def print_report(rig: str, flight: MappingFlight) -> None:
    """Print the flight's and the map's figures."""
    m = flight.map
    idx, values = m.known_cells()
    occupied = int(np.sum(values >= m.model.log_occupancy))
    rows = [
        ("simulated time", f"{flight.sim_seconds:.1f} s"),
        ("wall time", f"{flight.wall_seconds:.2f} s"),
        ("captures", f"{flight.scans} ({len(RIG_PRESETS[rig])} camera(s) each)"),
        ("capture (all cameras)", f"{flight.capture_ms:.2f} ms"),
        ("map insert (all clouds)", f"{flight.insert_ms:.2f} ms"),
        ("known cells", f"{len(idx)} of {m.num_cells}"),
        ("free / occupied", f"{len(idx) - occupied} / {occupied}"),
        ("occupied precision", f"{flight.precision:.4f}"),
    ]
    if flight.truth_cells:
        rows.append(("surface recall", f"{flight.recall:.4f} of {flight.truth_cells} cells"))
    width = max(len(r[0]) for r in rows)
    print(f"\nmapping flight: rig {rig!r}, backend {m.backend!r}, {m.resolution} m cells")
    for name, value in rows:
        print(f"  {name:<{width}}  {value}")


def save_outputs(rig: str, flight: MappingFlight, directory: Path) -> list[Path]:
    """Write the top-down map slice (if matplotlib is installed) and the ``.bt`` map."""
    directory.mkdir(parents=True, exist_ok=True)
    m = flight.map
    written = []
    bt = directory / f"map_{rig}_{m.backend}.bt"
    m.export_bt(bt)
    written.append(bt)
    plt = pyplot()
    if plt is None:
        return written
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Rectangle

    z = float(np.median(flight.path[:, 2]))
    mb = m.mapped_bounds
    # One sample at each cell's centre (an arange over the bounds can give one too many).
    xs = mb.lo[0] + (np.arange(m.shape[0]) + 0.5) * m.resolution
    ys = mb.lo[1] + (np.arange(m.shape[1]) + 0.5) * m.resolution
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    labels = m.labels_at(np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)]))
    fig, ax = plt.subplots(figsize=(9, 7.5))
    colours = ListedColormap(["0.85", "white", "black"])  # unknown, free, occupied
    ax.imshow(
        labels.reshape(gx.shape).T + 1, origin="lower", cmap=colours, vmin=0, vmax=2,
        extent=(mb.lo[0], mb.hi[0], mb.lo[1], mb.hi[1]), interpolation="nearest",
    )  # fmt: skip
    for box in flight.boxes:
        if box.lo[2] <= z <= box.hi[2]:
            w, h = box.size[0], box.size[1]
            ax.add_patch(Rectangle(box.lo[:2], w, h, fill=False, ec="tab:red", lw=1.0, ls="--"))
    ax.plot(flight.path[:, 0], flight.path[:, 1], color="tab:blue", lw=1.5, label="path")
    ax.set(
        title=f"map slice at z = {z:.2f} m ({rig} rig): grey unknown, white free, black "
        f"occupied; boxes dashed",
        xlabel="x [m]", ylabel="y [m]",
    )  # fmt: skip
    ax.legend(loc="upper left")
    return [*written, save(fig, directory / f"map_{rig}_{m.backend}.png")]


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.mapping_demo",
        description="Fly through the world of boxes, map it from the depth sensor, report.",
    )
    parser.add_argument("--rig", choices=sorted(RIG_PRESETS), default="front")
    parser.add_argument("--backend", choices=sorted(BACKENDS), default="octree")
    parser.add_argument(
        "--resolution", type=number_in(MIN_RESOLUTION, MAX_RESOLUTION, "m"), default=0.1,
        help=f"map cell size in [{MIN_RESOLUTION}, {MAX_RESOLUTION}] m (default 0.1)",
    )  # fmt: skip
    parser.add_argument("--plot", type=Path, metavar="DIR", help="write the PNG and .bt here")
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Run the mapping flight; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    check_output_dir(parser, "--plot", args.plot)
    try:
        flight = fly_and_map(args.rig, args.backend, args.resolution)
    except ValueError as err:
        parser.error(str(err))
    print_report(args.rig, flight)
    if args.plot is not None:
        for path in save_outputs(args.rig, flight, args.plot):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
