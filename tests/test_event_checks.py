"""Zones and the arena are checked within a step, not only at its end, below 10 Hz decisions.

Collisions were checked at every physics substep, but intrusion and leaving the arena only from
the pose at the end of a step: at a slow ``decision_hz`` the UAV flew farther per step than a
zone is thick, and crossed it (or left the arena and came back) unseen. Now both are also
checked after every 0.1 s of flight within a step; at the default 10 Hz a step is one such
period, and it is checked at its end alone, as before.
"""

from __future__ import annotations

import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401

UP = np.array([0.0, 0.0, 0.5], np.float32)
AHEAD = np.array([1.0, 0.0, 0.0], np.float32)


def _wall_env(mode: str, hz: float, scale: float, wall: tuple[float, float]) -> gym.Env:
    """A thin zone across the whole straight path to a target 20 m ahead (the review's flight)."""
    scale_arg = {"max_speed": scale} if mode == "velocity" else {"max_offset": scale}
    return gym.make(
        "UavRestrictedArea-v1", target=(20.0, 0.0, 2.0), zones=[(*wall, -30.0, 30.0)],
        action_mode=mode, decision_hz=hz, yaw_mode="fixed", **scale_arg,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("mode", "hz", "scale", "wall"),
    [
        ("velocity", 1.0, 2.0, (8.0, 8.5)),  # 2 m a step at the default speed
        ("velocity", 2.0, 8.0, (8.0, 8.5)),  # 4 m a step
        ("waypoint", 1.0, 3.0, (7.0, 7.5)),  # about 2.3 m a step: the wall between two ends
    ],
)
def test_a_zone_crossed_within_a_step_is_an_intrusion(mode, hz, scale, wall):
    env = _wall_env(mode, hz, scale, wall)
    u = env.unwrapped
    try:
        _, info = env.reset(seed=0)
        edge = wall[0] - u.vehicle.radius  # where the airframe reaches the zone
        for n in range(1, 30):
            # Climb to 1.8 m, then fly straight along +x through the wall.
            action = UP if info["position"][2] < 1.8 else AHEAD
            _, _, terminated, truncated, info = env.step(action)
            if info["position"][0] > edge:  # the step in which the UAV reached the zone
                break
            assert not (info["intrusion"] or terminated or truncated), (n, info["position"])
        else:
            pytest.fail("the UAV never reached the wall")
        end = u._zone_distance(np.asarray(info["position"]))
        # It flew through within the step: its pose at the end alone is clear of the zone.
        assert end > 0.0 and info["position"][0] > wall[1], info["position"]
        assert info["intrusion"] and terminated, info
        assert info["reward_intrusion"] == -u.weights.intrusion < 0.0
        assert info["zone_distance"] < 0.0  # the smallest over the step's checks
        assert info["sim_time"] == pytest.approx(n / hz)  # the whole decision period flown
    finally:
        env.close()


def test_leaving_the_arena_and_coming_back_within_a_step_is_out_of_arena():
    # The ceiling is 6 m above the target: 7.4 m. Two steps up at 4 m/s end below it (6.8 m),
    # moving up fast; the third, commanding down, carries on up through it (to about 7.9 m)
    # before the UAV turns, and ends below it again (about 7.1 m).
    env = gym.make(
        "UavRestrictedArea-v1", target=(5.0, 0.0, 1.4), zones=[], action_mode="velocity",
        max_speed=4.0, decision_hz=1.0, yaw_mode="fixed",
    )  # fmt: skip
    u = env.unwrapped
    try:
        env.reset(seed=0)
        assert u.arena.hi[2] == pytest.approx(7.4)
        for _ in range(2):
            _, _, terminated, _, info = env.step(np.array([0.0, 0.0, 1.0], np.float32))
            assert not (info["out_of_arena"] or terminated), info["position"]
        _, _, terminated, _, info = env.step(np.array([0.0, 0.0, -1.0], np.float32))
        assert u.arena.contains(info["position"]), info["position"]  # back in by the end
        assert info["position"][2] > 6.9  # still near the ceiling: it turned within the step
        assert info["out_of_arena"] and terminated, info
        assert info["reward_out_of_arena"] == -u.weights.out_of_arena < 0.0
        assert not info["collision"] and not info["intrusion"]
    finally:
        env.close()


