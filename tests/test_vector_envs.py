"""Vector envs: async workers under every start method fly the same episodes as in-process."""

from __future__ import annotations

import multiprocessing

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from uav_nav_env.envs.registration import ENVS

STEPS = 8
METHODS = [
    m for m in ("fork", "spawn", "forkserver") if m in multiprocessing.get_all_start_methods()
]


def _run(vec, seed):
    """Observations and rewards of a seeded rollout with fixed actions."""
    rng = np.random.default_rng(0)
    obs, _ = vec.reset(seed=seed)
    out = [obs]
    for _ in range(STEPS):
        actions = rng.uniform(-1, 1, size=(vec.num_envs, 3)).astype(np.float32)
        obs, reward, term, trunc, _ = vec.step(actions)
        out.append((obs, reward, term, trunc))
    return out


def _same(a, b):
    for x, y in zip(a, b, strict=True):
        if isinstance(x, dict):
            for key in x:
                np.testing.assert_array_equal(x[key], y[key], err_msg=key)
        else:
            (ox, *rest_x), (oy, *rest_y) = x, y
            _same([ox], [oy])
            for u, v in zip(rest_x, rest_y, strict=True):
                np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize(
    ("env_id", "method"),
    [("UavRestrictedArea-v0", m) for m in METHODS]
    + [(e, "forkserver") for e in sorted(ENVS) if e != "UavRestrictedArea-v0"],
)
def test_async_workers_match_the_sync_vector_env(env_id, method):
    sync = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync")
    asyn = gym.make_vec(
        env_id, num_envs=2, vectorization_mode="async", vector_kwargs={"context": method}
    )
    try:
        a, b = _run(sync, seed=5), _run(asyn, seed=5)
    finally:
        sync.close()
        asyn.close()
    _same(a, b)
    # The two sub-envs got different seeds, so different layouts.
    assert not np.array_equal(a[0]["target"][0], a[0]["target"][1])


def test_sb3_subprocvecenv_with_forkserver_matches_dummyvecenv():
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env

    # Workers import nothing: the module prefix makes gym.make import uav_nav_env there.
    kwargs = {"env_id": "uav_nav_env:UavRestrictedArea-v0", "n_envs": 2, "seed": 3}
    dummy = make_vec_env(**kwargs)
    sub = make_vec_env(
        **kwargs,
        vec_env_cls=sb3.common.vec_env.SubprocVecEnv,
        vec_env_kwargs={"start_method": "forkserver"},
    )
    try:
        od, os_ = dummy.reset(), sub.reset()
        rng = np.random.default_rng(1)
        for _ in range(5):
            actions = rng.uniform(-1, 1, size=(2, 3)).astype(np.float32)
            od, rd, _, _ = dummy.step(actions)
            os_, rs, _, _ = sub.step(actions)
            np.testing.assert_array_equal(rd.astype(np.float32), rs.astype(np.float32))
        for key in od:
            np.testing.assert_array_equal(od[key], os_[key])
    finally:
        dummy.close()
        sub.close()
