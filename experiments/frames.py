"""A frame of every view of an env, as PNG files, and what each view costs to render.

The baseline flies ``--steps`` decisions of the env (a named ``--case``, or the layout of
``--seed``); then every view (``chase``, ``overview``, ``top``) is rendered ``--repeat`` times at
``--size`` and its last frame written to ``OUT/<env>_<view>.png``. The median wall time per
frame is printed for each view (rendering changes nothing in the episode, so the views all
show the same moment).

Run ``python -m experiments.frames --help`` (or ``uav-nav frames --help``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import uav_nav_env  # noqa: F401  (registers the envs)
from experiments._args import check_count, check_output_dir
from experiments.episodes import make_policy
from uav_nav_env.envs.registration import CASES, ENVS, LATEST
from uav_nav_env.envs.views import VIEWS

__all__ = ["main", "render_views"]


def render_views(
    env_id: str, out: Path, *, case: str | None = None, seed: int = 0, steps: int = 40,
    size: tuple[int, int] = (480, 360), repeat: int = 5,
) -> dict[str, tuple[Path, float]]:  # fmt: skip
    """Fly the baseline ``steps`` decisions, then write a PNG per view.

    Returns:
        Per view, the file written and the median milliseconds per frame over ``repeat``
        renders.
    """
    from PIL import Image

    kwargs: dict[str, Any] = {"render_mode": "rgb_array", "render_size": size}
    if case is not None:
        kwargs["case"] = case
    env = gym.make(env_id, **kwargs)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, tuple[Path, float]] = {}
    try:
        obs, _ = env.reset(seed=seed)
        policy = make_policy("baseline", env, seed)
        start = True
        for _ in range(steps):
            action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
            start = False
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
        u = env.unwrapped
        for view in VIEWS:
            u.render_view = view  # type: ignore[attr-defined]
            times = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                frame = env.render()
                times.append(time.perf_counter() - t0)
            assert isinstance(frame, np.ndarray)
            path = out / f"{env_id}_{view}.png"
            Image.fromarray(frame).save(path)
            written[view] = (path, statistics.median(times) * 1e3)
    finally:
        env.close()
    return written


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog=prog or "python -m experiments.frames",
        description="Write a frame of every view of an env and time each view.",
    )
    parser.add_argument("--env", default=LATEST["UavNavigation"], choices=sorted(ENVS))
    parser.add_argument("--case", help="a named case of the env (default: the layout of --seed)")
    parser.add_argument("--seed", type=int, default=0, help="the reset's seed (default 0)")
    parser.add_argument("--steps", type=int, default=40,
                        help="baseline decisions before the frames (default 40)")  # fmt: skip
    parser.add_argument("--size", type=int, nargs=2, default=[480, 360], metavar=("W", "H"),
                        help="frame size, pixels (default 480 360)")  # fmt: skip
    parser.add_argument("--repeat", type=int, default=5,
                        help="renders per view, for the median time (default 5)")  # fmt: skip
    parser.add_argument("--out", type=Path, default=Path("docs/figures"), metavar="DIR",
                        help="where the PNGs go (default docs/figures)")  # fmt: skip
    return parser


def main(argv: list[str] | None = None, *, prog: str | None = None) -> int:
    """Write the frames; returns the process exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    known = CASES.get(args.env, ())
    if args.case is not None and args.case not in known:
        parser.error(f"unknown case {args.case!r} for {args.env}; its cases are {sorted(known)}")
    if args.seed < 0:
        parser.error(f"--seed must be a non-negative int, got {args.seed}")
    if args.steps < 0:
        parser.error(f"--steps must be a non-negative int, got {args.steps}")
    check_count(parser, "--repeat", args.repeat)
    w, h = args.size
    if not all(16 <= v <= 4096 for v in (w, h)):
        parser.error(f"--size must be two ints in [16, 4096], got {w} {h}")
    check_output_dir(parser, "--out", args.out)
    written = render_views(args.env, args.out, case=args.case, seed=args.seed,
                           steps=args.steps, size=(w, h), repeat=args.repeat)  # fmt: skip
    for view, (path, ms) in written.items():
        print(
            f"{view:>8}: {ms:7.1f} ms per {w} x {h} frame (median of {args.repeat}); wrote {path}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
