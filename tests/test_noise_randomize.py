"""Sensor noise drawn per episode: depth and odometry stds within the asked ranges.

The stds and the noise's seed are recorded with the vehicle's factors and replayed bit for
bit; the noise measured from samples has the drawn std; it is drawn after the factors, so they
stay the ones drawn without it; and zero-std noise changes no bit of an episode.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from bad_input import Bad, check

import uav_nav_env  # noqa: F401
from uav_nav_env.sensors import DepthCameraConfig
from uav_nav_env.vehicle.randomize import NOISES, VehicleRandomization, check_factors

NOISY = {
    "depth_noise": (0.01, 0.05), "position_noise": (0.01, 0.03), "velocity_noise": (0.02, 0.05)
}  # fmt: skip
HOVER = {"target": (20.0, 0.0, 2.0), "start": (0.0, 0.0, 2.0), "anchor": "setpoint"}


def _rollout(env, seed, steps=15, options=None):
    """The info of the reset, the observed states and the final map's known cells."""
    _, info = env.reset(seed=seed, options=options)
    rng = np.random.default_rng(0)
    states = []
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        states.append(obs["state"].copy())
    idx, values = env.unwrapped.map.known_cells()
    return info, np.array(states), (np.asarray(idx).tobytes(), np.asarray(values).tobytes())


def test_noise_is_drawn_recorded_and_replayed_bit_for_bit():
    env = gym.make("UavStaticObstacles-v1", randomize={"mass": 0.1, **NOISY})
    plain = gym.make("UavStaticObstacles-v1")
    try:
        info, states, cells = _rollout(env, 3)
        drawn = info["scenario"]["vehicle"]
        assert sorted(drawn) == sorted(["mass", *NOISY, "noise_seed"])
        for key, (lo, hi) in NOISY.items():
            assert lo <= drawn[key] <= hi
        assert env.unwrapped.rig.configs[0].noise_std == drawn["depth_noise"]
        # The same seed: the same stds, states and map; another seed draws other stds.
        again, states_again, cells_again = _rollout(env, 3)
        assert again["scenario"] == info["scenario"]
        assert np.array_equal(states, states_again) and cells == cells_again
        other, _, _ = _rollout(env, 4)
        assert other["scenario"]["vehicle"]["depth_noise"] != drawn["depth_noise"]
        # A plain env (another seed) replays the scenario: the same noise, bit for bit.
        replay, replay_states, replay_cells = _rollout(
            plain, 9, options={"scenario": info["scenario"]}
        )
        assert replay["scenario"] == info["scenario"]
        assert np.array_equal(states, replay_states) and cells == replay_cells
        # Without the noise the same layout and vehicle sense another map, observe other states.
        quiet = {"mass": drawn["mass"]}
        _, quiet_states, quiet_cells = _rollout(
            plain, 3, options={"scenario": {**info["scenario"], "vehicle": quiet}}
        )
        assert quiet_cells != cells and not np.array_equal(quiet_states, states)
        # The odometry noise is observed, never flown: the true paths differ by millimetres.
        assert np.abs(quiet_states[:, :3] - states[:, :3]).max() < 0.2
    finally:
        env.close()
        plain.close()


def test_noise_is_drawn_after_the_factors_and_zero_noise_changes_no_bit():
    spread = {"mass": 0.2, "inertia": 0.1}
    zero = {k: (0.0, 0.0) for k in NOISES}
    runs = {}
    for name, randomize in (("factors", spread), ("noisy", {**spread, **NOISY}),
                            ("zero", {**spread, **zero})):  # fmt: skip
        env = gym.make("UavNavigation-v1", randomize=randomize)
        try:
            runs[name] = _rollout(env, 5)
        finally:
            env.close()
    factors = runs["factors"][0]["scenario"]
    for name in ("noisy", "zero"):
        scenario = runs[name][0]["scenario"]
        assert {k: v for k, v in scenario["vehicle"].items() if k in spread} == factors["vehicle"]
        assert {k: v for k, v in scenario.items() if k != "vehicle"} == {
            k: v for k, v in factors.items() if k != "vehicle"
        }
    # Zero stds: the same states and map as no noise at all.
    assert np.array_equal(runs["zero"][1], runs["factors"][1])
    assert runs["zero"][2] == runs["factors"][2]


def test_the_odometry_noise_measured_has_the_drawn_std():
    env = gym.make(
        "UavNavigation-v1", **HOVER,
        randomize={"position_noise": (0.02, 0.06), "velocity_noise": (0.05, 0.1)},
    )  # fmt: skip
    try:
        _, info = env.reset(seed=2)
        drawn = info["scenario"]["vehicle"]
        dp, dv = [], []
        for _ in range(200):
            obs, *_, info = env.step(np.zeros(3, dtype=np.float32))
            truth = env.unwrapped.uav.true_state()
            dp.append(obs["state"][:3] - np.asarray(info["position"]))
            dv.append(obs["state"][3:6] - np.asarray(truth.velocity))
    finally:
        env.close()
    # 600 samples each: the std within 10 % (its standard error is 2.9 %), mean near zero.
    for errors, std in ((np.array(dp), drawn["position_noise"]),
                        (np.array(dv), drawn["velocity_noise"])):  # fmt: skip
        assert np.std(errors) == pytest.approx(std, rel=0.1)
        assert abs(np.mean(errors)) < 4 * std / math.sqrt(errors.size)


