"""The difficulty curriculum on synthetic outcomes, its SB3 callback, and fixed layouts."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import pytest

import uav_nav_env  # noqa: F401
from experiments.curriculum import DifficultyCurriculum, FixedLayouts, curriculum_callback


def feed(curriculum, rate, episodes):
    """Episodes at a success rate spread evenly (every window of 20 holds 20 * rate)."""
    changes = []
    for i in range(episodes):
        changed = curriculum.record(math.floor((i + 1) * rate) > math.floor(i * rate))
        if changed is not None:
            changes.append(changed)
    return changes


def test_it_raises_above_70_and_lowers_below_60_percent():
    c = DifficultyCurriculum(start=0.0, step=0.25, window=50)
    assert feed(c, 0.95, 49) == [] and c.difficulty == 0.0  # waits for a full window
    assert feed(c, 0.95, 151) == [0.25, 0.5, 0.75, 1.0]  # one raise per full window
    assert feed(c, 0.95, 100) == []  # the top stays the top
    assert feed(c, 0.2, 30) == [0.75]  # failing: back down once the window's rate drops
    between = DifficultyCurriculum(start=0.5, step=0.25, window=50)
    assert feed(between, 0.65, 300) == [] and between.difficulty == 0.5  # it stays


def test_a_change_clears_the_window():
    c = DifficultyCurriculum(start=0.5, step=0.1, window=4)
    for _ in range(4):
        last = c.record(True)
    assert last == pytest.approx(0.6) and c.success_rate is None
    assert [c.record(False) for _ in range(4)][-1] == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"start": 1.5}, r"curriculum start must be a number in \[0, 1\]"),
        ({"step": 0.0}, r"curriculum step must be a number in \(0, 1\]"),
        ({"raise_at": 0.5, "lower_at": 0.6}, r"lower_at \(0.6\) must be below raise_at"),
        ({"window": 0}, "curriculum window must be a positive int"),
    ],
)
def test_bad_curricula_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DifficultyCurriculum(**kwargs)


def test_the_callback_sets_the_difficulty_of_every_training_env():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    kwargs = {"observation": "learning", "sensor_every": 1000, "difficulty": 0.0}
    venv = make_vec_env("UavRestrictedArea-v0", n_envs=2, seed=0, env_kwargs=kwargs)
    curriculum = DifficultyCurriculum(start=0.4, step=0.3, lower_at=0.5, raise_at=0.9, window=2)
    callback = curriculum_callback(curriculum)
    model = PPO("MultiInputPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0)
    model.learn(640, callback=callback)
    assert callback.history[0] == (0, 0.4)
    # A random policy fails: every full window lowers the difficulty, down to 0.
    assert [d for _, d in callback.history][1:] == sorted(
        {d for _, d in callback.history[1:]}, reverse=True
    )
    assert venv.get_attr("difficulty") == [curriculum.difficulty] * 2
    venv.close()


def test_fixed_layouts_replay_the_same_seeds_at_every_evaluation():
    env = FixedLayouts(gym.make("UavRestrictedArea-v0"), seeds=[11, 12, 13])
    try:
        first = [env.reset()[1]["scenario"] for _ in range(3)]
        again = [env.reset()[1]["scenario"] for _ in range(3)]
        assert first == again and first[0] != first[1]
        assert env.reset(seed=12)[1]["scenario"] == first[1]
    finally:
        env.close()
    with pytest.raises(ValueError, match="at least one seed"):
        FixedLayouts(gym.make("UavRestrictedArea-v0"), seeds=[])


def test_training_records_its_curriculum_and_validation_layouts(tmp_path):
    pytest.importorskip("stable_baselines3")
    import json

    from stable_baselines3 import PPO

    from experiments.train import VALIDATION_SEED, train

    recipe = Path("experiments/hyperparams/ppo_learning.yml")
    curriculum = DifficultyCurriculum(start=0.2, step=0.2, window=5)
    path = train("UavRestrictedArea-v0", "ppo", 2048, 2, 0, tmp_path, config=recipe,
                 eval_freq=2048, eval_episodes=2, progress=False,
                 curriculum=curriculum)  # fmt: skip
    record = json.loads((tmp_path / "train.json").read_text())
    assert record["validation_seeds"] == [VALIDATION_SEED, VALIDATION_SEED + 1]
    assert record["curriculum"]["history"][0] == [0, 0.2]
    # The learning observation's features go to SB3's own extractor, not the map CNN.
    model = PPO.load(path, device="cpu")
    assert type(model.policy.features_extractor).__name__ == "CombinedExtractor"
    with pytest.raises(ValueError, match="has no difficulty to raise"):
        train("UavDynamicObstacle-v0", "ppo", 64, 1, 0, tmp_path / "s", curriculum=curriculum,
              progress=False)  # fmt: skip
