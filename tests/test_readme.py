"""The README's code, run as printed: the baseline reaches the target in every env."""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from policies import CognitionPolicy
from uav_nav_env.sensors.rig import SensorRig, surround_rig

README = Path(__file__).resolve().parents[1] / "README.md"
PRINTED_MAKE = 'gym.make("UavRestrictedArea-v1", case="1.2")'


def using_the_envs_code() -> str:
    """The first Python block under the README's "Using the envs" heading."""
    text = README.read_text()
    section = text[text.index("## Using the envs") :]
    match = re.search(r"```python\n(.*?)```", section, re.DOTALL)
    assert match is not None, "no python block under 'Using the envs'"
    code = match.group(1)
    assert PRINTED_MAKE in code, "the README's example no longer makes the printed env"
    return code


@pytest.mark.parametrize(
    ("env_id", "case"),
    [
        ("UavRestrictedArea-v1", "1.2"),
        ("UavStaticObstacles-v1", "wall"),
        ("UavStaticObstacles-v1", "pillars"),
        ("UavStaticObstacles-v1", "overhang"),
        ("UavStaticObstacles-v1", "corridor"),
        ("UavDynamicObstacle-v1", "4.1"),
    ],
)
def test_the_readme_example_reaches_the_target_in_each_env(env_id, case, capsys):
    code = using_the_envs_code().replace(PRINTED_MAKE, f"gym.make({env_id!r}, case={case!r})")
    namespace: dict[str, object] = {"__name__": "readme_example"}
    try:
        exec(compile(code, str(README), "exec"), namespace)
    finally:
        env = namespace.get("env")
        if env is not None:
            env.close()  # type: ignore[attr-defined]
    info = namespace["info"]
    assert isinstance(info, dict)
    assert info["is_success"], (env_id, case, info["distance_to_target"])
    assert not info["collision"] and not info["intrusion"]
    assert capsys.readouterr().out.startswith("True")


@pytest.mark.parametrize(
    "env_id", ["UavRestrictedArea-v1", "UavStaticObstacles-v1", "UavDynamicObstacle-v1"]
)
def test_built_from_the_spaces_alone_the_baseline_names_for_env(env_id):
    env = gym.make(env_id)
    try:
        with pytest.raises(ValueError, match=r"CognitionPolicy\.for_env\(env"):
            CognitionPolicy(env.observation_space, env.action_space, seed=0)
        policy = CognitionPolicy.for_env(env, seed=0)
    finally:
        env.close()
    base = env.unwrapped
    assert policy.max_offset == base.max_offset
    # Static avoidance is on exactly where the rig sees all round (the static env).
    assert (policy.static_avoidance is not None) == (env_id == "UavStaticObstacles-v1")
    if policy.static_avoidance is not None:
        assert policy.window_shape == base.window_shape
        assert policy.map_resolution == base.window_cell


def test_the_constructor_names_what_it_lacks():
    env = gym.make("UavStaticObstacles-v1")
    try:
        space, actions = env.observation_space, env.action_space
        with pytest.raises(ValueError, match="cannot read max_offset, static_avoidance"):
            CognitionPolicy(space, actions)
        with pytest.raises(ValueError, match="cannot read map_resolution, window_shape"):
            CognitionPolicy(space, actions, max_offset=1.0, static_avoidance=True)
        base = env.unwrapped
        explicit = CognitionPolicy(
            space, actions, max_offset=base.max_offset, static_avoidance=True,
            map_resolution=base.window_cell, window_shape=base.window_shape,
            max_obstacles=base.max_obstacles, obstacle_history=base.obstacle_history,
        )  # fmt: skip
        obs, _ = env.reset(seed=3)
        np.testing.assert_array_equal(
            explicit.predict(obs)[0], CognitionPolicy.for_env(env).predict(obs)[0]
        )
        with pytest.raises(ValueError, match="window_shape must be 3 positive odd ints"):
            CognitionPolicy.for_env(env, window_shape=(21, 21))
        with pytest.raises(ValueError, match="map_resolution must be a positive number"):
            CognitionPolicy.for_env(env, map_resolution=0)
        with pytest.raises(TypeError, match=r"unknown CognitionPolicy parameters \['stp'\]"):
            CognitionPolicy.for_env(env, stp=1.0)
    finally:
        env.close()
    with pytest.raises(TypeError, match="needs a UAV navigation env"):
        CognitionPolicy.for_env(None)


def test_a_rig_sees_all_round_only_when_its_frusta_cover_the_sphere():
    assert SensorRig("surround").sees_all_round
    assert not SensorRig("front").sees_all_round
    assert not SensorRig(surround_rig()[:5]).sees_all_round  # no downward face
    narrow = tuple(c.with_changes(hfov_deg=80.0) for c in surround_rig())
    assert not SensorRig(narrow).sees_all_round  # gaps along the cube's edges


PRINTED_SIZE = "render_size=(640, 480), max_episode_steps=100"


def test_the_readme_video_example_records_every_frame(tmp_path, monkeypatch):
    """The RecordVideo block under "Seeing it", run as printed but with small, short frames."""
    pytest.importorskip("moviepy")
    iio = pytest.importorskip("imageio.v3")
    text = README.read_text()
    section = text[text.index("## Seeing it") :]
    match = re.search(r"```python\n(.*?RecordVideo.*?)```", section, re.DOTALL)
    assert match is not None, "no RecordVideo block under 'Seeing it'"
    code = match.group(1)
    assert PRINTED_SIZE in code, "the README's video example changed its size or length"
    code = code.replace(PRINTED_SIZE, "render_size=(64, 48), max_episode_steps=5")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, str(README), "exec"), {"__name__": "readme_video"})
    frames = iio.imread(tmp_path / "videos" / "overview-episode-0.mp4", plugin="FFMPEG")
    assert frames.shape == (6, 48, 64, 3)  # the reset and 5 steps


def _parts_table() -> list[tuple[str, list[str]]]:
    """The README's "Parts" table: each module and the names it says the module holds."""
    text = README.read_text()
    section = text[text.index("### Parts") :]
    section = section[: section.index("\n### ", 1)]
    rows = []
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 2 or not cells[0].startswith("`uav_nav_env"):
            continue
        # Class and constant names (CamelCase, UPPER_CASE) and dotted paths; not the prose.
        names = re.findall(r"`([A-Za-z_][\w.]*)`", cells[1])
        names = [n for n in names if re.match(r"[A-Z]", n) or "." in n]
        rows.append((cells[0].strip("`"), names))
    return rows


def test_every_name_of_the_parts_table_is_in_its_module():
    # Five were in submodules only (MinimumJerkMove, Wind, WindConfig, NavigationScenario,
    # NAVIGATION_CASES): ``from uav_nav_env.sim import Wind`` raised ImportError.
    import importlib

    rows = _parts_table()
    assert len(rows) >= 8
    missing = []
    for module_name, names in rows:
        module = importlib.import_module(module_name)
        for name in names:
            target: object = module
            for part in name.split("."):
                if not hasattr(target, part):  # a submodule not imported by the package
                    try:
                        target = importlib.import_module(f"{target.__name__}.{part}")  # type: ignore[attr-defined]
                        continue
                    except (ImportError, AttributeError):
                        missing.append(f"{module_name}: {name}")
                        break
                target = getattr(target, part)
    assert not missing, missing
