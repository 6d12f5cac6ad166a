"""A short training on an easy fixed level beats the random policy: the envs can be learnt.

This catches the "RL does not learn" class of env bug (a wrong sign, an unobservable target, an
action that does not anchor, a reward that pays for hovering): 20 000 steps of PPO with the
learning recipe (``experiments/hyperparams/ppo_learning.yml``) on a target 6 m away with no
zone reach it every time, where random actions never do.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import pytest
import yaml

import uav_nav_env  # noqa: F401

ENV = "UavRestrictedArea-v0"
RECIPE = Path(__file__).resolve().parents[1] / "experiments/hyperparams/ppo_learning.yml"
EASY = {"target": [6.0, 0.0, 2.0], "zones": []}


def success_rate(env, act, episodes=10):
    wins = 0
    for seed in range(1000, 1000 + episodes):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(act(obs))
            done = terminated or truncated
        wins += bool(info["is_success"])
    return wins / episodes


def test_a_short_training_on_an_easy_level_beats_random(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from experiments.train import train

    config = yaml.safe_load(RECIPE.read_text())
    entry = config[ENV]
    entry["env_kwargs"].update(EASY)
    entry["n_steps"] = 1024
    path = tmp_path / "easy.yml"
    path.write_text(yaml.safe_dump(config))
    model_path = train(ENV, "ppo", 20_000, 2, 0, tmp_path / "run", config=path,
                       eval_freq=10**9, eval_episodes=1, progress=False)  # fmt: skip
    model = PPO.load(model_path, device="cpu")
    env = gym.make(ENV, **entry["env_kwargs"])
    try:
        learned = success_rate(env, lambda obs: model.predict(obs, deterministic=True)[0])
        env.action_space.seed(0)
        chance = success_rate(env, lambda obs: env.action_space.sample())
    finally:
        env.close()
    assert chance == 0.0
    assert learned >= 0.8, learned


def test_the_evaluator_flies_a_saved_model_in_the_env_of_its_card(tmp_path, capsys):
    """Training writes a card beside each model; the evaluator reads its env_kwargs, so a
    model trained on the learning observation is evaluated as it was trained."""
    pytest.importorskip("stable_baselines3")
    import json

    from experiments.episodes import model_card_path, model_env_kwargs
    from experiments.evaluate import main
    from experiments.train import train

    config = yaml.safe_load(RECIPE.read_text())
    config[ENV]["env_kwargs"].update(EASY)
    path = tmp_path / "easy.yml"
    path.write_text(yaml.safe_dump(config))
    model = train(ENV, "ppo", 2048, 2, 0, tmp_path / "run", config=path, eval_freq=2048,
                  eval_episodes=1, progress=False)  # fmt: skip
    card = json.loads(model_card_path(model).read_text())
    assert card["env_kwargs"] == config[ENV]["env_kwargs"]
    assert model_env_kwargs(f"sb3:{model}") == card["env_kwargs"]
    assert model_card_path(tmp_path / "run/best/best_model.zip").is_file()
    assert main(["--policy", f"sb3:{model}", "--seeds", "2"]) == 0
    out = capsys.readouterr().out
    assert "env_kwargs from the model card" in out and "of 2" in out
    # A setting that needs the card's (braking needs its velocity actions) is checked with it.
    assert main(["--policy", f"sb3:{model}", "--seeds", "1", "--set", "env_kwargs.braking=2"]) == 0
    assert "of 1" in capsys.readouterr().out
    model_card_path(model).write_text("[1, 2]")
    with pytest.raises(ValueError, match="must hold a mapping with an 'env_kwargs' mapping"):
        model_env_kwargs(f"sb3:{model}")
