"""Sweeps: grid expansion, the same figures on every backend, resuming a killed sweep."""

from __future__ import annotations

import json
import math
import secrets
import shutil
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from experiments.episodes import summary
from experiments.sweep import (
    TIMING_FIELDS,
    ResultsFile,
    Run,
    SweepError,
    execute_run,
    format_summary,
    group_summary,
    main,
    runs_from_spec,
    sweep,
)

ENV = "UavRestrictedArea-v0"
SMALL = {"env": ENV, "seeds": 3, "grid": {"policy": ["baseline", "random"]}}
"""Six short episodes: the baseline reaches its targets, the random policy falls."""


def _figures(record):
    """A record's result without the wall-clock fields (those measure the machine)."""
    return {k: v for k, v in record["result"].items() if k not in TIMING_FIELDS}


def _same(a, b):
    """Equal figures, NaN equal to NaN."""
    assert a.keys() == b.keys()
    for k in a:
        x, y = a[k], b[k]
        nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
        assert nan or x == y, (k, x, y)


def test_a_grid_expands_in_order_over_seeds():
    spec = {
        "env": "UavStaticObstacles-v0", "seeds": [4, 7], "env_kwargs": {"sensor_every": 3},
        "grid": {"env_kwargs.density": ["sparse", "dense"], "policy_kwargs.step": [0.5, 1.0]},
        "runs": [{}, {"env_kwargs": {"sensor_every": 1}}],
    }  # fmt: skip
    runs = runs_from_spec(spec)
    assert len(runs) == 2 * 2 * 2 + 2 * 2 * 2  # the base's grid, then the variant's
    first = runs[0]
    assert first.env_kwargs == {"sensor_every": 3, "density": "sparse"}
    assert first.policy_kwargs == {"step": 0.5} and first.seed == 4
    assert [r.seed for r in runs[:2]] == [4, 7]
    assert runs[8].env_kwargs == {"sensor_every": 1, "density": "sparse"}
    assert len({r.key for r in runs}) == len(runs)
    # The key is the run's identity: the same fields give the same key in any order.
    again = Run(env="UavStaticObstacles-v0", seed=4, policy_kwargs={"step": 0.5},
                env_kwargs={"density": "sparse", "sensor_every": 3})  # fmt: skip
    assert again.key == first.key and Run.from_dict(first.to_dict()) == first
    assert first.params()["density"] == "sparse" and first.params()["step"] == 0.5


def test_the_example_static_study_file_is_the_static_study():
    """The example file and ``uav-nav static-study --seeds 10`` fly the same runs (same keys),
    so either fills the other's results file."""
    from experiments.static_study import RESOLUTIONS, STEPS, cell_runs
    from experiments.sweep import load_sweep

    file_runs = load_sweep(Path("experiments/sweeps/static_study.yml"))
    study = [
        r
        for d in ("sparse", "medium", "dense")
        for step in STEPS
        for res in RESOLUTIONS
        for r in cell_runs(step, res, d, range(10))
    ]
    assert len(file_runs) == 270 and {r.key for r in file_runs} == {r.key for r in study}


@pytest.mark.parametrize("name", ["baseline_vs_random.yml", "ppo_seeds.yml"])
def test_the_example_files_parse(name):
    from experiments.sweep import load_sweep

    assert load_sweep(Path("experiments/sweeps") / name)


