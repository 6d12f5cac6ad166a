"""Evaluated episodes logged to a Rerun recording (``.rrd``), to scrub through in 3-D.

Each episode is flown again here (rendering and logging never change an episode; its path is
checked against the evaluated one) and logged under ``episodes/<label>/``:

* ``zones`` (translucent red boxes from the ground to the arena's ceiling), ``obstacles``
  (the static boxes and cylinders), ``target``, ``arena``: static;
* ``uav``: its pose (a transform, with its airframe as a cylinder under it) at every step;
* ``trail``: the path flown so far;
* ``cloud``: each capture's hits (every camera of the rig), at the steps it senses;
* ``map``: the map's occupied cells as boxes coloured by height, every ``map_every`` steps
  and at the end;
* ``movers``: the moving obstacles' positions, where there are any.

The timelines are ``step`` (the decision index) and ``sim_time``. Open the file with
``rerun FILE.rrd`` (the viewer comes with ``pip install rerun-sdk``, the ``rerun`` extra).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from experiments.episodes import EpisodeResult, flown_env_kwargs, make_policy, run_episode

__all__ = ["MAP_EVERY", "height_colours", "log_episodes", "rerun_problem"]

MAP_EVERY = 10
"""The map's occupied cells are logged every this many steps (and at the end)."""
_VIRIDIS = np.array([(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)],
                    dtype=np.float64)  # fmt: skip


def rerun_problem() -> str | None:
    """Why no recording can be written here (rerun-sdk missing), or ``None``."""
    try:
        import rerun  # noqa: F401
    except ImportError as err:
        return f"logging to Rerun needs rerun-sdk (the 'rerun' extra): {err}"
    return None


def height_colours(z: np.ndarray, top: float) -> np.ndarray:
    """(N, 3) uint8 colours of heights ``z`` (m) from 0 to ``top`` on a viridis-like scale."""
    k = np.clip(np.asarray(z, dtype=np.float64) / max(top, 1e-9), 0.0, 1.0) * (len(_VIRIDIS) - 1)
    out = np.stack([np.interp(k, np.arange(len(_VIRIDIS)), _VIRIDIS[:, c]) for c in range(3)], 1)
    return out.astype(np.uint8)


class _Logger(gym.Wrapper[Any, Any, Any, Any]):
    """Logs the episode's state after ``reset()`` and every ``step()``."""

    def __init__(self, env: gym.Env[Any, Any], rec: Any, prefix: str, map_every: int) -> None:
        super().__init__(env)
        self.rec, self.prefix, self.map_every = rec, prefix, map_every
        self.steps = 0

    def reset(self, **kwargs: Any) -> Any:
        obs, info = self.env.reset(**kwargs)
        self.steps = 0
        self._static(info["scenario"])
        self._log(info, final=False)
        return obs, info

    def step(self, action: Any) -> Any:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        self._log(info, final=terminated or truncated)
        return obs, reward, terminated, truncated, info

    def _static(self, scenario: Mapping[str, Any]) -> None:
        import rerun as rr

        u, rec, p = self.env.unwrapped, self.rec, self.prefix
        arena = u.arena  # type: ignore[attr-defined]
        top = float(arena.hi[2])
        lo, hi = np.asarray(arena.lo), np.asarray(arena.hi)
        rec.log(f"{p}/arena", rr.Boxes3D(centers=[(lo + hi) / 2], half_sizes=[(hi - lo) / 2],
                                         colors=[(120, 120, 120)]), static=True)  # fmt: skip
        zones = list(u._zone_rects())  # type: ignore[attr-defined]
        if zones:
            rec.log(f"{p}/zones", rr.Boxes3D(
                centers=[((z.xmin + z.xmax) / 2, (z.ymin + z.ymax) / 2, top / 2) for z in zones],
                half_sizes=[((z.xmax - z.xmin) / 2, (z.ymax - z.ymin) / 2, top / 2)
                            for z in zones],
                colors=[(220, 30, 30, 70)] * len(zones), fill_mode="solid",
            ), static=True)  # fmt: skip
        boxes = scenario.get("boxes", [])
        if boxes:
            rec.log(f"{p}/obstacles/boxes", rr.Boxes3D(
                centers=[b[0] for b in boxes], half_sizes=[b[1] for b in boxes],
                colors=[(150, 150, 150)] * len(boxes), fill_mode="solid",
            ), static=True)  # fmt: skip
        cylinders = scenario.get("cylinders", [])
        if cylinders:
            rec.log(f"{p}/obstacles/cylinders", rr.Cylinders3D(
                centers=[c[0] for c in cylinders], radii=[c[1] for c in cylinders],
                lengths=[c[2] for c in cylinders], colors=[(150, 150, 150)] * len(cylinders),
                fill_mode="solid",
            ), static=True)  # fmt: skip
        rec.log(f"{p}/target", rr.Points3D([scenario["target"]], radii=[0.15],
                                           colors=[(255, 190, 10)]), static=True)  # fmt: skip
        v = u.vehicle  # type: ignore[attr-defined]
        rec.log(f"{p}/uav/body", rr.Cylinders3D(lengths=[v.body_height], radii=[v.radius],
                                                colors=[(50, 75, 230)]), static=True)  # fmt: skip

    def _log(self, info: Mapping[str, Any], final: bool) -> None:
        import rerun as rr

        u, rec, p = self.env.unwrapped, self.rec, self.prefix
        rec.set_time("step", sequence=self.steps)
        rec.set_time("sim_time", duration=float(info["sim_time"]))
        pos, orn = u.world.pose(u.uav.body)  # type: ignore[attr-defined]
        rec.log(f"{p}/uav", rr.Transform3D(translation=pos, quaternion=rr.Quaternion(xyzw=orn)))
        trail = np.asarray(u._trail)  # type: ignore[attr-defined]
        rec.log(f"{p}/trail", rr.LineStrips3D([trail], colors=[(30, 90, 200)]))
        movers = info.get("obstacle_positions")
        if movers is not None and len(movers):
            rec.log(f"{p}/movers", rr.Points3D(np.asarray(movers), radii=[0.3],
                                               colors=[(230, 115, 25)]))  # fmt: skip
        if self.steps % u.sensor_every == 0:  # type: ignore[attr-defined]
            clouds = u.capture()  # type: ignore[attr-defined]
            hits = np.concatenate([c.points[c.hit] for c in clouds]).reshape(-1, 3)
            rec.log(f"{p}/cloud", rr.Points3D(hits, radii=[0.02], colors=[(250, 120, 200)]))
        if final or self.steps % self.map_every == 0:
            m = u.map  # type: ignore[attr-defined]
            idx, values = m.known_cells()
            cells = m.cell_centers(idx[values >= m.model.log_occupancy])
            cells = cells[cells[:, 2] > m.resolution]  # above the floor
            top = float(u.arena.hi[2])  # type: ignore[attr-defined]
            rec.log(f"{p}/map", rr.Boxes3D(
                centers=cells, half_sizes=np.full((len(cells), 3), m.resolution / 2),
                colors=height_colours(cells[:, 2], top), fill_mode="solid",
            ))  # fmt: skip


