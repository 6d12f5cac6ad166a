"""Bad input at the base env's and the restricted-area env's boundaries, as a table.

Every row passes one bad (or borderline) value to ``gym.make`` kwargs, ``reset`` (its seed,
its options and replayed scenarios) or ``step``, and states the error that must name the
argument and what is allowed, or, for a legitimate borderline value, checks that it works.
The harness is ``tests/bad_input.py``; rows that allocated gigabytes before their check
existed run isolated (a memory cap and a timeout).
"""

from __future__ import annotations

import pytest
from bad_input import Bad, check

PRE = """
from uav_nav_env.envs.base import RewardWeights
from uav_nav_env.envs.restricted_area import UavRestrictedAreaEnv
from uav_nav_env.sensors import Odometry, OdometryNoise
from uav_nav_env.sim import SimConfig

R = "UavRestrictedArea-v0"
SCENARIO = {"start": [0, 0, 0], "target": [12, 0, 2], "zones": [[4, 8, -3, 3]]}


def replay(scenario, **kwargs):
    env = gym.make(R, **kwargs)
    try:
        return env.reset(seed=0, options={"scenario": {**SCENARIO, **scenario}})
    finally:
        env.close()


def step(action, **kwargs):
    env = gym.make(R, case="1.1", **kwargs)
    try:
        env.reset(seed=0)
        return env.step(action)
    finally:
        env.close()


def fly_to_target(env, steps=100):
    # Straight at the target; returns the last info and whether any step intruded.
    obs, info = env.reset(seed=0)
    intruded = info["intrusion"]
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(np.clip(obs["target"], -1, 1))
        intruded = intruded or info["intrusion"]
        if terminated or truncated:
            break
    return info, intruded
"""


def row(id: str, code: str, match: str = "", **kwargs: object) -> Bad:
    """A row whose code sees the helpers in ``PRE`` besides the harness's own."""
    return Bad(id, PRE + code, match, **kwargs)  # type: ignore[arg-type]


TRIPLE = r"must be 3 numbers \(x, y, z\)"
ZONES = r"zones must be a list of zones \(xmin, xmax, ymin, ymax\)"
RIG = (r"a rig is a preset name \(\['front', 'surround'\]\) or a list of at least one "
       r"DepthCameraConfig")  # fmt: skip
ACTION = r"action must be 3 real numbers \(shape \(3,\), float or int\)"
SHAPE = r"action must have shape \(3,\), the action space's, got shape"
BOUND = r"beyond the observation bound of \+-1000 m \(POSITION_BOUND\)"
AIRFRAME = r"the airframe \(radius 0\.315 m\) would be in the zone there; keep"
INTS = r"must be an int in"

# -- a custom layout's lists and triples ---------------------------------------------------------
LAYOUT = [
    row("target-int", "gym.make(R, target=5, zones=[])", rf"target {TRIPLE}, got 5"),
    row("target-string", "gym.make(R, target='abc', zones=[])", rf"target {TRIPLE}, got 'abc'"),
    row("target-two-numbers", "gym.make(R, target=(5, 0), zones=[])", rf"target {TRIPLE}"),
    row("target-of-strings", "gym.make(R, target=np.array(['5', '0', '2']), zones=[])",
        rf"target {TRIPLE}"),
    row("target-inf", "gym.make(R, target=(np.inf, 0, 2), zones=[])", r"target must be finite"),
    row("target-missing", "gym.make(R, zones=[])",
        r"a custom layout needs target and zones; missing \['target'\]"),
    row("start-int", "gym.make(R, target=(5, 0, 2), zones=[], start=5)",
        rf"start {TRIPLE}, got 5"),
    row("start-nan", "gym.make(R, target=(5, 0, 2), zones=[], start=(np.nan, 0, 0))",
        r"start must be finite"),
    row("start-none-is-the-default",
        "env = make(R, target=(5, 0, 2), zones=[], start=None)\n"
        "assert env.unwrapped.fixed.start == (0.0, 0.0, 0.0)\n", error=None),
    row("start-with-a-case-is-not-ignored", "gym.make(R, case='1.1', start=(1, 0, 0))",
        r"give either case or target and zones and start, not both"),
    row("start-without-target-is-not-ignored", "gym.make(R, start=(1, 0, 0))",
        r"a custom layout needs target and zones; missing \['target', 'zones'\]"),
    row("zones-int", "gym.make(R, target=(5, 0, 2), zones=5)", rf"{ZONES}, got 5"),
    row("zones-string", "gym.make(R, target=(5, 0, 2), zones='abcd')",
        rf"{ZONES}, got 'abcd'"),
    row("zones-mapping", "gym.make(R, target=(5, 0, 2), zones={'xmin': 1})", ZONES),
    row("zone-int", "gym.make(R, target=(5, 0, 2), zones=[5])",
        r"zones\[0\] must be 4 numbers \(xmin, xmax, ymin, ymax\), m, got 5"),
    row("zone-three-numbers", "gym.make(R, target=(5, 0, 2), zones=[(8, 9, 1)])",
        r"zones\[0\] must be 4 numbers \(xmin, xmax, ymin, ymax\)"),
    row("zone-string-edge", "gym.make(R, target=(5, 0, 2), zones=[(8, 9, 'a', 4)])",
        r"zones\[0\] ymin must be a finite number, got 'a'"),
    row("zone-nan-edge",
        "gym.make(R, target=(5, 0, 2), zones=[(8, 9, -1, 1), (8, 9, np.nan, 4)])",
        r"zones\[1\] ymin must be finite"),
    row("zone-inverted", "gym.make(R, target=(5, 0, 2), zones=[(9, 8, -1, 1)])",
        r"zones\[0\] needs xmin < xmax"),
    row("numpy-layout-works",
        "env = make(R, target=np.array([20.0, 0, 2]), zones=np.array([[10, 15, -4, 4]]))\n"
        "assert env.unwrapped.fixed.zones[0].as_tuple() == (10.0, 15.0, -4.0, 4.0)\n",
        error=None),
    row("case-int", "gym.make(R, case=5)", r"unknown case 5; Table I has \['1\.1'"),
    row("case-list", "gym.make(R, case=['1.1'])", r"unknown case \['1\.1'\]; Table I has"),
    row("too-many-zones", "gym.make(R, target=(30, 0, 2), zones=[(5, 6, -1, 1)] * 5)",
        r"layout has 5 zones but max_zones is 4; raise max_zones"),
]  # fmt: skip

