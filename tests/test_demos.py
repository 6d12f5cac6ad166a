"""Demonstrations: the baseline's episodes in a learner's env, as a Minari dataset."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from bad_input import usage_error

pytest.importorskip("minari")
pytest.importorskip("h5py")  # Minari's HDF5 format (the learn extra's minari[hdf5])

import minari

from experiments.demos import (
    INFO_KEYS,
    datasets_root,
    default_dataset_id,
    learner_env_kwargs,
    load_demos,
    main,
    record_demos,
)
from policies import CognitionPolicy
from uav_nav_env.envs.learning_obs import MAP_RAYS

ENV = "UavRestrictedArea-v1"
SHORT = {"max_episode_steps": 40}
"""Episodes cut at 4 s keep the tests quick (the recording is the same up to the cut)."""


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    argv = ["--env", ENV, "--episodes", "3", "--seed-start", "7", "--out", str(out),
            "--set", "env_kwargs.max_episode_steps=40"]  # fmt: skip
    assert main(argv) == 0
    return out


def test_the_command_writes_a_dataset_minari_loads_with_the_learners_spaces(recorded):
    dataset_id = default_dataset_id(ENV)
    assert dataset_id == "uav-nav/UavRestrictedArea-v1/baseline-v0"
    with datasets_root(recorded):
        dataset = minari.load_dataset(dataset_id)
    learner = gym.make(ENV, **learner_env_kwargs(ENV))
    try:
        assert dataset.observation_space == learner.observation_space
        assert dataset.action_space == learner.action_space
    finally:
        learner.close()
    assert dataset.total_episodes == 3 and dataset.total_steps == 3 * 40
    assert set(dataset.observation_space.spaces) == {
        "goal", "velocity", "arena", "zone_ranges", "nearest_zones", "movers", "prev_action",
    }  # fmt: skip
    meta = dataset.storage.metadata
    assert meta["algorithm_name"].startswith("CognitionPolicy")
    assert meta["author"] == {"uav-nav-env developers"}
    assert "learning agent's configuration" in meta["description"]
    assert meta["recording"]["seeds"] == [7, 8, 9]
    assert meta["recording"]["env_kwargs"]["action_mode"] == "velocity"
    assert meta["recording"]["flown_observation"] == "both"
    # The env spec is the learner's: recovering it makes the learner's env.
    assert dataset.spec.env_spec.kwargs["observation"] == "learning"
    seeds = [int(m["seed"]) for m in dataset.storage.get_episode_metadata(range(3))]
    assert seeds == [7, 8, 9]  # each episode's own, as Minari keeps it
    for ep in dataset.iterate_episodes():
        assert len(ep.actions) == 40 and ep.observations["goal"].shape == (41, 5)
        assert set(ep.infos) == set(INFO_KEYS) and ep.infos["position"].shape == (41, 3)
        assert ep.truncations[-1] and not ep.terminations.any()
        assert np.abs(ep.actions).max() <= 1.0


def test_the_stored_pairs_are_the_learners_env_and_the_baseline_acting_in_it(recorded):
    """Replaying the stored actions in the learner's env (observation "learning") gives the
    stored observations; the baseline flying the "both" env emits the stored actions."""
    dataset = load_demos(recorded)
    ep = next(dataset.iterate_episodes())
    env = gym.make(ENV, **learner_env_kwargs(ENV, overrides=SHORT))
    try:
        obs, _ = env.reset(seed=7)
        for t, action in enumerate(ep.actions):
            for k, v in obs.items():
                np.testing.assert_array_equal(v, ep.observations[k][t], err_msg=f"{k} at {t}")
            obs, reward, *_ = env.step(action)
            assert reward == pytest.approx(ep.rewards[t], abs=1e-12)
    finally:
        env.close()
    both = gym.make(ENV, **learner_env_kwargs(ENV, overrides={**SHORT, "observation": "both"}))
    try:
        policy = CognitionPolicy.for_env(both, seed=7)
        assert policy.action_mode == "velocity" and policy.action_frame == "task"
        obs, _ = both.reset(seed=7)
        action, _ = policy.predict(obs)
        np.testing.assert_array_equal(action, ep.actions[0])
    finally:
        both.close()


def test_the_same_arguments_record_identical_arrays(recorded, tmp_path):
    again = record_demos(ENV, 3, tmp_path, seed_start=7, env_kwargs=SHORT)
    assert again.seeds == [7, 8, 9]
    a, b = load_demos(recorded), load_demos(tmp_path)
    for x, y in zip(a.iterate_episodes(), b.iterate_episodes(), strict=True):
        for k in x.observations:
            np.testing.assert_array_equal(x.observations[k], y.observations[k])
        np.testing.assert_array_equal(x.actions, y.actions)
        np.testing.assert_array_equal(x.rewards, y.rewards)
        for k in INFO_KEYS:
            np.testing.assert_array_equal(x.infos[k], y.infos[k])
    other = record_demos(ENV, 1, tmp_path / "other", seed_start=8, env_kwargs=SHORT)
    assert other.seeds == [8]
    first = next(load_demos(tmp_path / "other").iterate_episodes())
    second = list(a.iterate_episodes())[1]
    np.testing.assert_array_equal(first.actions, second.actions)  # seed 8 is seed 8


def test_successes_only_flies_on_until_it_has_enough(tmp_path):
    """Cut at 14.5 s, the layouts of seeds 1000-1003 are not reached (the baseline needs
    17-25 s) and 1004's is (13.9 s): the failures are left out, and the dataset id says so."""
    record = record_demos(ENV, 1, tmp_path, seed_start=1000, successes_only=True,
                          env_kwargs={"max_episode_steps": 145})  # fmt: skip
    assert record.dataset_id == "uav-nav/UavRestrictedArea-v1/baseline-successes-v0"
    assert record.episodes == 1 and record.successes == 1
    assert record.skipped == [1000, 1001, 1002, 1003] and record.seeds == [1004]
    dataset = load_demos(tmp_path)
    ep = next(dataset.iterate_episodes())
    assert ep.terminations[-1] and bool(ep.infos["is_success"][-1])
    meta = dataset.storage.metadata["recording"]
    assert meta["successes_only"] is True and meta["skipped_seeds"] == record.skipped
    assert meta["seeds"] == [1004]
    with pytest.raises(ValueError, match=r"only 0 of 12 episodes \(seeds 0-11\) reached"):
        record_demos(ENV, 1, tmp_path / "none", successes_only=True,
                     env_kwargs={"max_episode_steps": 5})  # fmt: skip


