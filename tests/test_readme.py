"""The README and the docs say what is true: their snippets run, and what they name exists.

The README's quick start and the Python blocks of the runnable docs pages run as written
(the blocks of one page share a namespace, as a reader would type them); every Python block
of every page compiles; every ``gripbench.`` module path, ``gb.`` name, file, link,
``gripbench`` command with its options, ``make`` target and ``python -m`` module they name
exists.
"""

from __future__ import annotations

import importlib
import importlib.util
import re
from pathlib import Path

import pytest

import gripbench as gb
from gripbench.cli import main
from gripbench.plugins.entry_points import ENTRY_POINT_GROUPS

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
# pages whose Python blocks run as written; the others need a simulator scene, or register
# a study in the report (a side effect on every later test), and only compile
RUNNABLE = ["usage.md", "flask.md", "quality.md", "solver_time.md", "distributed.md"]
RUNNABLE_SLOW = ["gradients.md", "objects.md"]  # an exact bracket; mesh sampling

FENCE = re.compile(r"^ *```(\w*)\n(.*?)^ *```", re.S | re.M)
INLINE = re.compile(r"`([^`]+)`")  # a code span may run over a line break


def rel(page: Path) -> str:
    """Return the page's path from the repository root (for test ids)."""
    return page.relative_to(ROOT).as_posix()


def blocks(page: Path, lang: str) -> list[str]:
    """Return the fenced blocks of one language on a page, dedented."""
    found = []
    for match in FENCE.finditer(page.read_text()):
        if match.group(1) == lang:
            lines = match.group(2).splitlines()
            indent = min((len(ln) - len(ln.lstrip()) for ln in lines if ln.strip()), default=0)
            found.append("\n".join(ln[indent:] for ln in lines) + "\n")
    return found


def code_spans(page: Path) -> list[str]:
    """Return the page's inline code spans and fenced lines (outside code: prose)."""
    text = page.read_text()
    spans = []
    for match in FENCE.finditer(text):
        spans += match.group(2).replace("\\\n", " ").splitlines()  # continuation lines
    spans += [span.replace("\n", " ") for span in INLINE.findall(FENCE.sub("", text))]
    return spans


def everywhere(pattern: str) -> list[tuple[str, str]]:
    """Return ``(page, match)`` for every match of ``pattern`` in the code of every page."""
    found = set()
    for page in PAGES:
        for span in code_spans(page):
            found.update((rel(page), m) for m in re.findall(pattern, span))
    return sorted(found)


def run_page(name: str) -> dict:
    """Run every Python block of a docs page in one namespace and return it."""
    page = ROOT / "docs" / name
    namespace: dict = {"__name__": "docs"}
    for block in blocks(page, "python"):
        exec(compile(block, str(page), "exec"), namespace)
    return namespace


def test_readme_opens_with_the_two_commands():
    first_block = blocks(README, "bash")[0]
    commands = [line.split("#")[0].strip() for line in first_block.splitlines()]
    assert commands[:2] == ["make report", "make test"]


def makefile_rules() -> dict[str, list[str]]:
    """Return each Makefile target's prerequisites."""
    rules = {}
    for line in (ROOT / "Makefile").read_text().splitlines():
        match = re.match(r"^([$()\w.-]+):(?!=)(.*)$", line)
        if match:
            rules[match.group(1)] = match.group(2).split()
    return rules


@pytest.mark.parametrize("target", ["report", "test"])
def test_the_two_commands_set_up_their_own_virtual_environment(target):
    rules = makefile_rules()
    seen, todo = set(), [target]
    while todo:
        name = todo.pop()
        seen.add(name)
        todo += [p for p in rules.get(name, []) if p not in seen]
    assert "$(STAMP)" in seen
    recipe = (ROOT / "Makefile").read_text().split("$(STAMP): pyproject.toml\n")[1]
    assert recipe.splitlines()[0].strip() == "$(PYTHON) -m venv $(VENV)"


