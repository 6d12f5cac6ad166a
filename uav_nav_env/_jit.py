"""The one place that decides how hot-path kernels are compiled.

Kernels are plain-float functions compiled by Numba with on-disk caching, so a fresh process
pays the compile cost once per machine. ``fastmath`` stays off: the same inputs must give the
same bits on every run. Setting ``NUMBA_DISABLE_JIT=1`` runs the same functions as Python for
debugging.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])


def kernel(func: F) -> F:
    """Compile ``func`` as a cached, GIL-free Numba kernel."""
    return numba.njit(cache=True, nogil=True, fastmath=False)(func)  # type: ignore[return-value]


def inline_kernel(func: F) -> F:
    """Compile ``func`` as a kernel that Numba inlines into its callers.

    For small helpers called per cell or per step: a call between compiled functions that
    passes arrays costs reference-count updates on each of them, more than the work itself.
    """
    return numba.njit(cache=True, nogil=True, fastmath=False, inline="always")(func)  # type: ignore[return-value]
