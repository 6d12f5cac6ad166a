"""Bad input at the boundaries of the static- and dynamic-obstacle envs.

``gym.make`` kwargs, replayed scenarios (``reset(options={"scenario": ...})``), the scenario
dataclasses' ``from_dict`` and the obstacle tracker: each row passes one bad (or borderline)
value and states the error, whose message must name the argument and what is allowed, or the
behaviour a legitimate value must have. The harness is ``bad_input``.
"""

from __future__ import annotations

import pytest
from bad_input import Bad, check

S = "UavStaticObstacles-v0"
D = "UavDynamicObstacle-v0"

WALL = "[((4, 0, 1), (0.2, 1, 1))]"
"""A small custom static layout: a block between the start and the target (8, 0, 2)."""
CROSS = "[((-6, 4, 2), (6, 4, 2))]"
"""A custom dynamic layout: one obstacle crossing the UAV's way to (0, 8, 2)."""

SEALED = (
    "[((8, 0, 3.6), (1.2, 1.2, 0.2)), ((8, 0, 0.4), (1.2, 1.2, 0.2)),"
    " ((6.8, 0, 2), (0.2, 1.2, 1.8)), ((9.2, 0, 2), (0.2, 1.2, 1.8)),"
    " ((8, 1.2, 2), (1.2, 0.2, 1.8)), ((8, -1.2, 2), (1.2, 0.2, 1.8))]"
)
"""A hollow box around the target (8, 0, 2): every side 0.8 m or more from it."""


def static(**kwargs: str) -> str:
    """A row that makes the static env with these kwargs (given as source) and resets it."""
    return f"make({S!r}, {', '.join(f'{k}={v}' for k, v in kwargs.items())})"


def dynamic(**kwargs: str) -> str:
    """A row that makes the dynamic env with these kwargs (given as source) and resets it."""
    return f"make({D!r}, {', '.join(f'{k}={v}' for k, v in kwargs.items())})"


def replay(env_id: str, scenario: str, **kwargs: str) -> str:
    """A row that replays a scenario (given as source) in a new env."""
    args = "".join(f", {k}={v}" for k, v in kwargs.items())
    return (
        f"env = gym.make({env_id!r}{args})\n"
        "try:\n"
        f"    env.reset(seed=0, options={{'scenario': {scenario}}})\n"
        "finally:\n"
        "    env.close()\n"
    )


def static_scene(**fields: str) -> str:
    """A static scenario's dict (source) with these fields over a small valid one."""
    base = {"start": "[0, 0, 0]", "target": "[8, 0, 2]", "boxes": "[[[4, 0, 1], [0.2, 1, 1]]]"}
    base.update(fields)
    return "{" + ", ".join(f"{k!r}: {v}" for k, v in base.items() if v != "DROP") + "}"


def dynamic_scene(**fields: str) -> str:
    """A dynamic scenario's dict (source) with these fields over a small valid one."""
    base = {"start": "[0, 0, 2]", "target": "[0, 8, 2]", "obstacles": "[[[-6, 4, 2], [6, 4, 2]]]"}
    base.update(fields)
    return "{" + ", ".join(f"{k!r}: {v}" for k, v in base.items() if v != "DROP") + "}"


DENSITY = (
    r"density must be one of \['dense', 'medium', 'sparse'\] or a footprint fraction in "
    r"\(0, 0.5\]"
)
BOXES = r"obstacles must be a list of boxes \(\(cx, cy, cz\), \(hx, hy, hz\)\)"
WORLD = r"must have x in \[-500, 500\], y in \[-500, 500\], z in \[0, 500\] m"
SPEED = r"obstacle_speed must be a number in \[0.1, 2\] m/s"
LATENCY = r"track_latency must be a number in \[0, 1\] s"
RATE = r"track_hz \(the tracker's rate_hz, at most physics_hz\) must be a number in \[1, 240\] Hz"
NOISE = r"track_noise \(the tracker's noise_std\) must be a number in \[0, 1\] m"
NUM = r"num_obstacles \(at most max_obstacles=2 and 4\) must be an int in \[1, 2\]"
PATHS = r"obstacle_paths must be a list of obstacle paths \(\(sx, sy, sz\), \(tx, ty, tz\)\)"
HOVER = r"start must stand on the ground \(z = 0\) or hover at least 0.5 m up"
SEALED_MSG = r"no path from the start .* to the target .* keeps a clearance of 0.565 m"