def test_cases_make_one_run_each():
    runs = runs_from_spec({"env": ENV, "cases": ["1.1", "1.4"]})
    assert [(r.case, r.seed) for r in runs] == [("1.1", 0), ("1.4", 0)]
    # As in uav-nav evaluate, seed_start is each case's seed (case 1.1's tie-break).
    runs = runs_from_spec({"env": ENV, "cases": ["1.1", "1.4"], "seed_start": 3})
    assert [(r.case, r.seed) for r in runs] == [("1.1", 3), ("1.4", 3)]


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"env": "Nope-v0"}, "unknown env 'Nope-v0'"),
        ({"env": ENV, "sedes": 3}, "unknown sweep keys ['sedes']"),
        ({"env": ENV, "grid": {"density": ["a"]}}, "grid axis 'density' must be"),
        ({"env": ENV, "grid": {"env_kwargs.x": 3}}, "must be a non-empty list"),
        ({"env": ENV, "cases": ["9.9"]}, "unknown case '9.9'"),
        ({"env": ENV, "seeds": 0}, "'seeds' must be a positive count"),
        ({"env": ENV, "seeds": 2, "cases": ["1.1"]}, "either 'seeds' or 'cases'"),
        ({"env": ENV, "policy": "greedy"}, "unknown policy 'greedy'"),
        ({"env": ENV, "env_kwargs": {"x": {1, 2}}}, "plain YAML/JSON values"),
        ({"env": ENV, "kind": "train", "train": {"lr": 1}}, "unknown train settings ['lr']"),
        (
            {"env": ENV, "kind": "train", "grid": {"policy": ["baseline", "random"]}},
            "a training run takes no policy",
        ),
        (
            {"env": ENV, "kind": "train", "policy_kwargs": {"step": 0.5}},
            "a training run takes no policy_kwargs",
        ),
        ({"env": ENV, "kind": "train", "cases": ["1.1"]}, "a training run takes no case"),
        ({"env": ENV, "seeds": [3, 5, 3]}, "the same run twice"),
        ({"env": ENV, "seeds": 1, "grid": {"env": [ENV, ENV]}}, "the same run twice"),
        ({"seeds": 2}, "needs an 'env'"),
        ({"env": ENV, "seeds": 2, "seed_start": -1}, "'seed_start' must be a non-negative int"),
        ({"env": ENV, "seeds": 2, "seed_start": "9000"}, "'seed_start' must be a non-negative"),
        ({"env": ENV, "seeds": 2, "seed_start": True}, "'seed_start' must be a non-negative"),
        ({"env": ENV, "seeds": [1, 2], "seed_start": 3}, "not to a list of seeds"),
    ],
)
def test_malformed_sweeps_name_the_bad_value(spec, message):
    with pytest.raises(SweepError, match=message.replace("[", r"\[").replace("]", r"\]")):
        runs_from_spec(spec)


def test_a_bad_kwarg_names_the_run():
    runs = runs_from_spec({"env": ENV, "env_kwargs": {"max_offset": -1.0}})
    with pytest.raises(SweepError, match=r"run .*max_offset.* failed: max_offset"):
        sweep(runs)


def test_workers_give_the_same_figures_as_one_process(tmp_path):
    runs = runs_from_spec(SMALL)
    one = sweep(runs, keep_episodes=True)
    two = sweep(runs, workers=2, out=tmp_path / "two.jsonl")
    for a, b in zip(one, two, strict=True):
        assert a.record["key"] == b.record["key"]
        _same(_figures(a.record), _figures(b.record))
    baseline = [o.record["result"] for o in one if o.record["run"]["policy"] == "baseline"]
    assert all(r["success"] and r["min_zone_m"] > 0 for r in baseline)
    lines = (tmp_path / "two.jsonl").read_text().splitlines()
    assert len(lines) == len(runs) and {json.loads(x)["key"] for x in lines} == {
        r.key for r in runs
    }
    rows = group_summary([o.record for o in one], ["policy"])
    assert [(r["policy"], r["runs"], r["success"]) for r in rows] == [
        ("baseline", 3, 1.0), ("random", 3, 0.0)
    ]  # fmt: skip
    assert rows[0]["failures"] == "-" and rows[1]["failures"] == "collision 3"
    for row in rows:  # the evaluator's summary of the same episodes counts them alike
        s = summary([o.episode for o in one if o.record["run"]["policy"] == row["policy"]])
        assert (row["success"], row["collisions"], row["intrusions"]) == (
            s["success_rate"], s["collisions"], s["intrusions"]
        )  # fmt: skip
    assert "baseline" in format_summary(rows)
    with pytest.raises(SweepError, match="cannot group by 'colour'"):
        group_summary([o.record for o in one], ["colour"])


