"""Reviewed defects of the views and videos, each checked where it showed.

- ``record_video`` encodes each frame as it is rendered: its memory does not grow with the
  episode, and a failure mid-episode leaves nothing at the final path.
- The overview frames the arena: the UAV stays in the frame until the episode ends, and the
  camera stands still.
- The chase camera comes in front of a solid that would hide the UAV.
"""

from __future__ import annotations

import gc
import tracemalloc
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from experiments.episodes import make_policy, run_episode
from uav_nav_env.envs.base import UavNavEnv


def _episode(steps: int):
    env = gym.make("UavRestrictedArea-v1", case="1.2", max_episode_steps=steps)
    try:
        return run_episode(env, make_policy("baseline", env, seed=0), 0, "1.2")
    finally:
        env.close()


def _video_peak(tmp_path: Path, result: object, size: tuple[int, int]) -> int:
    """Traced peak bytes of recording ``result``'s episode (checking the mp4's frames)."""
    from experiments.video import record_video

    iio = pytest.importorskip("imageio.v3")
    path = tmp_path / f"v{size[0]}.mp4"
    gc.collect()
    tracemalloc.start()
    try:
        record_video(result, "UavRestrictedArea-v1", "baseline", path, case="1.2", view="top",
                     size=size, env_kwargs={"max_episode_steps": 200})  # fmt: skip
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    frames = iio.imread(path, plugin="FFMPEG")
    assert frames.shape == (len(result.path), size[1], size[0], 3)  # the reset and every step
    return peak


def test_a_videos_memory_is_a_few_frames_whatever_its_length(tmp_path):
    """The same episode's video at 64 x 48 and at 960 x 720: the peaks differ by a few large
    frames (the render's own), not by one a frame (keeping them, 91 frames: 189 MB)."""
    pytest.importorskip("imageio_ffmpeg")
    result = _episode(200)  # the baseline reaches the target: 91 positions
    assert len(result.path) > 80
    small = _video_peak(tmp_path, result, (64, 48))
    large = _video_peak(tmp_path, result, (960, 720))
    frame = 960 * 720 * 3
    assert large - small < 8 * frame, (small / 1e6, large / 1e6)


def test_frames_are_encoded_as_they_are_rendered_and_a_failure_leaves_no_file(
    tmp_path, monkeypatch
):
    """The writer has every earlier frame at each render; a render failing mid-episode then
    leaves no file (an older one stays), no partial file and no folder made for it."""
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2

    from experiments import video

    result = _episode(12)
    real_writer, real_render = imageio.v2.get_writer, UavNavEnv.render
    appended: list[int] = []
    seen: list[tuple[int, int]] = []  # (renders so far, frames the writer had then)

    def counting_writer(uri: object, **kw: object) -> object:
        writer = real_writer(uri, **kw)

        def append(frame: np.ndarray) -> None:
            appended.append(1)
            type(writer).append_data(writer, frame)

        writer.append_data = append  # type: ignore[method-assign]
        return writer

    def render(self: UavNavEnv) -> object:
        seen.append((len(seen), len(appended)))
        return real_render(self)

    monkeypatch.setattr(imageio.v2, "get_writer", counting_writer)
    monkeypatch.setattr(UavNavEnv, "render", render)
    path = tmp_path / "ok.mp4"
    kwargs = {"max_episode_steps": 12}
    assert video.record_video(result, "UavRestrictedArea-v1", "baseline", path, case="1.2",
                              view="top", size=(64, 48), env_kwargs=kwargs) == path  # fmt: skip
    assert len(seen) == len(result.path) == len(appended)
    assert all(done == renders for renders, done in seen)  # streamed, none held back
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.mp4"]

    # A render failing at the 6th frame, after 5 have been encoded.
    def failing_render(self: UavNavEnv) -> object:
        if len(seen) == 5:
            partials = list(target.parent.glob(".*.partial.mp4"))
            seen.append((-1, len(partials)))
            raise OSError("the renderer gave up")
        return render(self)

    seen.clear()
    appended.clear()
    monkeypatch.setattr(UavNavEnv, "render", failing_render)
    target = tmp_path / "new" / "deeper" / "v.mp4"
    with pytest.raises(OSError, match="the renderer gave up"):
        video.record_video(result, "UavRestrictedArea-v1", "baseline", target, case="1.2",
                           view="top", size=(64, 48), env_kwargs=kwargs)  # fmt: skip
    gc.collect()
    assert len(appended) == 5 and seen[-1] == (-1, 1)  # mid-stream, into the partial file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.mp4"]  # nor the folders

    older = path.read_bytes()
    seen.clear()
    with pytest.raises(OSError, match="the renderer gave up"):
        video.record_video(result, "UavRestrictedArea-v1", "baseline", path, case="1.2",
                           view="top", size=(64, 48), env_kwargs=kwargs)  # fmt: skip
    gc.collect()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.mp4"]
    assert path.read_bytes() == older


