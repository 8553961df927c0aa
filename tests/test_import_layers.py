"""The package's import graph: the model layer imports nothing above it, and no circles.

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

UNDONE = ("gripbench.programs.qp.model", "gripbench.programs.qp.repair",
          "gripbench.analysis.quality", "gripbench.analysis.epsilon_gradient",
          "gripbench.testing.conformance", "gripbench.testing.sensitivity_rules",
          "gripbench.model.closure", "gripbench.programs.base", "gripbench.kernel_cache",
          "gripbench.analysis.sensitivity", "gripbench.programs.socp.within",
          "gripbench.programs.socp.clarabel_backend", "gripbench.programs.solution_builder",
          "gripbench.verify.verifier", "gripbench.scenarios")
"""Modules once in an import circle, taken out of it (the last: the backend base and the
one-shot sensitivity, the numba warm-up and the kernels, the exact SOCP and its
within-tolerance solve, the Solution builder's type of a problem, the verifier's kernel)."""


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


def test_no_module_is_in_an_import_circle():
    assert sorted(_modules_in_circles(_import_graph())) == []


def test_the_circles_undone_stay_undone():
    graph = _import_graph()
    assert set(UNDONE) <= set(graph)  # no name here is stale
    assert _modules_in_circles(graph).isdisjoint(UNDONE)
