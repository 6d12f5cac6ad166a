"""The same inputs give bit-identical flights."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from uav_nav_env.envs.base import layout
from uav_nav_env.flight import FlightSim
from uav_nav_env.sensors import DepthCameraConfig, Odometry, OdometryNoise
from uav_nav_env.state import Setpoint


def _fly(vehicle: str, seed: int | None = None) -> np.ndarray:
    odometry = None
    if seed is not None:
        noise = OdometryNoise(position=0.01, velocity=0.02, attitude=0.005, body_rates=0.01)
        odometry = Odometry(noise, np.random.default_rng(seed))
    with FlightSim(vehicle, odometry=odometry) as sim:

        def ref(t: float) -> Setpoint:
            return Setpoint.hold_position((math.sin(t), 0.5 * t, 2.0), yaw=0.3 * t)

        log = sim.run(ref, duration=4.0)
    return np.concatenate([log.position, log.orientation, log.velocity, log.rotor_speeds], axis=1)


def test_two_runs_are_bit_identical(vehicle):
    a, b = _fly(vehicle), _fly(vehicle)
    assert a.tobytes() == b.tobytes()


def test_noisy_odometry_replays_with_the_same_seed():
    a, b, c = _fly("firefly", seed=3), _fly("firefly", seed=3), _fly("firefly", seed=4)
    assert a.tobytes() == b.tobytes()
    assert a.tobytes() != c.tobytes()
    # Noise perturbs the flight by millimetres; it does not destabilise it.
    assert np.abs(a[:, :3] - c[:, :3]).max() < 0.05


def _observations(env, steps=4, **reset):
    obs, info = env.reset(**reset)
    seen = [obs]
    for _ in range(steps):
        seen.append(env.step(np.zeros(3, dtype=np.float32))[0])
    return info["scenario"], seen


@pytest.mark.parametrize(
    ("env_id", "noise", "stream"),
    [
        ("UavRestrictedArea-v1", {"odometry_noise": OdometryNoise(position=0.05)}, "odometry"),
        ("UavDynamicObstacle-v1", {"track_noise": 0.1}, "tracker"),
        ("UavRestrictedArea-v1", {"rig": [DepthCameraConfig(noise_std=0.02)]}, "depth"),
    ],
    ids=["odometry", "tracker", "depth"],
)
def test_an_episode_with_the_envs_own_noise_replays_bit_for_bit(env_id, noise, stream):
    """The noise streams' seeds travel in ``info["scenario"]`` (through JSON too): a replay
    under any seed senses as the episode did, and a new seed senses differently."""
    flown, replayed = gym.make(env_id, **noise), gym.make(env_id, **noise)
    try:
        scenario, first = _observations(flown, seed=0)
        recorded = json.loads(json.dumps(scenario))
        assert list(recorded["sensor_seeds"]) == [stream]
        for seed in (0, 5):
            _, again = _observations(replayed, seed=seed, options={"scenario": recorded})
            assert all(
                np.array_equal(a[k], b[k]) for a, b in zip(first, again, strict=True) for k in a
            )
        _, other = _observations(replayed, seed=1, options={"scenario": layout(recorded)})
        assert not all(
            np.array_equal(a[k], b[k]) for a, b in zip(first, other, strict=True) for k in a
        )
    finally:
        flown.close()
        replayed.close()
