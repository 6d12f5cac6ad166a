"""A short soak of every env: random and extreme actions never give a bad observation.

The ``soak`` benchmark section runs the same over thousands of cycles and measures memory.
"""

from __future__ import annotations

from experiments.bench_soak import soak
from uav_nav_env.envs.registration import LATEST


def test_random_and_extreme_actions_keep_every_observation_finite_and_in_its_space():
    counts = soak(cycles=4, steps=30, seed=7)
    envs = len(LATEST)  # every env's latest version, the combined one too
    assert counts.cycles == 4 * envs and counts.steps == 120 * envs
    assert counts.exceptions == []
    assert counts.nonfinite_obs == 0
    assert counts.outside_space == 0