def test_nothing_is_written_to_the_home_directory(tmp_path, monkeypatch):
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.delenv("MINARI_DATASETS_PATH", raising=False)
    record_demos(ENV, 1, tmp_path / "out", env_kwargs={"max_episode_steps": 5})
    assert list(home.iterdir()) == []
    assert (tmp_path / "out" / default_dataset_id(ENV) / "data" / "metadata.json").is_file()
    assert "MINARI_DATASETS_PATH" not in __import__("os").environ


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env", "UavNowhere-v0", "--episodes", "1"], "invalid choice: 'UavNowhere-v0'"),
        (["--env", ENV, "--episodes", "0"], "--episodes must be a positive count, got 0"),
        (["--env", ENV, "--episodes", "-3"], "--episodes must be a positive count, got -3"),
        (["--env", ENV, "--episodes", "1", "--seed-start", "-1"],
         "--seed-start must be an int >= 0, got -1"),
        (["--env", ENV, "--episodes", "1", "--set", "env_kwargs.action_mode=teleport"],
         "action_mode must be one of"),
        (["--env", ENV, "--episodes", "1", "--set", "policy.step=1"],
         "--set 'policy.step': use env_kwargs.NAME or policy_kwargs.NAME"),
        (["--env", ENV, "--episodes", "1", "--set", "policy_kwargs.nope=1"],
         "unknown CognitionPolicy parameters ['nope']"),
        (["--env", ENV, "--episodes", "1", "--dataset-id", "no spaces/allowed here-v0"],
         "dataset id 'no spaces/allowed here-v0' is not (namespace/)name-vN"),
        (["--env", "UavStaticObstacles-v0", "--episodes", "1"],
         "has no entry for 'UavStaticObstacles-v0'"),
    ],
)  # fmt: skip
def test_bad_arguments_are_named(argv, message, capsys, tmp_path):
    assert message in usage_error(main, [*argv, "--out", str(tmp_path)], capsys)


