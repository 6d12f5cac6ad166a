"""The velocity-window study reproduces the paper's two effects, and where they come from."""

from __future__ import annotations

import math

import pytest

from experiments.velocity_window import (
    CONDITIONS,
    ESTIMATORS,
    WINDOWS,
    main,
    moving_threshold,
    study,
)


@pytest.fixture(scope="module")
def results():
    return {(r.estimator, r.condition, r.window): r for r in study()}


def test_timestamped_estimates_are_exact_without_noise_at_short_windows(results):
    for w in (0.01, 0.04, 0.1):
        r = results[("timestamped", "ideal", w)]
        assert r.max_ratio == pytest.approx(1.0, abs=0.01) and r.rms_error < 0.03


def test_long_windows_underestimate_the_top_speed(results):
    """The obstacle speeds up and slows down between waypoints (the paper: above ~0.5 s)."""
    assert results[("timestamped", "ideal", 1.0)].max_ratio < 0.92
    assert results[("timestamped", "ideal", 0.5)].max_ratio < 0.97


def test_short_windows_overestimate_when_positions_update_slowly(results):
    """Updates every 35 ms (the paper's processing time) and a nominal window below it."""
    r = results[("nominal", "updates every 35 ms", 0.01)]
    assert r.max_ratio > 3.0
    assert results[("nominal", "updates every 35 ms", 0.1)].max_ratio < 1.1


def test_the_nominal_window_reads_the_position_held_that_long_ago(results):
    """The held position ``t`` ago is the newest sample at least ``t`` old. Below the update
    interval it is often the newest itself (estimate 0), else the one before (v T / t): on
    average the true speed. Behind a 50 ms latency every window up to 50 ms reads 0."""
    for w in (0.01, 0.02):
        r = results[("nominal", "updates every 35 ms", w)]
        assert r.mean_ratio == pytest.approx(1.0, abs=0.1) and r.max_ratio > 1.5
    assert results[("nominal", "latency 50 ms", 0.04)].max_ratio == 0.0
    assert results[("nominal", "latency 50 ms", 0.2)].mean_ratio > 0.7


def test_noise_makes_the_papers_window_overestimate(results):
    """With 2 cm of tracker noise, 0.04 s already gives more than twice the true top speed."""
    assert results[("timestamped", "noise 2 cm", 0.04)].max_ratio > 2.0
    assert results[("timestamped", "noise 2 cm", 0.5)].max_ratio < 1.2


def test_bad_speed_argument(capsys):
    with pytest.raises(SystemExit):
        main(["--speed", "0"])
    assert "--speed must be in" in capsys.readouterr().err


def test_a_slow_obstacle_still_gets_every_figure():
    """At 0.1 m/s (the slowest --speed allowed) the obstacle never passes 0.2 m/s: the moving
    threshold is half its cruise speed there, so no mean ratio or RMS error is NaN."""
    assert moving_threshold(1.0) == 0.2 and moving_threshold(5.0) == 0.2  # the README's
    assert moving_threshold(0.1) == pytest.approx(0.05)
    slow = study(0.1)
    assert len(slow) == len(ESTIMATORS) * len(CONDITIONS) * len(WINDOWS)
    for r in slow:
        assert all(math.isfinite(v) for v in (r.max_ratio, r.mean_ratio, r.rms_error)), r
    ideal = {r.window: r for r in slow if (r.estimator, r.condition) == ("timestamped", "ideal")}
    assert ideal[0.04].mean_ratio == pytest.approx(1.0, abs=0.02) and ideal[0.04].rms_error < 0.01
