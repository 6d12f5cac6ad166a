"""Videos of evaluated episodes: each flown again with rendering, one mp4 per episode.

Rendering never changes an episode (the same seed gives the same flight, bit for bit, with and
without frames), so the evaluator runs its episodes as usual, wherever its sweep runs them, and
this module flies each one again here with ``render_mode="rgb_array"``, writing a frame at the
reset and after every step (at the env's decision rate: the video plays in real time). Each
frame goes to the encoder as it is rendered (none is kept: an episode's length does not
bound its memory). The flown path is checked against the evaluated one. Writing needs imageio
with its ffmpeg plugin (the ``viz`` extra).
"""

from __future__ import annotations

import contextlib
import numbers
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from experiments.episodes import EpisodeResult, flown_env_kwargs, make_policy, run_episode
from uav_nav_env._validate import choice, is_sequence
from uav_nav_env.envs.views import MAX_RENDER_SIZE, MIN_RENDER_SIZE, VIEWS

__all__ = [
    "VIDEO_SIZE",
    "VIEWS",
    "FrameRecorder",
    "check_video_size",
    "record_video",
    "video_writer_problem",
]

VIDEO_SIZE = (640, 480)
"""The default frame size, pixels (width, height; multiples of 16, as encoders like)."""


class FrameRecorder(gym.Wrapper[Any, Any, Any, Any]):
    """Hands ``render()``'s frame after ``reset()`` and after every ``step()`` to ``sink``.

    Each frame goes to ``sink`` as soon as it is rendered, and none is kept here, so memory
    stays that of one frame however long the episode.

    Attributes:
        sink: Called with each frame, an ``(H, W, 3)`` uint8 array (a video writer's
            ``append_data``, say).
        count: Frames handed to ``sink`` since the last ``reset()`` (its frame included).
    """

    def __init__(self, env: gym.Env[Any, Any], sink: Callable[[np.ndarray], object]) -> None:
        super().__init__(env)
        self.sink = sink
        self.count = 0

    def reset(self, **kwargs: Any) -> Any:
        """Reset the env and hand on its first frame."""
        out = self.env.reset(**kwargs)
        self.count = 0
        self._frame()
        return out

    def step(self, action: Any) -> Any:
        """Step the env and hand on the frame after it."""
        out = self.env.step(action)
        self._frame()
        return out

    def _frame(self) -> None:
        frame = self.env.render()
        assert isinstance(frame, np.ndarray)
        self.sink(frame)
        self.count += 1


def video_writer_problem() -> str | None:
    """Why no mp4 can be written here (imageio or its ffmpeg plugin missing), or ``None``."""
    try:
        import imageio.v2  # noqa: F401
        import imageio_ffmpeg  # noqa: F401
    except ImportError as err:
        return f"writing videos needs imageio and imageio-ffmpeg (the 'viz' extra): {err}"
    return None


def record_video(
    result: EpisodeResult, env_id: str, policy_spec: str, path: Path, *,
    case: str | None = None, view: str = "chase", size: tuple[int, int] = VIDEO_SIZE,
    env_kwargs: Mapping[str, Any] | None = None, policy_kwargs: Mapping[str, Any] | None = None,
) -> Path:  # fmt: skip
    """Fly ``result``'s episode again with rendering and write it to ``path`` as an mp4.

    Args:
        result: The evaluated episode (its seed, case label and path).
        env_id: The env it flew in.
        policy_spec: The policy that flew it (``baseline``, ``random``, ``sb3:PATH``).
        path: Where the mp4 goes.
        case: The named case it flew (``None``: a random layout of its seed).
        view: One of ``VIEWS``.
        size: Frame (width, height), pixels, each an even int in ``[16, 4096]``.
        env_kwargs: The evaluation's env kwargs (a saved model's card's come first).
        policy_kwargs: The policy's parameters.

    Returns:
        ``path``, written only once the whole video is: a failure writes nothing there (nor
        leaves a partial file beside it, nor a folder it made), and an older file at ``path``
        stays. The frames are encoded as they are rendered, none kept in memory.

    Raises:
        ValueError: ``view`` is not one of ``VIEWS``, or ``size`` is not two even ints in
            ``[16, 4096]`` (checked before anything is flown).
        RuntimeError: The flight differs from the evaluated one (it never should), or no
            writer is installed.
    """
    view = choice("view", view, VIEWS)
    size = check_video_size(size)
    problem = video_writer_problem()
    if problem is not None:
        raise RuntimeError(problem)
    import imageio.v2 as iio

    kwargs = flown_env_kwargs(policy_spec, env_kwargs, case)
    kwargs.update(render_mode="rgb_array", render_view=view, render_size=size)
    # Written beside ``path`` (with its suffix, which picks the format) frame by frame as the
    # episode flies, and moved onto it once whole and checked: a failure leaves no file (nor
    # a folder made for it).
    made = [d for d in (path.parent, *path.parent.parents) if not d.exists()]
    partial = path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        env = gym.make(env_id, **kwargs)
        try:
            fps = float(env.unwrapped.decision_hz)  # type: ignore[attr-defined]
            writer: Any = iio.get_writer(partial, fps=fps, codec="libx264", quality=7,
                                         macro_block_size=1, ffmpeg_log_level="error")  # fmt: skip
            try:
                recorder = FrameRecorder(env, writer.append_data)
                policy = make_policy(policy_spec, recorder, result.seed, **(policy_kwargs or {}))
                again = run_episode(recorder, policy, result.seed, result.label)
            except BaseException:
                # Stop the encoder now (a writer left open finishes its file when collected).
                with contextlib.suppress(Exception):
                    writer.close()
                raise
            writer.close()
        finally:
            env.close()
        if again.path.shape != result.path.shape or not np.array_equal(again.path, result.path):
            raise RuntimeError(
                f"episode {result.label} (seed {result.seed}) flew differently when rendered: "
                f"{len(again.path)} against {len(result.path)} positions"
            )
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        for folder in made:  # the deepest first; only if still empty
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
    return path


def check_video_size(size: object) -> tuple[int, int]:
    """``size`` as a video's frame ``(width, height)``: two even ints in ``[16, 4096]``.

    The encoder wants even sizes; the bounds are a frame's (``render_size``).

    Raises:
        ValueError: ``size`` is not two such ints, naming it.

    >>> check_video_size((96, 64))
    (96, 64)
    >>> check_video_size((95, 64))
    Traceback (most recent call last):
    ...
    ValueError: size must be two even ints (width, height) in [16, 4096], got (95, 64)
    """
    allowed = f"two even ints (width, height) in [{MIN_RENDER_SIZE}, {MAX_RENDER_SIZE}]"
    pair = tuple(size) if is_sequence(size) else ()
    if len(pair) != 2 or not all(
        isinstance(v, numbers.Integral) and not isinstance(v, bool | np.bool_)
        and MIN_RENDER_SIZE <= int(v) <= MAX_RENDER_SIZE and int(v) % 2 == 0
        for v in pair
    ):  # fmt: skip
        raise ValueError(f"size must be {allowed}, got {size!r}")
    return (int(pair[0]), int(pair[1]))
