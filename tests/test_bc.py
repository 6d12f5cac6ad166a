"""Behaviour cloning on a demonstrations dataset, and RL fine-tuning from its policy."""

from __future__ import annotations

import json
import re

import gymnasium as gym
import numpy as np
import pytest
import yaml
from bad_input import usage_error

pytest.importorskip("stable_baselines3")
pytest.importorskip("minari")
pytest.importorskip("h5py")

from experiments.bc import behaviour_clone, demo_arrays
from experiments.bc import main as bc_main
from experiments.demos import learner_env_kwargs, load_demos, record_demos
from experiments.evaluate import main as evaluate_main
from experiments.train import HYPERPARAMS, init_from_model, load_recipe, train
from experiments.train import main as train_main

ENV = "UavRestrictedArea-v1"


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    """Four baseline episodes cut at 6 s: 240 pairs, 180 of them for training."""
    out = tmp_path_factory.mktemp("demos")
    record_demos(ENV, 4, out, seed_start=0, env_kwargs={"max_episode_steps": 60})
    return out


@pytest.fixture(scope="module")
def quick_recipe(tmp_path_factory):
    """The learning recipe's env and network, with rollouts of 128 steps and no learning:
    a run of it keeps the policy it starts from."""
    entry = yaml.safe_load((HYPERPARAMS / "ppo_learning.yml").read_text())[ENV]
    entry.update(n_envs=1, n_steps=128, batch_size=64, n_epochs=1, learning_rate=0.0)
    path = tmp_path_factory.mktemp("recipe") / "ppo.yml"
    path.write_text(yaml.safe_dump({ENV: entry}))
    return path


@pytest.fixture(scope="module")
def cloned(demos, tmp_path_factory):
    out = tmp_path_factory.mktemp("bc") / "bc.zip"
    result = behaviour_clone(demos, ENV, out, epochs=30, batch_size=32, value_epochs=10)
    return result


def _weights(policy):
    return {k: v.detach().numpy().copy() for k, v in policy.state_dict().items()}


def test_the_pairs_are_each_episodes_observations_before_its_actions(demos):
    dataset = load_demos(demos)
    obs, actions, episode, returns = demo_arrays(dataset, ["goal", "prev_action"], gamma=0.5)
    assert actions.shape == (240, 3) and obs["goal"].shape == (240, 5)
    assert np.bincount(episode).tolist() == [60, 60, 60, 60]
    first = next(dataset.iterate_episodes())
    np.testing.assert_array_equal(obs["goal"][:60], first.observations["goal"][:60])
    # The previous action the env shows is the action before: the pairs are in step order.
    np.testing.assert_array_equal(obs["prev_action"][1:60], actions[:59])
    assert returns[59] == pytest.approx(first.rewards[59])
    assert returns[58] == pytest.approx(first.rewards[58] + 0.5 * first.rewards[59])


def test_ppo_cloning_lowers_its_loss_and_reproduces_the_baselines_actions(cloned):
    first, last = cloned.history[0], cloned.history[-1]
    assert cloned.loss == "nll" and len(cloned.history) == 31
    # The actions' negative log-likelihood per pair falls by more than 1 nat (2.2 -> 0.5 here).
    assert last["train"] < first["train"] - 1.0 and last["val"] < first["val"] - 1.0
    # The deterministic action on the training observations: 0.41 -> 0.04 mean abs error.
    assert cloned.action_mae_train < 0.08 < 0.3 < cloned.action_mae_start
    assert cloned.action_mae_train < cloned.action_mae_start / 5
    assert cloned.action_mae_val < 0.3  # an episode never seen
    # The policy kept is the epoch of the lowest validation loss.
    assert cloned.kept_epoch == min(range(31), key=lambda e: cloned.history[e]["val"])
    # The value net alone, on the demonstrations' returns.
    values = cloned.value_history
    assert len(values) == 11 and values[-1]["train"] < values[0]["train"] / 10


def test_the_clone_is_an_sb3_zip_with_a_card_the_evaluator_flies_in_its_env(cloned, tmp_path):
    from stable_baselines3 import PPO

    card = json.loads(cloned.path.with_suffix(".json").read_text())
    assert card["env"] == ENV and card["algo"] == "ppo"
    assert card["env_kwargs"] == learner_env_kwargs(ENV)
    bc = card["behaviour_cloning"]
    assert bc["dataset"] == "uav-nav/UavRestrictedArea-v1/baseline-v0"
    assert bc["train_episodes"] == 3 and bc["val_episodes"] == 1 and bc["train_pairs"] == 180
    assert [h["epoch"] for h in bc["history"]] == list(range(31))
    model = PPO.load(cloned.path, device="cpu")
    recipe = load_recipe(ENV, "ppo", HYPERPARAMS / "ppo_learning.yml")
    assert model.policy.net_arch == recipe.policy_kwargs["net_arch"]
    report = tmp_path / "eval.json"
    assert evaluate_main(["--env", ENV, "--policy", f"sb3:{cloned.path}", "--seeds", "1",
                          "--set", "env_kwargs.max_episode_steps=30", "--json",
                          str(report)]) == 0  # fmt: skip
    # It flew (in the card's env: the default env's observations would not fit the model).
    doc = json.loads(report.read_text())
    assert doc["env_kwargs"] == {"max_episode_steps": 30} and doc["summary"]["episodes"] == 1
    assert doc["episodes"][0]["steps"] == 30


