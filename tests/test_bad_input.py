"""Bad input at the map's boundary, and the harness that the bad-input tables share.

The tables: this file (the map's hangs and blow-ups), ``test_bad_input_env.py`` (the base env
and the restricted area), ``test_bad_input_obstacles.py`` (the static and dynamic envs) and
``test_bad_input_api.py`` (the policy, clouds and maps, config files and command lines).
"""

from __future__ import annotations

import pytest
from bad_input import Bad, check, run_in_process, run_isolated

ROWS = [
    Bad("cloud-origin-far-outside",
        "m = make_map(((0, 0, 0), (10, 10, 4)), 0.1)\n"
        "s = m.insert_points((1e12, 5, 2), [(5, 5, 2)])\n"
        "assert (s.occupied_updates, s.free_updates) == (1, 49), s\n",
        error=None, isolated=True),
    Bad("cloud-origin-just-outside-point-far-away",
        "m = make_map(((0, 0, 0), (10, 10, 4)), 0.1)\n"
        "s = m.insert_points((-0.5, 5, 2), [(-1e12, 5, 2)])\n"
        "assert s.free_updates == 0 and s.out_of_arena == 1, s\n",
        error=None, isolated=True),
    Bad("cloud-points-1e19",
        "m = make_map(((0, 0, 0), (10, 10, 4)), 0.1)\n"
        "s = m.insert_points((5.05, 5.05, 2.05), [(1e19, 5.05, 2.05)])\n"
        "assert s.free_updates == 50, s\n",
        error=None, isolated=True),
    Bad("cloud-points-1e39-are-non-finite",
        "m = make_map(((0, 0, 0), (10, 10, 4)), 0.1)\n"
        "s = m.insert_points((5.05, 5.05, 2.05), [(1e39, 5.05, 2.05)])\n"
        "assert s.dropped_nonfinite == 1 and s.free_updates == 0, s\n",
        error=None, isolated=True),
    Bad("map-390M-cells-takes-memory-for-what-was-seen",
        "m = make_map(((0, 0, 0), (390, 100, 10)), 0.1)\n"
        "assert m.num_cells == 3900 * 1000 * 100 and m.memory_bytes() < 20e6, m.memory_bytes()\n",
        error=None, isolated=True),
    Bad("map-390M-cells-octomap",
        "make_map(((0, 0, 0), (390, 100, 10)), 0.1, backend='octomap')",
        r"spans 3\.9e\+08 cells, more than the 64000000 \(MAX_CELLS\) the octomap backend "
        r"maps; use a coarser resolution", isolated=True),
    Bad("map-of-an-absurd-arena",
        "make_map(((-1e300, 0, 0), (1e300, 1, 1)), 0.1)",
        r"spans 2e\+301 x 10 x 10 cells, .* more than max_memory_bytes=2147483648 \(2048 MiB\) "
        r"allows with one brick; use a coarser resolution", isolated=True),
]  # fmt: skip


@pytest.mark.parametrize("row", [row.param() for row in ROWS])
def test_bad_map_input(row):
    check(row)


# -- the harness itself: a row that does not do what it states must fail ----------------------


def test_a_row_that_raises_nothing_fails():
    with pytest.raises(pytest.fail.Exception, match="DID NOT RAISE"):
        run_in_process(Bad("quiet", "x = 1", "anything"))


def test_a_row_whose_message_does_not_say_what_is_wrong_fails():
    with pytest.raises(AssertionError, match="does not say what is wrong"):
        run_in_process(Bad("vague", "raise ValueError('bad')", "resolution must"))


def test_an_isolated_row_that_hangs_fails_on_its_timeout(monkeypatch):
    import bad_input

    monkeypatch.setattr(bad_input, "ISOLATED_TIMEOUT", 3.0)
    with pytest.raises(pytest.fail.Exception, match="a hang"):
        run_isolated(Bad("hang", "import time\ntime.sleep(60)", isolated=True))


def test_an_isolated_row_that_allocates_without_bound_fails():
    with pytest.raises(pytest.fail.Exception, match="out of memory"):
        run_isolated(Bad("greedy", "np.ones(2**33)", "", error=MemoryError, isolated=True))


def test_an_isolated_row_that_is_accepted_fails():
    with pytest.raises(AssertionError, match="accepted, expected ValueError"):
        run_isolated(Bad("lenient", "x = 1", "must", isolated=True))
