"""Videos recorded with Gymnasium's RecordVideo: one frame per rendered step, at the env's
decision rate, at the env's render size, in every view."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401

pytest.importorskip("moviepy")
iio = pytest.importorskip("imageio.v3")
pytest.importorskip("imageio_ffmpeg")

STEPS = 24
SIZE = (96, 64)
"""Small frames (width, height; even, as the encoder wants)."""


@pytest.mark.parametrize(
    ("decision_hz", "view"), [(10.0, "chase"), (20.0, "chase"), (10.0, "overview"), (10.0, "top")]
)
def test_recorded_video_has_every_frame_at_the_decision_rate(tmp_path, decision_hz, view):
    env = gym.make(
        "UavRestrictedArea-v0", case="1.2", render_mode="rgb_array", render_view=view,
        render_size=SIZE, decision_hz=decision_hz, max_episode_steps=STEPS,
    )  # fmt: skip
    folder = tmp_path / "videos"
    env = gym.wrappers.RecordVideo(env, str(folder), name_prefix="flight", disable_logger=True)
    try:
        env.reset(seed=0)
        steps, done = 0, False
        while not done:
            _, _, terminated, truncated, _ = env.step(np.array([0.5, 0.0, 0.5], np.float32))
            steps += 1
            done = terminated or truncated
    finally:
        env.close()
    assert steps == STEPS  # truncated by the time limit, not ended early
    (video,) = sorted(folder.glob("*.mp4"))
    frames = iio.imread(video, plugin="FFMPEG")
    meta = iio.immeta(video, plugin="FFMPEG")
    assert frames.shape == (STEPS + 1, SIZE[1], SIZE[0], 3)  # the reset frame and one per step
    assert meta["fps"] == pytest.approx(decision_hz)
    assert frames.std() > 1.0  # a picture, not a blank
