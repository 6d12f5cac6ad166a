"""The static-obstacle study's machinery on one small setting."""

from __future__ import annotations

import contextlib
import json
import math
import signal
import subprocess
import sys
import time

import psutil
import pytest

from experiments.static_study import (
    StudyCell,
    cell_from_records,
    cell_runs,
    format_table,
    main,
    run_cell,
)
from experiments.sweep import sweep


def test_one_cell_of_the_study():
    (outcome,) = sweep(cell_runs(1.0, 0.2, "sparse", [0]))
    record = outcome.record
    cell = cell_from_records(1.0, 0.2, "sparse", [record])
    assert cell.episodes == 1 and cell.success_rate == 1.0 and cell.collisions == 0
    assert math.isfinite(cell.time_s) and cell.rays == 6 * 25 * 25  # the default rig at 0.2 m
    r = record["result"]
    # The env captures at every decision (the reset's capture goes untimed: the timer is put
    # on the map the reset makes), and the sensing time is per capture of the six cameras.
    assert r["captures"] == r["steps"] > 0
    assert cell.sensing_ms == pytest.approx(r["sensing_ms"], rel=1e-12)
    assert cell.policy_ms == r["policy_ms"]
    # Both timings are spent inside the run: together they fit in its wall time.
    inside_s = (r["sensing_ms"] * r["captures"] + r["policy_ms"] * r["steps"]) / 1e3
    assert 0 < inside_s <= record["wall_s"]
    assert "sparse" in format_table([cell])


def test_parallel_workers_give_the_same_flights(tmp_path):
    """Episodes flown in worker processes are the same as in this one."""
    out = tmp_path / "study.json"
    argv = ["--seeds", "1", "--steps", "1,2", "--resolutions", "0.2", "--densities", "sparse"]
    assert main([*argv, "--workers", "2", "--json", str(out)]) == 0
    cells = json.loads(out.read_text())
    assert [(c["step"], c["resolution"]) for c in cells] == [(1.0, 0.2), (2.0, 0.2)]
    here = run_cell(step=2.0, resolution=0.2, density="sparse", seeds=[0])
    for key in ("success_rate", "time_s", "path_m", "collisions", "failures", "rays"):
        a, b = cells[1][key], getattr(here, key)
        assert a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b)), key


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--densities", "foggy"], "unknown density 'foggy'"),
        (["--steps", "1,x"], "numbers"),
        (["--workers", "0"], "--workers must be a positive count"),
    ],
)
def test_bad_study_arguments(argv, message, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    assert message in capsys.readouterr().err


def test_workers_exit_when_the_study_is_killed():
    """SIGTERM on the study (no cleanup runs) must not leave its workers flying."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "experiments.static_study", "--seeds", "5", "--workers", "2",
         "--steps", "0.5", "--resolutions", "0.2", "--densities", "dense"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    workers: list[psutil.Process] = []
    try:
        # Deadlines here only guard against a hang: each wait ends on the event it waits for.
        workers = _wait_for(lambda: _workers(proc), HANG_S)
        assert proc.poll() is None, "the study ended before it could be killed"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(HANG_S) == -signal.SIGTERM
        _wait_for(lambda: not any(_flying(w) for w in workers), HANG_S)
    finally:
        proc.kill()
        for w in workers:
            with contextlib.suppress(psutil.Error):
                w.kill()


HANG_S = 300.0
"""How long a wait may take before the test calls it a hang, s."""


def _workers(proc: subprocess.Popen[bytes]) -> list[psutil.Process]:
    """The study's two episode workers once both are up (the processes multiprocessing
    spawned, not its resource tracker), else an empty list."""
    assert proc.poll() is None, "the study ended before its workers were seen"
    found = []
    for child in psutil.Process(proc.pid).children(recursive=True):
        with contextlib.suppress(psutil.Error):  # a child that ended while being read
            if "spawn_main" in " ".join(child.cmdline()):
                found.append(child)
    assert len(found) <= 2, found
    return found if len(found) == 2 else []


def _flying(process: psutil.Process) -> bool:
    """Whether the process still runs (a zombie waiting for its reaper does not)."""
    try:
        return process.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _wait_for(probe, timeout: float):
    """The first truthy value of ``probe()``, polled until ``timeout`` (a hang) has passed."""
    deadline = time.monotonic() + timeout
    while not (value := probe()):
        assert time.monotonic() < deadline, f"no {probe} after {timeout} s"
        time.sleep(0.1)
    return value


def _cell(successes: int, episodes: int, step: float = 1.0) -> StudyCell:
    return StudyCell(
        step=step, resolution=0.2, density="dense", episodes=episodes,
        success_rate=successes / episodes, time_s=20.0, path_m=15.0, collisions=0,
        policy_ms=0.5, rays=3750, sensing_ms=2.0,
        failures=list(range(episodes - successes)),
    )  # fmt: skip


def test_the_success_rate_reads_100_only_if_every_episode_succeeded(tmp_path, monkeypatch):
    """199 of 200 reads 99.5 % in the table and on the heatmap, not the 100 % '{:.0%}' gives."""
    cells = [_cell(199, 200), _cell(200, 200, step=2.0), _cell(1, 200, step=0.5)]
    rates = [row.split()[3] for row in format_table(cells).splitlines()[2:]]
    assert rates == ["99.5%", "100%", "0.5%"]
    pytest.importorskip("matplotlib")
    import experiments.static_study as static_study

    texts = []

    def keep(fig, path):
        texts.append(sorted(t.get_text() for t in fig.axes[0].texts))
        return save(fig, path)

    save = static_study.save
    monkeypatch.setattr(static_study, "save", keep)
    static_study.save_heatmaps(cells, tmp_path)
    assert texts == [["0.5%", "100%", "99.5%"], ["20.0", "20.0", "20.0"]]