# -- where start and target may lie --------------------------------------------------------------
RING = "[(8, 22, -7, -5), (8, 22, 5, 7), (8, 10, -5, 5), (20, 22, -5, 5)]"
"""Four zones that wall the point (15, 0) in."""

PLACES = [
    # Refused at make: accepted before, the target could not be reached without intrusion.
    row("target-walled-in-by-zones", f"gym.make(R, target=(15, 0, 2), zones={RING})",
        r"layout has no path from the start \(0\.0, 0\.0, 0\.0\) to the target \(15\.0, 0\.0, "
        r"2\.0\) that keeps the airframe out of the zones: grown by 0\.365 m"),
    # A gap the airframe passes (0.8 m against its 0.73 m grown width) is no wall.
    row("target-behind-a-gap-the-airframe-passes",
        "gym.make(R, target=(15, 0, 2), zones=[(8, 22, -7, -5), (8, 22, 5, 7), "
        "(8, 10, -5, -0.4), (8, 10, 0.4, 5), (20, 22, -5, 5)], max_zones=5)", error=None),
    row("target-0.1-m-outside-a-zone",
        "gym.make(R, target=(9.9, 0, 2), zones=[(10, 15, -4, 4)])",
        rf"layout target \(9\.9, 0\.0, 2\.0\) is 0\.1 m from zones\[0\].*{AIRFRAME} target"),
    row("start-0.1-m-outside-a-zone",
        "gym.make(R, target=(10, -1, 2), zones=[(-5, 20, 0.1, 5)])",
        rf"layout start \(0\.0, 0\.0, 0\.0\) is 0\.1 m from zones\[0\].*{AIRFRAME} start "
        r"more than 0\.365 m \(radius \+ ZONE_CLEARANCE\)"),
    row("start-at-the-airframe-radius",
        "gym.make(R, target=(10, -1, 2), zones=[(-5, 20, 0.315, 5)])",
        r"layout start .* is 0\.315 m from zones\[0\]"),
    row("target-just-beyond-the-clearance-is-reachable",
        "env = gym.make(R, start=(6, 0, 0), target=(9.625, 0, 2), zones=[(10, 15, -4, 4)])\n"
        "info, intruded = fly_to_target(env)\n"
        "env.close()\n"
        "assert info['is_success'] and not intruded, info\n", error=None),
    row("start-just-beyond-the-clearance-begins-outside",
        "env = gym.make(R, target=(10, -1, 2), zones=[(-5, 20, 0.366, 5)])\n"
        "info, intruded = fly_to_target(env)\n"
        "env.close()\n"
        "assert info['is_success'] and not intruded, info\n", error=None),
    row("clearance-follows-the-vehicle",
        "make(R, vehicle='hummingbird', target=(9.66, 0, 2), zones=[(10, 15, -4, 4)])\n"
        "gym.make(R, target=(9.66, 0, 2), zones=[(10, 15, -4, 4)])\n",
        r"layout target .* is 0\.34 m from zones\[0\]"),
    row("target-inside-a-zone", "gym.make(R, target=(12, 0, 2), zones=[(10, 15, -4, 4)])",
        r"target \(12\.0, 0\.0, 2\.0\) lies inside restricted zone 0"),
    row("start-equals-target", "gym.make(R, start=(5, 0, 0), target=(5, 0, 0), zones=[])",
        r"layout target \(5\.0, 0\.0, 0\.0\) is 0 m from the start .*within goal_radius "
        r"\(0\.3 m\): the episode would succeed before the first step"),
    row("target-within-goal-radius", "gym.make(R, target=(0.1, 0, 0.2), zones=[])",
        r"within goal_radius \(0\.3 m\)"),
    row("goal-radius-covering-a-case", "gym.make(R, case='1.2', goal_radius=50)",
        r"layout target \(10\.0, 3\.0, 2\.0\) is .* within goal_radius \(50 m\)"),
    row("target-beyond-the-observation-bound", "gym.make(R, target=(1500, 0, 2), zones=[])",
        rf"layout target \(1500\.0, 0\.0, 2\.0\) has x = 1500 m, {BOUND}"),
    row("target-1e300", "gym.make(R, target=(0, 1e300, 2), zones=[])",
        rf"has y = 1e\+300 m, {BOUND}"),
    row("zone-beyond-the-observation-bound",
        "gym.make(R, target=(5, 0, 2), zones=[(2000, 2010, -1, 1)])",
        rf"layout zones\[0\] xmin = 2000 m lies {BOUND}"),
    row("arena-beyond-the-observation-bound",
        "gym.make(R, target=(995, 0, 2), zones=[], map_resolution=5.0)",
        rf"layout's arena .* \(the layout plus its margin\) reaches {BOUND}"),
    row("arena-wider-than-the-relative-observations",
        "gym.make(R, start=(-600, 0, 0), target=(600, 0, 2), zones=[], map_resolution=5.0)",
        r"layout's arena spans \(1220\.0, 20\.0, 8\.5\) m, more than the 1000 m "
        r"\(POSITION_BOUND\)"),
    row("arena-of-3e8-cells-fits-the-sparse-map", "gym.make(R, target=(450, 450, 2), zones=[])",
        error=None),
    row("arena-beyond-the-map-memory-cap-refused-at-make",
        "gym.make(R, target=(450, 450, 2), zones=[], map_resolution=0.01, map_window_cell=0.16)",
        r"layout's arena \(470\.0, 470\.0, 8\.5\) m at 0\.01 m spans 47008 x 47008 x 864 cells, "
        r"3\.729e\+09 bricks of 8 x 8 x 8; the map's fixed tables .* more than "
        r"max_memory_bytes=2147483648 \(2048 MiB\)"),
    row("arena-beyond-the-octomap-cell-limit-refused-at-make",
        "gym.make(R, target=(450, 450, 2), zones=[], map_backend='octomap')",
        r"layout's arena \(470\.0, 470\.0, 8\.5\) m at 0\.2 m spans 3\.13e\+08 cells, more "
        r"than the 64000000 \(MAX_CELLS\) the octomap backend maps"),
    row("a-large-arena-that-fits-works-and-is-counted-as-the-map-counts",
        "from uav_nav_env.envs.base import map_cells\n"
        "env = gym.make(R, target=(200, -7.3, 2.9), zones=[(50, 60, -13.7, 5)])\n"
        "env.reset(seed=0)\n"
        "cells, arena = env.unwrapped.map.num_cells, env.unwrapped.arena\n"
        "env.close()\n"
        "assert cells == map_cells(arena, 0.2) > 2_000_000, cells\n", error=None),
    row("no-random-layout-fits-the-map", "gym.make(R, map_resolution=0.04, map_backend='octomap')",
        r"random layouts span at least \(35\.0, 20\.0, 7\.5\) m, which no map holds at "
        r"map_resolution 0\.04 m with map_backend 'octomap': .* more than the 64000000"),
]  # fmt: skip