@pytest.fixture
def ray_cluster(monkeypatch, tmp_path):
    """A local Ray instance with 2 CPUs, started as a cluster head; its address in RAY_ADDRESS.

    Ray 2.61 and newer refuse to start a head without an authentication token. As Ray documents
    for a cluster started with ``ray start``, the token is made before the head starts and
    every process of the cluster (here the head and this test's driver) reads it from
    ``RAY_AUTH_TOKEN_PATH``, with ``RAY_AUTH_MODE=token``. Nothing is read from or written to
    the home directory, so a new machine behaves like any other.
    """
    pytest.importorskip("ray")
    ray_cli = Path(sys.executable).with_name("ray")
    if not ray_cli.exists():
        ray_cli = Path(shutil.which("ray") or "ray")
    token = tmp_path / "ray_auth_token"
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    monkeypatch.setenv("RAY_AUTH_MODE", "token")
    monkeypatch.setenv("RAY_AUTH_TOKEN_PATH", str(token))
    monkeypatch.delenv("RAY_AUTH_TOKEN", raising=False)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [str(ray_cli), "start", "--head", "--num-cpus=2", f"--port={port}",
           "--node-ip-address=127.0.0.1", "--include-dashboard=false",
           "--disable-usage-stats"]  # fmt: skip
    started = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert started.returncode == 0, f"ray start failed:\n{started.stdout}\n{started.stderr}"
    monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{port}")
    try:
        yield f"127.0.0.1:{port}"
    finally:
        subprocess.run([str(ray_cli), "stop", "--force"], capture_output=True, timeout=120)


def test_ray_gives_the_same_figures_as_local_workers(tmp_path, ray_cluster):
    runs = runs_from_spec(SMALL)
    local = sweep(runs, workers=2)
    on_ray = sweep(runs, backend="ray", out=tmp_path / "ray.jsonl")  # address from RAY_ADDRESS
    for a, b in zip(local, on_ray, strict=True):
        assert a.record["key"] == b.record["key"]
        _same(_figures(a.record), _figures(b.record))
    assert len((tmp_path / "ray.jsonl").read_text().splitlines()) == len(runs)
    # A bad run fails on the cluster with the same message as here.
    bad = runs_from_spec({"env": ENV, "env_kwargs": {"max_offset": -1.0}})
    with pytest.raises(SweepError, match=r"run .*max_offset.* failed: max_offset"):
        sweep(bad, backend="ray")


KILL_AT = 3
"""The killed sweep's command line stores this many records, then dies writing the next."""

_KILLED_SWEEP = """
import json, os, signal, sys
from experiments.sweep import ResultsFile, main

write = ResultsFile.append
stored = 0

def append(self, record):
    # The kill lands in the middle of a write: half the record's line reaches the file.
    global stored
    if stored == {kill_at}:
        line = json.dumps(record, sort_keys=True, allow_nan=True) + "\\n"
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(line[: len(line) // 2])
        os.kill(os.getpid(), signal.SIGKILL)
    write(self, record)
    stored += 1

ResultsFile.append = append
main(sys.argv[1:])
"""


def test_a_killed_sweep_finishes_only_the_missing_runs(tmp_path):
    spec = {"env": ENV, "seeds": 8}
    path = tmp_path / "spec.yml"
    path.write_text(json.dumps(spec))
    out = tmp_path / "out.jsonl"
    code = _KILLED_SWEEP.format(kill_at=KILL_AT)
    argv = [sys.executable, "-c", code, str(path), "--out", str(out), "--no-progress"]
    killed = subprocess.run(argv, capture_output=True, text=True, timeout=600)  # a hang guard
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    text = out.read_text()
    assert not text.endswith("\n")  # the last record is cut short
    kept = [json.loads(x)["key"] for x in text.splitlines()[:KILL_AT]]
    assert len(text.splitlines()) == KILL_AT + 1
    ran = []
    runs = runs_from_spec(spec)
    assert kept == [r.key for r in runs[:KILL_AT]]
    outcomes = sweep(runs, out=out, progress=lambda n, total, run, rec: ran.append(run.key))
    assert ran == [r.key for r in runs[KILL_AT:]]  # the cut record's run ran again
    lines = [json.loads(x) for x in out.read_text().splitlines()]
    assert [x["key"] for x in lines] == [r.key for r in runs]
    fresh = sweep(runs, workers=2)
    for a, b in zip(outcomes, fresh, strict=True):
        _same(_figures(a.record), _figures(b.record))
    # Started once more, there is nothing left to run.
    ran.clear()
    sweep(runs, out=out, progress=lambda n, total, run, rec: ran.append(run.key))
    assert ran == []


def test_a_foreign_file_is_refused(tmp_path):
    bad = tmp_path / "notes.jsonl"
    bad.write_text("hello\n")
    with pytest.raises(SweepError, match="not a sweep results file"):
        ResultsFile(bad).load()
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes, no newline at the end")  # not a record cut short
    with pytest.raises(SweepError, match="not a sweep results file"):
        ResultsFile(notes).load()
    assert notes.read_text() == "my notes, no newline at the end"  # left as it was
    with pytest.raises(SweepError, match="does not exist"):
        ResultsFile(tmp_path / "no" / "such.jsonl")


