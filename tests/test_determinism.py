"""The same inputs give bit-identical flights."""

import math

import numpy as np

from uav_nav_env.flight import FlightSim
from uav_nav_env.sensors import Odometry, OdometryNoise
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