# -- numbers -------------------------------------------------------------------------------------
NUMBERS = [
    row("physics-hz-string", "gym.make(R, physics_hz='240')",
        r"physics_hz must be a number in \[10, 10000\] Hz, got '240'"),
    row("physics-hz-none", "gym.make(R, physics_hz=None)",
        r"physics_hz must be a number in \[10, 10000\] Hz, got None"),
    row("physics-hz-nan", "gym.make(R, physics_hz=float('nan'))",
        r"physics_hz must be a number in \[10, 10000\] Hz, got nan"),
    row("physics-hz-bool", "gym.make(R, physics_hz=True)", r"physics_hz must be a number"),
    row("decision-hz-string", "gym.make(R, decision_hz='10')",
        r"decision_hz must be a number in \[0\.1, 240\] Hz, got '10'"),
    row("decision-hz-faster-than-physics", "gym.make(R, decision_hz=1000)",
        r"decision_hz must be a number in \[0\.1, 240\] Hz, got 1000"),
    row("decision-hz-of-a-million-substeps", "gym.make(R, decision_hz=1e-6)",
        r"decision_hz must be a number in \[0\.1, 240\] Hz, got 1e-06"),
    row("decision-hz-not-dividing-physics-hz", "gym.make(R, decision_hz=7)",
        r"physics_hz \(240\) must be a whole multiple of decision_hz \(7\); 34\.29 physics "),
    row("max-offset-string", "gym.make(R, max_offset='far')",
        r"max_offset must be a number in \(0, 100\] m, got 'far'"),
    row("max-offset-zero", "gym.make(R, max_offset=0)",
        r"max_offset must be a number in \(0, 100\] m, got 0"),
    row("max-offset-inf", "gym.make(R, max_offset=float('inf'))",
        r"max_offset must be a number in \(0, 100\] m, got inf"),
    row("max-offset-array", "gym.make(R, max_offset=np.array([1.0]))",
        r"max_offset must be a number in \(0, 100\] m, got array\(\[1\.\]\)"),
    row("max-speed-string", "gym.make(R, max_speed='2')",
        r"max_speed must be a number in \(0, 50\] m/s, got '2'"),
    row("max-speed-beyond-the-observation", "gym.make(R, max_speed=1e9)",
        r"max_speed must be a number in \(0, 50\] m/s, got 1000000000\.0"),
    row("braking-with-waypoints", "gym.make(R, braking=2.0)",
        r"braking caps velocity actions: it needs action_mode='velocity', got "
        r"action_mode='waypoint' with braking=2"),
    row("braking-negative", "gym.make(R, braking=-1, action_mode='velocity')",
        r"braking must be a number in \(0, 20\] m/s\^2, got -1"),
    row("braking-string", "gym.make(R, braking='2', action_mode='velocity')",
        r"braking must be a number in \(0, 20\] m/s\^2, got '2'"),
    row("braking-nan", "gym.make(R, braking=float('nan'), action_mode='velocity')",
        r"braking must be a number in \(0, 20\] m/s\^2, got nan"),
    row("max-yaw-rate-none", "gym.make(R, max_yaw_rate=None)",
        r"max_yaw_rate must be a number in \(0, 50\] rad/s, got None"),
    row("goal-radius-string", "gym.make(R, goal_radius='0.3')",
        r"goal_radius must be a positive number, got '0\.3'"),
    row("goal-radius-negative", "gym.make(R, goal_radius=-1)",
        r"goal_radius must be a positive number, got -1"),
    row("map-resolution-word", "gym.make(R, map_resolution='fine')",
        r"map_resolution must be a number in \[0\.01, 5\] m, got 'fine'"),
    row("map-resolution-none", "gym.make(R, map_resolution=None)",
        r"map_resolution must be a number in \[0\.01, 5\] m, got None"),
    row("map-resolution-zero", "gym.make(R, map_resolution=0)",
        r"map_resolution must be a number in \[0\.01, 5\] m, got 0"),
    row("map-window-cell-string", "gym.make(R, map_window_cell='x')",
        r"map_window_cell must be a positive number, got 'x'"),
    row("map-window-cell-not-a-power-of-two", "gym.make(R, map_window_cell=0.6)",
        r"map_window_cell must be the map resolution \(0\.2 m\) times 1, 2, 4, 8 or 16, "
        r"got 0\.6"),
    row("numpy-scalars-are-numbers",
        "env = gym.make(R, case='1.1', max_offset=np.float32(1.5), max_speed=np.float64(2),\n"
        "               decision_hz=np.int64(20), physics_hz=np.float32(240),\n"
        "               goal_radius=np.float16(0.5), map_resolution=np.float64(0.2),\n"
        "               max_zones=np.int32(3), sensor_every=np.int64(2))\n"
        "env.reset(seed=0)\n"
        "env.step(np.zeros(3))\n"
        "u = env.unwrapped\n"
        "env.close()\n"
        "assert u.substeps == 12 and u.max_offset == 1.5 and type(u.max_zones) is int\n"
        "assert env.observation_space['zones'].shape == (15,)\n", error=None),
    row("zero-d-arrays-are-numbers",
        "env = make(R, case='1.1', max_offset=np.array(1.5), decision_hz=np.asarray(20.0),\n"
        "           max_zones=np.array(3), goal_radius=np.array(0.5))\n"
        "u = env.unwrapped\n"
        "assert (u.substeps, u.max_offset, u.max_zones, u.goal_radius) == (12, 1.5, 3, 0.5)\n",
        error=None),
]  # fmt: skip