def test_the_depth_noise_measured_has_the_drawn_std():
    env = gym.make("UavStaticObstacles-v1", randomize={"depth_noise": (0.02, 0.08)})
    try:
        _, info = env.reset(seed=1)
        std = info["scenario"]["vehicle"]["depth_noise"]
        base = env.unwrapped
        pose = base.world.pose(base.uav.body)
        exclude = base._sensor_exclude()
        rng = np.random.default_rng(0)
        exact = base._nominal_rig.capture(base.world, *pose, exclude)
        errors = []
        for _ in range(4):  # four captures of the same view, four draws of the noise
            noisy = base.rig.capture(base.world, *pose, exclude, rng)
            for camera, a, b in zip(base.rig.cameras, noisy, exact, strict=True):
                _, rot_wc = camera.pose(*pose)
                depth = (b.points - b.origin) @ rot_wc[:, 0]
                inside = b.hit & a.hit & (depth > 0.5) & (depth < camera.config.max_range - 0.5)
                errors.append(((a.points - b.points) @ rot_wc[:, 0])[inside])
        e = np.concatenate(errors)
    finally:
        env.close()
    assert e.size > 800
    # The noise moves each hit along its ray by a depth error of the drawn std.
    assert np.std(e) == pytest.approx(std, rel=0.1)


def test_draws_fall_within_their_ranges():
    r = VehicleRandomization.of({"depth_noise": [0.0, 0.02], "attitude_noise": (0.01, 0.01)})
    assert r is not None and r.to_dict() == {"depth_noise": (0.0, 0.02),
                                             "attitude_noise": (0.01, 0.01)}  # fmt: skip
    draws = [r.draw(np.random.default_rng(s)) for s in range(50)]
    assert all(0.0 <= d["depth_noise"] <= 0.02 and d["attitude_noise"] == 0.01 for d in draws)
    assert len({d["noise_seed"] for d in draws}) == 50
    assert check_factors(draws[0]) == draws[0]


BAD = [
    Bad("a single number", "make('UavRestrictedArea-v1', randomize={'depth_noise': 0.02})",
        r"randomize\['depth_noise'\] must be a range \(lo, hi\) of stds in m with "
        r"0 <= lo <= hi <= 0.5"),
    Bad("reversed range", "make('UavRestrictedArea-v1', randomize={'position_noise': (0.2, 0.1)})",
        r"randomize\['position_noise'\] must be a range \(lo, hi\) of stds in m with"),
    Bad("too wide", "make('UavRestrictedArea-v1', randomize={'velocity_noise': (0, 5)})",
        r"randomize\['velocity_noise'\] must be a range .* in m/s with 0 <= lo <= hi <= 1"),
    Bad("a string", "make('UavRestrictedArea-v1', randomize={'attitude_noise': ('0', '1')})",
        r"randomize\['attitude_noise'\] must be a range \(lo, hi\) of stds in rad"),
    Bad("unknown noise", "make('UavRestrictedArea-v1', randomize={'depth_nose': (0, 0.1)})",
        r"unknown randomize parameter\(s\) \['depth_nose'\]; allowed: \[.*'depth_noise'"),
    Bad("replayed std out of range",
        "env = gym.make('UavRestrictedArea-v1', case='1.1')\n"
        "_, info = env.reset(seed=0)\n"
        "env.reset(options={'scenario': {**info['scenario'], "
        "'vehicle': {'depth_noise': 2.0, 'noise_seed': 1}}})",
        r"options\['scenario'\]: replayed scenario vehicle\['depth_noise'\] \(a noise std\) "
        r"must be a number in \[0, 0.5\] m"),
    Bad("replayed std without its seed",
        "env = gym.make('UavRestrictedArea-v1', case='1.1')\n"
        "_, info = env.reset(seed=0)\n"
        "env.reset(options={'scenario': {**info['scenario'], "
        "'vehicle': {'position_noise': 0.01}}})",
        r"replayed scenario vehicle has noise stds \['position_noise'\] but no 'noise_seed'"),
    Bad("replayed seed not an int",
        "env = gym.make('UavRestrictedArea-v1', case='1.1')\n"
        "_, info = env.reset(seed=0)\n"
        "env.reset(options={'scenario': {**info['scenario'], "
        "'vehicle': {'position_noise': 0.01, 'noise_seed': 1.5}}})",
        r"replayed scenario vehicle\['noise_seed'\] must be an int in \[0, "),
]  # fmt: skip


@pytest.mark.parametrize("row", [b.param() for b in BAD])
def test_bad_input(row):
    check(row)


def test_a_rig_noisy_in_its_own_configs_senses_with_the_envs_generator():
    rig = [DepthCameraConfig(noise_std=0.02)]
    env = gym.make("UavRestrictedArea-v1", case="1.1", rig=rig)
    try:
        a, b, c = _rollout(env, 0, steps=3), _rollout(env, 0, steps=3), _rollout(env, 1, steps=3)
    finally:
        env.close()
    assert a[2] == b[2] and a[2] != c[2]  # seeded by the env: the same seed, the same map