def test_sac_clones_its_actors_deterministic_action_by_squared_error(demos, tmp_path):
    result = behaviour_clone(demos, ENV, tmp_path / "sac.zip", algo="sac", epochs=30,
                             batch_size=32, keep="last")  # fmt: skip
    assert result.kept_epoch == 30
    first, last = result.history[0], result.history[-1]
    assert result.loss == "mse" and result.value_history == []
    assert last["train"] < first["train"] / 10  # 0.22 -> 0.006 here
    assert result.action_mae_train < 0.08


def test_the_same_arguments_clone_the_same_weights(demos, tmp_path):
    from stable_baselines3 import PPO

    paths = [tmp_path / "a.zip", tmp_path / "b.zip"]
    for path in paths:
        behaviour_clone(demos, ENV, path, epochs=2, batch_size=64, value_epochs=1, seed=3)
    a, b = (_weights(PPO.load(p, device="cpu").policy) for p in paths)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_fine_tuning_starts_from_the_clones_policy(demos, quick_recipe, tmp_path):
    """256 RL steps from the clone at learning rate 0: the run's policy is the clone's, every
    parameter, and acts as it does; the record names where it started."""
    from stable_baselines3 import PPO

    start = tmp_path / "bc.zip"
    behaviour_clone(demos, ENV, start, config=quick_recipe, epochs=5, value_epochs=2)
    out = tmp_path / "run"
    argv = ["--env", ENV, "--config", str(quick_recipe), "--timesteps", "256", "--n-envs",
            "1", "--out", str(out), "--init-from", str(start), "--no-progress"]  # fmt: skip
    assert train_main(argv) == 0
    record = json.loads((out / "train.json").read_text())
    assert record["init_from"] == str(start) and record["timesteps"] == 256
    clone, tuned = PPO.load(start, device="cpu"), PPO.load(out / f"ppo_{ENV}.zip", device="cpu")
    a, b = _weights(clone.policy), _weights(tuned.policy)
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    keys = list(clone.observation_space.spaces)
    obs = {k: v[:5] for k, v in demo_arrays(load_demos(demos), keys)[0].items()}
    np.testing.assert_array_equal(clone.predict(obs, deterministic=True)[0],
                                  tuned.predict(obs, deterministic=True)[0])  # fmt: skip


def test_log_std_resets_the_clones_exploration_and_nothing_else(cloned, quick_recipe, tmp_path):
    """--log-std -0.5 after --init-from (learning rate 0): the log-std is -0.5 in every action
    dimension, every other parameter is the clone's, and the record says so."""
    from stable_baselines3 import PPO

    out = tmp_path / "run"
    argv = ["--env", ENV, "--config", str(quick_recipe), "--timesteps", "256", "--n-envs",
            "1", "--out", str(out), "--init-from", str(cloned.path), "--log-std", "-0.5",
            "--no-progress"]  # fmt: skip
    assert train_main(argv) == 0
    assert json.loads((out / "train.json").read_text())["log_std"] == -0.5
    clone = _weights(PPO.load(cloned.path, device="cpu").policy)
    tuned = _weights(PPO.load(out / f"ppo_{ENV}.zip", device="cpu").policy)
    assert not np.allclose(clone["log_std"], -0.5)
    np.testing.assert_array_equal(tuned["log_std"], np.full_like(clone["log_std"], -0.5))
    for k in clone.keys() - {"log_std"}:
        np.testing.assert_array_equal(tuned[k], clone[k], err_msg=k)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"log_std": -0.5}, "log_std resets a started policy's exploration: give it with"),
        ({"log_std": float("nan"), "init": True}, "log_std must be a number in [-20, 2], got nan"),
        ({"log_std": 5.0, "init": True}, "log_std must be a number in [-20, 2], got 5.0"),
    ],
)  # fmt: skip
def test_a_bad_log_std_is_named(kwargs, message, cloned, tmp_path):
    init = cloned.path if kwargs.pop("init", False) else None
    with pytest.raises(ValueError, match=re.escape(message)):
        train(ENV, "ppo", 64, 1, 0, tmp_path / "s", init_from=init, **kwargs)
    with pytest.raises(ValueError, match="log_std is for PPO's Gaussian policy; sac's"):
        train(ENV, "sac", 64, 1, 0, tmp_path / "s", init_from=cloned.path, log_std=-0.5)