# -- sizes ---------------------------------------------------------------------------------------
SIZES = [
    row("max-zones-a-billion", "gym.make(R, max_zones=10**9)",
        rf"max_zones {INTS} \[1, 64\], got 1000000000", isolated=True),
    row("max-zones-bool", "gym.make(R, max_zones=True)", rf"max_zones {INTS} \[1, 64\], got True"),
    row("max-zones-float", "gym.make(R, max_zones=4.0)", rf"max_zones {INTS} \[1, 64\], got 4\.0"),
    row("max-zones-64-works",
        "env = gym.make(R, max_zones=64)\n"
        "assert env.observation_space['zones'].shape == (320,)\n", error=None),
    row("max-obstacles-a-million", "gym.make(R, max_obstacles=10**6)",
        rf"max_obstacles {INTS} \[1, 16\], got 1000000", isolated=True),
    row("max-obstacles-float", "gym.make(R, max_obstacles=2.0)",
        rf"max_obstacles {INTS} \[1, 16\], got 2\.0"),
    row("obstacle-history-ten-million", "gym.make(R, obstacle_history=10**7)",
        rf"obstacle_history {INTS} \[1, 1000\], got 10000000", isolated=True),
    row("obstacle-history-bool", "gym.make(R, obstacle_history=True)",
        rf"obstacle_history {INTS} \[1, 1000\], got True"),
    row("largest-obstacle-block-works",
        "env = gym.make(R, max_obstacles=16, obstacle_history=1000)\n"
        "assert env.observation_space['obstacles'].shape == (64000,)\n", error=None),
    row("sensor-every-float", "gym.make(R, sensor_every=1.5)",
        r"sensor_every must be a positive int, got 1\.5"),
    row("sensor-every-bool", "gym.make(R, sensor_every=True)",
        r"sensor_every must be a positive int, got True"),
    row("max-offset-1000", "gym.make(R, max_offset=1000)",
        r"max_offset must be a number in \(0, 100\] m, got 1000", isolated=True),
    row("default-window-follows-max-offset", "gym.make(R, max_offset=100)",
        r"the default map_window \(max_offset \+ 1 = 101 m, 1 m up\) at 0\.2 m cells is "
        r"1011 x 1011 x 11 = 1\.12e\+07 cells, more than the 1048576 a local_map window may "
        r"have \(MAX_WINDOW_CELLS\); give a smaller max_offset"),
    row("large-offset-with-a-small-window-works",
        "env = gym.make(R, max_offset=100, map_window=(2, 2, 1))\n"
        "assert env.unwrapped.window_shape == (21, 21, 11)\n", error=None),
    row("map-window-huge", "gym.make(R, map_window=(1e4, 1e4, 10))",
        r"map_window \(10000\.0, 10000\.0, 10\.0\) m at 0\.2 m cells is 100001 x 100001 x 101 "
        r"= 1\.01e\+12 cells, more than the 1048576", isolated=True),
    row("map-window-int", "gym.make(R, map_window=5)", rf"map_window {TRIPLE}, got 5"),
    row("map-window-negative", "gym.make(R, map_window=(1, -1, 1))",
        r"map_window must be 3 positive half extents \(x, y, z\), m, got \(1, -1, 1\)"),
    row("map-window-nan", "gym.make(R, map_window=(1, float('nan'), 1))",
        r"map_window must be finite"),
    row("fine-map-default-window", "gym.make(R, map_resolution=0.01)",
        r"the default map_window .* at 0\.01 m cells is 401 x 401 x 201 = 3\.23e\+07 cells"),
]  # fmt: skip

