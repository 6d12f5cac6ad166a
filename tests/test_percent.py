"""The printed tables' shares: a whole per cent, never 100 % or 0 % unless exactly."""

from __future__ import annotations

import pytest

from experiments._table import percent


@pytest.mark.parametrize(
    ("k", "n", "text"),
    [
        (2, 2, "100%"),
        (0, 7, "0%"),
        (1, 8, "12%"),  # as "{:.0%}" gives it, where the share is not near 0 or 100
        (3, 4, "75%"),
        (2, 3, "67%"),
        (98, 100, "98%"),
        (199, 200, "99.5%"),
        (1, 200, "0.5%"),
        (2999, 3000, "99.97%"),
        (1, 3000, "0.03%"),
    ],
)
def test_a_share_is_whole_unless_it_would_read_100_or_0(k, n, text):
    assert percent(k, n) == text
    if 0 < k < n:
        assert percent(k, n) not in {"100%", "0%"}
    else:
        assert percent(k, n) == f"{k / n:.0%}"


@pytest.mark.parametrize(("k", "n"), [(1, 0), (-1, 5), (6, 5)])
def test_a_share_outside_its_count_is_refused(k, n):
    with pytest.raises(ValueError, match=rf"0 <= k <= n and n >= 1, got {k} of {n}"):
        percent(k, n)
