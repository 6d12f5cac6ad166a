"""Shared fixtures for the test-suite, and the rule that a missing extra fails under CI."""

from __future__ import annotations

import os
from collections.abc import Generator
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