# -- kinds and choices ---------------------------------------------------------------------------
KINDS = [
    row("vehicle-unknown", "gym.make(R, vehicle='nope')",
        r"unknown vehicle 'nope'; choose one of \['firefly', 'hummingbird'\] or pass "
        r"VehicleParams"),
    row("vehicle-list", "gym.make(R, vehicle=['firefly'])",
        r"unknown vehicle \['firefly'\]; choose one of"),
    row("action-mode-unknown", "gym.make(R, action_mode='teleport')",
        r"action_mode must be one of \['velocity', 'waypoint'\], got 'teleport'"),
    row("action-mode-list", "gym.make(R, action_mode=['waypoint'])",
        r"action_mode must be one of \['velocity', 'waypoint'\], got \['waypoint'\]"),
    row("yaw-mode-none", "gym.make(R, yaw_mode=None)",
        r"yaw_mode must be one of \['fixed', 'travel'\], got None"),
    row("render-mode-unknown", "UavRestrictedAreaEnv(render_mode='ansi')",
        r"render_mode must be None or one of \['human', 'rgb_array'\], got 'ansi'"),
    row("render-mode-list", "UavRestrictedAreaEnv(render_mode=['rgb_array'])",
        r"render_mode must be None or one of \['human', 'rgb_array'\], got \['rgb_array'\]"),
    row("render-view-unknown", "gym.make(R, render_view='fpv')",
        r"render_view must be one of \['chase', 'overview', 'top'\], got 'fpv'"),
    row("render-view-none", "gym.make(R, render_view=None)",
        r"render_view must be one of \['chase', 'overview', 'top'\], got None"),
    row("render-size-small", "gym.make(R, render_size=8)",
        r"render_size must be an int or \(width, height\), pixels, each an int in \[16, 4096\], "
        r"got 8"),
    row("render-size-triple", "gym.make(R, render_size=(64, 48, 3))",
        r"render_size must be an int or \(width, height\).*got \(64, 48, 3\)"),
    row("render-size-float", "gym.make(R, render_size=(64.5, 48))",
        r"render_size must be an int or \(width, height\).*got \(64\.5, 48\)"),
    row("render-size-string", "gym.make(R, render_size='480')",
        r"render_size must be an int or \(width, height\).*got '480'"),
    row("depth-method-unknown", "gym.make(R, depth_method='lidar')",
        r"depth_method must be one of \['auto', 'raycast', 'render'\], got 'lidar'"),
    row("depth-method-none", "gym.make(R, depth_method=None)",
        r"depth_method must be one of \['auto', 'raycast', 'render'\], got None"),
    row("map-backend-unknown", "gym.make(R, map_backend='voxblox')",
        r"unknown map backend 'voxblox'; choose from \['octomap', 'octree'\]"),
    row("map-backend-none", "gym.make(R, map_backend=None)",
        r"unknown map backend None; choose from"),
    row("rig-int", "gym.make(R, rig=5)", rf"{RIG}, got 5"),
    row("rig-none", "gym.make(R, rig=None)", rf"{RIG}, got None"),
    row("rig-list-of-ints", "gym.make(R, rig=[1, 2])", rf"{RIG}, got \[1, 2\]"),
    row("rig-empty", "gym.make(R, rig=[])", rf"{RIG}, got \[\]"),
    row("rig-unknown-preset", "gym.make(R, rig='nope')",
        r"unknown sensor rig 'nope'; choose from \['front', 'surround'\]"),
    row("terminate-on-intrusion-no", "gym.make(R, terminate_on_intrusion='no')",
        r"terminate_on_intrusion must be True or False, got 'no'"),
    row("terminate-on-intrusion-zero", "gym.make(R, terminate_on_intrusion=0)",
        r"terminate_on_intrusion must be True or False, got 0"),
    row("terminate-on-intrusion-numpy-bool-works",
        "env = gym.make(R, terminate_on_intrusion=np.bool_(False))\n"
        "assert env.unwrapped.terminate_on_intrusion is False\n", error=None),
    row("reward-weights-mapping-works",
        "env = gym.make(R, case='1.1', reward_weights={'goal': 1.0, 'time': 0.5})\n"
        "env.reset(seed=0)\n"
        "*_, info = env.step(np.zeros(3))\n"
        "env.close()\n"
        "assert info['reward_time'] == -0.5 and env.unwrapped.weights.goal == 1.0\n"
        "assert env.unwrapped.weights.intrusion == RewardWeights().intrusion\n", error=None),
    row("reward-weights-unknown-name", "gym.make(R, reward_weights={'gaol': 1.0})",
        r"unknown reward_weights keys \['gaol'\]; allowed \['clearance', 'clearance_margin', "
        r"'collision', 'goal'"),
    row("reward-weights-negative-clearance", "gym.make(R, reward_weights={'clearance': -1.0})",
        r"reward_weights clearance must be a finite number >= 0, got -1.0"),
    row("reward-weights-int", "gym.make(R, reward_weights=5)",
        r"reward_weights must be a RewardWeights, a mapping of its fields \['progress', 'goal'"),
    row("reward-weight-negative", "gym.make(R, reward_weights={'goal': -1})",
        r"reward_weights goal must be a finite number >= 0, got -1"),
    row("reward-weight-string", "gym.make(R, reward_weights={'goal': '1'})",
        r"reward_weights goal must be a finite number >= 0, got '1'"),
    row("reward-weight-bool", "gym.make(R, reward_weights=RewardWeights(time=True))",
        r"reward_weights time must be a finite number >= 0, got True"),
    row("odometry-noise-float", "gym.make(R, odometry_noise=0.1)",
        r"odometry_noise must be an OdometryNoise or None, got 0\.1"),
    row("odometry-noise-mapping", "gym.make(R, odometry_noise={'position': 0.1})",
        r"odometry_noise must be an OdometryNoise or None"),
    row("odometry-noise-of-numpy-floats-works",
        "noise = OdometryNoise(position=np.float32(0.01), attitude=np.float64(0.001))\n"
        "make(R, case='1.1', odometry_noise=noise)\n"
        "assert type(noise.position) is float\n", error=None),
    row("odometry-noise-string", "OdometryNoise(velocity='0.1')",
        r"noise velocity must be a non-negative std \(a finite number >= 0\), got '0\.1'"),
    row("odometry-given-a-float", "Odometry(0.1)",
        r"noise must be an OdometryNoise or None, got 0\.1"),
    row("odometry-given-a-seed", "Odometry(OdometryNoise(position=0.1), 5)",
        r"rng must be a np\.random\.Generator or None, got 5"),
    row("sim-config-gravity-string", "SimConfig(gravity='9.8')",
        r"gravity must be a number in \[0, 1000\] m/s\^2, got '9\.8'"),
    row("sim-config-solver-iterations-bool", "SimConfig(solver_iterations=True)",
        rf"solver_iterations {INTS} \[1, 10000\], got True"),
    row("sim-config-ground-string", "SimConfig(ground='yes')",
        r"ground must be True or False, got 'yes'"),
]  # fmt: skip

