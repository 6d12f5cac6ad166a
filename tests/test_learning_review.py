"""The learning review's defects, each refused or fixed where it was found.

1. The SAC and TD3 learning recipes' static entry kept the ``local_map`` window in its
   observation: a million-transition replay buffer of it needs 34.5 GiB per array, and
   building the model failed with numpy's raw ``MemoryError``. The entries now read the map's
   range readings, and the trainer estimates an off-policy learner's replay buffer before
   building it and refuses, by name, one the available memory cannot hold (a
   ``MemoryError`` while building is named too).
2. Non-finite hyperparameters (``learning_rate: .inf``, ``ent_coef: .nan``, ...) passed the
   range checks, started a training that failed in torch with its folder written, and a
   rerun into that folder was refused: every non-finite number is refused by name first.
3. A training sweep's run ``env_kwargs`` reached an env only when the trained model was
   evaluated: a misspelt kwarg was found after the training. The sweep makes that env
   before any run.
4. With ``--n-envs`` 2 or more, env kwargs that ``--curriculum``'s difficulty clashes with
   failed in the ``SubprocVecEnv`` workers (tracebacks), and with one env left an empty
   ``--out``: the training envs are made in-process first and named.
5. Three committed cards (EvalCallback's best models) described their run's final model:
   every card's ``timesteps`` is its zip's own.
6. ``--init-from`` with SAC copied the policy alone: the learned entropy coefficient (and
   its optimizer's state) restarted at the file's value.
7. rl-zoo3 reads a YAML list ``train_freq`` (``[8, "step"]``) as a tuple; the trainer passed
   the list on and SB3 refused it.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import experiments.train
from experiments.curriculum import DifficultyCurriculum
from experiments.sweep import Run, SweepError, sweep
from experiments.train import (
    HYPERPARAMS,
    init_from_model,
    load_recipe,
    main,
    replay_buffer_bytes,
    train,
)

ENV = "UavRestrictedArea-v0"
LEARNING = """
  env_kwargs:
    observation: learning
    action_mode: velocity
    action_frame: task
    yaw_mode: fixed
    sensor_every: 1200
"""
TINY_PPO = f"""
{ENV}:
  policy: MultiInputPolicy
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  policy_kwargs: "dict(net_arch=[32])"
"""
TINY_SAC = f"""
{ENV}:
  policy: MultiInputPolicy
  buffer_size: 1000
  learning_starts: 50
  batch_size: 32
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[32, 32])"
"""


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _spaces(env_id: str, **kwargs):
    env = gym.make(env_id, **kwargs)
    try:
        return env.observation_space, env.action_space
    finally:
        env.close()


# 1. replay buffers that fit, and a clear refusal of one that does not


@pytest.mark.parametrize("algo", ["sac", "td3"])
@pytest.mark.parametrize(
    "env_id", ["UavRestrictedArea-v0", "UavStaticObstacles-v1", "UavDynamicObstacle-v1"]
)
def test_the_off_policy_learning_recipes_replay_buffers_are_what_their_comments_say(algo, env_id):
    """A million transitions: 67 floats (0.56 GB) each observation, 101 in the static env
    with the map's range readings (0.83 GB), stored twice, plus the action and the rest."""
    recipe = load_recipe(env_id, algo, HYPERPARAMS / f"{algo}_learning.yml")
    assert recipe.hyper["buffer_size"] == 1_000_000
    obs, act = _spaces(env_id, **recipe.env_kwargs)
    assert "local_map" not in obs.spaces
    floats = 101 if env_id == "UavStaticObstacles-v1" else 67
    need = replay_buffer_bytes(recipe.cls, recipe.hyper, obs, act, 2)
    assert need == 1_000_000 * (2 * floats * 4 + 3 * 4 + 3 * 4)
    assert need == (832_000_000 if floats == 101 else 560_000_000)


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_the_off_policy_static_entry_builds(algo):
    from experiments.train import _check_model

    recipe = load_recipe("UavStaticObstacles-v1", algo, HYPERPARAMS / f"{algo}_learning.yml")
    recipe.complete()
    _check_model(recipe, "UavStaticObstacles-v1", 1, 0, recipe.env_kwargs, None)


