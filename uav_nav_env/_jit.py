"""The one place that decides how hot-path kernels are compiled.

Kernels are plain-float functions compiled by Numba with on-disk caching, so a fresh process
pays the compile cost once per machine. ``fastmath`` stays off: the same inputs must give the
same bits on every run. Setting ``NUMBA_DISABLE_JIT=1`` runs the same functions as Python for
debugging.

Numba checks a cached kernel against its own source file only, while a kernel compiles in
the kernels it calls from other modules (the flight kernel the controller's, the fused
sensing kernel the map's insert): after an edit or an upgrade of those, the cache would
serve the old code. So the cache of every kernel of this package is stamped with its own
file and with a digest of all the package's modules that define kernels (those importing
this module): a change to any of them recompiles the package's kernels once, about 15 s.
Kernels elsewhere are cached as Numba caches them.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, TypeVar

import numba
from numba.core import caching

F = TypeVar("F", bound=Callable[..., Any])

PACKAGE_DIR = Path(__file__).resolve().parent
"""The package whose kernels are stamped with its kernel modules' digest."""


def sources_digest(paths: Iterable[Path]) -> str:
    """A digest of these files' names (relative to the package) and contents, in name order."""
    h = hashlib.sha256()
    for path in sorted(Path(p) for p in paths):
        try:
            name = str(path.resolve().relative_to(PACKAGE_DIR))
        except ValueError:
            name = str(path)
        h.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def kernel_modules() -> list[Path]:
    """The package's source files that define kernels (they import this module)."""
    marker = "from uav_nav_env._jit import"
    return [
        path
        for path in sorted(PACKAGE_DIR.rglob("*.py"))
        if path.name != "_jit.py" and marker in path.read_text(encoding="utf-8")
    ]


@functools.lru_cache(maxsize=1)
def package_kernels_digest() -> str:
    """``sources_digest`` of ``kernel_modules()``, once per process."""
    return sources_digest(kernel_modules())


def _in_package(py_file: str) -> bool:
    try:
        Path(py_file).resolve().relative_to(PACKAGE_DIR)
    except (ValueError, OSError):
        return False
    return True


class _PackageStamp:
    """A locator's stamp for this package's kernels: their file's and the kernel modules'."""

    def get_source_stamp(self) -> Any:
        return (super().get_source_stamp(), package_kernels_digest())  # type: ignore[misc]

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> Any:
        if not _in_package(py_file):
            return None
        return super().from_function(py_func, py_file)  # type: ignore[misc]


def _install_locators() -> None:
    """Put a package-stamped variant of each file-backed Numba locator first in its list."""
    impl = caching.CacheImpl
    if any(issubclass(k, _PackageStamp) for k in impl._locator_classes):
        return
    ours: list[Any] = [
        type(f"Package{base.__name__}", (_PackageStamp, base), {})
        for base in (
            caching.UserProvidedCacheLocator,
            caching.InTreeCacheLocator,
            caching.UserWideCacheLocator,
        )
    ]
    impl._locator_classes[:0] = ours


_install_locators()


def kernel(func: F) -> F:
    """Compile ``func`` as a cached, GIL-free Numba kernel."""
    return numba.njit(cache=True, nogil=True, fastmath=False)(func)  # type: ignore[return-value]


def inline_kernel(func: F) -> F:
    """Compile ``func`` as a kernel that Numba inlines into its callers.

    For small helpers called per cell or per step: a call between compiled functions that
    passes arrays costs reference-count updates on each of them, more than the work itself.
    """
    return numba.njit(cache=True, nogil=True, fastmath=False, inline="always")(func)  # type: ignore[return-value]
