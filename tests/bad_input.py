"""A table of bad inputs and what each must give: the harness of the bad-input tests.

Each row is a few lines of code that pass one bad (or borderline) value to a public boundary:
``gym.make`` kwargs, ``reset`` options and replayed scenarios, ``step``, the baseline policy,
the map and point clouds, the command lines and config files. A row states what must happen:
an exception of a given type whose message matches a pattern (naming the argument and what is
allowed), or, for a borderline value that is legitimate, code that checks the right behaviour.

Rows that could hang or allocate without bound run in a subprocess with a memory cap and a
timeout, so a regression fails that row instead of the whole suite.

A row's code sees ``gym``, ``np``, ``uav_nav_env``, ``CognitionPolicy``, ``make_map``,
``PointCloud``, a helper ``make(env_id, **kwargs)`` that makes, resets and closes an env, and
``cli(main, argv)`` that runs a command line and turns its refusal (a non-zero exit) into a
``ValueError`` carrying what it printed.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from dataclasses import dataclass

import pytest

ISOLATED_MEMORY = 3 * 2**30
"""Address-space cap of an isolated row's process, bytes (the suite's own needs fit in 1 GiB)."""
ISOLATED_TIMEOUT = 120.0
"""A row that takes longer than this has hung, s (a correct one takes about a second)."""

PRELUDE = """
import gymnasium as gym
import numpy as np
import uav_nav_env
from policies import CognitionPolicy
from uav_nav_env.mapping import make_map
from uav_nav_env.sensors import PointCloud


def make(env_id, **kwargs):
    env = gym.make(env_id, **kwargs)
    try:
        env.reset(seed=0)
    finally:
        env.close()
    return env


def cli(main, argv):
    # Run a command line's main(argv); a refusal raises ValueError with what it printed.
    import contextlib, io
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
    except SystemExit as exit:
        code = exit.code
    if code not in (0, None):
        raise ValueError(f"exit {code}: {err.getvalue()}")
    return code
"""


@dataclass(frozen=True)
class Bad:
    """One bad input and the error it must give.

    Attributes:
        id: A short name for the row (the test id).
        code: Statements that pass the bad value; the last of them must raise.
        match: A regex the message must match (``re.search``): the argument's name and
            what is allowed, at least. Empty for a row that must run cleanly (``error=None``).
        error: The exception type, or ``None`` for a borderline input that must work (the
            code then asserts the right behaviour itself).
        isolated: Run in a subprocess with a memory cap and a timeout.
    """

    id: str
    code: str
    match: str = ""
    error: type[BaseException] | None = ValueError
    isolated: bool = False

    def param(self) -> object:
        """The row as a pytest parameter with its id."""
        return pytest.param(self, id=self.id)


def run_in_process(row: Bad) -> None:
    """Run a row here and check what it gives."""
    namespace: dict[str, object] = {"__name__": "bad_input_row"}
    exec(compile(PRELUDE, "<prelude>", "exec"), namespace)
    code = compile(textwrap.dedent(row.code), f"<{row.id}>", "exec")
    if row.error is None:
        exec(code, namespace)
        return
    with pytest.raises(row.error) as info:
        exec(code, namespace)
    _check_message(row, str(info.value))


CHILD = """
import json, resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({cap}, {cap}))
namespace = {{"__name__": "bad_input_row"}}
exec(compile({prelude!r}, "<prelude>", "exec"), namespace)
try:
    exec(compile({code!r}, "<row>", "exec"), namespace)
except BaseException as err:
    print(json.dumps({{"error": [c.__name__ for c in type(err).__mro__], "message": str(err)}}))
else:
    print(json.dumps({{"error": None, "message": ""}}))
"""


def run_isolated(row: Bad) -> None:
    """Run a row in a subprocess with a memory cap and a timeout, and check what it gives."""
    child = CHILD.format(cap=ISOLATED_MEMORY, prelude=PRELUDE, code=textwrap.dedent(row.code))
    try:
        done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True,
                              timeout=ISOLATED_TIMEOUT)  # fmt: skip
    except subprocess.TimeoutExpired:
        pytest.fail(f"{row.id}: still running after {ISOLATED_TIMEOUT:.0f} s (a hang)")
    lines = done.stdout.strip().splitlines()
    assert done.returncode == 0 and lines, (
        f"{row.id}: the process died (exit {done.returncode}):\n{done.stderr[-2000:]}"
    )
    result = json.loads(lines[-1])
    if row.error is None:
        assert result["error"] is None, (
            f"{row.id}: raised {result['error'][0]}: {result['message']}"
        )
        return
    assert result["error"] is not None, f"{row.id}: accepted, expected {row.error.__name__}"
    assert row.error.__name__ in result["error"], (
        f"{row.id}: raised {result['error'][0]}: {result['message']}, expected {row.error.__name__}"
    )
    if "MemoryError" in result["error"]:
        pytest.fail(f"{row.id}: ran out of memory instead of refusing the size up front")
    _check_message(row, result["message"])


def _check_message(row: Bad, message: str) -> None:
    assert re.search(row.match, message), (
        f"{row.id}: the message does not say what is wrong.\n"
        f"  expected (regex): {row.match}\n  got: {message}"
    )


def check(row: Bad) -> None:
    """Run a row where it belongs and check what it gives."""
    if row.isolated:
        run_isolated(row)
    else:
        run_in_process(row)


def usage_error(main: object, argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """What a command line's ``main(argv)`` prints when its parser refuses (exit 2)."""
    with pytest.raises(SystemExit) as exit_:
        main(argv)  # type: ignore[operator]
    assert exit_.value.code == 2
    return capsys.readouterr().err
