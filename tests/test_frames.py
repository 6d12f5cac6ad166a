"""``uav-nav frames``: a PNG of every view, the same moment in each, and each view's time."""

from __future__ import annotations

import re

import numpy as np
import pytest
from PIL import Image

from experiments.frames import main
from uav_nav_env.envs.registration import LATEST


def test_frames_writes_every_view_and_times_it(tmp_path, capsys):
    argv = ["--env", "UavDynamicObstacle-v1", "--case", "4.1", "--steps", "3", "--size", "64",
            "48", "--repeat", "2", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0
    printed = capsys.readouterr().out
    for view in ("chase", "overview", "top"):
        path = tmp_path / f"UavDynamicObstacle-v1_{view}.png"
        image = np.asarray(Image.open(path))
        assert image.shape == (48, 64, 3) and image.std() > 5.0
        (line,) = [x for x in printed.splitlines() if x.strip().startswith(f"{view}:")]
        ms = float(re.search(r"([\d.]+) ms per 64 x 48 frame \(median of 2\)", line).group(1))
        assert ms > 0.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--case", "9.9"], f"unknown case '9.9' for {LATEST['UavNavigation']}"),
        (["--size", "8", "48"], "--size must be two ints in [16, 4096], got 8 48"),
        (["--steps", "-1"], "--steps must be a non-negative int, got -1"),
        (["--repeat", "0"], "--repeat"),
    ],
)
def test_frames_rejects_bad_input(tmp_path, argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--out", str(tmp_path)])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