def test_a_recorder_hands_on_each_frame_and_keeps_none():
    from experiments.video import FrameRecorder

    got: list[np.ndarray] = []
    env = FrameRecorder(
        gym.make("UavRestrictedArea-v1", case="1.2", render_mode="rgb_array",
                 render_view="top", render_size=(32, 24)),
        got.append,
    )  # fmt: skip
    try:
        env.reset(seed=0)
        for _ in range(3):
            env.step(np.zeros(3, np.float32))
    finally:
        env.close()
    assert env.count == len(got) == 4 and all(f.shape == (24, 32, 3) for f in got)
    assert not any(isinstance(v, list) and v for v in vars(env).values())


@pytest.mark.parametrize(
    ("env_id", "case", "action"),
    [
        ("UavRestrictedArea-v1", "1.2", (-1.0, -1.0, 1.0)),  # the review's flight
        ("UavRestrictedArea-v1", "1.2", (1.0, -1.0, 0.5)),
        ("UavNavigation-v1", "zone-wall", (-1.0, -1.0, 1.0)),
    ],
)
def test_the_overview_keeps_the_uav_in_view_until_the_episode_ends(env_id, case, action):
    w, h = 320, 240
    env = gym.make(env_id, case=case, render_mode="rgb_array", render_view="overview",
                   render_size=(w, h), max_episode_steps=300)  # fmt: skip
    try:
        env.reset(seed=0)
        u = env.unwrapped
        first = u.camera()
        uvs, done, ended_out = [], False, False
        while not done:
            _, _, terminated, truncated, info = env.step(np.array(action, np.float32))
            done = terminated or truncated
            ended_out = bool(info["out_of_arena"])
            uvs.append(u.project([info["position"]])[0])
            assert u.camera() == first  # a still camera: no jump during a video
        frame = env.render()
        uv = uvs[-1]
        r, g, b = frame[round(float(uv[1])), round(float(uv[0]))].astype(int)
    finally:
        env.close()
    uv_all = np.array(uvs)
    assert ended_out  # flown out of the arena, the episode's end
    assert np.all(np.isfinite(uv_all))
    assert np.all((uv_all[:, 0] >= 0) & (uv_all[:, 0] < w)), uv_all[:, 0].min()
    assert np.all((uv_all[:, 1] >= 0) & (uv_all[:, 1] < h)), uv_all[:, 1].min()
    assert b > r + 40, (r, g, b)  # the UAV's blue, at the last frame too


def _blue(frame: np.ndarray, uv: np.ndarray) -> bool:
    r, g, b = frame[round(float(uv[1])), round(float(uv[0]))].astype(int)
    return bool(r < 90 and g < 130 and b > r + 60)


