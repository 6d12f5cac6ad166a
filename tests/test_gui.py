"""``render_mode="human"``: PyBullet's window, under a virtual display (Xvfb), and its errors."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

import uav_nav_env  # noqa: F401

TESTS = Path(__file__).resolve().parent


def _in_a_fresh_process(call: str) -> None:
    """Run ``gui_cases.<call>`` in a new Python process on the virtual display (see there)."""
    done = subprocess.run(
        [sys.executable, "-c", f"import gui_cases; gui_cases.{call}"],
        cwd=TESTS, env={**os.environ, "PYTHONPATH": str(TESTS)}, capture_output=True,
        text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, f"gui_cases.{call} failed:\n{done.stdout}\n{done.stderr}"


@pytest.mark.parametrize("view", ["chase", "overview", "top"])
def test_the_window_shows_the_world_with_its_decorations(virtual_display, view):
    _in_a_fresh_process(f"decorations({view!r})")


@pytest.mark.parametrize("depth_method", ["raycast", "render"])
def test_the_window_never_changes_the_episode(virtual_display, depth_method):
    _in_a_fresh_process(f"never_changes_the_episode({depth_method!r})")


def test_one_window_per_process(virtual_display):
    _in_a_fresh_process("one_window_per_process()")


def test_the_windows_picture_is_from_the_camera_last_set(virtual_display):
    # The window takes a camera in its own thread, tens of milliseconds later; the picture
    # was taken from the camera before it (44 of 50 reads at once were stale).
    _in_a_fresh_process("picture_from_the_camera_last_set()")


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
