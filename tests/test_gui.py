"""``render_mode="human"``: PyBullet's window, under a virtual display (Xvfb), and its errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401

ACTION = np.array([0.8, 0.2, 0.6], dtype=np.float32)


def _fly(render_mode: str | None, steps: int = 4, **kwargs: object) -> tuple[bytes, gym.Env]:
    env = gym.make("UavRestrictedArea-v1", case="1.2", render_mode=render_mode,
                   render_size=(160, 120), **kwargs)  # fmt: skip
    obs, _ = env.reset(seed=1)
    out = [obs[k].tobytes() for k in sorted(obs)]
    for _ in range(steps):
        obs, reward, *_ = env.step(ACTION)
        out += [*(obs[k].tobytes() for k in sorted(obs)), np.float64(reward).tobytes()]
    return b"".join(out), env


@pytest.mark.parametrize("view", ["chase", "overview", "top"])
def test_the_window_shows_the_world_with_its_decorations(virtual_display, view):
    _, env = _fly("human", render_view=view)
    try:
        u = env.unwrapped
        assert u.world.gui and env.render() is None
        # The target marker and the zone's translucent volume, neither a physical body.
        assert len(u.world.decorations) == 2
        assert not set(u.world.decorations) & set(u.world.bodies)
        picture = u.world.gui_image(160, 120).astype(int)
    finally:
        env.close()
    r, g, b = picture[..., 0], picture[..., 1], picture[..., 2]
    pink = (r > g + 25) & (abs(g - b) < 30)  # red blended over the grey ground or the sky
    assert 0.002 < pink.mean() < 0.6, pink.mean()
    assert picture.std() > 10  # a picture, not a blank window


@pytest.mark.parametrize("depth_method", ["raycast", "render"])
def test_the_window_never_changes_the_episode(virtual_display, depth_method):
    windowed, env = _fly("human", depth_method=depth_method)
    env.close()
    headless, env = _fly(None, depth_method=depth_method)
    env.close()
    assert windowed == headless


def test_one_window_per_process(virtual_display):
    _, first = _fly("human", steps=0)
    try:
        second = gym.make("UavRestrictedArea-v1", case="1.2", render_mode="human")
        with pytest.raises(RuntimeError, match="PyBullet allows one GUI connection per process"):
            second.reset(seed=0)
        second.close()
    finally:
        first.close()
    _, again = _fly("human", steps=0)  # once closed, a new window opens
    again.close()


@pytest.mark.parametrize(
    ("display", "message"),
    [
        (None, "no display: DISPLAY is not set"),
        (":4711", r"no X server on DISPLAY=':4711' \(no socket /tmp/.X11-unix/X4711\)"),
    ],
)
def test_without_a_display_human_mode_fails_clearly(monkeypatch, display, message):
    if display is None:
        monkeypatch.delenv("DISPLAY", raising=False)
    else:
        monkeypatch.setenv("DISPLAY", display)
    with pytest.raises(
        RuntimeError, match=rf"render_mode='human' opens PyBullet's window: {message}"
    ):
        gym.make("UavRestrictedArea-v1", render_mode="human")
    gym.make("UavRestrictedArea-v1", render_mode="rgb_array").close()  # needs no display


def test_the_windows_picture_is_from_the_camera_last_set(virtual_display):
    # The window takes a camera in its own thread, tens of milliseconds later; the picture
    # was taken from the camera before it (44 of 50 reads at once were stale).
    from uav_nav_env.sim.world import SimWorld

    world = SimWorld(gui=True, window_size=(160, 120))
    try:
        world.add_box((10.0, 0.0, 1.0), (1.0, 1.0, 1.0), rgba=(1.0, 0.0, 0.0, 1.0))
        for k in range(6):
            at_box = k % 2 == 0
            world.set_gui_camera((10.0, 0.0, 1.0) if at_box else (-10.0, 0.0, 1.0),
                                 4.0, 90.0 * k, -20.0)  # fmt: skip
            r, g, b = world.gui_image(80, 60)[25:35, 35:45].astype(int).transpose(2, 0, 1)
            red = ((r > 150) & (g < 80) & (b < 80)).mean()
            assert red > 0.9 if at_box else red < 0.1, (k, red)
    finally:
        world.close()