def test_the_chase_camera_comes_in_front_of_a_solid_that_hides_the_uav():
    from uav_nav_env.envs.views import CHASE_CLEARANCE, CHASE_MIN, chase_camera
    from uav_nav_env.sim import SimWorld
    from uav_nav_env.vehicle.params import FIREFLY

    w, h = 96, 72
    p = (0.0, 0.0, 2.0)
    with SimWorld() as world:
        uav = world.add_multirotor(FIREFLY, p)
        clear = chase_camera(p, 0.0, w, h, world=world, exclude=[uav])
        default = chase_camera(p, 0.0, w, h)
        assert clear == default  # nothing in the way: the usual eye
        # A wall across the line of sight, 1.7 m behind the UAV.
        world.add_box((-2.0, 0.0, 2.0), (0.3, 3.0, 3.0))
        assert world.ray_test([p], [default.eye])[1][0] >= 0
        cam = chase_camera(p, 0.0, w, h, world=world, exclude=[uav])
        pose = world.pose(uav)
        frames = {}
        for name, c in (("default", default), ("pulled", cam)):
            rgb, _ = world.render_image(c.view_matrix(), c.projection_matrix(), w, h)
            frames[name] = (rgb, c.project([p])[0])
        assert world.pose(uav) == pose
    eye, wanted = np.asarray(cam.eye), np.asarray(default.eye)
    d = float(np.linalg.norm(eye - p))
    # On the line to the wanted eye, in front of the wall's face (x = -1.7), by the clearance.
    along = (wanted - p) / np.linalg.norm(wanted - p)
    np.testing.assert_allclose((eye - p) / d, along, atol=1e-9)
    face = 1.7 / abs(along[0])
    assert d == pytest.approx(face - CHASE_CLEARANCE, abs=0.02) and d >= CHASE_MIN
    assert cam.target == default.target
    rgb, uv = frames["default"]
    assert not _blue(rgb, uv)  # the wall, where the UAV should be
    rgb, uv = frames["pulled"]
    assert 0 <= uv[0] < w and 0 <= uv[1] < h and _blue(rgb, uv)


def test_the_chase_camera_never_comes_nearer_than_its_minimum():
    from uav_nav_env.envs.views import CHASE_MIN, chase_camera
    from uav_nav_env.sim import SimWorld
    from uav_nav_env.vehicle.params import FIREFLY

    p = (0.0, 0.0, 2.0)
    with SimWorld() as world:
        uav = world.add_multirotor(FIREFLY, p)
        world.add_box((-0.8, 0.0, 2.0), (0.2, 3.0, 3.0))  # its face 0.6 m behind the UAV
        cam = chase_camera(p, 0.0, 64, 48, world=world, exclude=[uav])
    assert float(np.linalg.norm(np.subtract(cam.eye, p))) == pytest.approx(CHASE_MIN)


def test_a_line_is_drawn_at_the_pixels_project_gives():
    """A 3-D view's lines (the target's pole, the trail, the zones' edges) land on the pixel
    ``project()`` names for their points, not up to a pixel left of or above it."""
    from uav_nav_env.envs.views import Camera, compose
    from uav_nav_env.geometry import AABB

    w, h = 64, 48
    cam = Camera(eye=(0.0, -10.0, 2.0), target=(0.0, 0.0, 2.0), width=w, height=h)
    rgb = np.full((h, w, 3), 255, dtype=np.uint8)
    depth = np.ones((h, w), dtype=np.float32)  # nothing drawn: no surface hides the line
    x = 0.75 / cam.focal * 10.0  # 0.75 px right of the middle column
    pole = np.array([[x, 0.0, 1.0], [x, 0.0, 3.0]])
    frame = compose(rgb, depth, cam, AABB((-5.0, -5.0, 0.0), (5.0, 5.0, 4.0)),
                    lines=[(pole, (230, 170, 10))])  # fmt: skip
    uv = cam.project(pole)
    assert uv[0, 0] - np.floor(uv[0, 0]) > 0.5  # rounds up, where truncating would not
    col = round(float(uv[0, 0]))
    for r in range(round(float(uv[1, 1])) + 1, round(float(uv[0, 1]))):
        assert tuple(frame[r, col]) == (230, 170, 10), r
