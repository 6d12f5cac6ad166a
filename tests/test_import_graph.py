"""The layers import downward only: no import cycle among the project's modules.

Every import statement counts, function-local ones included (they hide a cycle from Python's
import machinery, not from the design). The graph is read from the source with ``ast``; nothing
is imported.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("uav_nav_env", "policies", "experiments")
LAYERS = {"experiments": 2, "policies": 1, "uav_nav_env": 0}
"""A package may import its own layer and those below it (a higher number imports a lower)."""


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_modules() -> dict[str, Path]:
    return {
        module_name(p): p
        for package in PACKAGES
        for p in sorted((ROOT / package).rglob("*.py"))
        if "__pycache__" not in p.parts
    }


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The project module an imported name lives in (a package's ``__init__`` for a package)."""
    while name:
        if name in modules:
            return name
        name = name.rpartition(".")[0]
    return None


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Project modules that ``module`` imports, anywhere in its source."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            names = [base] + [f"{base}.{alias.name}" for alias in node.names]
        for name in names:
            target = _resolve(name, modules)
            if target is not None and target != module:
                found.add(target)
    return found


def import_graph() -> dict[str, set[str]]:
    modules = project_modules()
    return {m: imports_of(m, p, modules) for m, p in modules.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as a path ``[a, b, ..., a]``, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state:
                cycle = visit(nxt)
                if cycle:
                    return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


def _package_init_edge(a: str, b: str) -> bool:
    """``a`` is a package's ``__init__`` re-exporting its own submodule ``b`` (not a cycle of
    design: the submodule never needs the ``__init__``'s names)."""
    return b.startswith(a + ".")


def test_the_project_has_no_import_cycle():
    graph = {
        a: {b for b in targets if not _package_init_edge(a, b)}
        for a, targets in import_graph().items()
    }
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_layers_import_downward_only():
    wrong = sorted(
        f"{a} -> {b}"
        for a, targets in import_graph().items()
        for b in targets
        if LAYERS[b.split(".")[0]] > LAYERS[a.split(".")[0]]
    )
    assert wrong == []


def test_the_cycle_finder_finds_a_hidden_cycle():
    graph = {"x.a": {"x.b"}, "x.b": {"x.c"}, "x.c": {"x.a"}, "x.d": {"x.a"}}
    assert find_cycle(graph) == ["x.a", "x.b", "x.c", "x.a"]
    assert find_cycle({"x.a": {"x.b"}, "x.b": set()}) is None


def test_function_local_imports_count(tmp_path):
    source = "def f():\n    from experiments.sweep import sweep\n    return sweep\n"
    path = tmp_path / "evaluate.py"
    path.write_text(source)
    modules = {"experiments.evaluate": path, "experiments.sweep": path}
    assert imports_of("experiments.evaluate", path, modules) == {"experiments.sweep"}
