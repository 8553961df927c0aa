"""The package's import graph: the model layer imports nothing above it, and no new circles.

The graph is read from the sources (``ast``): every ``import`` and ``from ... import`` of a
gripbench module, at module level or inside a function (a lazy import still ties the two
modules together), ``TYPE_CHECKING`` blocks included.
"""

import ast
from pathlib import Path

import gripbench

PACKAGE = Path(gripbench.__file__).parent

MODEL_MAY_IMPORT = ("gripbench.model", "gripbench.errors", "gripbench.validation")
"""What the grasp model (``gripbench.model``) may import: itself and the leaf helpers."""

CIRCLE_ALLOWED = (
    "gripbench.programs", "gripbench.programs.", "gripbench.verify", "gripbench.verify.",
    "gripbench.kernel_cache", "gripbench.analysis.closure", "gripbench.analysis.exact_closure",
    "gripbench.analysis.sensitivity", "gripbench.objects.sampling", "gripbench.objects.scenario",
    "gripbench.scenarios", "gripbench.scenarios.",
)
"""Modules (a name) or rooms (a prefix ending in ".") still in an import circle, to shrink,
never to grow: the backend base delegates ``sensitivity`` to ``analysis/sensitivity.py``,
which compiles problems; the numba warm-up in ``kernel_cache.py`` imports the backends whose
kernels import it; the batch SOCP's kernel warm-up builds the flask of ``scenarios``."""

UNDONE = ("gripbench.programs.qp.model", "gripbench.programs.qp.repair",
          "gripbench.analysis.quality", "gripbench.analysis.epsilon_gradient",
          "gripbench.testing.conformance", "gripbench.testing.sensitivity_rules",
          "gripbench.model.closure")
"""Modules once in an import circle, taken out of it."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _import_graph() -> dict[str, set[str]]:
    """Return each gripbench module's set of imported gripbench modules."""
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(anchor + ([base] if base else []))
                targets.add(base)
                targets.update(f"{base}.{alias.name}" for alias in node.names)
        graph[name] = {t for t in targets if t in paths and t != name}
    return graph


def _modules_in_circles(graph: dict[str, set[str]]) -> set[str]:
    """Return the modules in a strongly connected component of more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: set[str] = set()

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.update(component)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _allowed(module: str) -> bool:
    return any(module.startswith(p) if p.endswith(".") else module == p for p in CIRCLE_ALLOWED)


def test_the_graph_sees_lazy_and_relative_imports():
    graph = _import_graph()
    assert "gripbench.programs.qp.repair" in graph["gripbench.programs.qp.model"]
    assert "gripbench.analysis.exact_closure" in graph["gripbench.analysis.closure"]  # lazy
    assert "gripbench.scenarios.builtin" in graph["gripbench.scenarios"]  # a submodule
    assert {"gripbench.analysis.closure", "gripbench.analysis.exact_closure"} <= \
        _modules_in_circles({"gripbench.analysis.closure": {"gripbench.analysis.exact_closure"},
                             "gripbench.analysis.exact_closure": {"gripbench.analysis.closure"},
                             "gripbench.errors": set()})


def test_the_model_imports_nothing_above_it():
    graph = _import_graph()
    above = {(name, target) for name, targets in graph.items()
             if name.startswith("gripbench.model") for target in targets
             if not target.startswith(MODEL_MAY_IMPORT)}
    assert not above


def test_no_module_joins_an_import_circle():
    circled = _modules_in_circles(_import_graph())
    assert sorted(m for m in circled if not _allowed(m)) == []


def test_the_circles_undone_stay_undone():
    graph = _import_graph()
    assert set(UNDONE) <= set(graph)  # no name here is stale
    assert _modules_in_circles(graph).isdisjoint(UNDONE)