def test_quick_start_runs():
    block = re.search(r"## Quick start\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)
    grasp, sol = namespace["grasp"], namespace["sol"]
    assert grasp.primitive_wrenches(J=10, K=1).shape == (6, 36)
    assert sol.found and sol.forces.shape == (3, 4)


@pytest.mark.parametrize("name", RUNNABLE)
def test_the_python_blocks_of_a_docs_page_run(name):
    assert run_page(name), name


@pytest.mark.slow
@pytest.mark.parametrize("name", RUNNABLE_SLOW)
def test_the_python_blocks_of_a_slower_docs_page_run(name):
    assert run_page(name), name


@pytest.mark.parametrize("page", PAGES, ids=rel)
def test_every_python_block_compiles(page):
    for block in blocks(page, "python"):
        compile(block, str(page), "exec")


def resolve(dotted: str) -> object:
    """Get a dotted name: each part an attribute of the last, else a submodule of it."""
    parts = dotted.split(".")
    obj: object = importlib.import_module(parts[0])
    for i, part in enumerate(parts[1:], start=2):
        obj = getattr(obj, part) if hasattr(obj, part) else importlib.import_module(
            ".".join(parts[:i]))
    return obj


@pytest.mark.parametrize(("page", "dotted"), everywhere(r"\bgripbench(?:\.\w+)+"))
def test_module_paths_resolve(page, dotted):
    if dotted in ENTRY_POINT_GROUPS.values():
        return  # an entry-point group's name, not a module
    assert resolve(dotted) is not None, f"{page}: {dotted}"


@pytest.mark.parametrize(("page", "dotted"), everywhere(r"\bgb(?:\.\w+)+"))
def test_gb_names_resolve(page, dotted):
    obj: object = gb
    for part in dotted.split(".")[1:]:
        obj = getattr(obj, part)
    assert obj is not None, f"{page}: {dotted}"


FILES = (r"\b(?:tests|benchmarks|examples|notebooks|docs|src)/[\w./-]+"
         r"\.(?:py|ipynb|toml|md)\b(?:::\w+)?")


@pytest.mark.parametrize(("page", "path"), everywhere(FILES))
def test_files_named_exist(page, path):
    path, _, function = path.partition("::")
    assert (ROOT / path).is_file(), f"{page}: {path}"
    if function:
        assert f"def {function}(" in (ROOT / path).read_text(), f"{page}: {path}::{function}"


def links() -> list[tuple[str, str]]:
    """Return ``(page, target)`` of every relative Markdown link."""
    found = []
    for page in PAGES:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text()):
            if not target.startswith(("http://", "https://", "#", "mailto:")):
                found.append((rel(page), target))
    return found


@pytest.mark.parametrize(("page", "target"), links())
def test_links_resolve(page, target):
    path, _, anchor = target.partition("#")
    file = (ROOT / page).parent / path
    assert file.exists(), f"{page}: {target}"
    if anchor:
        headings = re.findall(r"^#+ (.*)$", file.read_text(), re.M)
        slugs = {re.sub(r"[^\w -]", "", h.lower()).replace(" ", "-") for h in headings}
        assert anchor in slugs, f"{page}: {target}"


def commands() -> list[tuple[str, str]]:
    """Return ``(command, options)`` of every ``gripbench COMMAND ...`` the pages show."""
    found = set()
    for page in PAGES:
        for span in code_spans(page):
            span = span.split(" #")[0].strip()
            match = re.match(r"^(?:time )?gripbench ([a-z][a-z-]*[a-z])\b(.*)$", span)
            if match:
                options = " ".join(sorted(set(re.findall(r"(?<!\S)--[a-z][\w-]*", match[2]))))
                found.add((match[1], options))
    return sorted(found)


@pytest.mark.parametrize(("command", "options"), commands())
def test_every_command_shown_exists_with_its_options(command, options, capsys):
    with pytest.raises(SystemExit) as done:
        main([command, "--help"])
    assert done.value.code == 0
    helptext = capsys.readouterr().out
    for option in options.split():
        assert re.search(rf"(?<![\w-]){option}(?![\w-])", helptext), f"{command} {option}"


@pytest.mark.parametrize(("page", "target"), everywhere(r"(?<![\w-])make ([a-z][\w-]*)"))
def test_every_make_target_shown_exists(page, target):
    assert target in makefile_rules(), f"{page}: make {target}"


@pytest.mark.parametrize(("page", "module"), everywhere(r"python -m ([\w.]+)"))
def test_every_python_m_module_exists(page, module):
    assert importlib.util.find_spec(module) is not None, f"{page}: python -m {module}"


def test_the_readme_links_every_docs_page():
    linked = set(re.findall(r"\]\(docs/([\w-]+\.md)\)", README.read_text()))
    assert linked == {page.name for page in PAGES[1:]}
