"""The window tests' bodies, each run by ``tests/test_gui.py`` in a fresh Python process.

PyBullet's window is one per process, with its own thread and OpenGL state; run after other
tests in a long-lived test process it sometimes never drew (its camera read all zeros), so
each case gets a process of its own. A case raises ``AssertionError`` on failure.
"""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np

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


def decorations(view: str) -> None:
    """The window shows the world, the target marker and the zone (neither a body)."""
    _, env = _fly("human", render_view=view)
    try:
        u = env.unwrapped
        assert u.world.gui and env.render() is None
        assert len(u.world.decorations) == 2
        assert not set(u.world.decorations) & set(u.world.bodies)
        picture = u.world.gui_image(160, 120).astype(int)
    finally:
        env.close()
    r, g, b = picture[..., 0], picture[..., 1], picture[..., 2]
    pink = (r > g + 25) & (abs(g - b) < 30)  # red blended over the grey ground or the sky
    assert 0.002 < pink.mean() < 0.6, pink.mean()
    assert picture.std() > 10  # a picture, not a blank window


def never_changes_the_episode(depth_method: str) -> None:
    """The same seed flies the same episode, bit for bit, with the window and without."""
    windowed, env = _fly("human", depth_method=depth_method)
    env.close()
    headless, env = _fly(None, depth_method=depth_method)
    env.close()
    assert windowed == headless


def one_window_per_process() -> None:
    """A second window in the process is refused, by name; once closed, a new one opens."""
    _, first = _fly("human", steps=0)
    try:
        second = gym.make("UavRestrictedArea-v1", case="1.2", render_mode="human")
        try:
            second.reset(seed=0)
        except RuntimeError as err:
            assert re.search("PyBullet allows one GUI connection per process", str(err)), err
        else:
            raise AssertionError("a second window opened")
        second.close()
    finally:
        first.close()
    _, again = _fly("human", steps=0)
    again.close()


def picture_from_the_camera_last_set() -> None:
    """The picture is taken from the camera last set (44 of 50 reads at once were stale)."""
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