def test_an_out_that_is_a_file_is_refused(tmp_path, capsys):
    target = tmp_path / "file.txt"
    target.write_text("x")
    err = usage_error(main, ["--env", ENV, "--episodes", "1", "--out", str(target)], capsys)
    assert f"--out {str(target)!r} is a file; give a directory" in err


def test_a_dataset_that_exists_is_not_overwritten(recorded, capsys):
    err = usage_error(main, ["--env", ENV, "--episodes", "1", "--out", str(recorded)], capsys)
    assert f"a dataset 'uav-nav/{ENV}/baseline-v0' exists under {str(recorded)!r}" in err


@pytest.mark.parametrize("kind", ["missing", "file", "empty", "unknown-id"])
def test_load_demos_names_what_it_was_given(kind, tmp_path):
    source = {
        "missing": str(tmp_path / "no" / "such"),
        "file": str(tmp_path / "f.txt"),
        "empty": str(tmp_path),
        "unknown-id": "uav-nav/Nothing/baseline-v0",
    }[kind]
    (tmp_path / "f.txt").write_text("x")
    message = {
        "missing": f"no dataset {source!r}: not a directory",
        "file": f"{source!r} is a file, not a Minari dataset",
        "empty": f"no Minari dataset under {source!r}",
        "unknown-id": f"no dataset {source!r}: not a directory",
    }[kind]
    with datasets_root(tmp_path), pytest.raises(ValueError) as err:
        load_demos(source)
    assert message in str(err.value)


def test_the_recording_is_described_in_json(recorded):
    meta = json.loads((recorded / default_dataset_id(ENV) / "data" / "metadata.json").read_text())
    assert meta["dataset_id"] == default_dataset_id(ENV)
    assert meta["recording"]["successes_only"] is False


def test_among_static_obstacles_the_map_is_recorded_too(tmp_path):
    """The static env's learning observation keeps its only view of the obstacles, the map:
    its recipe senses at every decision, and the dataset holds the map's range readings (the
    recipe's) and, asked for, the window."""
    env_id = "UavStaticObstacles-v1"
    record = record_demos(
        env_id, 1, tmp_path, env_kwargs={"max_episode_steps": 10, "learning_map": "both"}
    )
    assert record.dataset_id == "uav-nav/UavStaticObstacles-v1/baseline-v0"
    dataset = load_demos(tmp_path)
    ep = next(dataset.iterate_episodes())
    assert ep.observations["local_map"].shape == (11, 21 * 21 * 21)
    assert ep.observations["map_ranges"].shape == (11, MAP_RAYS)
    assert "state" not in ep.observations  # the baseline's blocks stay out
    recorded = dataset.storage.metadata["recording"]["env_kwargs"]
    assert recorded["sensor_every"] == 1 and recorded["learning_map"] == "both"
    # The map fills in as the rig senses: more cells known at the end than at the start.
    known = (ep.observations["local_map"] != -1).sum(axis=1)
    assert known[-1] > known[0]


@pytest.mark.parametrize("dataset_id", ["bad", "uav-nav/bad", "bad-vx"])
def test_a_dataset_id_without_a_version_is_named(dataset_id, tmp_path):
    with pytest.raises(ValueError, match=rf"dataset id {dataset_id!r} is not \(namespace/\)"):
        record_demos(ENV, 1, tmp_path, dataset_id=dataset_id)
    assert not any(tmp_path.iterdir())
