"""The evaluator: figures, files and plots, and one interface for every kind of policy."""

from __future__ import annotations

import csv
import json
import math

import gymnasium as gym
import numpy as np
import pytest

from experiments.evaluate import main, make_policy, run_episode, shortest_safe_path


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
        (["--cases", "9.9"], "unknown case '9.9' for UavRestrictedArea-v0"),
        (["--seeds", "0"], "positive"),
        (["--policy", "magic", "--cases", "1.2"], "unknown policy 'magic'"),
        (["--policy", "sb3:/no/such/model.zip", "--cases", "1.2"], "no saved model"),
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
    assert sorted(p.name for p in plots.iterdir()) == ["cases_4_1_3d.png", "cases_4_1_xy.png"]
    import gymnasium as gym

    from experiments.evaluate import make_policy, run_episode

    env = gym.make("UavDynamicObstacle-v0", case="4.1")
    try:
        r = run_episode(env, make_policy("baseline", env, 0), 0, "4.1")
    finally:
        env.close()
    assert r.obstacles.shape == (r.steps + 1, 1, 3)
    np.testing.assert_allclose(r.obstacles[0, 0], (-6.0, 0.0, 2.0), atol=1e-6)
    gaps = np.linalg.norm(r.obstacles[:, 0] - r.path, axis=1)
    assert gaps.min() == pytest.approx(r.min_separation_m, abs=1e-9)
    assert "obstacles" not in r.row()
