"""The learning curve reads the training run's Monitor files and evaluations."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from bad_input import usage_error

from experiments.learning_curve import eval_curve, main, training_curve


def _monitor(path, t_start, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = ["#" + json.dumps({"t_start": t_start, "env_id": "X"}), "r,l,t,is_success"]
    lines += [f"{r},{length},{t},{ok}" for r, length, t, ok in rows]
    path.write_text("\n".join(lines) + "\n")


def test_workers_are_merged_in_the_order_episodes_ended(tmp_path):
    # Worker 0 ends episodes at 1 s and 3 s, worker 1 at 2 s and 4 s (wall clock).
    _monitor(tmp_path / "monitor/0.monitor.csv", 100.0, [(-10, 10, 1.0, False), (5, 30, 3.0, True)])
    _monitor(tmp_path / "monitor/1.monitor.csv", 100.5, [(-8, 20, 1.5, False), (7, 40, 3.5, True)])
    curve = training_curve(tmp_path, window=2)
    np.testing.assert_array_equal(curve.steps, [30, 60, 100])  # lengths 10, 20, 30, 40
    np.testing.assert_allclose(curve.success, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(curve.returns, [-9.0, -1.5, 6.0])


def test_the_files_sb3s_monitor_writes_are_read(tmp_path):
    """SB3's own writer (what ``Monitor`` logs through): its header, columns and booleans."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.monitor import ResultsWriter

    episodes = {0: [(-10.0, 10, 1.0, False), (5.0, 30, 3.0, True)],
                1: [(-8.0, 20, 1.5, False), (7.0, 40, 3.5, True)]}  # fmt: skip
    for rank, rows in episodes.items():
        writer = ResultsWriter(str(tmp_path / "monitor" / f"{rank}.monitor.csv"),
                               header={"t_start": 100.0 + 0.5 * rank, "env_id": "X"},
                               extra_keys=("is_success",))  # fmt: skip
        for r, length, t, ok in rows:
            writer.write_row({"r": r, "l": length, "t": t, "is_success": ok})
        writer.close()
    curve = training_curve(tmp_path, window=1)
    np.testing.assert_array_equal(curve.steps, [10, 30, 60, 100])  # ended at 1, 2, 3, 4 s
    np.testing.assert_allclose(curve.success, [0.0, 0.0, 1.0, 1.0])
    np.testing.assert_allclose(curve.returns, [-10.0, -8.0, 5.0, 7.0])


def test_evaluations_and_the_command_line(tmp_path, capsys):
    _monitor(tmp_path / "monitor/0.monitor.csv", 0.0, [(1, 5, 1.0, True)] * 3)
    (tmp_path / "eval").mkdir()
    np.savez(tmp_path / "eval/evaluations.npz", timesteps=np.array([10, 20]),
             results=np.array([[1.0, 3.0], [5.0, 7.0]]),
             successes=np.array([[0.0, 1.0], [1.0, 1.0]]))  # fmt: skip
    curve = eval_curve(tmp_path)
    assert curve is not None
    np.testing.assert_allclose(curve.success, [0.5, 1.0])
    np.testing.assert_allclose(curve.returns, [2.0, 6.0])
    pytest.importorskip("matplotlib")
    assert main([str(tmp_path), "--window", "2", "--plot", str(tmp_path / "c.png")]) == 0
    assert (tmp_path / "c.png").stat().st_size > 0
    assert "deterministic evaluations" in capsys.readouterr().out


def test_a_directory_without_monitor_files_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main([str(tmp_path)])
    assert "no monitor files" in capsys.readouterr().err


def test_two_runs_share_one_figure(tmp_path, capsys, monkeypatch):
    """PPO and SAC on one env: each run's table is printed under its algorithm, and the one
    figure holds both (one line per run and curve)."""
    for algo, ok in (("ppo", True), ("sac", False)):
        run = tmp_path / algo
        _monitor(run / "monitor/0.monitor.csv", 0.0, [(1, 5, 1.0, ok)] * 4)
        (run / "train.json").write_text(json.dumps({"algo": algo, "env": "E-v0"}))
    pytest.importorskip("matplotlib")
    import experiments.learning_curve as lc

    panels = []

    def keep(fig, path):
        panels.extend([line.get_label() for line in ax.get_lines()] for ax in fig.axes)
        return save(fig, path)

    save = lc.save
    monkeypatch.setattr(lc, "save", keep)
    out = tmp_path / "both.png"
    assert main([str(tmp_path / "ppo"), str(tmp_path / "sac"), "--window", "2",
                 "--plot", str(out)]) == 0  # fmt: skip
    text = capsys.readouterr().out
    ppo, sac = text.split("sac on E-v0")
    assert "ppo on E-v0" in ppo and "100%" in ppo and "100%" not in sac
    assert out.stat().st_size > 0
    assert panels[0] == ["ppo: training (mean of 2 episodes)", "sac: training (mean of 2 episodes)"]