# -- reset: seed, options, replayed scenarios ----------------------------------------------------
RESET = [
    row("seed-string", "gym.make(R).reset(seed='1')", r"seed must be an int >= 0, got '1'"),
    row("seed-negative", "gym.make(R).reset(seed=-1)", r"seed must be an int >= 0, got -1"),
    row("seed-bool", "gym.make(R).reset(seed=True)", r"seed must be an int >= 0, got True"),
    row("seed-numpy-int-works",
        "a = gym.make(R)\nb = gym.make(R)\n"
        "x, _ = a.reset(seed=np.int64(3))\ny, _ = b.reset(seed=3)\na.close()\nb.close()\n"
        "assert all(np.array_equal(x[k], y[k]) for k in x)\n", error=None),
    row("replay-integer-beyond-a-float", "replay({'target': [10**400, 0, 2]})",
        r"target must be finite, got an integer of 1329 bits, beyond a float's range"),
    row("difficulty-integer-beyond-a-float", "gym.make(R, difficulty=10**400)",
        r"difficulty must be finite, got an integer of 1329 bits"),
    row("replay-unknown-keys-of-mixed-types", "replay({1: 0, 'foo': 0})",
        r"unknown scenario keys \['foo', 1\]; allowed \['name', 'start', 'target', 'zones'\]"),
    row("options-not-a-mapping", "gym.make(R).reset(options=5)",
        r"options must be a mapping such as \{'scenario': info\['scenario'\]\}, got int 5"),
    row("options-unknown-key", "gym.make(R).reset(options={'scenaro': {}})",
        r"unknown reset option\(s\) \['scenaro'\]; UavRestrictedAreaEnv takes \['scenario'\]"),
    row("replay-not-a-mapping", "gym.make(R).reset(options={'scenario': 5})",
        r"options\['scenario'\]: a scenario is a mapping, got int"),
    row("replay-unknown-key", "replay({'gale': 3})",
        r"options\['scenario'\]: unknown scenario keys \['gale'\]; allowed"),
    row("replay-wind-not-a-mapping", "replay({'wind': 3})",
        r"options\['scenario'\]: replayed scenario wind must be None, a WindConfig or a "
        r"mapping with keys \['steady', 'gusts'"),
    row("replay-missing-key", "gym.make(R).reset(options={'scenario': {'start': [0, 0, 0]}})",
        r"options\['scenario'\]: scenario is missing \['target', 'zones'\]"),
    row("replay-zones-int", "replay({'zones': 5})", rf"options\['scenario'\]: {ZONES}, got 5"),
    row("replay-zone-of-strings", "replay({'zones': ['abcd']})",
        r"options\['scenario'\]: zones\[0\] must be 4 numbers"),
    row("replay-target-none", "replay({'target': None})",
        rf"options\['scenario'\]: target {TRIPLE}, got None"),
    row("replay-start-string", "replay({'start': 'abc'})",
        rf"options\['scenario'\]: start {TRIPLE}, got 'abc'"),
    row("replay-name-int", "replay({'name': 5})",
        r"options\['scenario'\]: scenario name must be a string, got 5"),
    row("replay-too-many-zones", "replay({'zones': [[4, 5, -3, 3]] * 5})",
        r"replayed scenario has 5 zones but max_zones is 4"),
    row("replay-target-beyond-the-bound", "replay({'target': [1500, 0, 2]})",
        rf"replayed scenario target \(1500\.0, 0\.0, 2\.0\) has x = 1500 m, {BOUND}"),
    row("replay-target-near-a-zone", "replay({'target': [8.2, 0, 2]})",
        rf"replayed scenario target \(8\.2, 0\.0, 2\.0\) is 0\.2 m from zones\[0\].*{AIRFRAME}"),
    row("replay-start-is-the-target", "replay({'target': [0, 0, 0.05]})",
        r"replayed scenario target .* within goal_radius \(0\.3 m\)"),
    row("replay-arena-too-large", "replay({'target': [450, 450, 2]}, map_backend='octomap')",
        r"replayed scenario's arena \(470\.0, 473\.0, 8\.5\) m at 0\.2 m spans .* more than "
        r"the 64000000 \(MAX_CELLS\) the octomap backend maps"),
    row("step-after-a-refused-reset",
        "env = gym.make(R)\nenv.reset(seed=0)\n"
        "try:\n    env.reset(options={'scenario': {**SCENARIO, 'zones': 5}})\n"
        "except ValueError:\n    pass\n"
        "env.step(np.zeros(3))\n", r"call reset\(\) before step\(\)", error=RuntimeError),
    row("replay-round-trip-works",
        "_, info = replay({})\n_, again = replay(info['scenario'])\n"
        "assert again['scenario'] == info['scenario'] == {'name': 'custom', "
        "'start': [0.0, 0.0, 0.0], 'target': [12.0, 0.0, 2.0], 'zones': [[4.0, 8.0, -3.0, 3.0]]}\n",
        error=None),
]  # fmt: skip

