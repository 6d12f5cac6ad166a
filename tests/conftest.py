"""Shared fixtures for the test-suite, and the rule that a missing extra fails under CI."""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from collections.abc import Generator, Iterator
from typing import Any

import pytest

pytest_plugins = ["pytester"]

VEHICLES = ["firefly", "hummingbird"]

REQUIRE_EXTRAS = "UAV_NAV_REQUIRE_EXTRAS"
"""Set to 1 (``.ci/run`` does), a test skipped for a missing dependency fails instead.

CI installs every extra, so a skip there means an extra is broken, and it must not pass as
green. Locally, without the variable, ``pytest.importorskip`` skips as usual.
"""

MISSING_DEPENDENCY = "could not import"
"""How ``pytest.importorskip`` words its skip reason."""


NO_XVFB = "Xvfb is not installed (apt-get install -y xvfb): no virtual display"


@pytest.fixture(scope="session")
def display_if_any() -> Iterator[str | None]:
    """A virtual X display (Xvfb) for PyBullet's window: its ``DISPLAY`` value, or ``None``
    where Xvfb is missing (under CI, which installs it, that fails instead).

    ``DISPLAY`` is set to it for the session and put back afterwards.
    """
    binary = shutil.which("Xvfb")
    if binary is None:
        if _extras_required():
            pytest.fail(f"{NO_XVFB}; {REQUIRE_EXTRAS}=1 needs it (.ci/run installs it)")
        yield None
        return
    server, display = _start_xvfb(binary)
    before = os.environ.get("DISPLAY")
    os.environ["DISPLAY"] = display
    try:
        yield display
    finally:
        if before is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = before
        server.terminate()
        server.wait(timeout=10)


def _start_xvfb(binary: str) -> tuple[subprocess.Popen[bytes], str]:
    """Start Xvfb on the first free display from 99 on: the server and its ``DISPLAY``.

    Test processes running side by side (``pytest -n``) may pick the same free number; the
    loser's server exits at once (the lock is taken), and it moves on to the next number.
    """
    exit_codes = []
    for number in range(99, 1000):
        socket = f"/tmp/.X11-unix/X{number}"
        if os.path.exists(socket) or os.path.exists(f"/tmp/.X{number}-lock"):
            continue
        server = subprocess.Popen(
            [binary, f":{number}", "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        for _ in range(200):  # until the server listens (it exits at once on failure)
            if server.poll() is not None:
                break
            if os.path.exists(socket):
                return server, f":{number}"
            time.sleep(0.05)
        server.kill()
        exit_codes.append(server.wait(timeout=10))
        if len(exit_codes) == 5:
            break
    pytest.fail(f"Xvfb did not start on a free display (exit statuses {exit_codes})")


@pytest.fixture
def virtual_display(display_if_any: str | None) -> str:
    """``display_if_any``'s display; the test skips without one."""
    if display_if_any is None:
        pytest.skip(NO_XVFB)
    return display_if_any


@pytest.fixture(params=VEHICLES)
def vehicle(request: pytest.FixtureRequest) -> str:
    """Each RotorS preset in turn."""
    return request.param


def _extras_required() -> bool:
    return os.environ.get(REQUIRE_EXTRAS, "") == "1"


def _skip_reason(report: pytest.CollectReport | pytest.TestReport) -> str:
    longrepr = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        return str(longrepr[2])
    return str(longrepr)


def _fail_missing_dependency(report: pytest.CollectReport | pytest.TestReport) -> None:
    """Turn a skip for a missing dependency into a failure, when extras are required."""
    if not (report.skipped and _extras_required()):
        return
    reason = _skip_reason(report)
    if MISSING_DEPENDENCY not in reason:
        return
    report.outcome = "failed"
    report.longrepr = (
        f"{reason}\n{REQUIRE_EXTRAS}=1: every extra must be installed (pip install -e '.[all]'), "
        "so a test skipped for a missing dependency is a failure here"
    )


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: Any) -> Generator[None, Any, None]:
    outcome = yield
    _fail_missing_dependency(outcome.get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector: pytest.Collector) -> Generator[None, Any, None]:
    # A module-level importorskip skips the whole module at collection.
    outcome = yield
    _fail_missing_dependency(outcome.get_result())
