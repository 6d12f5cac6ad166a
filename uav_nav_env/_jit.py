"""The one place that decides how hot-path kernels are compiled.

Kernels are plain-float functions compiled by Numba with on-disk caching, so a fresh process
pays the compile cost once per machine. ``fastmath`` stays off: the same inputs must give the
same bits on every run. Setting ``NUMBA_DISABLE_JIT=1`` runs the same functions as Python for
debugging.

Numba checks a cached kernel against its own source file only, while a kernel compiles in
the kernels it calls from other modules (the flight kernel the controller's, the fused
sensing kernel the map's insert) and freezes the module-level constants it reads, wherever
they are defined (the setpoint layout of ``state``, the solid codes of
``geometry.primitives``): after an edit or an upgrade of those, the cache would serve the
old code. So the cache of every kernel of this package is stamped with its own file and with
a digest of the package's modules that define kernels (those importing this module) and of
every package module they import, directly or through others (``kernel_dependencies``): a
kernel can only read globals from those. A change to any of them recompiles the package's
kernels once, about 15 s; the modules no kernel module reaches (the envs, the scenarios)
can change freely. Kernels elsewhere are cached as Numba caches them.
"""

from __future__ import annotations

import functools
import hashlib
import re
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


_IMPORT = re.compile(
    r"^[ \t]*(?:from[ \t]+(?P<base>\.*[\w.]*)[ \t]+import[ \t]+(?P<names>\([^)]*\)|[^\n]*)"
    r"|import[ \t]+(?P<modules>[^\n]*))",
    re.MULTILINE,
)
"""An import statement at the start of a line: ``from base import names`` or ``import
modules`` (a parenthesised list may span lines). Read from the text, not parsed: a line of a
docstring that looks like one only adds a module to the digest, which is harmless."""


def _module_file(name: str) -> Path | None:
    """The package's file of module ``name`` (a package's ``__init__.py``), or None."""
    parts = name.split(".")
    if not parts or parts[0] != PACKAGE_DIR.name or not all(p.isidentifier() for p in parts):
        return None
    base = PACKAGE_DIR.joinpath(*parts[1:])
    for path in (base.with_suffix(".py") if len(parts) > 1 else None, base / "__init__.py"):
        if path is not None and path.is_file():
            return path
    return None


def _module_name(path: Path) -> str:
    parts = path.resolve().relative_to(PACKAGE_DIR.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path) -> set[Path]:
    """The package's files that the module at ``path`` imports (in any of its statements).

    ``from a.b import c`` imports ``a.b`` and, if it is a module, ``a.b.c``; a name that is
    no module of the package (a function, a class) resolves to the module it is read from.
    """
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[Path] = set()
    for m in _IMPORT.finditer(path.read_text(encoding="utf-8")):
        if m.group("modules") is not None:
            names = [_first_word(item) for item in _split(m.group("modules"))]
        else:
            base = m.group("base")
            level = len(base) - len(base.lstrip("."))
            if level:
                anchor = package.split(".")[: len(package.split(".")) - (level - 1)]
                base = ".".join([*anchor, base[level:]] if base[level:] else anchor)
            names = [base] + [f"{base}.{_first_word(item)}" for item in _split(m.group("names"))]
        for name in names:
            while name:
                target = _module_file(name)
                if target is not None:
                    found.add(target)
                    break
                name = name.rpartition(".")[0]
    found.discard(path)
    return found


def _split(names: str) -> list[str]:
    """The items of an import list (``a, b as c`` or a parenthesised one), comments dropped."""
    lines = (line.split("#", 1)[0] for line in names.strip().strip("()").splitlines())
    return [item.strip() for item in ",".join(lines).split(",") if item.strip()]


def _first_word(item: str) -> str:
    words = item.split()
    return words[0] if words else ""


def kernel_dependencies() -> list[Path]:
    """The kernel modules and every package module they import, directly or not, in name order.

    The globals a kernel reads (the kernels it calls, the constants it freezes) are defined in
    these; so is this module, whose settings compile them.
    """
    seen: set[Path] = set()
    todo = kernel_modules()
    while todo:
        path = todo.pop()
        if path not in seen:
            seen.add(path)
            todo.extend(imported_modules(path) - seen)
    return sorted(seen)


@functools.lru_cache(maxsize=1)
def package_kernels_digest() -> str:
    """``sources_digest`` of ``kernel_dependencies()``, once per process."""
    return sources_digest(kernel_dependencies())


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
