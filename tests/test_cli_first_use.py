"""Reviewed defects of the experiment commands: each bad input is refused up front, by name.

bc's --out in a missing directory, robustness' negative --masses, learning-curve's --plot and
a garbage evaluations file, the td3 learning recipe, demos' seed range and a failed write, a
render mode without a display, output paths only root's os.access would pass, evaluate's
--rerun over another output, and bc's --out over an existing model.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from bad_input import usage_error

from experiments import _args, robustness
from experiments import evaluate as evaluate_module
from experiments import frames as frames_module
from experiments import learning_curve as lc

ENV = "UavRestrictedArea-v1"
LINUX = sys.platform.startswith("linux")


def _learn():
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("minari")
    pytest.importorskip("h5py")


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    """Three baseline episodes cut at 2 s."""
    _learn()
    from experiments.demos import record_demos

    out = tmp_path_factory.mktemp("demos")
    record_demos(ENV, 3, out, env_kwargs={"max_episode_steps": 20})
    return out


def _bc_argv(demos, out, *extra):
    return ["--dataset", str(demos), "--env", ENV, "--epochs", "1", "--value-epochs", "0",
            "--batch-size", "64", "--out", str(out), *extra]  # fmt: skip


# 1. bc --out in a directory that does not exist yet


def test_bc_makes_the_directory_of_its_out(demos, tmp_path, capsys):
    from experiments.bc import main as bc_main

    out = tmp_path / "bc" / "deeper" / "bc_ppo.zip"
    assert bc_main(_bc_argv(demos, out)) == 0
    assert out.is_file() and out.with_suffix(".json").is_file()
    assert f"saved {out}," in capsys.readouterr().out


def test_bc_out_under_a_file_is_refused_before_the_fit(demos, tmp_path, capsys):
    from experiments.bc import main as bc_main

    (tmp_path / "afile").write_text("x")
    out = tmp_path / "afile" / "sub" / "m.zip"
    err = usage_error(bc_main, _bc_argv(demos, out), capsys)
    assert (f"--out {str(out)!r}: directory {str(out.parent)!r} lies under "
            f"{str(tmp_path / 'afile')!r}, a file") in err  # fmt: skip


# 2. robustness --masses with a negative first value


class _StopError(Exception):
    pass


@pytest.fixture
def masses_studied(monkeypatch):
    """The masses the robustness study is handed: filled in when it is called, which stops
    the command there."""
    seen: dict[str, list[float]] = {}

    def study(envs, points, seeds, workers, progress=None):
        seen["masses"] = sorted({p.mass_error for p in points})
        raise _StopError

    monkeypatch.setattr(robustness, "study", study)
    return seen


def _uav_nav_robustness(argv):
    from experiments.cli import main as cli_main

    return cli_main(["robustness", *argv])


@pytest.mark.parametrize(
    ("main", "option"),
    [(robustness.main, "--masses"), (robustness.main, "--mass"), (_uav_nav_robustness, "--masses")],
    ids=["robustness --masses", "robustness --mass", "uav-nav robustness --masses"],
)
def test_robustness_takes_a_negative_mass_list_after_the_option(main, option, masses_studied):
    with pytest.raises(_StopError):
        main([option, "-30,0,30", "--envs", ENV, "--seeds", "1", "--winds", "0"])
    assert masses_studied["masses"] == [-30.0, 0.0, 30.0]


def test_robustness_masses_without_a_value_is_still_refused(capsys):
    err = usage_error(robustness.main, ["--masses", "--seeds", "1"], capsys)
    assert "argument --masses: expected one argument" in err
    err = usage_error(robustness.main, ["--masses", "-60"], capsys)
    assert "argument --masses: expected numbers in [-50, 50] %, got '-60'" in err


# 3. learning-curve --plot: a supported suffix, and the path actually written


def _monitor(directory: Path) -> None:
    path = directory / "monitor" / "0.monitor.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = ["#" + json.dumps({"t_start": 0.0, "env_id": "X"}), "r,l,t,is_success"]
    rows += [f"1.0,5,{t}.0,True" for t in range(1, 4)]
    path.write_text("\n".join(rows) + "\n")


@pytest.mark.parametrize(
    ("name", "got"), [("curve.xyz", "the suffix '.xyz'"), ("curve", "no suffix")]
)
def test_learning_curve_plot_needs_a_figure_suffix_up_front(name, got, tmp_path, capsys):
    _monitor(tmp_path)
    plot = tmp_path / name
    err = usage_error(lc.main, [str(tmp_path), "--plot", str(plot)], capsys)
    assert f"--plot {str(plot)!r} must name a .png, .pdf or .svg file, got {got}" in err
    assert capsys.readouterr().out == ""  # nothing read or printed first
    assert not list(tmp_path.glob("curve*"))


def test_save_returns_the_path_it_wrote(tmp_path):
    from experiments._plotting import pyplot, save

    plt = pyplot()
    if plt is None:
        pytest.skip("matplotlib is not installed")
    fig, _ = plt.subplots()
    written = save(fig, tmp_path / "figure")
    assert written == tmp_path / "figure.png"
    assert written.is_file() and not (tmp_path / "figure").exists()


def test_learning_curve_writes_an_svg_and_says_where(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    _monitor(tmp_path)
    plot = tmp_path / "curve.svg"
    assert lc.main([str(tmp_path), "--window", "2", "--plot", str(plot)]) == 0
    assert plot.is_file() and plot.read_text().lstrip().startswith("<?xml")
    assert f"wrote {plot}\n" in capsys.readouterr().out


# 4. a garbage eval/evaluations.npz


def _bad_npz(path: Path, kind: str) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "text":
        path.write_text("not an archive\n")
        return "not an npz archive"
    if kind == "no-timesteps":
        np.savez(path, results=np.zeros((2, 3)))
        return "no timesteps array"
    if kind == "one-array":
        with path.open("wb") as fh:
            np.save(fh, np.zeros(3))
        return "it holds one array, not an npz archive"
    if kind == "shapes":
        np.savez(path, timesteps=np.arange(3), results=np.zeros((2, 3)))
        return "expected timesteps of shape (N,) and results of shape (N, episodes), got (3,)"
    np.savez(path, timesteps=np.arange(2), results=np.array([[{}], [{}]], dtype=object))
    return "its results array holds Python objects, not numbers"


@pytest.mark.parametrize("kind", ["text", "no-timesteps", "one-array", "shapes", "objects"])
def test_a_garbage_evaluations_file_is_named(kind, tmp_path, capsys):
    _monitor(tmp_path)
    path = tmp_path / "eval" / "evaluations.npz"
    detail = _bad_npz(path, kind)
    with pytest.raises(ValueError) as err:
        lc.eval_curve(tmp_path)
    assert str(err.value).startswith(f"{str(path)!r} is not EvalCallback's evaluations: ")
    assert detail in str(err.value)
    message = usage_error(lc.main, [str(tmp_path)], capsys)
    assert f"{str(path)!r} is not EvalCallback's evaluations: " in message
    assert "Traceback" not in message


# 5. the td3 learning recipe


def test_the_td3_learning_file_is_sac_learnings_env_and_network():
    pytest.importorskip("stable_baselines3")
    from experiments.demos import learner_env_kwargs
    from experiments.train import HYPERPARAMS, load_recipe

    td3 = yaml.safe_load((HYPERPARAMS / "td3_learning.yml").read_text())
    sac = yaml.safe_load((HYPERPARAMS / "sac_learning.yml").read_text())
    assert sorted(td3) == sorted(sac)
    for env_id in td3:
        recipe = load_recipe(env_id, "td3", HYPERPARAMS / "td3_learning.yml")
        assert recipe.env_kwargs == sac[env_id]["env_kwargs"]
        assert recipe.policy_kwargs == {"net_arch": [128, 128]}
        assert learner_env_kwargs(env_id, "td3") == sac[env_id]["env_kwargs"]


def test_bc_clones_with_td3_by_its_learning_file(demos, tmp_path, capsys):
    from stable_baselines3 import TD3

    from experiments.bc import main as bc_main

    out = tmp_path / "td3.zip"
    assert bc_main(_bc_argv(demos, out, "--algo", "td3")) == 0
    assert "mse loss" in capsys.readouterr().out
    card = json.loads(out.with_suffix(".json").read_text())
    assert card["algo"] == "td3" and card["behaviour_cloning"]["loss"] == "mse"
    model = TD3.load(out, device="cpu")
    for a, b in zip(model.policy.actor.parameters(), model.policy.actor_target.parameters(),
                    strict=True):  # fmt: skip
        assert np.array_equal(a.detach().numpy(), b.detach().numpy())


# 6. demos' seed range, a failed write, and bc on a dataset without episodes


def test_demos_refuses_a_seed_start_beyond_int64_up_front(tmp_path, capsys):
    _learn()
    from experiments.demos import main as demos_main

    out = tmp_path / "out"
    err = usage_error(demos_main, ["--env", ENV, "--episodes", "1", "--seed-start",
                                   "99999999999999999999", "--out", str(out)], capsys)  # fmt: skip
    assert (
        "--seed-start must be an int in [0, 9223372036854775807] (seed S is flown, and "
        "Minari stores each seed as an int64), got 99999999999999999999"
    ) in err
    err = usage_error(
        demos_main,
        [
            "--env",
            ENV,
            "--episodes",
            "2",
            "--successes-only",
            "--seed-start",
            str(2**63 - 10),
            "--out",
            str(out),
        ],
        capsys,
    )
    assert (
        "--seed-start must be an int in [0, 9223372036854775794] (seeds S to S + 13 may be flown"
    ) in err
    assert not out.exists()


def test_record_demos_bounds_its_last_seed():
    _learn()
    from experiments.demos import record_demos

    allowed = r"seed_start must be an int in \[0, 9223372036854775806\], got 9223372036854775807"
    with pytest.raises(ValueError, match=allowed):
        record_demos(ENV, 2, Path("unused"), seed_start=2**63 - 1)


def test_a_failed_write_leaves_no_dataset_behind(tmp_path, monkeypatch):
    _learn()
    import minari

    from experiments.demos import default_dataset_id, load_demos, record_demos

    real = minari.create_dataset_from_buffers

    def fails(*args, **kwargs):
        real(*args, **kwargs)  # the dataset's folder is written, then the write fails
        raise OSError("No space left on device")

    out = tmp_path / "out"
    monkeypatch.setattr(minari, "create_dataset_from_buffers", fails)
    with pytest.raises(OSError, match="No space left"):
        record_demos(ENV, 1, out, env_kwargs={"max_episode_steps": 5})
    assert not out.exists()  # everything the write made is gone
    monkeypatch.setattr(minari, "create_dataset_from_buffers", real)
    record = record_demos(ENV, 1, out, env_kwargs={"max_episode_steps": 5})
    assert record.path == out / default_dataset_id(ENV)
    assert load_demos(out).total_episodes == 1


def test_a_failed_write_keeps_what_was_there(tmp_path, monkeypatch):
    _learn()
    import minari

    from experiments.demos import default_dataset_id, record_demos

    out = tmp_path / "out"
    (out / "uav-nav").mkdir(parents=True)
    (out / "uav-nav" / "other.txt").write_text("keep")

    def fails(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(minari, "create_dataset_from_buffers", fails)
    with pytest.raises(RuntimeError, match="boom"):
        record_demos(ENV, 1, out, env_kwargs={"max_episode_steps": 5})
    assert (out / "uav-nav" / "other.txt").read_text() == "keep"
    assert not (out / default_dataset_id(ENV)).exists()


def test_bc_refuses_a_dataset_without_episodes(tmp_path, capsys):
    _learn()
    import gymnasium as gym
    import minari

    from experiments.bc import main as bc_main
    from experiments.demos import datasets_root, default_dataset_id, learner_env_kwargs

    env = gym.make(ENV, **learner_env_kwargs(ENV))
    try:
        with datasets_root(tmp_path / "empty"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            minari.create_dataset_from_buffers(
                default_dataset_id(ENV), [], env=env.spec, observation_space=env.observation_space,
                action_space=env.action_space, algorithm_name="x", author="x",
                author_email="x@example.org", code_permalink="x",
            )  # fmt: skip
    finally:
        env.close()
    source = str(tmp_path / "empty")
    out = tmp_path / "m.zip"
    err = usage_error(bc_main, ["--dataset", source, "--env", ENV, "--out", str(out)], capsys)
    assert (f"the dataset at {source!r} (uav-nav/{ENV}/baseline-v0) holds no episodes: "
            "record it again with uav-nav demos") in err  # fmt: skip
    assert not out.exists()


# 7. render_mode="human" without a display


@pytest.mark.skipif(not LINUX, reason="a display is looked for on Linux only")
def test_demos_names_a_missing_display(tmp_path, capsys, monkeypatch):
    _learn()
    from experiments.demos import main as demos_main

    monkeypatch.delenv("DISPLAY", raising=False)
    out = tmp_path / "out"
    err = usage_error(demos_main, ["--env", ENV, "--episodes", "1", "--out", str(out), "--set",
                                   "env_kwargs.render_mode=human"], capsys)  # fmt: skip
    assert (
        f"error: {ENV}: render_mode='human' opens PyBullet's window: no display: DISPLAY is not set"
    ) in err
    assert "Traceback" not in err and not out.exists()


def test_evaluate_names_a_runtime_error_of_its_runs(capsys, monkeypatch):
    def sweep(*args, **kwargs):
        raise RuntimeError("render_mode='human' opens PyBullet's window: no display")

    monkeypatch.setattr(evaluate_module, "sweep", sweep)
    err = usage_error(evaluate_module.main, ["--seeds", "1"], capsys)
    assert "error: render_mode='human' opens PyBullet's window: no display" in err


# 8. output paths os.access passes but no write would (root, /proc, /sys)


def _parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(prog="p")


def _refused(check, *args, capsys) -> str:
    with pytest.raises(SystemExit) as exit_:
        check(_parser(), *args)
    assert exit_.value.code == 2
    return capsys.readouterr().err


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")
def test_a_file_in_proc_is_refused_up_front(capsys):
    err = _refused(_args.check_output_file, "--json", Path("/proc/audit.json"), capsys=capsys)
    assert "p: error: --json '/proc/audit.json': " in err
    if os.geteuid() == 0:
        assert ("cannot create a file in directory '/proc' (No such file or directory)"
                in err)  # fmt: skip


@pytest.mark.skipif(not os.path.isdir("/sys/kernel"), reason="needs /sys")
def test_a_file_or_directory_in_sys_is_refused_up_front(capsys):
    err = _refused(_args.check_output_file, "--csv", Path("/sys/a.csv"), capsys=capsys)
    assert "p: error: --csv '/sys/a.csv': " in err
    err = _refused(_args.check_output_dir, "--plots", Path("/sys/x/y"), capsys=capsys)
    assert "p: error: --plots '/sys/x/y': " in err and "'/sys'" in err


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")
@pytest.mark.parametrize(
    ("main", "argv", "message"),
    [
        (evaluate_module.main, ["--seeds", "1", "--json", "/proc/audit.json"],
         "--json '/proc/audit.json': "),
        (frames_module.main, ["--out", "/proc/x"], "--out '/proc/x': "),
        (lc.main, ["@run", "--plot", "/proc/lc.png"], "--plot '/proc/lc.png': "),
    ],
)  # fmt: skip
def test_the_commands_refuse_proc_before_any_work(main, argv, message, tmp_path, capsys,
                                                   monkeypatch):  # fmt: skip
    _monitor(tmp_path)
    monkeypatch.setattr(evaluate_module, "evaluate", lambda *a, **k: pytest.fail("it flew"))
    monkeypatch.setattr(frames_module, "render_views", lambda *a, **k: pytest.fail("it flew"))
    argv = [str(tmp_path) if a == "@run" else a for a in argv]
    err = usage_error(main, argv, capsys)
    assert message in err and "'/proc'" in err


def test_the_probes_leave_nothing_behind_and_truncate_nothing(tmp_path):
    new, old = tmp_path / "new.json", tmp_path / "old.json"
    old.write_text("keep")
    before = old.stat().st_mtime_ns
    for path in (new, old):
        _args.check_output_file(_parser(), "--json", path)
    _args.check_output_dir(_parser(), "--plots", tmp_path / "plots" / "deeper")
    _args.check_output_dir(_parser(), "--plots", tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.json"]
    assert old.read_text() == "keep" and old.stat().st_mtime_ns == before


# 9. evaluate --rerun naming --json's or --csv's file


@pytest.mark.parametrize("other", ["--json", "--csv"])
def test_evaluate_refuses_rerun_over_another_output(other, tmp_path, capsys, monkeypatch):
    """The same file by another name (relative here, absolute there)."""
    monkeypatch.setattr(evaluate_module, "evaluate", lambda *a, **k: pytest.fail("it flew"))
    monkeypatch.chdir(tmp_path)
    argv = ["--seeds", "1", other, str(tmp_path / "out.rrd"), "--rerun", "out.rrd"]
    err = usage_error(evaluate_module.main, argv, capsys)
    assert f"{other} and --rerun name the same file 'out.rrd': give each its own file" in err


# 10. bc --out over an existing model or card


@pytest.mark.parametrize("existing", ["model", "card", "both"])
def test_bc_refuses_an_existing_out(existing, demos, tmp_path, capsys):
    from experiments.bc import behaviour_clone
    from experiments.bc import main as bc_main

    out, card = tmp_path / "m.zip", tmp_path / "m.json"
    if existing in ("model", "both"):
        out.write_text("old model")
    if existing in ("card", "both"):
        card.write_text("old card")
    what = {
        "model": "the model exists already: give a new name, or remove it first",
        "card": f"its card {str(card)!r} exists already: give a new name, or remove it first",
        "both": f"the model and its card {str(card)!r} exist already: give a new name, or "
        "remove them first",
    }[existing]
    err = usage_error(bc_main, _bc_argv(demos, out), capsys)
    assert f"--out {str(out)!r}: {what}" in err
    with pytest.raises(ValueError, match="exist"):
        behaviour_clone(demos, ENV, out, epochs=1)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        {"model": ["m.zip"], "card": ["m.json"], "both": ["m.json", "m.zip"]}[existing]
    )
    assert all(p.read_text().startswith("old") for p in tmp_path.iterdir())
