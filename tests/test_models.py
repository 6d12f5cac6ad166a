"""The committed models fly: each loads with its card's env and reaches unseen layouts.

A behaviour check of what the repository ships (the full figures, 100 unseen seeds each, are
the README's): a few unseen seeds per model, every one reached without a collision.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import pytest

import uav_nav_env  # noqa: F401
from experiments.episodes import make_policy, model_env_kwargs, run_episode

MODELS = Path(__file__).resolve().parents[1] / "models"
SHIPPED = sorted(p.name for p in MODELS.glob("*.zip"))


@pytest.mark.parametrize("name", SHIPPED)
def test_a_committed_model_reaches_unseen_layouts(name):
    pytest.importorskip("stable_baselines3")
    path = MODELS / name
    card = json.loads(path.with_suffix(".json").read_text())
    assert card["model"] == name  # the card is this model's
    spec = f"sb3:{path}"
    env = gym.make(card["env"], **model_env_kwargs(spec))
    try:
        policy = make_policy(spec, env, 0)
        for seed in (1000, 1001, 1002):  # unseen: training and validation use others
            result = run_episode(env, policy, seed, f"seed {seed}")
            assert result.success and not result.collision, (name, seed, result.row())
    finally:
        env.close()