def test_a_random_start_differs_from_the_clone(cloned, quick_recipe):
    """Without --init-from the recipe's model starts elsewhere; init_from_model copies in."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    recipe = load_recipe(ENV, "ppo", HYPERPARAMS / "ppo_learning.yml")
    recipe.complete()
    env = DummyVecEnv([lambda: gym.make(ENV, **recipe.env_kwargs)])
    try:
        model = recipe.make(env, 0, device="cpu")
        before = _weights(model.policy)
        init_from_model(model, cloned.path)
        after = _weights(model.policy)
    finally:
        env.close()
    assert not np.array_equal(before["action_net.weight"], after["action_net.weight"])
    from stable_baselines3 import PPO

    clone = _weights(PPO.load(cloned.path, device="cpu").policy)
    for k in clone:
        np.testing.assert_array_equal(after[k], clone[k])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env", "UavNowhere-v0"], "invalid choice: 'UavNowhere-v0'"),
        (["--env", ENV, "--epochs", "0"], "--epochs must be a positive count, got 0"),
        (["--env", ENV, "--val-fraction", "1.5"], "--val-fraction must be in [0, 0.9], got 1.5"),
        (["--env", ENV, "--lr", "-1"], "--lr must be a positive number, got -1.0"),
        (["--env", ENV, "--value-epochs", "-2"], "--value-epochs must be an int >= 0, got -2"),
        (["--env", ENV, "--algo", "sac", "--value-epochs", "5"],
         "--value-epochs fits PPO's value head; --algo sac has none"),
        (["--env", ENV, "--keep", "worst"], "argument --keep: invalid choice: 'worst'"),
    ],
)  # fmt: skip
def test_bad_arguments_are_named(argv, message, demos, tmp_path, capsys):
    err = usage_error(bc_main, [*argv, "--dataset", str(demos), "--out", str(tmp_path / "m.zip")],
                     capsys)  # fmt: skip
    assert message in err


def test_a_dataset_that_does_not_exist_is_named(tmp_path, capsys):
    missing = tmp_path / "no" / "such"
    err = usage_error(bc_main, ["--dataset", str(missing), "--env", ENV, "--out",
                               str(tmp_path / "m.zip")], capsys)  # fmt: skip
    assert f"no dataset {str(missing)!r}: not a directory" in err


def test_an_out_that_is_a_directory_or_not_a_zip_is_refused(demos, tmp_path, capsys):
    base = ["--dataset", str(demos), "--env", ENV]
    assert f"--out {str(tmp_path)!r} must name a .zip file" in usage_error(
        bc_main, [*base, "--out", str(tmp_path)], capsys
    )
    (tmp_path / "d.zip").mkdir()
    assert f"--out {str(tmp_path / 'd.zip')!r} is a directory" in usage_error(
        bc_main, [*base, "--out", str(tmp_path / "d.zip")], capsys
    )


def test_a_dataset_of_another_env_or_recipe_is_refused(demos, tmp_path, capsys):
    err = usage_error(bc_main, ["--dataset", str(demos), "--env", "UavRestrictedArea-v0",
                               "--out", str(tmp_path / "m.zip")], capsys)  # fmt: skip
    assert "was recorded in 'UavRestrictedArea-v1', not 'UavRestrictedArea-v0'" in err
    other = tmp_path / "ppo.yml"
    entry = yaml.safe_load((HYPERPARAMS / "ppo_learning.yml").read_text())[ENV]
    entry["env_kwargs"]["max_zones"] = 6
    other.write_text(yaml.safe_dump({ENV: entry}))
    err = usage_error(bc_main, ["--dataset", str(demos), "--env", ENV, "--config", str(other),
                               "--out", str(tmp_path / "m.zip")], capsys)  # fmt: skip
    assert "holds other observations than UavRestrictedArea-v1 gives" in err
    assert "nearest_zones is (16,) there, (24,) in the env" in err


def test_init_from_a_missing_or_mismatched_model_is_named(cloned, tmp_path, capsys):
    base = ["--env", ENV, "--timesteps", "64", "--n-envs", "1", "--out", str(tmp_path / "r"),
            "--no-progress"]  # fmt: skip
    err = usage_error(train_main, [*base, "--init-from", str(tmp_path / "none.zip")], capsys)
    assert f"--init-from: no saved model at {str(tmp_path / 'none.zip')!r}" in err
    # The default ppo.yml's network reads the baseline's observation: the clone does not fit,
    # which is found before the run's monitor files are written (an earlier run's stays).
    log = tmp_path / "r" / "monitor" / "0.monitor.csv"
    log.parent.mkdir(parents=True)
    log.write_text("an earlier run's log\n")
    err = usage_error(train_main, [*base, "--init-from", str(cloned.path)], capsys)
    assert "was trained on other observations than this env gives" in err
    assert log.read_text() == "an earlier run's log\n"
    with pytest.raises(ValueError, match="max_minutes must be positive"):
        train(ENV, "ppo", 64, 1, 0, tmp_path / "s", init_from=cloned.path, max_minutes=0.0)
