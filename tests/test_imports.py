"""The package's import graph: no cycle anywhere, and `aispo.model` depends on nothing above it."""

from __future__ import annotations

import ast
from pathlib import Path

import aispo

PACKAGE = Path(aispo.__file__).parent
# What the network may import from the project: its own files, the typed configs and the tensor checks.
MODEL_MAY_IMPORT = ("aispo.model", "aispo.config", "aispo.validation")


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every aispo module `path` imports, at module level or inside functions."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("aispo")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("aispo"):
                found.add(target)
                found |= {f"{target}.{a.name}" for a in node.names}
    # Importing a.b.c runs the __init__ of a and a.b first.
    return found | {".".join(t.split(".")[:k]) for t in found for k in range(2, t.count(".") + 1)}


def _graph() -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {name: {m for m in _imports(path) if m in modules and m != name} for name, path in modules.items()}


def test_no_import_cycle():
    graph = _graph()
    state: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            # importing a package's submodule runs the package's __init__ first; that edge is not a cycle
            if node.startswith(nxt + "."):
                continue
            if state.get(nxt) == 1:
                raise AssertionError("import cycle: " + " -> ".join(trail[trail.index(nxt):] + [nxt]))
            if nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])


def test_the_model_package_depends_on_nothing_above_it():
    graph = _graph()
    for name, targets in graph.items():
        if name.startswith("aispo.model"):
            above = sorted(t for t in targets if not t.startswith(MODEL_MAY_IMPORT))
            assert not above, f"{name} imports {above}"


def test_the_graph_sees_relative_imports():
    assert "aispo.model.dpt" in _graph()["aispo.model.aispo"]


def test_every_name_a_benchmark_script_imports_from_the_package_exists():
    """The benchmark scripts run by hand, not in the suite: a renamed function must not break one silently."""
    import importlib.util

    missing = []
    for script in sorted((PACKAGE.parents[1] / "benchmarks").glob("*.py")):
        for node in ast.walk(ast.parse(script.read_text())):
            if isinstance(node, ast.ImportFrom) and not node.level and (node.module or "").startswith("aispo"):
                module = importlib.import_module(node.module)
                missing += [f"{script.name}: {node.module}.{a.name}" for a in node.names
                            if not hasattr(module, a.name) and importlib.util.find_spec(
                                f"{node.module}.{a.name}") is None]
    assert not missing, missing


def test_every_name_a_benchmark_script_imports_from_a_sibling_script_exists():
    """The scripts share helpers (doc_sections, frames, ...) by plain imports from benchmarks/: a renamed helper
    must not break a script that the suite never runs."""
    benchmarks = PACKAGE.parents[1] / "benchmarks"
    scripts = {path.stem: path for path in benchmarks.glob("*.py")}
    assert {"doc_sections", "frames"} <= set(scripts)
    missing = []
    for script in sorted(scripts.values()):
        for node in ast.walk(ast.parse(script.read_text())):
            if isinstance(node, ast.ImportFrom) and not node.level and node.module in scripts:
                defined = _top_level_names(scripts[node.module])
                missing += [f"{script.name}: {node.module}.{a.name}" for a in node.names if a.name not in defined]
    assert not missing, missing


def _top_level_names(path: Path) -> set[str]:
    """The names a module defines at its top level: functions, classes, assignments and imports."""
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names |= {t.id for t in targets if isinstance(t, ast.Name)}
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names |= {(a.asname or a.name).split(".")[0] for a in node.names}
    return names
