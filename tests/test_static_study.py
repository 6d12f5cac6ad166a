"""The static-obstacle study's machinery on one small setting."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from experiments.static_study import cell_from_records, cell_runs, format_table, main, run_cell
from experiments.sweep import sweep


def test_one_cell_of_the_study():
    (outcome,) = sweep(cell_runs(1.0, 0.2, "sparse", [0]))
    record = outcome.record
    cell = cell_from_records(1.0, 0.2, "sparse", [record])
    assert cell.episodes == 1 and cell.success_rate == 1.0 and cell.collisions == 0
    assert math.isfinite(cell.time_s) and cell.rays == 6 * 25 * 25  # the default rig at 0.2 m
    r = record["result"]
    # The env captures every third decision (not at the reset, whose map the step replaces),
    # and the mapper's time is counted per capture of all six clouds.
    assert r["captures"] == r["steps"] // 3 > 0
    assert cell.mapper_ms == pytest.approx(r["mapper_ms"], rel=1e-12)
    assert cell.policy_ms == r["policy_ms"]
    # Both timings are spent inside the run: together they fit in its wall time.
    inside_s = (r["mapper_ms"] * r["captures"] + r["policy_ms"] * r["steps"]) / 1e3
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


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads children from /proc")
def test_workers_exit_when_the_study_is_killed():
    """SIGTERM on the study (no cleanup runs) must not leave its workers flying."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "experiments.static_study", "--seeds", "5", "--workers", "2",
         "--steps", "0.5", "--resolutions", "0.2", "--densities", "dense"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while len(_children(proc.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        workers = _children(proc.pid)
        assert len(workers) >= 2
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)
        deadline = time.monotonic() + 10
        while any(Path(f"/proc/{w}").exists() for w in workers) and time.monotonic() < deadline:
            time.sleep(0.2)
        alive = [w for w in workers if Path(f"/proc/{w}/status").exists() and not _zombie(w)]
        assert not alive
    finally:
        proc.kill()


def _children(pid: int) -> list[int]:
    out = []
    for status in Path("/proc").glob("[0-9]*/status"):
        try:
            fields = dict(line.split(":\t", 1) for line in status.read_text().splitlines())
        except (OSError, ValueError):
            continue
        if fields.get("PPid", "").strip() == str(pid):
            out.append(int(status.parent.name))
    return out


def _zombie(pid: int) -> bool:
    try:
        return "zombie" in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True