def test_the_command_line(tmp_path, capsys):
    out = tmp_path / "r.jsonl"
    argv = ["--env", ENV, "--seeds", "2", "--grid", "policy=[baseline,random]", "--out",
            str(out), "--group-by", "policy", "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "baseline" in text and "random" in text and "4 runs" in text
    with pytest.raises(SystemExit):
        main(["--env", ENV, "--workers", "0"])
    assert "--workers must be a positive count" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--env", ENV, "--set", "density=dense"])
    assert "use env_kwargs.NAME" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--env", ENV, "--backend", "ray", "--ray-runtime-env", "[1]"])
    assert "expected a JSON object" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--env", ENV, "--ray-address", "head:6379"])
    assert "need --backend ray" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--env", ENV, "--backend", "ray", "--workers", "2"])
    assert "--workers sets local processes" in capsys.readouterr().err


def test_cases_on_the_command_line_replace_the_files_seeds(tmp_path, capsys):
    spec = tmp_path / "spec.yml"
    spec.write_text(json.dumps({"env": ENV, "seeds": 3}))
    out = tmp_path / "r.jsonl"
    assert main([str(spec), "--cases", "1.1", "--out", str(out), "--no-progress"]) == 0
    records = [json.loads(x) for x in out.read_text().splitlines()]
    assert [r["run"]["case"] for r in records] == ["1.1"]


def test_seed_start_sweeps_later_seeds_without_a_file(tmp_path, capsys):
    out = tmp_path / "r.jsonl"
    argv = ["--env", ENV, "--seeds", "2", "--seed-start", "9000", "--out", str(out),
            "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    assert "2 runs" in capsys.readouterr().out
    records = [json.loads(x) for x in out.read_text().splitlines()]
    assert sorted(r["run"]["seed"] for r in records) == [9000, 9001]
    assert all(r["result"]["seed"] == r["run"]["seed"] for r in records)
    # A file's seed_start names the same runs: the file's sweep finds them all done.
    spec = tmp_path / "later.yml"
    spec.write_text(f"env: {ENV}\nseeds: 2\nseed_start: 9000\n")
    assert main([str(spec), "--out", str(out), "--no-progress"]) == 0
    assert len(out.read_text().splitlines()) == 2
    runs = runs_from_spec({"env": ENV, "seeds": 30, "seed_start": 9000})
    assert [r.seed for r in runs] == list(range(9000, 9030))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--seeds", "2", "--seed-start", "-1"], "--seed-start must be a non-negative int, got -1"),
        (["--seeds", "2", "--seed-start", "x"], "argument --seed-start: invalid int value: 'x'"),
    ],
)
def test_bad_seed_start_is_named(argv, message, capsys):
    with pytest.raises(SystemExit):
        main(["--env", ENV, *argv])
    assert message in capsys.readouterr().err


def test_a_training_sweep_trains_saves_and_evaluates(tmp_path):
    pytest.importorskip("stable_baselines3")
    config = tmp_path / "ppo.yml"
    config.write_text(
        f"{ENV}:\n  policy: MultiInputPolicy\n  n_steps: 64\n  batch_size: 64\n  n_epochs: 1\n"
        "  policy_kwargs:\n    net_arch: [32]\n"
    )
    train = {"algo": "ppo", "timesteps": 128, "config": str(config), "eval_seeds": 1}
    spec = {"env": ENV, "kind": "train", "seeds": 2, "train": train}
    runs = runs_from_spec(spec)
    parallel = sweep(runs, workers=2, out=tmp_path / "a.jsonl")
    here = sweep(runs[:1], out=tmp_path / "b.jsonl")
    import gymnasium as gym

    from experiments.episodes import make_policy, run_episode

    for run, outcome in zip(runs, parallel, strict=True):
        result = outcome.record["result"]
        model = Path(result["model"])
        assert model.is_file() and model.parent == tmp_path / "a.runs" / run.key
        assert result["timesteps"] == 128 and result["eval_episodes"] == 1
        # The figures are the saved model's own on the first evaluation layout (seed 10000),
        # flown here without the sweep or the evaluator's summary.
        env = gym.make(ENV)
        try:
            episode = run_episode(env, make_policy(f"sb3:{model}", env, 10_000), 10_000, "eval")
        finally:
            env.close()
        _same(
            {k: result[k] for k in ("success", "collisions", "intrusions", "time_s", "min_zone_m")},
            {"success": float(episode.success), "collisions": int(episode.collision),
             "intrusions": int(episode.min_zone_m < 0), "time_s": episode.time_s,
             "min_zone_m": episode.min_zone_m},
        )  # fmt: skip
    a, b = (_figures(o.record) for o in (parallel[0], here[0]))
    a.pop("model"), b.pop("model")
    _same(a, b)


