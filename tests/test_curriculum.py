"""The difficulty curriculum on synthetic outcomes, its SB3 callback, fixed layouts, and the
replay of failed layouts."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import pytest

import uav_nav_env  # noqa: F401
from experiments.curriculum import (
    DifficultyCurriculum,
    FixedLayouts,
    ReplayFailures,
    curriculum_callback,
)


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


class OneStepLayouts(gym.Env):
    """Episodes of one step on the layout of the reset's seed; ``solved(seed, tries)`` says
    whether the ``tries``-th flight of that layout succeeds."""

    observation_space = gym.spaces.Discrete(1)
    action_space = gym.spaces.Discrete(1)

    def __init__(self, solved):
        self.solved, self.tries, self.layouts = solved, {}, []

    def reset(self, *, seed=None, options=None):
        assert seed is not None  # the wrapper always chooses the layout
        self.layout = seed
        self.tries[seed] = self.tries.get(seed, 0) + 1
        self.layouts.append(seed)
        return 0, {}

    def step(self, action):
        success = self.solved(self.layout, self.tries[self.layout])
        return 0, 0.0, True, False, {"is_success": success}


def fly(env, episodes):
    for _ in range(episodes):
        env.reset()
        env.step(0)


def test_failed_layouts_are_flown_again_until_solved():
    """A third of the fresh layouts fail on their first flight and succeed on their second:
    each failure comes back, about ``probability`` of the resets are replays, and a solved
    layout leaves the list."""
    inner = OneStepLayouts(lambda seed, tries: seed % 3 != 0 or tries > 1)
    env = ReplayFailures(inner, probability=0.4)
    env.reset(seed=7)
    env.step(0)
    fly(env, 3000)
    fresh = list(dict.fromkeys(inner.layouts))
    failures = [s for s in fresh if s % 3 == 0]
    replayed = [s for s in failures if inner.tries[s] > 1]
    # Every failure but those still waiting was flown again, once (then it was solved).
    assert len(replayed) >= len(failures) - len(env.failed) and len(failures) > 500
    assert all(inner.tries[s] == 2 for s in replayed)
    assert all(inner.tries[s] == 1 for s in fresh if s % 3 != 0)
    assert env.replays == sum(inner.tries[s] - 1 for s in fresh)
    # A third of fresh layouts fail, each replayed once: replays are a quarter of resets.
    assert 0.2 < env.replays / 3001 < 0.3
    assert set(env.failed) <= set(failures) and len(env.failed) < 20


def test_a_layout_that_keeps_failing_stays_and_the_list_is_capped():
    inner = OneStepLayouts(lambda seed, tries: False)
    env = ReplayFailures(inner, probability=0.5, capacity=8)
    env.reset(seed=1)
    env.step(0)
    fly(env, 200)
    assert len(env.failed) == 8 and env.replays > 50
    # Only fresh failures join the list: a failing replay does not add its layout twice.
    assert len(set(env.failed)) == 8


def test_replays_are_the_same_from_the_same_seed():
    runs = []
    for _ in range(2):
        inner = OneStepLayouts(lambda seed, tries: seed % 2 == 0)
        env = ReplayFailures(inner, probability=0.3)
        env.reset(seed=123)
        env.step(0)
        fly(env, 100)
        runs.append(inner.layouts)
    assert runs[0] == runs[1] and runs[0][0] == 123


def test_a_replayed_layout_is_the_failed_world():
    """On the static env: an episode cut short (a failure) is flown again in the same world."""
    env = ReplayFailures(gym.make("UavStaticObstacles-v1", max_episode_steps=1), probability=1.0)
    try:
        _, info = env.reset(seed=5)
        env.step(env.action_space.sample())
        assert env.failed == [5]
        _, again = env.reset()
        assert again["scenario"] == info["scenario"] and env.replays == 1
    finally:
        env.close()
    with pytest.raises(ValueError, match="replay probability"):
        ReplayFailures(OneStepLayouts(lambda s, t: True), probability=1.5)


def test_a_replay_at_another_difficulty_is_the_failed_world():
    """A seed's layout depends on the difficulty too: a replay after a curriculum's change is
    drawn at the failed episode's difficulty, and the env keeps its own after it."""
    inner = gym.make("UavRestrictedArea-v1", difficulty=0.0, max_episode_steps=1)
    env = ReplayFailures(inner, probability=1.0)
    try:
        _, info = env.reset(seed=5)
        env.step(env.action_space.sample())
        assert env.failed == [5]
        env.unwrapped.set_difficulty(1.0)
        _, again = env.reset()
        assert again["scenario"] == info["scenario"] and env.replays == 1
        assert env.unwrapped.difficulty == 1.0
        _, fresh = inner.reset(seed=5)  # the same seed at 1.0 is another world
        assert fresh["scenario"] != info["scenario"]
    finally:
        env.close()


def test_a_curriculum_starts_the_training_envs_at_its_start(tmp_path, monkeypatch):
    """SB3 resets the envs before the callback can set the difficulty: they are made at the
    curriculum's start, so the first episodes fly it; the evaluation env flies the recipe's."""
    pytest.importorskip("stable_baselines3")
    from experiments import train as train_module

    made = []
    real = train_module._make_vec

    def recording(env_id, n_envs, seed, env_kwargs, *args, **kwargs):
        made.append(dict(env_kwargs))
        return real(env_id, n_envs, seed, env_kwargs, *args, **kwargs)

    monkeypatch.setattr(train_module, "_make_vec", recording)
    config = tmp_path / "ppo.yml"
    config.write_text(
        "UavRestrictedArea-v0:\n  policy: MultiInputPolicy\n  n_steps: 64\n  batch_size: 64\n"
        "  n_epochs: 1\n  policy_kwargs:\n    net_arch: [32]\n"
    )
    train_module.train("UavRestrictedArea-v0", "ppo", 64, 1, 0, tmp_path / "run", config,
                       progress=False, curriculum=DifficultyCurriculum(start=0.3))  # fmt: skip
    assert made[0]["difficulty"] == 0.3  # the training envs
    assert "difficulty" not in made[1]  # the evaluation env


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