STATIC_ROWS = [
    # -- the custom layout's obstacles --
    Bad("s-obstacles-int", static(obstacles="5", target="(8, 0, 2)"), BOXES),
    Bad("s-obstacles-string", static(obstacles="'box'", target="(8, 0, 2)"), BOXES),
    Bad("s-obstacles-generator", static(obstacles="(b for b in [])", target="(8, 0, 2)"), BOXES),
    Bad("s-obstacle-not-a-pair", static(obstacles="[5]", target="(8, 0, 2)"),
        r"obstacles\[0\] must be \(center, half_extents\), got 5"),
    Bad("s-obstacle-center-none", static(obstacles="[(None, (1, 1, 1))]", target="(8, 0, 2)"),
        r"obstacles\[0\] center must be 3 numbers \(x, y, z\), got None"),
    Bad("s-obstacle-center-bool",
        static(obstacles="[((True, 0, 1), (1, 1, 1))]", target="(8, 0, 2)"),
        r"obstacles\[0\] center must be 3 numbers"),
    Bad("s-obstacle-center-nan",
        static(obstacles="[((4, np.nan, 1), (1, 1, 1))]", target="(8, 0, 2)"),
        r"obstacles\[0\] center must be finite"),
    Bad("s-box-lo-above-hi", static(obstacles="[((4, 0, 1), (-0.2, 1, 1))]", target="(8, 0, 2)"),
        r"obstacles\[0\] half_extents must be 3 positive numbers up to 500 m, got \(-0.2"),
    Bad("s-box-zero-size", static(obstacles="[((4, 0, 1), (0, 1, 1))]", target="(8, 0, 2)"),
        r"obstacles\[0\] half_extents must be 3 positive numbers up to 500 m"),
    Bad("s-box-infinite", static(obstacles="[((4, 0, 1), (np.inf, 1, 1))]", target="(8, 0, 2)"),
        r"obstacles\[0\] half_extents must be finite"),
    Bad("s-box-absurd-size", static(obstacles="[((4, 0, 1), (1e6, 1, 1))]", target="(8, 0, 2)"),
        r"obstacles\[0\] half_extents must be 3 positive numbers up to 500 m"),
    Bad("s-box-center-below-ground",
        static(obstacles="[((4, 0, -2), (1, 1, 1))]", target="(8, 0, 2)"),
        r"obstacles\[0\] center " + WORLD),
    Bad("s-box-over-the-target", static(obstacles="[((8, 0, 2), (1, 1, 1))]", target="(8, 0, 2)"),
        r"target \(8.0, 0.0, 2.0\) is 0.00 m from an obstacle, boxes\[0\] .* must keep 0.5 m"),
    Bad("s-box-over-the-start", static(obstacles="[((0, 0, 1), (1, 1, 1))]", target="(8, 0, 2)"),
        r"start \(0.0, 0.0, 0.0\) is 0.00 m from an obstacle, boxes\[0\]"),
    Bad("s-target-sealed-in-a-box", static(obstacles=SEALED, target="(8, 0, 2)"), SEALED_MSG),
    Bad("s-no-room-to-take-off",  # a shelf 0.95 m up
        static(obstacles="[((0, 0, 1.25), (1, 1, 0.3))]", target="(8, 0, 2)"),
        r"the start \(0.0, 0.0, 0.0\) has no room to take off: .* within 0.565 m of an obstacle"),
    Bad("s-too-many-obstacles",
        static(obstacles="[((20, 20, 1), (0.1, 0.1, 0.1))] * 10**7", target="(8, 0, 2)"),
        r"obstacles holds 10000000 obstacles; a static world holds at most 1000", isolated=True),
    Bad("s-absurd-arena",
        static(obstacles="[((0, 300, 1), (1, 1, 1))]", target="(300, 0, 2)",
               map_resolution="0.4"),
        r"arena .* is too large to prove a path through it: .* more than the 8000000",
        isolated=True),
    Bad("s-arena-too-fine-for-the-octomap-backend",
        static(obstacles="[]", target="(300, 0, 2)", map_resolution="0.05",
               map_backend="'octomap'"),
        r"layout's arena .* at 0.05 m spans .* cells, more than the 64000000 \(MAX_CELLS\) the "
        r"octomap backend maps; use a coarser resolution",
        isolated=True),
    # -- start, target and case --
    Bad("s-target-int", static(obstacles=WALL, target="5"),
        r"target must be 3 numbers \(x, y, z\), got 5"),
    Bad("s-target-string", static(obstacles=WALL, target="'far'"),
        r"target must be 3 numbers \(x, y, z\), got 'far'"),
    Bad("s-target-nan", static(obstacles=WALL, target="(8, 0, np.nan)"), r"target must be finite"),
    Bad("s-target-below-ground", static(obstacles=WALL, target="(8, 0, -1)"), "target " + WORLD),
    Bad("s-target-far-away", static(obstacles=WALL, target="(1e9, 0, 2)"), "target " + WORLD),
    Bad("s-target-at-the-start", static(obstacles="[]", target="(0, 0, 0.2)"),
        r"layout target .* within goal_radius \(0.3 m\): the episode would succeed before"),
    Bad("s-start-below-ground", static(obstacles=WALL, target="(8, 0, 2)", start="(0, 0, -1)"),
        "start " + WORLD),
    Bad("s-start-nan", static(obstacles=WALL, target="(8, 0, 2)", start="(np.nan, 0, 0)"),
        r"start must be finite, got \(nan, 0.0, 0.0\)"),
    Bad("s-start-outside-the-world", static(obstacles=WALL, target="(8, 0, 2)",
                                            start="(0, -1e4, 0)"), "start " + WORLD),
    Bad("s-start-with-a-named-case", static(case="'wall'", start="(1, 1, 0)"),
        r"start=\(1, 1, 0\) differs from the named case 'wall''s start \(0.0, 0.0, 0.0\); a case "
        r"sets its start: give another start only with a custom layout"),
    Bad("s-case-unknown", static(case="'maze'"),
        r"unknown case 'maze'; STATIC_CASES has \['corridor', 'overhang', 'pillars', 'wall'\]"),
    Bad("s-case-a-list", static(case="['wall']"), r"unknown case \['wall'\]; STATIC_CASES has"),
    Bad("s-obstacles-without-target", static(obstacles=WALL), r"a custom layout needs target"),
    Bad("s-start-alone-is-no-layout", static(start="(5, 5, 0)"),
        r"a custom layout needs target; missing \['target'\]"),
    Bad("s-feasibility-clearance-above-the-arena",
        "from uav_nav_env.scenarios.static_obstacles import StaticObstacleScenario\n"
        "StaticObstacleScenario((0, 0, 0), (10, 0, 1)).check_feasible(5.0)",
        r"a path must keep 5 m from the ground, and the layout's arena is only 4.5 m tall"),
    # -- random worlds --
    Bad("s-density-none-is-the-default",
        f"assert gym.make({S!r}, density=None).unwrapped.density == 'medium'", error=None),
    Bad("s-density-with-a-case", static(case="'wall'", density="'dense'"),
        r"density \('dense'\) sets random worlds only"),
    Bad("s-density-with-a-custom-layout",
        static(obstacles="[((4, 0, 1), (0.2, 1, 1))]", target="(8, 0, 2)", density="0.2"),
        r"density \(0.2\) sets random worlds only"),
    Bad("s-density-list", static(density="[0.1]"), DENSITY),
    Bad("s-density-bool", static(density="True"), DENSITY),
    Bad("s-density-nan", static(density="float('nan')"), DENSITY),
    Bad("s-density-inf", static(density="float('inf')"), DENSITY),
    Bad("s-density-zero", static(density="0"), DENSITY),
    Bad("s-density-negative", static(density="-0.1"), DENSITY),
    Bad("s-density-too-dense", static(density="0.9"), DENSITY),
    Bad("s-density-unknown-name", static(density="'crowded'"),
        r"unknown density 'crowded'; density must be one of \['dense', 'medium', 'sparse'\]"),
    # -- sensing --
    Bad("s-map-resolution-string", static(map_resolution="'fine'"),
        r"map_resolution must be a number in \[0.01, 5\] m, got 'fine'"),
    Bad("s-map-resolution-tiny", static(map_resolution="1e-9"),
        r"map_resolution must be a number in \[0.01, 5\] m"),
    Bad("s-map-resolution-nan", static(map_resolution="float('nan')"),
        r"map_resolution must be a number in \[0.01, 5\] m"),
    # -- replayed scenarios and from_dict --
    Bad("s-replay-boxes-int", replay(S, static_scene(boxes="5")),
        r"scenario boxes must be a list of boxes"),
    # Named as the option it came in, as the restricted-area and navigation envs do.
    Bad("s-replay-none", replay(S, "None"),
        r"^options\['scenario'\]: a scenario is a mapping, got NoneType"),
    Bad("s-replay-target-none", replay(S, static_scene(target="None")),
        r"target must be 3 numbers \(x, y, z\), got None"),
    Bad("s-replay-sealed-target",
        replay(S, static_scene(boxes=SEALED.replace("(", "[").replace(")", "]"))), SEALED_MSG),
    Bad("s-replay-box-lo-above-hi", replay(S, static_scene(boxes="[[[4, 0, 1], [1, -1, 1]]]")),
        r"scenario boxes\[0\] half_extents must be 3 positive numbers"),
    Bad("s-replay-cylinder-negative-radius",
        replay(S, static_scene(cylinders="[[[4, 3, 1], -0.3, 2]]")),
        r"scenario cylinders\[0\] radius must be a number in \(0, 500\] m, got -0.3"),
    Bad("s-replay-cylinder-zero-height",
        replay(S, static_scene(cylinders="[[[4, 3, 1], 0.3, 0]]")),
        r"scenario cylinders\[0\] height must be a number in \(0, 500\] m"),
    Bad("s-replay-cylinder-nan-radius",
        replay(S, static_scene(cylinders="[[[4, 3, 1], float('nan'), 2]]")),
        r"scenario cylinders\[0\] radius must be a number in \(0, 500\] m, got nan"),
    Bad("s-replay-start-of-four", replay(S, static_scene(start="[0, 0, 0, 0]")),
        r"start must be 3 numbers \(x, y, z\), got \[0, 0, 0, 0\]"),
    Bad("s-replay-cylinder-not-a-triple", replay(S, static_scene(cylinders="[[[4, 3, 1], 0.3]]")),
        r"scenario cylinders\[0\] must be \(center, radius, height\)"),
    Bad("s-replay-name-int", replay(S, static_scene(name="5")), r"name must be a string, got 5"),
    Bad("s-replay-not-a-mapping", replay(S, "5"), r"a scenario is a mapping, got int"),
    Bad("s-replay-unknown-key", replay(S, static_scene(gale="3")),
        r"unknown scenario keys \['gale'\]; allowed"),
    Bad("s-from-dict-too-many-boxes",
        "from uav_nav_env.scenarios import StaticObstacleScenario\n"
        "StaticObstacleScenario.from_dict(" + static_scene(boxes="[[[20, 20, 1], [0.1, 0.1, 0.1]]]"
                                                           " * 1001") + ")",
        r"scenario boxes holds 1001 obstacles; a static world holds at most 1000"),
    # -- legitimate borderline values --
    Bad("s-numpy-values-work",
        f"env = gym.make({S!r}, target=np.array([8.0, 0, 2]), start=np.zeros(3),\n"
        "               obstacles=np.array([[[4, 0, 1], [0.2, 1, 1]]]))\n"
        "_, info = env.reset(seed=0)\n"
        "env.close()\n"
        "assert info['scenario']['boxes'] == [[[4.0, 0.0, 1.0], [0.2, 1.0, 1.0]]]\n"
        "assert all(type(v) is float for v in info['scenario']['target'])\n",
        error=None),
    Bad("s-numpy-density-works", static(density="np.float32(0.2)"), error=None),
    Bad("s-0d-arrays-work", static(density="np.array(0.2)", map_resolution="np.array(0.2)"),
        error=None),
    Bad("s-densest-world-works", static(density="0.5"), error=None),
    Bad("s-start-just-clear-of-a-box",  # 0.8 m: the clearance and a cell's snap
        static(obstacles="[((1.0, 0, 1), (0.2, 1, 1))]", target="(4, 0, 2)"), error=None),
    Bad("s-start-under-a-shelf",  # flies out at 0.625 m, under the shelf's 0.565 m clearance
        static(obstacles="[((0, 0, 1.5), (1, 1, 0.3))]", target="(8, 0, 2)"), error=None),
    Bad("s-start-beside-a-low-block",  # climbs to 1 m before it flies
        static(obstacles="[((0.8, 0, 0.25), (0.2, 1, 0.25))]", target="(8, 0, 2)"), error=None),
    Bad("s-box-sunk-into-the-ground",
        static(obstacles="[((4, 0, 0), (0.5, 0.5, 0.5))]", target="(8, 0, 2)"), error=None),
    Bad("s-target-at-the-edge-of-the-world", static(obstacles="[]", target="(500, 0, 2)"),
        error=None),
    # Fast without a clock: a named case is proven once and for all, so a make and a reset
    # run no search; its replay (a layout from outside) searches once per process.
    Bad("s-named-cases-are-fast-and-replay",
        "from uav_nav_env.scenarios.static_obstacles import _infeasibility\n"
        "for case in ('wall', 'pillars', 'overhang', 'corridor'):\n"
        "    before = _infeasibility.cache_info()\n"
        f"    env = gym.make({S!r}, case=case)\n"
        "    _, info = env.reset(seed=0)\n"
        "    assert _infeasibility.cache_info() == before, (case, before)\n"
        "    for seed in (1, 2):\n"
        "        _, again = env.reset(seed=seed, options={'scenario': info['scenario']})\n"
        "        assert again['scenario'] == info['scenario']\n"
        "    env.close()\n"
        "    after = _infeasibility.cache_info()\n"
        "    assert (after.misses, after.hits) == (before.misses + 1, before.hits + 1), after\n",
        error=None),
    Bad("s-custom-layout-checked-once",
        "from uav_nav_env.scenarios.static_obstacles import _infeasibility\n"
        f"gym.make({S!r}, obstacles={WALL}, target=(8, 0, 2))\n"
        "before = _infeasibility.cache_info()\n"
        f"gym.make({S!r}, obstacles={WALL}, target=(8, 0, 2))\n"
        "after = _infeasibility.cache_info()\n"
        "assert (after.hits, after.misses) == (before.hits + 1, before.misses), (before, after)\n",
        error=None),
]  # fmt: skip

