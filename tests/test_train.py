"""Training smoke tests: learn, save, load, evaluate; the same seed trains the same weights."""

from __future__ import annotations

import itertools
import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from experiments.evaluate import main as evaluate_main
from experiments.train import load_hyperparams, main, train

SMALL = """
UavRestrictedArea-v0:
  policy: MultiInputPolicy
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  policy_kwargs:
    net_arch: [32]
"""


@pytest.fixture
def small_config(tmp_path):
    path = tmp_path / "ppo.yml"
    path.write_text(SMALL)
    return path


def test_the_issues_command_trains_saves_and_evaluates(tmp_path):
    """The default PPO file, two forkserver workers, 1024 steps; then the evaluator loads it."""
    out = tmp_path / "run"
    argv = ["--env", "UavRestrictedArea-v0", "--algo", "ppo", "--timesteps", "1024",
            "--n-envs", "2", "--seed", "0", "--out", str(out), "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    model = out / "ppo_UavRestrictedArea-v0.zip"
    assert model.is_file() and (out / "tb").is_dir()
    record = json.loads((out / "train.json").read_text())
    # PPO collects whole rollouts: 2 workers x n_steps 1024 = 2048 steps for the 1024 asked.
    assert record["requested_timesteps"] == 1024 and record["timesteps"] == 2048
    assert record["n_envs"] == 2
    report = tmp_path / "eval.json"
    assert evaluate_main(["--env", "UavRestrictedArea-v0", "--policy", f"sb3:{model}",
                          "--seeds", "2", "--json", str(report)]) == 0  # fmt: skip
    assert json.loads(report.read_text())["summary"]["episodes"] == 2


def test_saved_model_predicts_the_same_after_loading(tmp_path, small_config):
    from stable_baselines3 import PPO

    path = train("UavRestrictedArea-v0", "ppo", 128, 1, 3, tmp_path / "a", small_config,
                 progress=False)  # fmt: skip
    model = PPO.load(path)
    again = PPO.load(path)
    env = gym.make("UavRestrictedArea-v0")
    try:
        obs, _ = env.reset(seed=1)
        for _ in range(5):
            a, _ = model.predict(obs, deterministic=True)
            b, _ = again.predict(obs, deterministic=True)
            np.testing.assert_array_equal(a, b)
            obs, *_ = env.step(a)
    finally:
        env.close()
    extractor = type(model.policy.features_extractor)
    assert extractor.__module__ == "policies.sb3_features"


def test_the_same_seed_trains_the_same_weights(tmp_path, small_config):
    from stable_baselines3 import PPO

    paths = [
        train("UavRestrictedArea-v0", "ppo", 128, 1, seed, tmp_path / f"{name}", small_config,
              progress=False)
        for name, seed in (("a", 5), ("b", 5), ("c", 6))
    ]  # fmt: skip
    weights = [
        np.concatenate([p.detach().numpy().ravel() for p in PPO.load(path).policy.parameters()])
        for path in paths
    ]
    np.testing.assert_array_equal(weights[0], weights[1])
    assert not np.array_equal(weights[0], weights[2])


def test_hyperparameter_files_follow_the_zoo_layout():
    for algo in ("ppo", "sac", "td3"):
        for env_id in ("UavRestrictedArea-v0", "UavStaticObstacles-v0", "UavDynamicObstacle-v0"):
            h = load_hyperparams(algo, env_id)
            assert h["policy"] == "MultiInputPolicy" and h["n_timesteps"] > 0 and h["n_envs"] >= 1


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algo", "dqn"], "invalid choice: 'dqn'"),
        (["--timesteps", "0"], "--timesteps must be a positive count"),
        (["--config", "/no/such.yml"], "no hyperparameter file"),
        (["--replay-failures", "0"], "replay_failures must be a probability in (0, 1], got 0.0"),
    ],
)
def test_bad_training_arguments(argv, message, capsys, tmp_path):
    with pytest.raises(SystemExit):
        main([*argv, "--out", str(tmp_path), "--no-progress"])
    assert message in capsys.readouterr().err


