"""Domain randomisation of the flown vehicle, the controller keeping the nominal model.

The factors are drawn per episode within the asked half-widths, recorded and replayed bit for
bit, leave the layout as it is without them, and act on the physics: a heavier vehicle sags
below a held waypoint by the weight the controller does not know over its position gain, and
the integral action takes the sag out.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from bad_input import Bad, check

import uav_nav_env  # noqa: F401
from uav_nav_env.vehicle import FIREFLY
from uav_nav_env.vehicle.randomize import VehicleRandomization, apply_factors

SPREAD = {"mass": 0.2, "inertia": 0.1, "motor_constant": 0.05, "motor_time_constant": 0.3}
HOVER = {"target": (20.0, 0.0, 2.0), "start": (0.0, 0.0, 2.0), "anchor": "setpoint"}


def _rollout(env, seed, steps=20, options=None):
    obs, info = env.reset(seed=seed, options=options)
    states = []
    for _ in range(steps):
        obs, *_ = env.step(np.zeros(3, dtype=np.float32))
        states.append(obs["state"].copy())
    return info, np.array(states)


def test_factors_are_drawn_recorded_and_replayed():
    env = gym.make("UavStaticObstacles-v1", randomize=SPREAD)
    plain = gym.make("UavStaticObstacles-v1")
    try:
        info, states = _rollout(env, 3)
        factors = info["scenario"]["vehicle"]
        assert sorted(factors) == sorted(SPREAD)
        for key, w in SPREAD.items():
            values = factors[key] if key == "inertia" else [factors[key]]
            assert all(1 - w <= v <= 1 + w for v in values) and values != [1.0]
        assert len(factors["inertia"]) == 3
        # The same seed draws the same vehicle and flies the same episode; another seed not.
        again, states_again = _rollout(env, 3)
        assert again["scenario"] == info["scenario"] and np.array_equal(states, states_again)
        other, _ = _rollout(env, 4)
        assert other["scenario"]["vehicle"] != factors
        # The layout is the one drawn without randomisation; a plain env replays the episode.
        base_info, _ = _rollout(plain, 3, steps=1)
        layout = {k: v for k, v in info["scenario"].items() if k != "vehicle"}
        assert base_info["scenario"] == layout
        replay, replay_states = _rollout(plain, 9, options={"scenario": info["scenario"]})
        assert replay["scenario"] == info["scenario"] and np.array_equal(states, replay_states)
    finally:
        env.close()
        plain.close()


def test_a_vehicle_drawn_too_heavy_for_its_rotors_starts_at_full_speed():
    """Spreads the randomisation allows can draw a hover speed above the rotors' top speed:
    the reset starts the rotors at their top speed (the vehicle sinks) instead of failing."""
    env = gym.make("UavRestrictedArea-v1", randomize={"mass": 0.5, "motor_constant": 0.5})
    try:
        heavy = 0
        for seed in range(40):
            env.reset(seed=seed)
            uav = env.unwrapped.uav
            if uav.vehicle.hover_rotor_speed > uav.vehicle.max_rotor_speed:
                heavy += 1
                assert np.all(uav.rotors.speeds == uav.vehicle.max_rotor_speed)
    finally:
        env.close()
    assert heavy > 0  # such draws came up among these seeds


def test_apply_factors_scales_the_vehicle():
    v = apply_factors(FIREFLY, {"mass": 1.2, "inertia": [1.1, 0.9, 1.0], "motor_time_constant": 2})
    assert v.mass == pytest.approx(1.2 * FIREFLY.mass)
    assert v.inertia == pytest.approx((1.1 * FIREFLY.inertia[0], 0.9 * FIREFLY.inertia[1],
                                       FIREFLY.inertia[2]))  # fmt: skip
    assert v.time_constant_up == pytest.approx(2 * FIREFLY.time_constant_up)
    assert v.motor_constant == FIREFLY.motor_constant  # not asked: nominal
    assert VehicleRandomization.of({"mass": 0.0}).draw(np.random.default_rng(0)) == {"mass": 1.0}


@pytest.mark.parametrize(
    ("mass", "gain", "low", "high"),
    [(1.1, None, 0.22, 0.29), (1.1, 2.0, -0.005, 0.005), (1.15, 2.0, -0.005, 0.005)],
)
def test_a_heavier_vehicle_sags_below_its_waypoint_unless_integrated(mass, gain, low, high):
    # 10 % heavier than the model: 0.157 kg the controller does not know, 1.54 N over the
    # position gain of 6 N/m: 0.256 m below a held waypoint without integral action (15 %:
    # 0.385 m). The integral action takes it out: within 2 mm at the held waypoint.
    kwargs = {} if gain is None else {"integral_gain": gain}
    env = gym.make("UavNavigation-v1", **HOVER, **kwargs)
    try:
        _, info = env.reset(seed=0)
        scenario = {**info["scenario"], "vehicle": {"mass": mass}}
        _, states = _rollout(env, 0, steps=150, options={"scenario": scenario})
    finally:
        env.close()
    sag = 2.0 - states[-30:, 2]  # the last 3 s, settled
    assert low <= sag.mean() <= high, sag.mean()
    assert np.ptp(sag) < 0.02  # settled


BAD = [
    Bad("unknown parameter", "make('UavRestrictedArea-v1', randomize={'drag': 0.1})",
        r"unknown randomize parameter\(s\) \['drag'\]; allowed: \['mass', 'inertia'"),
    Bad("spread too wide", "make('UavRestrictedArea-v1', randomize={'mass': 0.8})",
        r"randomize\['mass'\] must be a relative half-width in \[0, 0.5\]"),
    Bad("spread not a number", "make('UavRestrictedArea-v1', randomize={'mass': '10%'})",
        r"randomize\['mass'\] must be a relative half-width"),
    Bad("not a mapping", "make('UavRestrictedArea-v1', randomize=0.1)",
        r"randomize must be None or a mapping of \['mass'"),
    Bad("replayed factor out of range",
        "env = gym.make('UavRestrictedArea-v1', case='1.1')\n"
        "_, info = env.reset(seed=0)\n"
        "env.reset(options={'scenario': {**info['scenario'], 'vehicle': {'mass': 3.0}}})",
        r"options\['scenario'\]: replayed scenario vehicle\['mass'\] must be a factor in "
        r"\[0.5, 1.5\]"),
    Bad("replayed inertia of two factors",
        "env = gym.make('UavRestrictedArea-v1', case='1.1')\n"
        "_, info = env.reset(seed=0)\n"
        "env.reset(options={'scenario': {**info['scenario'], 'vehicle': {'inertia': [1, 1]}}})",
        r"vehicle\['inertia'\] must be three factors"),
]  # fmt: skip


@pytest.mark.parametrize("row", [b.param() for b in BAD])
def test_bad_input(row):
    check(row)


def test_the_tracking_error_is_the_sag_below_the_held_waypoint():
    env = gym.make("UavNavigation-v1", **HOVER)
    try:
        _, info = env.reset(seed=0)
        assert np.isnan(info["tracking_error"])  # no setpoint yet
        errors = {}
        for mass in (1.0, 1.1):
            env.reset(options={"scenario": {**info["scenario"], "vehicle": {"mass": mass}}})
            for _ in range(150):
                *_, step_info = env.step(np.zeros(3, dtype=np.float32))
            errors[mass] = step_info["tracking_error"]
    finally:
        env.close()
    assert errors[1.0] < 0.01
    assert 0.22 <= errors[1.1] <= 0.29  # the sag of the test above
