"""Plain-text tables for the experiments' printed results."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["percent", "text_table"]


def text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Right-aligned columns two spaces apart, a rule under the header."""
    widths = [max(len(x) for x in col) for col in zip(header, *rows, strict=True)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True))]
    lines.append("-" * len(lines[0]))
    lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths, strict=True)) for row in rows]
    return "\n".join(lines)


def percent(k: int, n: int) -> str:
    """The share of ``k`` in ``n`` as a whole per cent (``"95%"``), never rounded to 0 or 100.

    A share that would round to ``100%`` while ``k < n`` (199 of 200), or to ``0%`` while
    ``k > 0`` (1 of 200), gets as many decimals as it takes to differ from 100 and 0
    (``"99.5%"``, ``"0.5%"``, ``"99.97%"``): a success rate of 100 % means every episode.

    Raises:
        ValueError: ``n`` is not positive, or ``k`` is not in ``[0, n]``.
    """
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"a share needs 0 <= k <= n and n >= 1, got {k} of {n}")
    share = k / n
    text = f"{share:.0%}"
    decimals = 0
    while (text == f"{1:.{decimals}%}" and k < n) or (text == f"{0:.{decimals}%}" and k > 0):
        decimals += 1
        text = f"{share:.{decimals}%}"
    return text
