"""What an episode counts as: one rule for the evaluator's summary and the sweep's groups."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from experiments.episodes import EpisodeResult, ending, run_episode, summary
from experiments.sweep import Run, group_summary

ENV = "UavRestrictedArea-v0"


def _episode(seed, end, *, min_zone=1.0, collision=False):
    success = end == "success"
    return EpisodeResult(
        label=f"seed {seed}", seed=seed, success=success, time_s=10.0 if success else math.nan,
        path_m=12.0, shortest_m=11.0, ratio=12.0 / 11.0 if success else math.nan,
        min_zone_m=min_zone, min_separation_m=math.inf, in_zone_s=0.3 if min_zone < 0 else 0.0,
        collision=collision, max_tilt_deg=10.0, policy_ms=0.1, steps=100, end=end,
        scenario={"target": [10.0, 0.0, 2.0], "zones": []}, path=np.zeros((101, 3)),
    )  # fmt: skip


EPISODES = [
    _episode(0, "success"),
    _episode(1, "success", min_zone=-0.2),  # through a zone's edge, and on to the target
    _episode(2, "intrusion", min_zone=-0.5),
    _episode(3, "collision", collision=True),
    _episode(4, "collision", min_zone=-0.1, collision=True),  # into a zone, then the ground
    _episode(5, "time limit"),
    _episode(6, "out_of_arena", min_zone=math.inf),  # no zone at all
]


def _record(episode, run):
    result = episode.row()
    result.pop("scenario")
    return {"key": run.key, "run": run.to_dict(), "result": result, "wall_s": 1.0}


def test_the_rule_reads_each_ending():
    judged = [ending(e.row()) for e in EPISODES]
    assert [j.end for j in judged] == [e.end for e in EPISODES]
    assert [j.success for j in judged] == [True, True, False, False, False, False, False]
    assert [j.collision for j in judged] == [False, False, False, True, True, False, False]
    assert [j.intrusion for j in judged] == [False, True, True, False, True, False, False]
    # A record without zone figures (an env without zones) counts no intrusion.
    assert not ending({"success": False, "collision": True, "end": "collision"}).intrusion


def test_the_summary_and_the_sweep_count_the_same_episodes_alike():
    s = summary(EPISODES)
    records = [_record(e, Run(env=ENV, seed=e.seed)) for e in EPISODES]
    (row,) = group_summary(records)
    assert (s["episodes"], s["collisions"], s["intrusions"]) == (7, 2, 3)
    assert (row["runs"], row["collisions"], row["intrusions"]) == (7, 2, 3)
    assert row["success"] == pytest.approx(s["success_rate"]) == pytest.approx(2 / 7)
    assert [f["end"] for f in s["failures"]] == [
        "intrusion", "collision", "collision", "time limit", "out_of_arena"
    ]  # fmt: skip
    assert row["failures"] == "collision 2, intrusion 1, out_of_arena 1, time limit 1"


def test_a_training_run_counts_its_evaluation_episodes():
    """A training run's figures are its model's evaluation (summed by ``summary``): its group
    counts those episodes, as it would count them flown one run each."""
    flown = EPISODES[:4]
    s = summary(flown)
    run = Run(env=ENV, kind="train", seed=0, train={"eval_seeds": len(flown)})
    result = {
        "model": "ppo.zip", "timesteps": 128, "wall_s": 1.0, "steps_per_s": 128.0,
        "eval_episodes": len(flown), "success": s["success_rate"], "collisions": s["collisions"],
        "intrusions": s["intrusions"], "time_s": s["mean_time_s"], "min_zone_m": s["min_zone_m"],
    }  # fmt: skip
    trained = {"key": run.key, "run": run.to_dict(), "result": result, "wall_s": 1.0}
    (row,) = group_summary([trained])
    one_each = group_summary([_record(e, Run(env=ENV, seed=e.seed)) for e in flown])[0]
    for name in ("success", "collisions", "intrusions"):
        assert row[name] == pytest.approx(one_each[name]), name
    assert (row["success"], row["collisions"], row["intrusions"]) == (0.5, 1, 2)


@pytest.mark.parametrize("env_id", ["UavStaticObstacles-v1", "UavNavigation-v1"])
def test_an_episode_in_wind_on_a_randomised_vehicle_has_its_figures(env_id):
    """The shortest path reads the layout alone, not the wind and vehicle it was flown with."""
    import gymnasium as gym

    from experiments.episodes import make_policy, run_episode

    env = gym.make(env_id, wind={"steady": [1.0, 0.0, 0.0]}, randomize={"mass": 0.05})
    try:
        r = run_episode(env, make_policy("baseline", env, 0), 0, "seed 0")
    finally:
        env.close()
    assert {"wind", "vehicle"} <= set(r.scenario)
    assert r.success and math.isfinite(r.shortest_m) and 1.0 <= r.ratio < 3.0
    # Among obstacles: a clearance to them, and the controller about a step behind its waypoint.
    assert 0.0 < r.min_clearance_m < 5.0
    assert 0.5 < r.tracking_m < 1.5 and abs(r.tracking_z_m) < 0.2


class _IntoTheZone:
    """Flies to the nearest zone's centre at 2 m up and stays there."""

    def __init__(self, max_offset: float) -> None:
        self.max_offset = max_offset

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        zones = np.asarray(obs["zones"]).reshape(-1, 5)
        zone = zones[zones[:, 4] > 0.5][0]  # relative to the UAV: x from, x to, y from, y to
        action = np.zeros(3, dtype=np.float32)
        action[0] = (zone[0] + zone[1]) / 2 / self.max_offset
        action[1] = (zone[2] + zone[3]) / 2 / self.max_offset
        action[2] = (2.0 - float(obs["state"][2])) / self.max_offset
        return np.clip(action, -1, 1), state


def test_an_episode_cut_short_in_a_zone_ends_by_the_time_limit():
    env = gym.make(
        "UavRestrictedArea-v1", case="1.2", terminate_on_intrusion=False, max_episode_steps=120
    )
    try:
        result = run_episode(env, _IntoTheZone(env.unwrapped.max_offset), 0, "1.2")
    finally:
        env.close()
    assert result.steps == 120 and result.in_zone_s > 1.0  # it stayed in the zone
    assert result.end == "time limit" and ending(result.row()).intrusion
    assert summary([result])["failures"][0]["end"] == "time limit"