def _no_checks_within_steps(env: gym.Env, monkeypatch: pytest.MonkeyPatch) -> gym.Env:
    """``env`` with the checks within a step turned off: the zones and the arena at each
    step's end alone (the code path of a 10 Hz step, and of every step before the change)."""
    monkeypatch.setattr(env.unwrapped, "_check_every", lambda dt: 0)
    return env


def _episode(env: gym.Env, steps: int, seed: int) -> list[bytes]:
    """Each reset and step of seeded random-action episodes, ``steps`` steps in all, pickled
    (bit for bit)."""
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [pickle.dumps((obs, info))]
    for _ in range(steps):
        action = rng.uniform(-1.0, 1.0, 3).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        out.append(pickle.dumps((obs, reward, terminated, truncated, info)))
        if terminated or truncated:
            obs, info = env.reset()
            out.append(pickle.dumps((obs, info)))
    return out


# Why no hard-coded digests: (a) they would pass against the old code too (an unchanged
# episode is what they assert), (b) they break on every legitimate change to the dynamics,
# sensing or observations made elsewhere, for no fault of these checks. Instead the env runs
# the episode twice, once as it is and once with the checks within a step turned off (the
# old, end-of-step-only path), and every observation, reward and info must be the same bytes;
# and at each step ``zone_distance``, ``intrusion`` and ``out_of_arena`` must be those of the
# step's final pose alone. Either fails the moment the default rate gains a check within a
# step (``zone_distance`` would be the smallest over the step, the flags could differ).
DEFAULT_RATE = [
    ("UavRestrictedArea-v1", {"case": "1.2"}, 40),
    ("UavNavigation-v1", {}, 40),
]


@pytest.mark.parametrize(("env_id", "kwargs", "steps"), DEFAULT_RATE)
def test_default_rate_episodes_are_unchanged(env_id, kwargs, steps, monkeypatch):
    envs = [gym.make(env_id, **kwargs), gym.make(env_id, **kwargs)]
    try:
        plain = _no_checks_within_steps(envs[1], monkeypatch)
        assert _episode(envs[0], steps, seed=3) == _episode(plain, steps, seed=3)
        _assert_end_of_step_events(envs[0], steps, seed=4)
    finally:
        for env in envs:
            env.close()


def _assert_end_of_step_events(env: gym.Env, steps: int, seed: int) -> None:
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(rng.uniform(-1.0, 1.0, 3).astype(np.float32))
        _assert_end_events(env, info)
        if terminated or truncated:
            env.reset()


def _assert_end_events(env: gym.Env, info: dict[str, Any]) -> None:
    """The step's zone and arena events are those of its final pose (a 10 Hz step)."""
    u = env.unwrapped
    p = np.asarray(info["position"])
    assert info["zone_distance"] == u._zone_distance(p)
    assert info["intrusion"] == (u._zone_distance(p) < 0.0)
    assert info["out_of_arena"] == (not u.arena.contains(info["position"]))


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        ("UavDynamicObstacle-v1", {"case": "4.1"}),
        ("UavRestrictedArea-v1", {"case": "1.2", "action_mode": "waypoint"}),
    ],
)
def test_checks_within_a_step_move_nothing(env_id, kwargs, monkeypatch):
    """At 1 Hz the checks only read poses: the flight, the moving obstacles' tracks and every
    observation are the same bytes with them and without."""
    envs = [gym.make(env_id, decision_hz=1.0, **kwargs) for _ in range(2)]
    try:
        plain = _no_checks_within_steps(envs[1], monkeypatch)
        runs = []
        for env in (envs[0], plain):
            obs, _ = env.reset(seed=5)
            rng = np.random.default_rng(5)
            flight = [pickle.dumps(obs)]
            for _ in range(8):
                obs, _, _, _, info = env.step(rng.uniform(-1.0, 1.0, 3).astype(np.float32))
                flight.append(pickle.dumps((obs, info["position"], info["sim_time"])))
            runs.append(flight)
        assert runs[0] == runs[1]
    finally:
        for env in envs:
            env.close()
