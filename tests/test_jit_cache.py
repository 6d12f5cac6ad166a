"""Kernel caches follow the kernels they compile in, not only their own source file.

Numba validates a cached kernel against its own file; a kernel that calls kernels of other
modules (the flight kernel the controller's), or reads constants defined in others (the
setpoint layout in ``state``), would be served stale after those change. The package's
kernels are stamped with a digest of every module of it that defines kernels and of every
package module those import, directly or not.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
from numba.core import caching

from uav_nav_env import _jit
from uav_nav_env.flight import _substep_kernel

ROOT = Path(__file__).resolve().parents[1]


def test_a_package_kernel_is_stamped_with_its_file_and_the_kernel_modules():
    locator = _substep_kernel._cache._impl.locator
    assert isinstance(locator, _jit._PackageStamp)
    own, modules = locator.get_source_stamp()
    func = _substep_kernel.py_func
    plain = caching.InTreeCacheLocator.from_function(func, func.__code__.co_filename)
    assert own == plain.get_source_stamp()  # the file's own stamp, as Numba makes it
    assert modules == _jit.package_kernels_digest()
    names = {p.name for p in _jit.kernel_modules()}
    assert {"flight.py", "lee.py", "octree.py", "sensing.py", "rotor_model.py"} <= names


def test_the_digest_covers_the_modules_whose_constants_the_kernels_freeze():
    names = {str(p.relative_to(_jit.PACKAGE_DIR)) for p in _jit.kernel_dependencies()}
    # The setpoint layout (SP_*) the controller kernel reads, the solid codes (BOX, ...) the
    # ray caster reads, and the settings the kernels are compiled with.
    assert {"state.py", "geometry/primitives.py", "_jit.py", "control/lee.py"} <= names
    assert {p.name for p in _jit.kernel_modules()} <= {Path(n).name for n in names}
    # Modules no kernel module imports, directly or not, stay out (an edit there recompiles
    # nothing).
    assert "envs/base.py" not in names
    assert _jit.package_kernels_digest() == _jit.sources_digest(_jit.kernel_dependencies())


def test_the_imports_read_from_the_text_are_those_python_would_run():
    """The digest's import scan agrees with a full parse (``test_import_graph``)."""
    from test_import_graph import import_graph, project_modules

    graph, modules = import_graph(), project_modules()
    for name, path in modules.items():
        if not name.startswith("uav_nav_env"):
            continue
        parsed = {modules[m].resolve() for m in graph[name] if m.startswith("uav_nav_env")}
        assert _jit.imported_modules(path.resolve()) == parsed, name


def test_an_edit_to_a_module_a_kernel_reads_changes_the_digest(tmp_path, monkeypatch):
    """On a copy of the package: the setpoint layout and a solid code change the digest, an
    env's code does not."""
    copy = tmp_path / "uav_nav_env"
    shutil.copytree(_jit.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(_jit, "PACKAGE_DIR", copy)

    def digest() -> str:  # computed afresh, not the process's cached one
        return _jit.package_kernels_digest.__wrapped__()  # type: ignore[attr-defined]

    def edit(name: str, old: str, new: str) -> None:
        path = copy / name
        text = path.read_text()
        assert old in text
        path.write_text(text.replace(old, new, 1))

    before = digest()
    edit("envs/base.py", "\n", "\n# an edit no kernel reads\n")
    assert digest() == before
    edit("state.py", "SP_YAW = 9", "SP_YAW = 10")
    after_state = digest()
    assert after_state != before
    edit("geometry/primitives.py", "CYLINDER = 1", "CYLINDER = 3")
    assert digest() != after_state


def test_a_kernel_outside_the_package_is_cached_as_numba_caches_it(tmp_path):
    source = tmp_path / "elsewhere.py"
    source.write_text("def twice(x):\n    return 2 * x\n")
    sys.path.insert(0, str(tmp_path))
    try:
        import elsewhere  # type: ignore[import-not-found]

        twice = numba.njit(cache=True)(elsewhere.twice)
        assert twice(3) == 6
        assert not isinstance(twice._cache._impl.locator, _jit._PackageStamp)
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("elsewhere", None)


def test_the_digest_changes_with_any_kernel_module(tmp_path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    before = _jit.sources_digest([a, b])
    assert _jit.sources_digest([b, a]) == before  # in name order
    b.write_text("y = 3\n")
    assert _jit.sources_digest([a, b]) != before


_PROBE = textwrap.dedent(
    """
    import json, sys
    import uav_nav_env._jit as jit
    if sys.argv[1] == "edited":  # as if a kernel module had changed since the cache was written
        jit.package_kernels_digest = lambda: "another digest"
    from uav_nav_env.geometry.rotations import rotate_to_body_kernel as k
    k(0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 3.0)
    sig = k.signatures[0]
    print(json.dumps([k.stats.cache_hits[sig], k.stats.cache_misses[sig]]))
    """
)


def test_a_change_to_a_kernel_module_recompiles_from_a_warm_cache(tmp_path):
    """Three processes on one cache directory: the first compiles, the second loads it, the
    third sees another digest of the kernel modules and compiles again."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "PYTHONPATH": str(ROOT)}

    def run(mode: str) -> list[int]:
        out = subprocess.run(
            [sys.executable, "-c", _PROBE, mode], env=env, capture_output=True, text=True,
            check=True, cwd=ROOT, timeout=300,
        )  # fmt: skip
        return json.loads(out.stdout.strip().splitlines()[-1])

    assert run("same") == [0, 1]  # compiled and saved
    assert run("same") == [1, 0]  # loaded
    assert run("edited") == [0, 1]  # the stamp differs: compiled again
    assert run("edited") == [1, 0]  # and that one is kept
