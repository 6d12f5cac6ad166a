"""The robustness study's machinery on a few small cells, and what its figures mean."""

from __future__ import annotations

import json
import math

import pytest

from experiments.robustness import (
    Cell,
    Flight,
    Setting,
    cells,
    fly,
    format_table,
    main,
    settings,
    wind_config,
)

CASE = ("UavRestrictedArea-v1", "1.1")


def test_calm_air_and_the_nominal_mass_reach_the_target_of_case_1_1():
    f = fly(CASE[0], 0, Setting(0.0, 0.0, False), case=CASE[1])
    assert f.success and f.end == "success" and not f.collision
    # The baseline keeps the zones' 2 m margin less its radius (1.69 m here).
    assert 1.5 <= f.clearance_m <= 2.0
    # Chasing a waypoint up to 1 m ahead per axis: about 1 m behind it, level with it.
    assert 0.8 <= f.tracking_m <= 1.2
    assert abs(f.tracking_z_m) < 0.1


def test_a_heavier_vehicle_sags_below_its_waypoints_unless_integrated():
    heavy = fly(CASE[0], 0, Setting(0.0, 15.0, False), case=CASE[1])
    integrated = fly(CASE[0], 0, Setting(0.0, 15.0, True), case=CASE[1])
    # 15 % heavier than the model: 0.235 kg the controller does not know, 2.31 N over the
    # position gain of 6 N/m, 0.385 m below its waypoints: more than the 0.3 m goal radius, so
    # it hovers under the target to the time limit. The integral action takes the sag out
    # (the episode's mean is 0.10 m: it holds while the vehicle climbs away from its waypoint
    # at takeoff, and integrates once it is within 0.5 m of its waypoints' height).
    assert heavy.end == "time limit" and not heavy.success
    assert -0.45 <= heavy.tracking_z_m <= -0.33
    assert integrated.success and abs(integrated.tracking_z_m) < 0.15
    (cell_off, cell_on) = cells([heavy, integrated])
    assert (cell_off.success_rate, cell_on.success_rate) == (0.0, 1.0)
    assert cell_off.failures == (0,) and cell_on.failures == ()
    table = format_table([cell_off, cell_on])
    assert "mass +15 %" in table and "0% / 100%" in table  # one row: integral off / on


def test_integral_action_in_calm_air_keeps_the_baselines_margins():
    """Seed 0's restricted area, calm air, nominal mass, integral action on. Integrating
    whenever unsaturated, the integral wound up behind the waypoint the baseline sets ahead
    and the episode ended in a collision (clearance 0.97 m); holding while it chases, it
    reaches the target with the margins it has without integral action."""
    off = fly(CASE[0], 0, Setting(0.0, 0.0, False))
    on = fly(CASE[0], 0, Setting(0.0, 0.0, True))
    assert off.success and on.success and on.end == "success" and not on.collision
    assert on.clearance_m >= 1.4 and abs(on.clearance_m - off.clearance_m) < 0.2


def test_the_settings_and_the_wind():
    points = settings((0.0, 5.0), (-30.0, 0.0), (False,))
    assert [p.label for p in points] == ["nominal", "wind 5 m/s", "mass -30 %"]
    assert wind_config(0.0, 3) is None
    w = wind_config(5.0, 3)
    assert w is not None and w["turbulence"] == {"w20": 5.0, "height": 2.0}
    assert math.hypot(*w["steady"][:2]) == pytest.approx(5.0) and w["steady"][2] == 0.0
    # The direction is the seed's at every speed.
    w10 = wind_config(10.0, 3)
    assert w10 is not None and w10["steady"] == pytest.approx([2 * v for v in w["steady"]])


def test_the_command_line_writes_the_cells_and_the_plot(tmp_path):
    out, plot = tmp_path / "robustness.json", tmp_path / "fig" / "robustness.png"
    argv = ["--envs", "UavDynamicObstacle-v1", "--seeds", "2", "--winds", "0,5", "--masses", "0",
            "--integral", "off", "--json", str(out), "--plot", str(plot)]  # fmt: skip
    assert main([*argv, "--workers", "2"]) == 0
    doc = json.loads(out.read_text())
    assert [c["setting"]["wind"] for c in doc["cells"]] == [0.0, 5.0]
    assert [c["episodes"] for c in doc["cells"]] == [2, 2]
    assert len(doc["flights"]) == 4 and doc["wall_s"] > 0
    pytest.importorskip("matplotlib")
    assert plot.stat().st_size > 10_000
    # Flown in worker processes, the flights are the ones flown here.
    here = fly("UavDynamicObstacle-v1", 1, Setting(5.0, 0.0, False))
    there = doc["flights"][3]
    assert there["seed"] == 1 and there["setting"]["wind"] == 5.0
    for key in ("success", "end", "clearance_m", "tracking_m", "tracking_z_m"):
        assert there[key] == getattr(here, key), key


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--winds", "0,40"], "expected numbers in [0, 30] m/s, got '40'"),
        (["--masses", "60"], "expected numbers in [-50, 50] %, got '60'"),
        (["--envs", "UavRestrictedArea-v0"], "unknown env 'UavRestrictedArea-v0'"),
        (["--plot", "figure.jpg"], "--plot must name a .png file, got 'figure.jpg'"),
        (["--seeds", "0"], "--seeds must be a positive count"),
        (["--workers", "0"], "--workers must be a positive count"),
        (["--integral", "maybe"], "invalid choice: 'maybe'"),
    ],
)
def test_bad_study_arguments(argv, message, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    assert message in capsys.readouterr().err


def _cell(setting: Setting, successes: int, episodes: int) -> Cell:
    return Cell(
        env="UavNavigation-v1", setting=setting, episodes=episodes,
        success_rate=successes / episodes, clearance_mean_m=1.0, clearance_min_m=0.5,
        tracking_m=1.0, tracking_z_m=0.0, collisions=0,
        failures=tuple(range(episodes - successes)),
    )  # fmt: skip


def test_the_success_rate_reads_100_only_if_every_episode_succeeded():
    table = format_table([_cell(Setting(0.0, 0.0, False), 199, 200),
                          _cell(Setting(0.0, 0.0, True), 200, 200)])  # fmt: skip
    assert "99.5% / 100%" in table
    table = format_table([_cell(Setting(5.0, 0.0, False), 1, 200)])
    assert " 0.5% " in table


@pytest.mark.parametrize(
    ("integral", "footer"),
    [
        ("both", "pairs are integral action off / on (gain 2 N/(m s))"),
        ("on", "; entries are integral action on (gain 2 N/(m s))"),
        ("off", "; entries are integral action off\n"),
    ],
)
def test_the_footer_names_the_integral_setting_flown(integral, footer, monkeypatch, capsys):
    """``--integral on`` or ``off`` shows one value per entry: no 'pairs' of off / on."""
    import experiments.robustness as robustness

    def fake(envs, points, seeds, workers=1, progress=None):
        return [Flight(env=e, seed=s, setting=p, success=True, end="success", clearance_m=1.0,
                       tracking_m=1.0, tracking_z_m=0.0, collision=False)
                for e in envs for p in points for s in seeds]  # fmt: skip

    monkeypatch.setattr(robustness, "study", fake)
    argv = ["--envs", "UavRestrictedArea-v1", "--seeds", "1", "--winds", "0", "--masses", "0"]
    assert main([*argv, "--integral", integral]) == 0
    out = capsys.readouterr().out
    assert footer in out
    assert ("pairs" in out) == (integral == "both")
    assert ("100% / 100%" in out) == (integral == "both")
