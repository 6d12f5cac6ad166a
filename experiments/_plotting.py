"""Matplotlib for the experiments' figures: files only, and optional (the ``viz`` extra)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

__all__ = ["pyplot", "save"]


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
    """Lay out ``fig``, write it to ``path`` (PNG at 110 dpi) and close it; returns ``path``."""
    import matplotlib.pyplot as plt

    if tight:
        fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