def test_a_training_run_evaluates_in_the_env_it_was_trained_in(tmp_path, monkeypatch):
    """The model flies the env kwargs train.json records (the hyperparameter file's), with the
    run's own on top: a model of the learning observation is evaluated on it."""
    sb3 = pytest.importorskip("stable_baselines3")
    import gymnasium as gym

    import experiments.train
    from experiments.episodes import make_policy, run_episode

    trained_with = {"observation": "learning", "action_mode": "velocity"}

    def train(env_id, algo, timesteps, n_envs, seed, out, config=None, progress=True):
        # What experiments.train leaves behind: a saved model and its train.json.
        out.mkdir(parents=True, exist_ok=True)
        env = gym.make(env_id, **trained_with)
        try:
            model = sb3.PPO(
                "MultiInputPolicy", env, n_steps=32, batch_size=32, seed=seed, device="cpu"
            )
        finally:
            env.close()
        model.save(out / "ppo.zip")
        record = {"timesteps": 0, "wall_s": 1.0, "steps_per_s": 0.0, "env_kwargs": trained_with}
        (out / "train.json").write_text(json.dumps(record))
        return out / "ppo.zip"

    monkeypatch.setattr(experiments.train, "train", train)
    run = Run(env=ENV, kind="train", train={"eval_seeds": 1}, env_kwargs={"max_episode_steps": 10})
    (outcome,) = sweep([run], out=tmp_path / "t.jsonl")
    result = outcome.record["result"]
    env = gym.make(ENV, max_episode_steps=10, **trained_with)
    try:
        model = make_policy(f"sb3:{result['model']}", env, 10_000)
        here = run_episode(env, model, 10_000, "here")
    finally:
        env.close()
    assert result["eval_episodes"] == 1 and result["min_zone_m"] == here.min_zone_m
    assert result["success"] == float(here.success)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("- a\n- b\n", "must hold a mapping"),
        ("env: [\n", "malformed"),
        ("seeds: 1\nenv: UavRestrictedArea-v1\nseeds: 3\n", "found the key 'seeds' again"),
    ],
)
def test_a_bad_sweep_file_is_named(tmp_path, text, message):
    from experiments.sweep import load_sweep

    path = tmp_path / "bad.yml"
    path.write_text(text)
    with pytest.raises(SweepError, match=message):
        load_sweep(path)
    with pytest.raises(SweepError, match="no sweep file"):
        load_sweep(tmp_path / "missing.yml")


