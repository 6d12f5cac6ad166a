"""The evaluator: figures, files and plots, and one interface for every kind of policy."""

from __future__ import annotations

import csv
import json
import math
import re
import zipfile

import gymnasium as gym
import numpy as np
import pytest

import experiments.evaluate as evaluate_module
from experiments.episodes import EpisodeResult, make_policy, run_episode, shortest_safe_path
from experiments.evaluate import evaluate, main


def test_shortest_safe_path_is_exact_for_case_1_1():
    scenario = {"target": [30, 0, 2], "zones": [[10, 15, -4, 4]]}
    flat = 10.0 + 9.0 + math.hypot(13.0, 6.0)  # (0,0) -> (8,6) -> (17,6) -> (30,0)
    assert shortest_safe_path(scenario, (0, 0, 0)) == pytest.approx(math.hypot(flat, 2.0))
    assert shortest_safe_path({"target": [3, 4, 0], "zones": []}, (0, 0, 0)) == 5.0


def test_cli_writes_table_json_csv_and_plots(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out_json, out_csv, plots = tmp_path / "r.json", tmp_path / "r.csv", tmp_path / "plots"
    assert main(["--cases", "1.2", "1.3", "--json", str(out_json), "--csv", str(out_csv),
                 "--plots", str(plots)]) == 0  # fmt: skip
    printed = capsys.readouterr().out
    assert "1.2" in printed and "success 100% of 2" in printed
    assert "min clear" not in printed  # no obstacles in the restricted area
    doc = json.loads(out_json.read_text())
    assert doc["summary"]["success_rate"] == 1.0 and doc["summary"]["intrusions"] == 0
    assert [e["label"] for e in doc["episodes"]] == ["1.2", "1.3"]
    rows = list(csv.DictReader(out_csv.open()))
    assert len(rows) == 2 and float(rows[0]["ratio"]) < 1.15
    names = sorted(p.name for p in plots.iterdir())
    assert names == [
        "table_I_1_2_3d.png", "table_I_1_2_xy.png", "table_I_1_3_3d.png", "table_I_1_3_xy.png",
        "table_I_all.png",
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--cases", "9.9"], "unknown case '9.9' for UavRestrictedArea-v1"),
        (["--seeds", "0"], "positive"),
        (["--policy", "magic", "--cases", "1.2"], "unknown policy 'magic'"),
        (["--policy", "sb3:/no/such/model.zip", "--cases", "1.2"], "no saved model"),
        (["--set", "observation=learning"], "use env_kwargs.NAME or policy_kwargs.NAME"),
        (["--set", "env_kwargs.observation"], "expected NAME=VALUE"),
        (["--cases", "1.2", "--set", "env_kwargs.action_mode=warp"], "action_mode"),
        (
            ["--policy", "random", "--cases", "1.2", "--set", "policy_kwargs.step=1"],
            "takes no parameters",
        ),
        (["--cases", "1.2", "--video-size", "64", "48"], "--video-size set the videos: give"),
        (["--cases", "1.2", "--video-view", "top"], "--video-view set the videos: give them"),
        (["--cases", "1.2", "--json", "x.out", "--csv", "x.out"], "name the same file"),
        (["--cases", "1.2", "--backend", "ray", "--workers", "2"], "--workers sets local"),
    ],
)
def test_cli_rejects_bad_input(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_random_policy_runs_the_same_loop():
    env = gym.make("UavRestrictedArea-v0", case="1.2", max_episode_steps=30)
    try:
        r = run_episode(env, make_policy("random", env, seed=0), 0, "1.2")
    finally:
        env.close()
    assert 1 <= r.steps <= 30 and not r.success
    assert r.end in {"time limit", "collision", "out_of_arena"}
    assert math.isnan(r.ratio) and r.path.shape == (r.steps + 1, 3)


def test_an_sb3_model_is_evaluated_like_the_baseline(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3")
    env = gym.make("UavRestrictedArea-v0", case="1.2", max_episode_steps=20)
    try:
        model = sb3.PPO("MultiInputPolicy", env, n_steps=32, batch_size=16, n_epochs=1,
                        seed=0, device="cpu")  # fmt: skip
        model.learn(32)
        path = tmp_path / "ppo.zip"
        model.save(path)
        policy = make_policy(f"sb3:{path}", env, seed=0)
        r = run_episode(env, policy, 0, "1.2")
    finally:
        env.close()
    assert r.steps == 20 and np.all(np.isfinite(r.path))


def test_moving_obstacles_are_recorded_and_plotted(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    plots = tmp_path / "plots"
    assert main(["--env", "UavDynamicObstacle-v0", "--cases", "4.1", "--plots", str(plots)]) == 0
    printed = capsys.readouterr().out
    assert "min sep [m]" in printed and "min separation" in printed
    assert "min clear [m]" in printed and "min clearance" in printed
    assert sorted(p.name for p in plots.iterdir()) == ["cases_4_1_3d.png", "cases_4_1_xy.png"]
    import gymnasium as gym

    from experiments.episodes import make_policy, run_episode

    env = gym.make("UavDynamicObstacle-v0", case="4.1")
    try:
        r = run_episode(env, make_policy("baseline", env, 0), 0, "4.1")
    finally:
        env.close()
    assert r.obstacles.shape == (r.steps + 1, 1, 3)
    np.testing.assert_allclose(r.obstacles[0, 0], (-6.0, 0.0, 2.0), atol=1e-6)
    gaps = np.linalg.norm(r.obstacles[:, 0] - r.path, axis=1)
    assert gaps.min() == pytest.approx(r.min_separation_m, abs=1e-9)
    # Clearance is between the bodies' shapes, separation between their centres.
    assert 0.0 < r.min_clearance_m < r.min_separation_m - 0.3
    assert "obstacles" not in r.row()


def test_a_learned_agent_is_evaluated_with_the_env_kwargs_it_was_trained_with(tmp_path, capsys):
    """``--set env_kwargs.NAME=VALUE`` reaches gym.make for every episode: an agent trained on
    the learning observation with velocity actions flies that env, as it would here."""
    sb3 = pytest.importorskip("stable_baselines3")
    kwargs = {"observation": "learning", "action_mode": "velocity", "max_episode_steps": 20}
    env = gym.make("UavRestrictedArea-v0", **kwargs)
    try:
        model = sb3.PPO("MultiInputPolicy", env, n_steps=32, batch_size=16, n_epochs=1,
                        seed=0, device="cpu")  # fmt: skip
        model.learn(32)
    finally:
        env.close()
    path = tmp_path / "ppo.zip"
    model.save(path)
    out = tmp_path / "r.json"
    settings = [
        "--set", "env_kwargs.observation=learning", "--set", "env_kwargs.action_mode=velocity",
        "--set", "env_kwargs.max_episode_steps=20",
    ]  # fmt: skip
    assert main(["--policy", f"sb3:{path}", "--seeds", "2", *settings, "--json", str(out)]) == 0
    assert "env_kwargs {" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["env_kwargs"] == kwargs and doc["policy_kwargs"] == {}
    for e in doc["episodes"]:
        env = gym.make("UavRestrictedArea-v0", **kwargs)
        try:
            here = run_episode(env, make_policy(f"sb3:{path}", env, e["seed"]), e["seed"], "here")
        finally:
            env.close()
        assert (e["steps"], e["path_m"], e["end"]) == (here.steps, here.path_m, here.end)
    # Without them the model does not fit the env's observations, and the evaluator says so.
    with pytest.raises(SystemExit):
        main(["--policy", f"sb3:{path}", "--seeds", "1"])
    err = capsys.readouterr().err
    assert "trained on other observations" in err and "the model never saw local_map" in err


class _Twins:
    """Two policies given the same observations; the episode flies the first one's actions."""

    def __init__(self, first, second):
        self.first, self.second, self.calls = first, second, 0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        a, _ = self.first.predict(obs, episode_start=episode_start, deterministic=deterministic)
        b, _ = self.second.predict(obs, episode_start=episode_start, deterministic=deterministic)
        np.testing.assert_array_equal(a, b, err_msg=f"step {self.calls}")
        self.calls += 1
        return a, state


def test_the_baseline_seed_breaks_case_1_1s_tie():
    """Case 1.1's zone lies square across the path, so its two corners tie and the policy's
    seed picks one: alike seeded policies agree at every step of the episode, and seeds 0 and
    1 go round opposite sides (+y and -y) of the same world."""
    env = gym.make("UavRestrictedArea-v0", case="1.1")
    try:
        twins = _Twins(make_policy("baseline", env, 0), make_policy("baseline", env, 0))
        first = run_episode(env, twins, 0, "1.1")
        second = run_episode(env, make_policy("baseline", env, 1), 0, "1.1")
    finally:
        env.close()
    assert first.success and second.success and twins.calls == first.steps
    y0, y1 = first.path[:, 1], second.path[:, 1]
    assert y0.max() > 5.0 and y0.min() > -0.1  # round the extended zone's corner (8, 6)
    assert y1.min() < -5.0 and y1.max() < 0.1  # round (8, -6)


def test_cli_writes_a_video_per_episode_at_the_decision_rate(tmp_path, capsys):
    iio = pytest.importorskip("imageio.v3")
    pytest.importorskip("imageio_ffmpeg")
    out, video = tmp_path / "r.json", tmp_path / "video"
    argv = ["--cases", "1.2", "--json", str(out), "--video", str(video), "--video-size", "96",
            "64", "--set", "env_kwargs.max_episode_steps=30"]  # fmt: skip
    assert main(argv) == 0
    assert f"wrote {video / 'table_I_1_2.mp4'}" in capsys.readouterr().out
    (episode,) = json.loads(out.read_text())["episodes"]
    frames = iio.imread(video / "table_I_1_2.mp4", plugin="FFMPEG")
    meta = iio.immeta(video / "table_I_1_2.mp4", plugin="FFMPEG")
    assert frames.shape == (episode["steps"] + 1, 64, 96, 3)  # the reset and every step
    assert meta["fps"] == pytest.approx(10.0)
    # The chase view: sky over ground, the blue UAV below the middle.
    first = frames[0].astype(int)
    assert first[1, 1, 2] > first[1, 1, 0] + 30  # the sky in the top corner (a zone beside it)
    r, g, b = first[..., 0], first[..., 1], first[..., 2]
    blue = (r < 90) & (g < 130) & (b > r + 60)  # the body's dark blue, not the pale sky
    rows, cols = np.nonzero(blue)
    assert rows.size > 10 and rows.mean() > 32 and abs(cols.mean() - 48) < 10


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--video-size", "95", "64"],
            "--video-size must be two even ints in [16, 4096], got 95 64",
        ),
        (["--video-size", "8", "8"], "--video-size must be two even ints"),
        (["--video-view", "side"], "invalid choice: 'side'"),
    ],
)
def test_cli_rejects_bad_video_options(tmp_path, argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--cases", "1.2", "--video", str(tmp_path / "v"), *argv])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_map_figure_and_rerun_recording_of_a_static_episode(tmp_path, capsys):
    """The map's occupied cells beside the true obstacles, and the episode in Rerun: read back,
    the UAV's poses are the evaluated path, one cloud per capture, the map's cells above the
    floor and inside the pillars' reach."""
    pytest.importorskip("matplotlib")
    rr = pytest.importorskip("rerun")
    out, plots, rrd = tmp_path / "r.json", tmp_path / "plots", tmp_path / "run.rrd"
    argv = ["--env", "UavStaticObstacles-v1", "--cases", "pillars", "--json", str(out),
            "--plots", str(plots), "--rerun", str(rrd),
            "--set", "env_kwargs.max_episode_steps=25"]  # fmt: skip
    assert main(argv) == 0
    assert sorted(p.name for p in plots.iterdir()) == [
        "cases_pillars_3d.png", "cases_pillars_map.png", "cases_pillars_xy.png",
    ]  # fmt: skip
    (episode,) = json.loads(out.read_text())["episodes"]
    steps = episode["steps"]
    assert steps == 25
    rows: dict[str, list] = {}
    for chunk in rr.chunk.RrdReader(rrd).stream():
        batch = chunk.to_record_batch()
        rows.setdefault(str(chunk.entity_path), []).append(batch)
    p = "/episodes/pillars"

    def column(entity: str, name: str) -> list:
        return [v for b in rows[entity] for v in b.column(name).to_pylist()]

    poses = np.array([v[0] for v in column(f"{p}/uav", "Transform3D:translation")])
    assert poses.shape == (steps + 1, 3)
    assert column(f"{p}/uav", "step") == list(range(steps + 1))
    env = gym.make("UavStaticObstacles-v1", case="pillars", max_episode_steps=25)
    try:
        r = run_episode(env, make_policy("baseline", env, seed=0), 0, "pillars")
    finally:
        env.close()
    np.testing.assert_allclose(poses, r.path, atol=1e-5)  # the true path, as float32
    trail = column(f"{p}/trail", "LineStrips3D:strips")
    assert [len(t[0]) for t in trail] == list(range(1, steps + 2))
    clouds = column(f"{p}/cloud", "Points3D:positions")
    assert len(clouds) == steps + 1  # v1 senses at every decision
    assert sum(len(c) for c in clouds) > 1000
    maps = column(f"{p}/map", "Boxes3D:centers")
    assert column(f"{p}/map", "step") == [0, 10, 20, 25]
    final = np.array(maps[-1])
    assert len(final) > 100 and final[:, 2].min() > 0.1  # above the floor
    (pillars,) = column(f"{p}/obstacles/cylinders", "Cylinders3D:centers")
    assert len(pillars) == len(r.scenario["cylinders"])
    # Every occupied cell lies within a few cells of a pillar's surface.
    gaps = [min(abs(np.hypot(*(c[:2] - np.array(cyl[0][:2]))) - cyl[1])
                for cyl in r.scenario["cylinders"]) for c in final]  # fmt: skip
    assert max(gaps) < 3 * 0.2


def _episode(seed: int, success: bool) -> EpisodeResult:
    """A made-up episode's figures (no flight): the table and summary read nothing else."""
    return EpisodeResult(
        label=f"seed {seed}", seed=seed, success=success, time_s=10.0 if success else math.nan,
        path_m=12.0, shortest_m=11.0, ratio=12.0 / 11.0 if success else math.nan,
        min_zone_m=2.0, min_separation_m=math.inf, in_zone_s=0.0, collision=False,
        max_tilt_deg=5.0, policy_ms=0.1, steps=100, end="success" if success else "time limit",
        scenario={"target": [10.0, 0.0, 2.0], "zones": []}, path=np.zeros((101, 3)),
    )  # fmt: skip


def test_a_case_given_twice_is_refused(capsys):
    """Flown once and counted twice, it would read 'success 100% of 2'."""
    with pytest.raises(SystemExit) as exit_info:
        main(["--cases", "1.2", "1.3", "1.2"])
    assert exit_info.value.code == 2
    assert "--cases: '1.2' given twice; give each case once" in capsys.readouterr().err
    with pytest.raises(ValueError, match=r"case '1\.2' given twice: each case is flown once"):
        evaluate("UavRestrictedArea-v1", "baseline", ["1.2", "1.2"])


@pytest.mark.parametrize("seeds", [-3, 2.5, True, "3"])
def test_the_api_refuses_a_seed_count_that_is_no_count(seeds):
    with pytest.raises(ValueError, match=rf"seeds must be a non-negative int \(a number of "
                       rf"layouts\), got {re.escape(repr(seeds))}"):  # fmt: skip
        evaluate("UavRestrictedArea-v1", "baseline", seeds=seeds)


def test_the_success_rate_reads_100_only_if_every_episode_succeeded(monkeypatch, capsys):
    """199 of 200: '99.5%', not the '100%' that '{:.0%}' rounds it to."""
    results = [_episode(s, s != 7) for s in range(200)]
    monkeypatch.setattr(evaluate_module, "evaluate", lambda *a, **k: results)
    assert main(["--seeds", "200"]) == 0
    out = capsys.readouterr().out
    assert "\nsuccess 99.5% of 200, intrusions 0" in out and "failed: seed 7 (seed 7)" in out
    monkeypatch.setattr(evaluate_module, "evaluate", lambda *a, **k: results[8:10])
    assert main(["--seeds", "2"]) == 0
    assert "\nsuccess 100% of 2, " in capsys.readouterr().out


def test_the_json_records_the_env_kwargs_the_episodes_flew_in(tmp_path, monkeypatch):
    """A saved model flies its card's env_kwargs with the given ones on top: the JSON keeps
    the given ones as ``env_kwargs`` and what was flown as ``flown_env_kwargs``."""
    model = tmp_path / "ppo.zip"
    with zipfile.ZipFile(model, "w") as zf:
        zf.writestr("data", "{}")
    card = {"observation": "learning", "action_mode": "velocity", "max_episode_steps": 20}
    (tmp_path / "ppo.json").write_text(json.dumps({"env_kwargs": card}))
    calls = []

    def fake(*args, **kwargs):
        calls.append(kwargs)
        return [_episode(0, True)]

    monkeypatch.setattr(evaluate_module, "evaluate", fake)
    out = tmp_path / "r.json"
    given = ["--set", "env_kwargs.max_episode_steps=30", "--json", str(out)]
    assert main(["--policy", f"sb3:{model}", "--seeds", "1", *given]) == 0
    doc = json.loads(out.read_text())
    assert doc["env_kwargs"] == {"max_episode_steps": 30}
    assert doc["flown_env_kwargs"] == {**card, "max_episode_steps": 30}
    assert calls[-1]["max_episode_steps"] == 30 and "observation" not in calls[-1]
    # Without a card the episodes fly what was given; under Ray a model's card is read where
    # the episodes run, so what they flew is not known here.
    assert main(["--seeds", "1", *given]) == 0
    doc = json.loads(out.read_text())
    assert doc["env_kwargs"] == doc["flown_env_kwargs"] == {"max_episode_steps": 30}
    assert main(["--policy", f"sb3:{model}", "--seeds", "1", "--backend", "ray", *given]) == 0
    doc = json.loads(out.read_text())
    assert doc["env_kwargs"] == {"max_episode_steps": 30} and doc["flown_env_kwargs"] is None