def test_a_config_without_the_env_is_a_clear_error(tmp_path):
    path = tmp_path / "other.yml"
    path.write_text("CartPole-v1:\n  policy: MlpPolicy\n")
    with pytest.raises(ValueError, match="no entry for 'UavRestrictedArea-v0'"):
        load_hyperparams("ppo", "UavRestrictedArea-v0", path)


def test_a_wall_clock_budget_stops_the_training_and_saves(tmp_path, small_config):
    """The budget is read on the training's clock: one that ticks a second per reading makes
    the stop land on a known step, however fast the machine."""
    from stable_baselines3 import PPO

    ticks = itertools.count()
    path = train("UavRestrictedArea-v0", "ppo", 1_000_000, 1, 0, tmp_path / "t", small_config,
                 progress=False, max_minutes=1.5, clock=lambda: float(next(ticks)))  # fmt: skip
    record = json.loads((tmp_path / "t" / "train.json").read_text())
    # Read at the start (0 s) and after every step: step 90 reads 90 s, the 1.5 min budget.
    assert record["timesteps"] == 90 and record["requested_timesteps"] == 1_000_000
    assert record["stopped_on_budget"] is True and record["max_minutes"] == 1.5
    assert PPO.load(path).num_timesteps == 90  # saved as at the end
    with pytest.raises(ValueError, match="max_minutes must be positive"):
        train("UavRestrictedArea-v0", "ppo", 10, 1, 0, tmp_path / "u", small_config,
              progress=False, max_minutes=0.0)  # fmt: skip


def test_a_budget_not_spent_lets_the_training_finish(tmp_path, small_config):
    path = train("UavRestrictedArea-v0", "ppo", 128, 1, 0, tmp_path / "t", small_config,
                 progress=False, max_minutes=10.0, clock=lambda: 0.0)  # fmt: skip
    record = json.loads((tmp_path / "t" / "train.json").read_text())
    assert path.is_file() and record["timesteps"] == 128
    assert record["stopped_on_budget"] is False


def test_an_interrupt_saves_the_model_and_its_card(tmp_path, small_config):
    """Ctrl-C (KeyboardInterrupt) mid-training, here raised by the clock at its 60th reading:
    the model and its card are written as at the end, recorded as interrupted."""
    from stable_baselines3 import PPO

    ticks = itertools.count()

    def clock() -> float:
        if next(ticks) == 60:
            raise KeyboardInterrupt
        return 0.0

    path = train("UavRestrictedArea-v0", "ppo", 1_000_000, 2, 0, tmp_path / "t", small_config,
                 progress=False, max_minutes=10.0, clock=clock)  # fmt: skip
    record = json.loads((tmp_path / "t" / "train.json").read_text())
    assert record["interrupted"] is True and record["stopped_on_budget"] is False
    assert 0 < record["timesteps"] < 1_000_000
    assert json.loads(path.with_suffix(".json").read_text()) == record
    assert PPO.load(path).num_timesteps == record["timesteps"]


def test_sigterm_stops_the_training_as_an_interrupt_does(tmp_path, small_config):
    """SIGTERM (``kill``, a scheduler, a shell's end), here sent by the clock at its 60th
    reading: saved with its card, recorded as interrupted; the previous handler is back."""
    import os
    import signal

    from stable_baselines3 import PPO

    ticks = itertools.count()

    def clock() -> float:
        if next(ticks) == 60:
            os.kill(os.getpid(), signal.SIGTERM)
        return 0.0

    before = signal.getsignal(signal.SIGTERM)
    path = train("UavRestrictedArea-v0", "ppo", 1_000_000, 1, 0, tmp_path / "t", small_config,
                 progress=False, max_minutes=10.0, clock=clock)  # fmt: skip
    record = json.loads((tmp_path / "t" / "train.json").read_text())
    assert record["interrupted"] is True and 0 < record["timesteps"] < 1_000_000
    assert PPO.load(path).num_timesteps == record["timesteps"]
    assert signal.getsignal(signal.SIGTERM) is before