def log_episodes(
    path: Path, episodes: Sequence[tuple[EpisodeResult, str | None]], env_id: str,
    policy_spec: str, *, env_kwargs: Mapping[str, Any] | None = None,
    policy_kwargs: Mapping[str, Any] | None = None, map_every: int = MAP_EVERY,
) -> Path:  # fmt: skip
    """Fly each ``(result, case)`` again and log it to the Rerun recording ``path``.

    Args:
        path: The ``.rrd`` file to write.
        episodes: The evaluated episodes, each with its named case (``None``: a random layout
            of its seed).
        env_id: The env they flew in.
        policy_spec: The policy that flew them.
        env_kwargs: The evaluation's env kwargs (a saved model's card's come first).
        policy_kwargs: The policy's parameters.
        map_every: Log the map's occupied cells every this many steps.

    Returns:
        ``path``, written only once every episode is logged: a failure writes nothing there
        (nor leaves a partial file beside it), and an older recording at ``path`` stays.

    Raises:
        RuntimeError: rerun-sdk is missing, or an episode flew differently (it never should).
    """
    problem = rerun_problem()
    if problem is not None:
        raise RuntimeError(problem)
    import rerun as rr

    rec = rr.RecordingStream("uav-nav-env")
    path.parent.mkdir(parents=True, exist_ok=True)
    # Written beside ``path`` and moved onto it once whole: a failed run leaves no file, and
    # an older recording there stays as it was.
    partial = path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")
    try:
        try:
            rec.save(partial)
            rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            for result, case in episodes:
                kwargs = flown_env_kwargs(policy_spec, env_kwargs, case)
                prefix = "episodes/" + rr.escape_entity_path_part(result.label.replace(" ", "_"))
                env = _Logger(gym.make(env_id, **kwargs), rec, prefix, map_every)
                try:
                    policy = make_policy(policy_spec, env, result.seed, **(policy_kwargs or {}))
                    again = run_episode(env, policy, result.seed, result.label)
                finally:
                    env.close()
                if again.path.shape != result.path.shape or not np.array_equal(
                    again.path, result.path
                ):
                    raise RuntimeError(
                        f"episode {result.label} (seed {result.seed}) flew differently when logged"
                    )
        finally:
            rec.flush()
            rec.disconnect()
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    return path