def test_the_local_backend_never_imports_ray():
    code = (
        "import sys\n"
        "from experiments.sweep import Run, sweep\n"
        "sweep([Run(env='UavRestrictedArea-v0', policy='random')], workers=1)\n"
        "assert 'ray' not in sys.modules, 'ray was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_a_ray_address_nothing_answers_at_is_refused_at_once():
    pytest.importorskip("ray")
    import socket

    from experiments.sweep.backends import _check_reachable

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    for address in (f"127.0.0.1:{port}", f"ray://127.0.0.1:{port}"):
        with pytest.raises(SweepError, match=r"no Ray cluster answers at"):
            _check_reachable(address)
    with pytest.raises(SweepError, match=r"is not host:port"):
        _check_reachable("head")
    with socket.socket() as server:  # one that does answer
        server.bind(("127.0.0.1", 0))
        server.listen()
        _check_reachable(f"127.0.0.1:{server.getsockname()[1]}")
    _check_reachable("auto")
    _check_reachable(None)


def test_what_the_file_sets_run_by_run_the_command_line_cannot_override(tmp_path, capsys):
    spec = tmp_path / "s.yml"
    spec.write_text(
        f"env: {ENV}\nseeds: 1\ngrid:\n  env_kwargs.sensor_every: [1, 2]\n"
        "runs:\n  - {}\n  - {seeds: 3}\n"
    )
    for argv, message in (
        (["--set", "env_kwargs.sensor_every=3"], "--set env_kwargs.sensor_every: the file's grid"),
        (["--seeds", "2"], "--seeds: the file's runs set seeds for a run"),
        (["--cases", "1.1"], "--cases: the file's runs set cases for a run"),
    ):
        with pytest.raises(SystemExit):
            main([str(spec), *argv])
        assert message in capsys.readouterr().err


def test_a_variant_takes_no_grid_and_a_base_mapping_may_be_empty():
    with pytest.raises(SweepError, match=r"unknown run keys \['grid'\]"):
        runs_from_spec({"env": ENV, "runs": [{"grid": {"env_kwargs.sensor_every": [1, 2]}}]})
    runs = runs_from_spec(
        {"env": ENV, "env_kwargs": None, "grid": {"env_kwargs.sensor_every": [1, 3]}}
    )
    assert [r.env_kwargs for r in runs] == [{"sensor_every": 1}, {"sensor_every": 3}]
    with pytest.raises(SweepError, match=r"'env_kwargs' must be a mapping, got 'abc'"):
        runs_from_spec({"env": ENV, "env_kwargs": "abc", "runs": [{}]})
    with pytest.raises(SweepError, match=r"policy 'random' takes no parameters \(policy_kwargs"):
        runs_from_spec({"env": ENV, "policy": "random", "policy_kwargs": {"step": 1.0}})
    with pytest.raises(SweepError, match=r"case names are strings: quote them"):
        runs_from_spec({"env": ENV, "cases": [1.1]})


def test_group_by_needs_the_parameter_in_every_run(tmp_path, capsys):
    spec = tmp_path / "p.yml"
    spec.write_text(f"env: {ENV}\nruns:\n  - {{env_kwargs: {{sensor_every: 1}}}}\n  - {{}}\n")
    out = tmp_path / "p.jsonl"
    with pytest.raises(SystemExit):
        main([str(spec), "--out", str(out), "--group-by", "sensor_every", "--no-progress"])
    assert "cannot group by ['sensor_every']" in capsys.readouterr().err
    assert not out.exists()  # refused before any run


def test_a_whole_json_file_that_is_no_results_file_is_left_alone(tmp_path):
    from experiments.sweep.store import ResultsFile

    other = tmp_path / "other.json"
    other.write_text('{"a": 1}')
    with pytest.raises(SweepError, match=r"line 1 is not a sweep record"):
        ResultsFile(other).load()
    assert other.read_text() == '{"a": 1}'


def test_runs_are_equal_exactly_when_their_keys_are():
    a = Run(env=ENV, policy_kwargs={"step": 1})
    b = Run(env=ENV, policy_kwargs={"step": 1.0})
    assert a.key != b.key and a != b and len({a, b}) == 2
    assert Run(env=ENV, policy_kwargs={"step": 1.0}) == b


def test_a_training_sweep_needs_its_results_file_and_keeps_its_own_folder(tmp_path):
    """Its models go beside the results file (never into the working directory), and two
    results files of one stem do not share the trainings' folder."""
    run = Run(env=ENV, kind="train", train={"timesteps": 1})
    with pytest.raises(SweepError, match="give the results file"):
        sweep([run])
    with pytest.raises(SweepError, match="give it the workdir"):
        execute_run(run)
    from experiments.sweep.engine import _claim_workdir

    first = _claim_workdir(tmp_path / "ppo.jsonl")
    assert (
        first == (tmp_path / "ppo.runs").resolve()
        and _claim_workdir(tmp_path / "ppo.jsonl") == first
    )
    with pytest.raises(SweepError, match="holds the trainings of the results file"):
        _claim_workdir(tmp_path / "ppo")
    with pytest.raises(SweepError, match="holds the trainings of the results file"):
        sweep([run], out=tmp_path / "ppo")


def test_a_window_without_a_display_is_named_before_any_run(monkeypatch):
    """render_mode='human' needs a display: the env's own message, as a SweepError."""
    monkeypatch.delenv("DISPLAY", raising=False)
    run = Run(env=ENV, seed=0, env_kwargs={"render_mode": "human"})
    with pytest.raises(SweepError, match="no display"):
        sweep([run])