def test_every_checkpoint_has_its_card(tmp_path, small_config):
    """Each checkpoint gets the run's record up to it, so it is evaluated in its env as the
    final model is."""
    from stable_baselines3 import PPO

    train("UavRestrictedArea-v0", "ppo", 192, 1, 0, tmp_path / "t", small_config,
          progress=False, eval_freq=64, eval_episodes=1)  # fmt: skip
    final = json.loads((tmp_path / "t" / "train.json").read_text())
    saved = sorted((tmp_path / "t" / "checkpoints").glob("ppo_*_steps.zip"))
    assert [p.name for p in saved] == ["ppo_128_steps.zip", "ppo_192_steps.zip",
                                       "ppo_64_steps.zip"]  # fmt: skip
    for checkpoint in saved:
        card = json.loads(checkpoint.with_suffix(".json").read_text())
        assert card["model"] == checkpoint.name
        assert card["timesteps"] == PPO.load(checkpoint).num_timesteps
        assert card["timesteps"] == int(checkpoint.stem.split("_")[1])
        assert card["env_kwargs"] == final["env_kwargs"]
        assert card["interrupted"] is False and card["stopped_on_budget"] is False


def test_workers_are_stopped_even_when_one_died_mid_step():
    """After an interrupt a worker may be gone while the vector env still waits for its reply
    (SubprocVecEnv.close() would then wait for ever): the trainer stops the workers instead."""
    import os
    import signal

    from experiments.train import _make_vec, _stop_workers

    env = _make_vec("UavRestrictedArea-v0", 2, 0, {}, None)
    env.reset()
    env.step_async(np.zeros((2, 3), dtype=np.float32))
    os.kill(env.processes[0].pid, signal.SIGKILL)
    _stop_workers(env)
    assert all(not p.is_alive() for p in env.processes) and env.closed


def test_every_evaluation_flies_the_validation_layouts_from_the_first():
    """The evaluation env's resets take the fixed seeds in order from its very first reset
    (a vector env seeded by make_vec_env would hand that one a random seed)."""
    from experiments.train import _make_vec

    seeds = [50000, 50001, 50002]
    expected = []
    for seed in seeds:
        env = gym.make("UavRestrictedArea-v1")
        expected.append(env.reset(seed=seed)[1]["scenario"])
        env.close()
    vec = _make_vec("UavRestrictedArea-v1", 1, None, {}, None, seeds)
    try:
        flown = []
        for _ in range(4):
            vec.reset()
            flown.append(vec.reset_infos[0]["scenario"])
    finally:
        vec.close()
    assert flown == [*expected, expected[0]]  # in order, then round again


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("gamma: 7.0", "gamma must be in (0.0, 1.0], got 7.0"),
        ("gae_lambda: 2.0", "gae_lambda must be in (0.0, 1.0], got 2.0"),
        ("n_steps: 0", "found the key 'n_steps' again"),
        ("device: gpu9", "SB3 cannot build ppo"),
    ],
)
def test_a_hyperparameter_sb3_refuses_is_named_before_anything_is_written(
    change, message, tmp_path, capsys
):
    path = tmp_path / "bad.yml"
    path.write_text(SMALL.rstrip("\n") + f"\n  {change}\n")
    out = tmp_path / "run"
    out.mkdir()
    (out / "monitor").mkdir()
    log = out / "monitor" / "0.monitor.csv"
    log.write_text("an earlier run's log\n")
    with pytest.raises(SystemExit):
        main(["--env", "UavRestrictedArea-v0", "--config", str(path), "--timesteps", "64",
              "--out", str(out), "--no-progress"])  # fmt: skip
    assert message in capsys.readouterr().err
    assert log.read_text() == "an earlier run's log\n"  # left as it was
    fresh = tmp_path / "fresh"
    with pytest.raises(SystemExit):
        main(["--env", "UavRestrictedArea-v0", "--config", str(path), "--timesteps", "64",
              "--out", str(fresh), "--no-progress"])  # fmt: skip
    assert not fresh.exists()  # a refused run leaves no folder behind


