"""The Gymnasium contract of every registered env: checkers, determinism, vector envs,
rendering, fresh-process registration, bad input."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker

import uav_nav_env  # noqa: F401
from uav_nav_env.envs.registration import ENVS

ENV_IDS = sorted(ENVS)


OUT_OF_DATE = "is out of date. You should consider upgrading to version"
"""Gymnasium's notice on making an id with a newer version (v0 here): expected, not a fault."""


def _no_warnings(fn):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fn()
    messages = [str(w.message) for w in caught if OUT_OF_DATE not in str(w.message)]
    assert not messages, messages


def test_v0_is_out_of_date_and_v1_is_not():
    for env_id, old in (("UavStaticObstacles-v0", True), ("UavStaticObstacles-v1", False)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            gym.make(env_id).close()
        assert any(OUT_OF_DATE in str(w.message) for w in caught) == old


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env_is_silent(env_id, display_if_any):
    # The checker makes the env in every render mode, "human" (PyBullet's window) too: that
    # needs a display; without one the rgb_array mode alone is checked.
    env = gym.make(env_id, render_mode="rgb_array", render_size=64).unwrapped
    try:
        if display_if_any is None:
            _no_warnings(lambda: check_env(env, skip_render_check=True))
            _no_warnings(lambda: env_render_passive_checker(env))
        else:
            _no_warnings(lambda: check_env(env, skip_render_check=False))
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env_is_silent(env_id):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id).unwrapped
    try:
        _no_warnings(lambda: sb3_checker.check_env(env, warn=True))
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_passive_checker_is_silent_on_make(env_id):
    def run():
        env = gym.make(env_id)
        env.reset(seed=1)
        for _ in range(3):
            env.step(env.action_space.sample())
        env.close()

    _no_warnings(run)


def _rollout(env, seed, steps):
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    frames = [(obs, 0.0, False, False, info)]
    for _ in range(steps):
        out = env.step(env.action_space.sample())
        frames.append(out)
        if out[2] or out[3]:
            break
    return frames