def test_the_estimate_follows_sb3s_layout():
    """The observation twice (once with optimize_memory_usage), every key in its dtype; the
    buffer is ``buffer_size // n_envs`` rows of ``n_envs``; PPO has no buffer."""
    from stable_baselines3 import PPO, SAC, TD3

    obs, act = _spaces("UavStaticObstacles-v1")  # the baseline's raw blocks, local_map among them
    per_obs = sum(int(np.prod(s.shape)) * np.dtype(s.dtype).itemsize for s in obs.spaces.values())
    assert obs.spaces["local_map"].shape == (9261,)
    act_bytes = int(np.prod(act.shape)) * 4
    # SAC's own default buffer_size, a million.
    assert replay_buffer_bytes(SAC, {}, obs, act, 1) == 1_000_000 * (2 * per_obs + act_bytes + 12)
    assert replay_buffer_bytes(TD3, {"buffer_size": 7, "optimize_memory_usage": True}, obs, act,
                               2) == 6 * (per_obs + act_bytes + 12)  # fmt: skip
    assert replay_buffer_bytes(PPO, {}, obs, act, 1) is None


def test_a_replay_buffer_the_memory_cannot_hold_is_refused_before_anything_is_written(
    tmp_path, monkeypatch, capsys
):
    import psutil

    config = _write(tmp_path, "sac.yml", TINY_SAC.replace("1000\n", "1000000\n", 1) + LEARNING)
    monkeypatch.setattr(psutil, "virtual_memory", lambda: SimpleNamespace(available=2**27))
    out = tmp_path / "run"
    with pytest.raises(SystemExit):
        main(["--env", ENV, "--algo", "sac", "--config", str(config), "--timesteps", "64",
              "--n-envs", "1", "--out", str(out), "--no-progress"])  # fmt: skip
    err = capsys.readouterr().err
    assert (
        f"hyperparameter file {str(config)!r}, entry {ENV!r}: buffer_size 1000000 needs a "
        "replay buffer of about 0.5 GiB (each observation stored twice, the observation and "
        "the next), more than the 0.1 GiB this machine has available; give a smaller "
        "buffer_size or a smaller observation (e.g. env_kwargs learning_map: ranges in place "
        "of the local_map window)"
    ) in err
    assert "Traceback" not in err and not out.exists()


def test_a_memory_error_while_building_is_named(tmp_path, monkeypatch):
    config = _write(tmp_path, "sac.yml", TINY_SAC + LEARNING)
    message = "Unable to allocate 34.5 GiB for an array with shape (1000000, 1, 9261)"

    def make(self, env, seed, **overrides):
        raise MemoryError(message)

    monkeypatch.setattr(experiments.train.Recipe, "make", make)
    out = tmp_path / "run"
    with pytest.raises(ValueError) as err:
        train(ENV, "sac", 64, 1, 0, out, config, progress=False)
    assert str(err.value) == (
        f"hyperparameter file {str(config)!r}, entry {ENV!r}: SB3 cannot build sac: out of "
        f"memory ({message}); give a smaller buffer_size or a smaller observation"
    )
    assert not out.exists()


# 2. non-finite hyperparameters


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("learning_rate: .inf", "learning_rate must be a finite number, got inf"),
        ("learning_rate: .nan", "learning_rate must be a finite number, got nan"),
        ("ent_coef: .nan", "ent_coef must be a finite number, got nan"),
        ("vf_coef: -.inf", "vf_coef must be a finite number, got -inf"),
        ("max_grad_norm: .nan", "max_grad_norm must be a finite number, got nan"),
        ("gamma: .nan", "gamma must be a finite number, got nan"),
        ("target_kl: .inf", "target_kl must be a finite number, got inf"),
    ],
)
def test_a_non_finite_hyperparameter_is_named_before_anything_is_written(
    change, message, tmp_path, capsys
):
    config = _write(tmp_path, "bad.yml", TINY_PPO.rstrip("\n") + f"\n  {change}\n")
    where = f"hyperparameter file {str(config)!r}, entry {ENV!r}"
    with pytest.raises(ValueError) as err:
        load_recipe(ENV, "ppo", config)
    assert str(err.value) == f"{where}: {message}"
    out = tmp_path / "run"
    with pytest.raises(SystemExit):
        main(["--env", ENV, "--config", str(config), "--timesteps", "64", "--n-envs", "1",
              "--out", str(out), "--no-progress"])  # fmt: skip
    assert f"{where}: {message}" in capsys.readouterr().err
    assert not out.exists()  # so a corrected rerun into it is not refused