def test_offsets_continue_a_run_where_another_stopped(tmp_path, capsys):
    """A fine-tuning run started from another's final model: --offsets shifts its steps."""
    for name, t0 in (("first", 0.0), ("second", 0.0)):
        _monitor(tmp_path / name / "monitor/0.monitor.csv", t0, [(1, 5, 1.0, True)] * 4)
    argv = [str(tmp_path / "first"), str(tmp_path / "second"), "--window", "2"]
    assert main([*argv, "--offsets", "0", "1000"]) == 0
    first, second = capsys.readouterr().out.split(str(tmp_path / "second"))
    assert "        10" in first and "      1010" in second and "      1020" in second
    assert "--offsets gives 1 offsets for 2 directories" in usage_error(
        main, [*argv, "--offsets", "5"], capsys
    )
    assert "--offsets must be env steps >= 0, got [0, -1]" in usage_error(
        main, [*argv, "--offsets", "0", "-1"], capsys
    )


def test_a_window_longer_than_the_run_is_reported_as_the_one_used(tmp_path, capsys, monkeypatch):
    """3 episodes and --window 100: the one point averages 3, and says so in print and plot."""
    _monitor(tmp_path / "monitor/0.monitor.csv", 0.0, [(1, 5, 1.0, True)] * 3)
    assert training_curve(tmp_path, window=100).window == 3
    assert training_curve(tmp_path, window=2).window == 2
    assert main([str(tmp_path), "--window", "100"]) == 0
    out = capsys.readouterr().out
    assert "training episodes, mean of 3:" in out and "mean of 100" not in out
    pytest.importorskip("matplotlib")
    import experiments.learning_curve as lc

    labels = []

    def keep(fig, path):
        labels.extend(line.get_label() for line in fig.axes[0].get_lines())
        return save(fig, path)

    save = lc.save
    monkeypatch.setattr(lc, "save", keep)
    assert main([str(tmp_path), "--window", "100", "--plot", str(tmp_path / "c.png")]) == 0
    assert labels == ["training (mean of 3 episodes)"]


@pytest.mark.parametrize(
    ("header", "columns", "rows", "message"),
    [
        ("#not json", "r,l,t", ["1,5,1.0"],
         r"0\.monitor\.csv' is not a Monitor file: its header is not JSON \(Expecting value"),
        ('#["t_start"]', "r,l,t", ["1,5,1.0"],
         r"0\.monitor\.csv' is not a Monitor file: its header holds no t_start time"),
        ('#{"t_start": 0}', "r,t,is_success", ["1,1.0,True"],
         r"0\.monitor\.csv' is not a Monitor file: no l column \(its columns are \['r', 't', "
         r"'is_success'\]; a Monitor file has r, l, t\)"),
        ('#{"t_start": 0}', "r,l,t", ["1,5,1.0", "2,five,2.0"],
         r"0\.monitor\.csv', line 4: expected numbers r, l \(an int\) and t, got r='2', "
         r"l='five', t='2\.0'"),
    ],
)  # fmt: skip
def test_a_malformed_monitor_file_is_named_with_what_is_wrong(
    tmp_path, capsys, header, columns, rows, message
):
    path = tmp_path / "monitor/0.monitor.csv"
    path.parent.mkdir(parents=True)
    path.write_text("\n".join([header, columns, *rows]) + "\n")
    with pytest.raises(ValueError, match=message):
        training_curve(tmp_path)
    assert re.search(message, usage_error(main, [str(tmp_path)], capsys))


def test_a_malformed_train_json_is_named_with_what_is_wrong(tmp_path, capsys):
    _monitor(tmp_path / "monitor/0.monitor.csv", 0.0, [(1, 5, 1.0, True)] * 3)
    record = tmp_path / "train.json"
    record.write_text('{"algo": "ppo",')
    err = usage_error(main, [str(tmp_path)], capsys)
    assert f"the run's record {str(record)!r} is not JSON: Expecting property name" in err
    record.write_text("[1, 2]")
    err = usage_error(main, [str(tmp_path)], capsys)
    assert f"the run's record {str(record)!r} must hold a mapping, got list" in err
