"""Odometry reports the truth (ideal) or the truth plus seeded Gaussian noise."""

import math

import numpy as np
import pytest

from uav_nav_env.sensors import Odometry, OdometryNoise
from uav_nav_env.sim import BodyKinematics

YAWED = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))  # 90 deg about z
TRUTH = BodyKinematics((1.0, 2.0, 3.0), YAWED, (0.5, 0.0, -0.1), (0.3, 0.0, 0.2))


def test_ideal_odometry_is_truth_with_body_rates():
    s = Odometry().measure(TRUTH)
    assert s.position == TRUTH.position
    assert s.velocity == TRUTH.velocity
    assert s.orientation == TRUTH.orientation
    # World angular velocity (0.3, 0, 0.2) seen from a body yawed by +90 deg.
    assert s.body_rates == pytest.approx((0.0, -0.3, 0.2), abs=1e-12)


def test_noise_statistics_match_the_stds():
    noise = OdometryNoise(position=0.05, velocity=0.1, attitude=0.01, body_rates=0.02)
    odo = Odometry(noise, np.random.default_rng(0))
    samples = [odo.measure(TRUTH) for _ in range(4000)]
    pos = np.array([s.position for s in samples]) - TRUTH.position
    vel = np.array([s.velocity for s in samples]) - TRUTH.velocity
    assert pos.std(axis=0) == pytest.approx([0.05] * 3, rel=0.08)
    assert vel.std(axis=0) == pytest.approx([0.1] * 3, rel=0.08)
    assert np.abs(pos.mean(axis=0)).max() < 0.005
    quats = np.array([s.orientation for s in samples])
    assert np.allclose(np.linalg.norm(quats, axis=1), 1.0)
    angle = 2 * np.arccos(np.clip(np.abs(quats @ np.array(YAWED)), 0, 1))
    # The angle of a 3-D Gaussian rotation has RMS sqrt(3) * std.
    assert np.sqrt(np.mean(angle**2)) == pytest.approx(math.sqrt(3) * 0.01, rel=0.1)


def test_noise_requires_a_generator_and_valid_stds():
    with pytest.raises(ValueError, match="rng"):
        Odometry(OdometryNoise(position=0.1))
    with pytest.raises(ValueError, match="noise position must be a non-negative std"):
        OdometryNoise(position=-1.0)
    with pytest.raises(ValueError, match="velocity"):
        OdometryNoise(velocity=math.nan)
