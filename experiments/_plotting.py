"""Matplotlib for the experiments' figures: files only, and optional (the ``viz`` extra)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

__all__ = ["FORMATS", "plot_format_problem", "pyplot", "save"]

FORMATS = (".png", ".pdf", ".svg")
"""The figure files a ``--plot FILE`` may name (matplotlib writes each without extras)."""


def pyplot(who: str | None = None) -> Any:
    """``matplotlib.pyplot`` on the headless Agg backend, or ``None`` if matplotlib is missing.

    Args:
        who: Name to print in a note on stderr when matplotlib is missing (``None``: silent).
    """
    try:
        import matplotlib

        matplotlib.use("Agg")  # files only; never needs a display
        import matplotlib.pyplot as plt
    except ImportError:
        if who is not None:
            print(
                f"{who}: matplotlib is not installed (the 'viz' extra); no plots", file=sys.stderr
            )
        return None
    return plt


def save(fig: Any, path: Path, tight: bool = True) -> Path:
    """Lay out ``fig``, write it to ``path`` (110 dpi) and close it; returns the path written.

    The format is the suffix's (see ``FORMATS``); a path without one gets ``.png`` added, as
    matplotlib would add it, and the returned path says so.
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    if not path.suffix:
        path = path.with_name(path.name.rstrip(".") + ".png")
    if tight:
        fig.tight_layout()
    try:
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
    return path


def plot_format_problem(path: Path) -> str | None:
    """Why matplotlib would not write a figure to ``path`` (its suffix), or ``None``."""
    suffix = Path(path).suffix.lower()
    if suffix in FORMATS:
        return None
    got = f"the suffix {suffix!r}" if suffix else "no suffix"
    return f"must name a {', '.join(FORMATS[:-1])} or {FORMATS[-1]} file, got {got}"
