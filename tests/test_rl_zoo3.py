"""rl-zoo3 trains and enjoys our envs from our hyperparameter files, with our features extractor.

The files in ``experiments/hyperparams`` are read by both ``experiments.train`` and
``python -m rl_zoo3.train -conf``; ``policy_kwargs`` is rl-zoo3's Python string, which
rl-zoo3 evaluates and ``experiments.train`` parses without ``eval``: the two must agree.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("rl_zoo3")

from experiments.train import HYPERPARAMS, load_hyperparams, parse_policy_kwargs, train
from uav_nav_env.envs.registration import ENVS

ENV = "UavRestrictedArea-v0"
ALGOS = ("ppo", "sac", "td3")
# A few hundred steps on one env: whole PPO rollouts of 128, no evaluation, no checkpoints,
# no TensorBoard (rl-zoo3's defaults for -tb and --save-freq), one torch thread.
QUICK = ["--eval-freq", "-1", "--num-threads", "1", "--seed", "0"]
PPO_QUICK = ["-params", "n_envs:1", "n_steps:128", "batch_size:64", "n_epochs:1"]


def rl_zoo3(module: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``python -m rl_zoo3.<module> ARGS`` in a fresh process, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", f"rl_zoo3.{module}", *args], cwd=cwd, capture_output=True,
        text=True, timeout=300, check=False,
    )  # fmt: skip


def zoo_train(
    algo: str, folder: Path, *extra: str, conf: bool = True
) -> subprocess.CompletedProcess[str]:
    config = ["-conf", str(HYPERPARAMS / f"{algo}.yml")] if conf else []
    return rl_zoo3("train", "--algo", algo, "--env", ENV, "--gym-packages", "uav_nav_env",
                   *config, "-f", str(folder), *QUICK, *extra, cwd=folder)  # fmt: skip


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory):
    """One rl-zoo3 PPO training of 256 steps; its log folder and the finished process."""
    folder = tmp_path_factory.mktemp("zoo")
    done = zoo_train("ppo", folder, "-n", "256", *PPO_QUICK)
    return folder, done


def test_rl_zoo3_trains_with_our_features_extractor(zoo_run):
    from stable_baselines3 import PPO

    folder, done = zoo_run
    assert done.returncode == 0, done.stderr[-3000:]
    run = folder / "ppo" / f"{ENV}_1"
    model = PPO.load(run / f"{ENV}.zip")
    assert type(model.policy.features_extractor).__name__ == "UavFeatures"
    assert model.num_timesteps == 256 and model.n_envs == 1 and model.n_steps == 128
    assert model.policy_kwargs["net_arch"] == [128, 128]
    # rl-zoo3 keeps the file's string, so enjoy and reruns see what the file said.
    import yaml

    saved = yaml.load((run / ENV / "config.yml").read_text(), Loader=yaml.UnsafeLoader)
    assert dict(saved)["policy_kwargs"] == load_hyperparams("ppo", ENV)["policy_kwargs"]


def test_rl_zoo3_enjoy_runs_the_trained_model(zoo_run):
    folder, done = zoo_run
    assert done.returncode == 0, done.stderr[-3000:]
    shown = rl_zoo3("enjoy", "--algo", "ppo", "--env", ENV, "--gym-packages", "uav_nav_env",
                    "-f", str(folder), "--no-render", "-n", "50", "--num-threads", "1",
                    cwd=folder)  # fmt: skip
    assert shown.returncode == 0, shown.stderr[-3000:]
    assert f"{ENV}_1/{ENV}.zip" in shown.stdout


def test_rl_zoo3_td3_gets_our_extractor_and_action_noise(tmp_path):
    from stable_baselines3 import TD3
    from stable_baselines3.common.noise import NormalActionNoise

    done = zoo_train("td3", tmp_path, "-n", "100", "-params", "buffer_size:200",
                     "learning_starts:50", "batch_size:16")  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    model = TD3.load(tmp_path / "td3" / f"{ENV}_1" / f"{ENV}.zip")
    assert type(model.policy.actor.features_extractor).__name__ == "UavFeatures"
    assert isinstance(model.action_noise, NormalActionNoise)
    assert model.action_noise._sigma.tolist() == [0.1, 0.1, 0.1]


def test_rl_zoo3_needs_conf_for_our_envs(tmp_path):
    """Without -conf rl-zoo3 reads its own files, whose fallback is MlpPolicy: refused on Dict."""
    done = zoo_train("ppo", tmp_path, "-n", "64", conf=False)
    assert done.returncode != 0
    assert "Using 'default' hyperparameters" in done.stdout
    assert "You must use `MultiInputPolicy` when working with dict observation space" in done.stderr


@pytest.mark.parametrize("algo", ALGOS)
def test_our_trainer_reads_policy_kwargs_as_rl_zoo3_evaluates_them(algo):
    import rl_zoo3.exp_manager

    from policies.sb3_features import UavFeatures

    for env_id in ENVS:
        entry = load_hyperparams(algo, env_id)
        text = entry["policy_kwargs"]
        assert isinstance(text, str)
        ours = parse_policy_kwargs(text)
        assert ours == eval(text, vars(rl_zoo3.exp_manager))  # rl-zoo3's own reading
        assert ours["features_extractor_class"] is UavFeatures


def test_each_entry_states_its_envs_map_window():
    shapes = {}
    for env_id in ENVS:
        env = gym.make(env_id)
        shapes[env_id] = tuple(env.unwrapped.window_shape)
        env.close()
    for algo in ALGOS:
        for env_id in ENVS:
            entry = load_hyperparams(algo, env_id)
            assert not entry["env_kwargs"], "a window set by env_kwargs needs its own shape here"
            kwargs = parse_policy_kwargs(entry["policy_kwargs"])["features_extractor_kwargs"]
            assert tuple(kwargs["window_shape"]) == shapes[env_id], (algo, env_id)


def test_policy_kwargs_strings_rl_zoo3_files_use_are_read():
    import rl_zoo3.exp_manager

    text = ("dict(activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64]), ortho_init=False,"
            " log_std_init=-2, optimizer_class=th.optim.Adam, optimizer_kwargs={'eps': 1e-5},"
            " share_features_extractor=True, n_critics=1, normalize_images=None)")  # fmt: skip
    assert parse_policy_kwargs(text) == eval(text, vars(rl_zoo3.exp_manager))
    assert parse_policy_kwargs({"net_arch": [32]}) == {"net_arch": [32]}
    assert parse_policy_kwargs(None) == {}


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os').getcwd()",
        "dict(a=open('x'))",
        "dict(a=nn.__class__)",
        "dict(a=get_class_by_name('os.' + 'getcwd'))",
        "dict(**{'a': 1})",
        "dict(a=[i for i in range(3)])",
        "os.getcwd",
    ],
)
def test_policy_kwargs_strings_run_no_code(text):
    with pytest.raises(ValueError, match="is not supported"):
        parse_policy_kwargs(text)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[1, 2]", "is not a dict"),
        ("dict(a=", "is not a Python expression"),
        ("dict(c=get_class_by_name('policies.sb3_features.NoSuch'))", "cannot be imported"),
    ],
)
def test_bad_policy_kwargs_are_clear_errors(text, message):
    with pytest.raises(ValueError, match=message):
        parse_policy_kwargs(text)


@pytest.mark.parametrize(
    ("extra", "named"),
    [
        ("  normalize: true\n", "normalize"),
        ("  frame_stack: 4\n", "frame_stack"),
        ("  learning_rate: lin_0.0003\n", "learning_rate"),
    ],
)
def test_rl_zoo3_only_features_are_refused_by_name(tmp_path, extra, named):
    path = tmp_path / "ppo.yml"
    path.write_text(f"{ENV}:\n  policy: MultiInputPolicy\n  n_steps: 64\n{extra}")
    with pytest.raises(ValueError, match=f"'{named}'.*rl_zoo3.train"):
        train(ENV, "ppo", 64, 1, 0, tmp_path / "out", path, progress=False)