def test_an_out_folder_holding_a_run_is_refused(tmp_path, small_config):
    out = tmp_path / "run"
    (out / "best").mkdir(parents=True)
    (out / "best" / "best_model.zip").write_bytes(b"an earlier run's best model")
    with pytest.raises(ValueError, match=r"holds a training run already \(best\)"):
        train("UavRestrictedArea-v0", "ppo", 64, 1, 0, out, small_config, progress=False)
    assert (out / "best" / "best_model.zip").read_bytes() == b"an earlier run's best model"
    assert not (out / "monitor").exists()  # nothing of the new run was written


def test_the_best_models_card_is_its_own(tmp_path, small_config):
    out = tmp_path / "run"
    train("UavRestrictedArea-v0", "ppo", 192, 1, 0, out, small_config, eval_freq=64,
          eval_episodes=1, progress=False)  # fmt: skip
    final = json.loads((out / "train.json").read_text())
    best = json.loads((out / "best" / "best_model.json").read_text())
    evaluated = np.load(out / "eval" / "evaluations.npz")["timesteps"].tolist()
    assert best["model"] == "best_model.zip" and final["model"] != "best_model.zip"
    # Saved at an evaluation: its steps are that evaluation's, not the run's last.
    assert best["timesteps"] in evaluated and best["timesteps"] <= final["timesteps"]
    assert best["env_kwargs"] == final["env_kwargs"]


def test_a_sweeps_interrupted_training_is_trained_afresh(tmp_path, small_config):
    from experiments.sweep.runs import _train_run
    from experiments.sweep.spec import Run

    run = Run(env="UavRestrictedArea-v0", seed=0, kind="train", train={"timesteps": 64, "config":
              str(small_config), "eval_seeds": 1})  # fmt: skip
    out = tmp_path / run.key
    (out / "monitor").mkdir(parents=True)
    (out / "monitor" / "0.monitor.csv").write_text("an interrupted try's log\n")
    result = _train_run(run, out)
    assert result["timesteps"] == 64
    assert "interrupted" not in (out / "monitor" / "0.monitor.csv").read_text()


def test_an_off_policy_learner_started_from_a_model_acts_with_it_from_the_first_step(tmp_path):
    from stable_baselines3 import SAC

    config = tmp_path / "sac.yml"
    config.write_text(
        "UavRestrictedArea-v0:\n  policy: MultiInputPolicy\n  learning_starts: 1000\n"
        "  buffer_size: 1000\n  batch_size: 32\n  policy_kwargs:\n    net_arch: [32]\n"
    )
    first = train("UavRestrictedArea-v0", "sac", 64, 1, 0, tmp_path / "a", config,
                  progress=False)  # fmt: skip
    assert SAC.load(first).learning_starts == 1000  # a fresh policy explores at random first
    started = train("UavRestrictedArea-v0", "sac", 64, 1, 0, tmp_path / "b", config,
                    progress=False, init_from=first)  # fmt: skip
    # Random actions until learning_starts would have ignored the policy it started from.
    assert SAC.load(started).learning_starts == 0


def test_the_evaluator_flies_a_model_in_its_cards_env(tmp_path, small_config, capsys):
    path = train("UavRestrictedArea-v0", "ppo", 64, 1, 0, tmp_path / "a", small_config,
                 progress=False)  # fmt: skip
    report = tmp_path / "eval.json"
    assert evaluate_main(["--policy", f"sb3:{path}", "--seeds", "1", "--json", str(report)]) == 0
    assert json.loads(report.read_text())["env"] == "UavRestrictedArea-v0"  # not the default v1
    assert evaluate_main(["--env", "UavRestrictedArea-v1", "--policy", f"sb3:{path}",
                          "--seeds", "1"]) == 0  # fmt: skip
    assert "was trained in UavRestrictedArea-v0; flying it in UavRestrictedArea-v1" in (
        capsys.readouterr().err
    )
