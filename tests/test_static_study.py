"""The static-obstacle study's machinery on one small setting."""

from __future__ import annotations

import math

import pytest

from experiments.static_study import format_table, main, run_cell


def test_one_cell_of_the_study():
    cell = run_cell(step=1.0, resolution=0.2, density="sparse", seeds=[0])
    assert cell.episodes == 1 and cell.success_rate == 1.0 and cell.collisions == 0
    assert cell.mapper_ms > 0 and cell.policy_ms > 0 and math.isfinite(cell.time_s)
    assert "sparse" in format_table([cell])


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["--densities", "foggy"], "unknown density 'foggy'"), (["--steps", "1,x"], "numbers")],
)
def test_bad_study_arguments(argv, message, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    assert message in capsys.readouterr().err