DYNAMIC_ROWS = [
    # -- the custom layout's obstacle paths --
    Bad("d-obstacle-paths-int", dynamic(obstacle_paths="5", target="(0, 8, 2)"), PATHS),
    Bad("d-obstacle-paths-mapping", dynamic(obstacle_paths="{'a': 1}", target="(0, 8, 2)"), PATHS),
    Bad("d-obstacle-path-not-a-pair", dynamic(obstacle_paths="[5]", target="(0, 8, 2)"),
        r"obstacle_paths\[0\] must be an obstacle path \(start, target\), got 5"),
    Bad("d-obstacle-path-start-none",
        dynamic(obstacle_paths="[(None, (6, 4, 2))]", target="(0, 8, 2)"),
        r"obstacle_paths\[0\] start must be 3 numbers \(x, y, z\), got None"),
    Bad("d-obstacle-start-equals-target",
        dynamic(obstacle_paths="[((6, 4, 2), (6, 4, 2))]", target="(0, 8, 2)"),
        r"obstacle_paths\[0\] must move at least 0.5 m: its start .* are 0.00 m apart"),
    Bad("d-obstacle-below-flight-height",
        dynamic(obstacle_paths="[((-6, 4, 0.1), (6, 4, 2))]", target="(0, 8, 2)"),
        r"obstacle_paths\[0\] start and target must be at least 0.5 m above the ground"),
    Bad("d-obstacle-far-away",
        dynamic(obstacle_paths="[((-1e4, 4, 2), (6, 4, 2))]", target="(0, 8, 2)"),
        r"obstacle_paths\[0\] start " + WORLD),
    Bad("d-obstacle-target-inf",
        dynamic(obstacle_paths="[((-6, 4, 2), (np.inf, 4, 2))]", target="(0, 8, 2)"),
        r"obstacle_paths\[0\] target must be finite"),
    Bad("d-obstacle-starts-on-the-uav",
        dynamic(obstacle_paths="[((0, 0.5, 2), (6, 4, 2))]", target="(0, 8, 2)"),
        r"starts .* are 0.50 m apart; they need 2.0 m"),
    Bad("d-too-many-paths-for-the-observation",
        dynamic(obstacle_paths="[((-6, 4, 2), (6, 4, 2)), ((-6, 2, 2), (6, 2, 2)),"
                               " ((-6, 6, 2), (6, 6, 2))]", target="(0, 8, 2)"),
        r"the layout has 3 obstacles but the observation holds max_obstacles=2; make the env "
        r"with max_obstacles=3"),
    Bad("d-a-million-paths",
        dynamic(obstacle_paths="[((-6, 4, 2), (6, 4, 2))] * 10**6", target="(0, 8, 2)"),
        r"obstacle_paths holds 1000000 paths; a scenario holds at most 100", isolated=True),
    # -- start, target and case --
    Bad("d-start-below-rest-height",
        dynamic(obstacle_paths=CROSS, target="(0, 8, 2)", start="(0, 0, 0.05)"), HOVER),
    Bad("d-start-in-the-ground-effect",
        dynamic(obstacle_paths=CROSS, target="(0, 8, 2)", start="(0, 0, 0.3)"), HOVER),
    Bad("d-start-below-ground",
        dynamic(obstacle_paths=CROSS, target="(0, 8, 2)", start="(0, 0, -1)"), "start " + WORLD),
    Bad("d-start-nan", dynamic(obstacle_paths=CROSS, target="(0, 8, 2)", start="(0, np.nan, 2)"),
        r"start must be finite"),
    Bad("d-start-with-a-named-case", dynamic(case="'4.1'", start="(0, 0, 2)"),
        r"start=\(0, 0, 2\) differs from the named case '4.1''s start \(0.0, -6.0, 2.0\)"),
    Bad("d-start-repeating-the-named-case", dynamic(case="'4.1'", start="np.array([0, -6, 2])"),
        error=None),
    Bad("d-target-none", dynamic(obstacle_paths=CROSS, target="None"),
        r"a custom layout needs target and obstacle_paths; missing \['target'\]"),
    Bad("d-target-string", dynamic(obstacle_paths=CROSS, target="'north'"),
        r"target must be 3 numbers \(x, y, z\), got 'north'"),
    Bad("d-target-at-the-start", dynamic(obstacle_paths=CROSS, target="(0, 0, 2.1)"),
        r"layout target .* within goal_radius \(0.3 m\): the episode would succeed before"),
    Bad("d-case-unknown", dynamic(case="'4.9'"), r"unknown case '4.9'; Table III has \['4.1'"),
    Bad("d-case-a-number", dynamic(case="4.1"), r"unknown case 4.1; Table III has"),
    # -- random conflicts --
    Bad("d-num-obstacles-bool", dynamic(num_obstacles="True"), NUM),
    Bad("d-num-obstacles-float", dynamic(num_obstacles="1.0"), NUM),
    Bad("d-num-obstacles-zero", dynamic(num_obstacles="0"), NUM),
    Bad("d-num-obstacles-huge", dynamic(num_obstacles="10**9"), NUM),
    Bad("d-num-obstacles-beyond-random", dynamic(num_obstacles="5", max_obstacles="8"),
        r"num_obstacles \(at most max_obstacles=8 and 4\) must be an int in \[1, 4\]"),
    Bad("d-num-obstacles-with-a-case", dynamic(case="'4.1'", num_obstacles="2"),
        r"num_obstacles=2 applies to random conflicts only"),
    Bad("d-crossing-with-a-case", dynamic(case="'4.1'", crossing="'head-on'"),
        r"crossing='head-on' applies to random conflicts only"),
    Bad("d-start-alone-is-no-layout", dynamic(start="(5, 5, 2)"),
        r"a custom layout needs target and obstacle_paths; missing \['target', 'obstacle_paths'\]"),
    Bad("d-overtaking-more-than-two",
        dynamic(crossing="'overtaking'", num_obstacles="3", max_obstacles="3"),
        r"crossing='overtaking' takes at most 2 obstacles, got 3"),
    Bad("d-overtaking-two-works",
        dynamic(crossing="'overtaking'", num_obstacles="2"), error=None),
    Bad("d-crossing-unknown", dynamic(crossing="'sideways'"),
        r"unknown crossing 'sideways'; choose from \['head-on', .*\] or None"),
    Bad("d-crossing-a-list", dynamic(crossing="['head-on']"), r"unknown crossing \['head-on'\]"),
    # -- obstacle speed and vehicle --
    Bad("d-speed-string", dynamic(obstacle_speed="'fast'"), SPEED + ", got 'fast'"),
    Bad("d-speed-none", dynamic(obstacle_speed="None"), SPEED + ", got None"),
    Bad("d-speed-bool", dynamic(obstacle_speed="True"), SPEED + ", got True"),
    Bad("d-speed-zero", dynamic(obstacle_speed="0"), SPEED),
    Bad("d-speed-negative", dynamic(obstacle_speed="-1"), SPEED),
    Bad("d-speed-1e6", dynamic(obstacle_speed="1e6"), SPEED),
    Bad("d-speed-nan", dynamic(obstacle_speed="float('nan')"), SPEED),
    Bad("d-speed-inf", dynamic(obstacle_speed="float('inf')"), SPEED),
    Bad("d-obstacle-vehicle-unknown", dynamic(obstacle_vehicle="'blimp'"),
        r"unknown vehicle 'blimp'; choose one of \['firefly', 'hummingbird'\]"),
    # -- the tracker's settings --
    Bad("d-latency-1e18", dynamic(track_latency="1e18"), LATENCY),
    Bad("d-latency-1e9", dynamic(track_latency="1e9"), LATENCY),
    Bad("d-latency-negative", dynamic(track_latency="-0.1"), LATENCY),
    Bad("d-latency-string", dynamic(track_latency="'slow'"), LATENCY),
    Bad("d-latency-nan", dynamic(track_latency="float('nan')"), LATENCY),
    Bad("d-rate-zero", dynamic(track_hz="0"), RATE),
    Bad("d-rate-above-physics", dynamic(track_hz="1000"), RATE),
    Bad("d-rate-1e12", dynamic(track_hz="1e12"), RATE),
    Bad("d-rate-none", dynamic(track_hz="None"), RATE),
    Bad("d-rate-inf", dynamic(track_hz="float('inf')"), RATE),
    Bad("d-noise-negative", dynamic(track_noise="-0.01"), NOISE),
    Bad("d-noise-1e300", dynamic(track_noise="1e300"), NOISE),
    Bad("d-noise-inf", dynamic(track_noise="float('inf')"), NOISE),
    Bad("d-noise-bool", dynamic(track_noise="False"), NOISE),
    Bad("d-history-huge", dynamic(obstacle_history="10**9"),
        r"obstacle_history must be an int in \[1, 1000\], got 1000000000", isolated=True),
    # -- replayed scenarios --
    Bad("d-replay-none", replay(D, "None"),
        r"^options\['scenario'\]: a scenario is a mapping, got NoneType"),
    Bad("d-replay-obstacles-int", replay(D, dynamic_scene(obstacles="5")),
        r"scenario obstacles must be a list of obstacle paths"),
    Bad("d-replay-target-none", replay(D, dynamic_scene(target="None")),
        r"target must be 3 numbers \(x, y, z\), got None"),
    Bad("d-replay-start-below-rest-height", replay(D, dynamic_scene(start="[0, 0, 0.05]")), HOVER),
    Bad("d-replay-start-string", replay(D, dynamic_scene(start="'home'")),
        r"start must be 3 numbers \(x, y, z\), got 'home'"),
    Bad("d-replay-obstacle-start-equals-target",
        replay(D, dynamic_scene(obstacles="[[[6, 4, 2], [6, 4, 2]]]")),
        r"scenario obstacles\[0\] must move at least 0.5 m"),
    Bad("d-replay-too-many-obstacles",
        replay(D, dynamic_scene(obstacles="[[[-6, 4, 2], [6, 4, 2]], [[-6, 2, 2], [6, 2, 2]],"
                                          " [[-6, 6, 2], [6, 6, 2]]]")),
        r"the replayed scenario has 3 obstacles but the observation holds max_obstacles=2"),
    Bad("d-replay-no-obstacles", replay(D, dynamic_scene(obstacles="[]")),
        r"needs at least one obstacle path"),
    Bad("d-replay-missing-obstacles", replay(D, dynamic_scene(obstacles="DROP")),
        r"scenario is missing \['obstacles'\]"),
    Bad("d-replay-name-none", replay(D, dynamic_scene(name="None")),
        r"name must be a string, got None"),
    # -- legitimate borderline values --
    Bad("d-numpy-values-work",
        f"env = gym.make({D!r}, num_obstacles=np.int64(2), obstacle_speed=np.float32(1.5),\n"
        "               track_hz=np.float64(50), track_noise=np.float32(0.01),\n"
        "               track_latency=np.float64(0.05))\n"
        "_, info = env.reset(seed=0)\n"
        "env.close()\n"
        "c = env.unwrapped.tracker_config\n"
        "assert (c.rate_hz, c.latency) == (50.0, 0.05) and type(c.rate_hz) is float\n"
        "assert len(info['scenario']['obstacles']) == 2\n",
        error=None),
    Bad("d-0d-arrays-work",
        f"env = gym.make({D!r}, num_obstacles=np.array(2), obstacle_speed=np.array(1.5),\n"
        "               track_hz=np.array(50.0), track_latency=np.array(0))\n"
        "env.close()\n"
        "assert env.unwrapped.num_obstacles == 2 and env.unwrapped.obstacle_speed == 1.5\n",
        error=None),
    Bad("d-start-standing-on-the-ground",
        f"env = gym.make({D!r}, obstacle_paths={CROSS}, target=(0, 8, 2), start=(0, 0, 0))\n"
        "_, info = env.reset(seed=0)\n"
        "env.close()\n"
        "assert abs(info['position'][2] - env.unwrapped.vehicle.rest_height) < 0.02, info\n",
        error=None),
    Bad("d-start-hovering-at-the-lowest-height",
        f"env = gym.make({D!r}, obstacle_paths={CROSS}, target=(0, 8, 2), start=(0, 0, 0.5))\n"
        "_, info = env.reset(seed=0)\n"
        "env.close()\n"
        "assert abs(info['position'][2] - 0.5) < 0.02, info\n",
        error=None),
    Bad("d-slowest-and-fastest-obstacles",
        dynamic(obstacle_speed="0.1") + "\n" + dynamic(obstacle_speed="2.0"), error=None),
    Bad("d-longest-latency-slowest-rate",
        f"env = gym.make({D!r}, case='4.1', track_latency=1.0, track_hz=1.0)\n"
        "env.reset(seed=0)\n"
        "obs = [env.step(np.zeros(3, dtype=np.float32))[0]['obstacles'] for _ in range(11)]\n"
        "env.close()\n"
        "assert not obs[8].any() and obs[10].reshape(2, 51, 4)[0, 0, 3] >= 1.0\n",
        error=None),
    Bad("d-longest-history", dynamic(case="'4.1'", obstacle_history="1000"), error=None),
    Bad("d-paper-cases-and-their-replays",
        "for case in ('4.1', '4.2', '4.3', '4.4', '4.5'):\n"
        f"    env = gym.make({D!r}, case=case)\n"
        "    _, info = env.reset(seed=0)\n"
        "    _, again = env.reset(seed=1, options={'scenario': info['scenario']})\n"
        "    env.close()\n"
        "    assert again['scenario'] == info['scenario']\n",
        error=None),
]  # fmt: skip