def test_a_non_finite_number_inside_a_list_or_policy_kwargs_is_named(tmp_path):
    sac = _write(tmp_path, "sac.yml", TINY_SAC.rstrip("\n") + "\n  train_freq: [.inf, step]\n")
    with pytest.raises(ValueError, match=r"train_freq\[0\] must be a finite number, got inf$"):
        load_recipe(ENV, "sac", sac)
    text = TINY_PPO.replace('"dict(net_arch=[32])"', "{net_arch: [32], log_std_init: .nan}")
    ppo = _write(tmp_path, "ppo.yml", text)
    with pytest.raises(ValueError, match=r"policy_kwargs.log_std_init must be a finite number, "
                       r"got nan$"):  # fmt: skip
        load_recipe(ENV, "ppo", ppo)


# 3. a training sweep's run env kwargs, before any training


def test_a_training_runs_bad_env_kwarg_is_named_before_any_training(tmp_path, monkeypatch):
    config = _write(tmp_path, "ppo.yml", TINY_PPO + LEARNING)
    trained = []
    monkeypatch.setattr(experiments.train, "train", lambda *a, **k: trained.append(a))
    settings = {"algo": "ppo", "timesteps": 64, "config": str(config), "eval_seeds": 1}
    run = Run(env=ENV, kind="train", env_kwargs={"sensr_every": 3}, train=settings)
    with pytest.raises(SweepError) as err:
        sweep([run], out=tmp_path / "t.jsonl")
    text = str(err.value)
    assert text.startswith(f"run {json.dumps(run.to_dict())} failed: ")
    assert "unexpected keyword argument 'sensr_every'" in text
    # The env made is the one the model would be evaluated in: the recipe's kwargs, the run's
    # on top.
    assert "'observation': 'learning'" in text and "'sensr_every': 3" in text
    assert trained == [] and not (tmp_path / "t.runs").exists()


def test_a_training_runs_missing_hyperparameter_file_is_named_before_any_training(tmp_path):
    run = Run(env=ENV, kind="train", train={"config": str(tmp_path / "no.yml")})
    with pytest.raises(SweepError) as err:
        sweep([run], out=tmp_path / "t.jsonl")
    assert str(err.value) == (
        f"run {json.dumps(run.to_dict())} failed: no hyperparameter file "
        f"{str(tmp_path / 'no.yml')!r}"
    )
    assert not (tmp_path / "t.runs").exists()  # refused before the trainings' folder is made


# 4. env kwargs the curriculum clashes with, on worker processes


STATIC_DENSITY = """
UavStaticObstacles-v1:
  policy: MultiInputPolicy
  n_steps: 32
  batch_size: 32
  n_epochs: 1
  policy_kwargs: "dict(net_arch=[32, 32])"
  env_kwargs:
    observation: learning
    learning_map: ranges
    action_mode: velocity
    action_frame: task
    density: sparse
"""


@pytest.mark.parametrize("n_envs", [1, 2])
def test_env_kwargs_the_curriculum_clashes_with_are_named_in_process(tmp_path, n_envs):
    config = _write(tmp_path, "static.yml", STATIC_DENSITY)
    out = tmp_path / "run"
    with pytest.raises(ValueError) as err:
        train("UavStaticObstacles-v1", "ppo", 64, n_envs, 0, out, config, progress=False,
              curriculum=DifficultyCurriculum(start=0.0))  # fmt: skip
    kwargs = {"observation": "learning", "learning_map": "ranges", "action_mode": "velocity",
              "action_frame": "task", "density": "sparse"}  # fmt: skip
    assert str(err.value) == (
        f"hyperparameter file {str(config)!r}, entry 'UavStaticObstacles-v1': env_kwargs "
        f"{kwargs} with --curriculum's difficulty 0.0 do not fit UavStaticObstacles-v1: "
        "difficulty (0.0) sets the density of random worlds; give it without density, case, "
        "obstacles and target"
    )
    assert not out.exists()  # no empty folder left behind


