"""A short soak of every env: random and extreme actions never give a bad observation.

The ``soak`` benchmark section runs the same over thousands of cycles and measures memory.
"""

from __future__ import annotations

from experiments.bench_soak import soak


def test_random_and_extreme_actions_keep_every_observation_finite_and_in_its_space():
    counts = soak(cycles=4, steps=30, seed=7)
    assert counts.cycles == 12 and counts.steps == 360
    assert counts.exceptions == []
    assert counts.nonfinite_obs == 0
    assert counts.outside_space == 0