TRACKER = "from uav_nav_env.sensors.tracker import ObstacleTracker, TrackerConfig\n"

SCENARIO = "from uav_nav_env.scenarios import random_static_obstacles, random_crossing\n"

TRACKER_ROWS = [
    Bad("random-world-zero-attempts",
        SCENARIO + "random_static_obstacles(np.random.default_rng(0), max_attempts=0)",
        r"max_attempts must be an int in \[1, 1000\], got 0"),
    Bad("random-crossing-five-obstacles",
        SCENARIO + "random_crossing(np.random.default_rng(0), obstacles=5)",
        r"obstacles must be an int in \[1, 4\], got 5"),
    Bad("random-crossing-speed-string",
        SCENARIO + "random_crossing(np.random.default_rng(0), obstacle_speed='1')",
        r"obstacle_speed must be a number in \[0.1, 2\] m/s, got '1'"),
    Bad("t-latency-1e9", TRACKER + "TrackerConfig(latency=1e9)",
        r"latency must be a number in \[0, 1\] s, got 1000000000.0"),
    Bad("t-latency-1e18", TRACKER + "ObstacleTracker(1, TrackerConfig(latency=1e18))",
        r"latency must be a number in \[0, 1\] s"),
    Bad("t-rate-string", TRACKER + "TrackerConfig(rate_hz='100')",
        r"rate_hz must be a number in \[1, 1000\] Hz, got '100'"),
    Bad("t-rate-tiny", TRACKER + "TrackerConfig(rate_hz=1e-9)",
        r"rate_hz must be a number in \[1, 1000\] Hz"),
    Bad("t-noise-nan", TRACKER + "TrackerConfig(noise_std=float('nan'))",
        r"noise_std must be a number in \[0, 1\] m"),
    Bad("t-history-float", TRACKER + "TrackerConfig(history=51.0)",
        r"history must be an int in \[1, 1000\], got 51.0"),
    Bad("t-history-huge", TRACKER + "ObstacleTracker(1, TrackerConfig(history=10**12))",
        r"history must be an int in \[1, 1000\]", isolated=True),
    Bad("t-count-negative", TRACKER + "ObstacleTracker(-1)",
        r"count must be an int in \[0, 1000\]"),
    Bad("t-config-a-dict", TRACKER + "ObstacleTracker(1, {'rate_hz': 10})",
        r"config must be a TrackerConfig or None"),
    Bad("t-rng-a-seed", TRACKER + "ObstacleTracker(1, TrackerConfig(noise_std=0.1), 5)",
        r"rng must be a numpy Generator or None, got 5"),
    Bad("t-observe-wrong-shape", TRACKER + "ObstacleTracker(2).observe(0.0, [(0, 0, 2)])",
        r"positions must be 2 rows of 3 numbers \(x, y, z\), one per obstacle"),
    Bad("t-observe-nan-position", TRACKER + "ObstacleTracker(1).observe(0.0, [(0, np.nan, 2)])",
        r"positions must be finite"),
    Bad("t-observe-nan-time", TRACKER + "ObstacleTracker(1).observe(np.nan, [(0, 0, 2)])",
        r"time must be finite"),
    Bad("t-window-bad-origin", TRACKER + "ObstacleTracker(1).window(0.0, None)",
        r"origin must be 3 numbers \(x, y, z\), got None"),
    Bad("t-numpy-values-work",
        TRACKER + "config = TrackerConfig(np.float32(50), history=np.int64(3))\n"
        "t = ObstacleTracker(np.int64(2), config)\n"
        "assert t.observe(np.float64(0.0), np.zeros((2, 3)))\n"
        "assert t.window(np.float64(0.0), np.zeros(3)).shape == (2, 3, 4)\n",
        error=None),
]  # fmt: skip

ROWS = STATIC_ROWS + DYNAMIC_ROWS + TRACKER_ROWS


def test_the_table_is_large_and_its_ids_unique():
    ids = [row.id for row in ROWS]
    assert len(ids) == len(set(ids))
    assert len([r for r in ROWS if r.error is not None]) >= 70


@pytest.mark.parametrize("row", [row.param() for row in ROWS])
def test_bad_obstacle_input(row):
    check(row)