# 5. the committed cards are their models'


MODELS = Path(__file__).resolve().parents[1] / "models"


@pytest.mark.parametrize("name", sorted(p.name for p in MODELS.glob("*.zip")))
def test_every_committed_card_records_its_models_own_steps(name):
    """Read from the zip's ``data`` entry (SB3's JSON of the saved attributes), no torch."""
    path = MODELS / name
    with zipfile.ZipFile(path) as archive:
        saved = json.loads(archive.read("data"))
    card = json.loads(path.with_suffix(".json").read_text())
    assert card["model"] == name
    assert card["timesteps"] == saved["num_timesteps"]


# 6. SAC's entropy coefficient through --init-from


def test_init_from_copies_sacs_learned_entropy_coefficient(tmp_path):
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    config = _write(tmp_path, "sac.yml", TINY_SAC + LEARNING)
    recipe = load_recipe(ENV, "sac", config)
    recipe.complete()
    kwargs = recipe.env_kwargs
    env = DummyVecEnv([lambda: gym.make(ENV, **kwargs)])
    try:
        source = recipe.make(env, 0)
        target = recipe.make(env, 1)
    finally:
        env.close()
    assert target.log_ent_coef.item() == 0.0  # ent_coef "auto": from 1
    with torch.no_grad():
        source.log_ent_coef.fill_(math.log(0.05))
    # One step of its optimizer, so that its state (Adam's moments) is not empty.
    source.ent_coef_optimizer.zero_grad()
    (-source.log_ent_coef).sum().backward()
    source.ent_coef_optimizer.step()
    learned = source.log_ent_coef.item()
    path = tmp_path / "sac.zip"
    source.save(path)
    init_from_model(target, path)
    assert target.log_ent_coef.item() == learned
    assert target.log_ent_coef.requires_grad
    theirs = source.ent_coef_optimizer.state_dict()["state"][0]
    mine = target.ent_coef_optimizer.state_dict()["state"][0]
    assert sorted(mine) == sorted(theirs)
    for key in theirs:
        assert torch.equal(mine[key], theirs[key]), key
    # The optimizer still steps the model's own coefficient.
    assert target.ent_coef_optimizer.param_groups[0]["params"][0] is target.log_ent_coef


# 7. rl-zoo3's list train_freq


def test_a_list_train_freq_is_a_tuple_as_rl_zoo3_makes_it(tmp_path):
    from stable_baselines3.common.type_aliases import TrainFrequencyUnit
    from stable_baselines3.common.vec_env import DummyVecEnv

    text = TINY_SAC.rstrip("\n") + '\n  train_freq: [8, "step"]\n' + LEARNING
    config = _write(tmp_path, "sac.yml", text)
    recipe = load_recipe(ENV, "sac", config)
    assert recipe.hyper["train_freq"] == (8, "step")
    recipe.complete()
    env = DummyVecEnv([lambda: gym.make(ENV, **recipe.env_kwargs)])
    try:
        model = recipe.make(env, 0)
    finally:
        env.close()
    assert model.train_freq.frequency == 8 and model.train_freq.unit == TrainFrequencyUnit.STEP


def test_a_list_train_freq_trains_and_is_recorded(tmp_path):
    text = TINY_SAC.rstrip("\n") + '\n  train_freq: [8, "step"]\n' + LEARNING
    config = _write(tmp_path, "sac.yml", text)
    out = tmp_path / "run"
    train(ENV, "sac", 96, 1, 0, out, config, progress=False, eval_freq=10_000)
    record = json.loads((out / "train.json").read_text())
    assert record["timesteps"] == 96 and record["hyperparameters"]["train_freq"] == [8, "step"]