def _assert_same(a, b):
    assert len(a) == len(b)
    for (oa, ra, ta, ua, ia), (ob, rb, tb, ub, ib) in zip(a, b, strict=True):
        for key in oa:
            np.testing.assert_array_equal(oa[key], ob[key])
        assert (ra, ta, ua) == (rb, tb, ub)
        assert ia.keys() == ib.keys()
        for key in ia:
            assert ia[key] == ib[key] or (ia[key] != ia[key] and ib[key] != ib[key]), key


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_seeded_rollouts_of_two_instances_are_identical(env_id):
    envs = [gym.make(env_id), gym.make(env_id)]
    try:
        a, b = (_rollout(e, seed=7, steps=40) for e in envs)
        _assert_same(a, b)
        c = _rollout(envs[0], seed=8, steps=5)  # another seed: another layout
        assert c[0][4]["scenario"] != a[0][4]["scenario"]
    finally:
        for e in envs:
            e.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_make_and_make_vec_agree_through_an_autoreset(env_id):
    steps = 6
    single = gym.make(env_id, max_episode_steps=steps)
    vec = gym.make_vec(env_id, num_envs=1, vectorization_mode="sync", max_episode_steps=steps)
    try:
        rng = np.random.default_rng(0)
        actions = rng.uniform(-1, 1, size=(2 * steps + 2, 3)).astype(np.float32)
        obs, _ = single.reset(seed=3)
        vobs, _ = vec.reset(seed=3)
        pending_reset = False
        for n, action in enumerate(actions):
            for key in obs:
                np.testing.assert_array_equal(vobs[key][0], obs[key], err_msg=f"step {n} {key}")
            if pending_reset:
                # Gymnasium's next-step autoreset: the vector env resets on this step.
                obs, _ = single.reset()
                reward, done = 0.0, False
                pending_reset = False
            else:
                obs, reward, term, trunc, _ = single.step(action)
                done = term or trunc
                pending_reset = done
            vobs, vreward, vterm, vtrunc, _ = vec.step(action[None])
            assert float(vreward[0]) == reward and bool(vterm[0] or vtrunc[0]) == done
    finally:
        single.close()
        vec.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_fresh_process_make_with_module_prefix(env_id):
    code = (
        "import gymnasium as gym\n"
        f"env = gym.make('uav_nav_env:{env_id}')\n"
        "obs, info = env.reset(seed=0)\n"
        "print(sorted(obs))\n"
        "env.close()\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "['local_map', 'obstacles', 'state', 'target', 'zones']" in out.stdout


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_top_view_draws_the_scenario(env_id):
    env = gym.make(env_id, render_mode="rgb_array", render_view="top")
    try:
        env.reset(seed=0)
        for _ in range(5):
            env.step(np.array([1.0, 0.0, 1.0], dtype=np.float32))
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
        assert frame.shape[0] >= 240 and frame.shape[1] >= 240
        colours = {tuple(c) for c in frame.reshape(-1, 3)}
        assert (0, 0, 0) in colours  # the target's asterisk
        assert (30, 90, 200) in colours  # the UAV and its path
        zones, boxes, movers = (200, 40, 40), (170, 170, 170), (200, 60, 30)
        scene = {
            "UavRestrictedArea": [zones],
            "UavStaticObstacles": [boxes],
            "UavDynamicObstacle": [movers],
            "UavNavigation": [zones, boxes, movers],
        }
        # Zones dashed, obstacles filled, moving obstacles, or all three.
        for colour in scene[env_id.split("-")[0]]:
            assert colour in colours
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bad_actions(env_id):
    env = gym.make(env_id)
    try:
        env.reset(seed=0)
        for bad in ([np.nan, 0, 0], [0, np.inf, 0]):
            with pytest.raises(ValueError, match="finite"):
                env.step(np.array(bad, dtype=np.float32))
        with pytest.raises(ValueError, match="shape"):
            env.unwrapped.step(np.zeros(4))
        # Finite values beyond the box are clipped, not rejected.
        obs, *_ = env.unwrapped.step(np.array([50.0, -50.0, 3.0]))
        assert all(np.all(np.isfinite(v)) for v in obs.values())
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_lifecycle(env_id):
    env = gym.make(env_id).unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3, dtype=np.float32))
    env.reset(seed=0)
    env.close()
    env.close()  # twice is fine


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_case_and_custom_layout_errors_name_the_arguments(env_id):
    from uav_nav_env.envs.registration import CASES

    case = CASES[env_id][0]
    with pytest.raises(ValueError, match=r"give either case or .*target.*, not both"):
        gym.make(env_id, case=case, target=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match=r"unknown case .nope.; .* has \["):
        gym.make(env_id, case="nope")


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reset_refuses_unknown_options_by_name(env_id):
    env = gym.make(env_id)
    try:
        _, info = env.reset(seed=0)
        with pytest.raises(
            ValueError, match=r"unknown reset option\(s\) \['scenaro'\].*\['scenario'\]"
        ):
            env.reset(options={"scenaro": info["scenario"]})
        with pytest.raises(ValueError, match=r"options must be a mapping.*got str 'scenario'"):
            env.reset(options="scenario")
        # The right key replays the layout; no options, or empty ones, draw as before.
        _, replay = env.reset(seed=9, options={"scenario": info["scenario"]})
        assert replay["scenario"] == info["scenario"]
        _, fresh = env.reset(seed=0, options={})
        assert fresh["scenario"] == info["scenario"]
    finally:
        env.close()


@pytest.mark.parametrize("decision_hz", [10.0, 20.0, 5.0])
def test_render_fps_follows_the_decision_rate(decision_hz):
    env = gym.make("UavRestrictedArea-v0", decision_hz=decision_hz, render_mode="rgb_array")
    try:
        assert env.metadata["render_fps"] == decision_hz  # through the wrappers
        assert env.unwrapped.metadata["render_fps"] == decision_hz
    finally:
        env.close()
    other = gym.make("UavRestrictedArea-v0", decision_hz=40.0)
    assert other.metadata["render_fps"] == 40.0
    assert type(env.unwrapped).metadata["render_fps"] == 10  # the class keeps its default
    other.close()


@pytest.mark.parametrize(
    ("name", "v0_every"),
    [("UavRestrictedArea", 2), ("UavStaticObstacles", 3), ("UavDynamicObstacle", 3)],
)
def test_each_version_senses_as_its_history_says(name, v0_every):
    """v1 senses at every decision with the exact cast; v0 as it was (its rate, rendered)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=f".*{OUT_OF_DATE}.*")
        old = gym.make(f"{name}-v0")
    new = gym.make(f"{name}-v1")
    try:
        assert (old.unwrapped.sensor_every, old.unwrapped.depth_method) == (v0_every, "render")
        assert (new.unwrapped.sensor_every, new.unwrapped.depth_method) == (1, "auto")
        # A caller's keyword still wins over the version's pin.
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=f".*{OUT_OF_DATE}.*")
            assert gym.make(f"{name}-v0", sensor_every=1).unwrapped.sensor_every == 1
    finally:
        old.close()
        new.close()