# -- step ----------------------------------------------------------------------------------------
STEP = [
    row("action-complex", "step(np.array([1j, 0, 0]))",
        rf"{ACTION}, got array\(\[0\.\+1\.j.* of dtype complex128"),
    row("action-complex-list", "step([0.5 + 2j, 0, 0])",
        rf"{ACTION}, got \[\(0\.5\+2j\), 0, 0\] of dtype complex128"),
    row("action-string", "step('abc')", rf"{ACTION}, got 'abc'"),
    row("action-list-of-strings", "step(['1', '0', '0'])", rf"{ACTION}, got \['1', '0', '0'\]"),
    row("action-object-array", "step(np.array([1, None, 0], dtype=object))",
        rf"{ACTION}, got array\(\[1, None, 0\], dtype=object\)"),
    row("action-dict", "step({'x': 1})", rf"{ACTION}, got \{{'x': 1\}}"),
    row("action-none", "step(None)", rf"{ACTION}, got None"),
    row("action-bools", "step([True, False, True])",
        rf"{ACTION}, got \[True, False, True\] of dtype bool"),
    row("action-ragged", "step([[1, 0], [0]])", rf"{ACTION}, got \[\[1, 0\], \[0\]\]"),
    row("action-shape-2", "step(np.zeros(2))", rf"{SHAPE} \(2,\)"),
    row("action-shape-3x1", "step(np.zeros((3, 1)))", rf"{SHAPE} \(3, 1\)"),
    row("action-shape-1x3", "step([[0.0, 0.0, 0.0]])", rf"{SHAPE} \(1, 3\)"),
    row("action-scalar", "step(0.5)", rf"{SHAPE} \(\)"),
    row("action-nan", "step([np.nan, 0, 0])", r"action must be finite, got \[nan, 0\.0, 0\.0\]"),
    row("action-inf", "step(np.array([0, -np.inf, 0], np.float32))",
        r"action must be finite, got \[0\.0, -inf, 0\.0\]"),
    row("action-lists-ints-and-huge-values-work",
        "env = gym.make(R, case='1.1', action_mode='velocity')\nenv.reset(seed=0)\n"
        "for a in ([1, 0, 0], [0.5, 0.0, 0.25], np.float16([0, 0, 1]), [1e300, -10**30, 0]):\n"
        "    env.step(a)\n"
        "setpoint = env.unwrapped._setpoint(env.unwrapped._check_action([1e300, -10**30, 0]))\n"
        "env.close()\n"
        "assert tuple(setpoint.velocity) == (2.0, -2.0, 0.0), setpoint\n", error=None),
    row("step-before-reset", "UavRestrictedAreaEnv().step(np.zeros(3))",
        r"call reset\(\) before step\(\)", error=RuntimeError),
]  # fmt: skip

ROWS = LAYOUT + PLACES + NUMBERS + SIZES + KINDS + RESET + STEP


def test_the_table_is_large_and_its_ids_unique():
    assert len(ROWS) >= 80
    assert len({r.id for r in ROWS}) == len(ROWS)


@pytest.mark.parametrize("row", [row.param() for row in ROWS])
def test_bad_env_input(row):
    check(row)
