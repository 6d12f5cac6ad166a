"""The suite's own rules: under CI a test skipped for a missing dependency fails."""

from __future__ import annotations

from pathlib import Path

import pytest

CONFTEST = Path(__file__).with_name("conftest.py")

TESTS = """
import pytest

def test_needs_a_missing_extra():
    pytest.importorskip("uav_nav_no_such_extra")

@pytest.mark.skipif(True, reason="only on another platform")
def test_skipped_by_platform():
    pass

def test_plain():
    assert True
"""

MODULE_SKIP = """
import pytest

pytest.importorskip("uav_nav_no_such_extra")

def test_never_collected():
    pass
"""


@pytest.fixture
def suite(pytester: pytest.Pytester) -> pytest.Pytester:
    pytester.makeconftest(CONFTEST.read_text())
    pytester.makepyfile(test_inner=TESTS, test_module_skip=MODULE_SKIP)
    return pytester


def test_without_the_variable_a_missing_extra_skips(suite, monkeypatch):
    monkeypatch.delenv("UAV_NAV_REQUIRE_EXTRAS", raising=False)
    result = suite.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(passed=1, skipped=3)


def test_under_ci_a_missing_extra_fails_and_a_platform_skip_stays(suite, monkeypatch):
    monkeypatch.setenv("UAV_NAV_REQUIRE_EXTRAS", "1")
    result = suite.runpytest_subprocess("-p", "no:cacheprovider", "--continue-on-collection-errors")
    # The test's own importorskip fails; the module-level one is a collection error.
    result.assert_outcomes(passed=1, skipped=1, failed=1, errors=1)
    result.stdout.fnmatch_lines(["*uav_nav_no_such_extra*"])
    assert result.ret != 0
