"""The batch SOCP kernels name every module numba builds into them, with its current hash.

numba's cache of a kernel checks the source of the kernel's own file only. The helpers of
:mod:`gripbench.programs.socp_batch.ipm_kernel` and :mod:`.ipm_single` live in other
modules and are inlined into the kernels, so an edit of a helper alone would leave the old
machine code in the cache. Each kernel module lists those modules and a hash of their
sources: an edit of a helper makes these tests fail until the hash (a line of the kernel's
own file, which recompiles it) is updated.
"""

from __future__ import annotations

import ast
import hashlib
from pathlib import Path
from types import ModuleType

import pytest

from gripbench.programs.socp_batch import ipm_kernel, ipm_single

PACKAGE = "gripbench.programs.socp_batch"
FOLDER = Path(ipm_kernel.__file__).resolve().parent


def _package_imports(name: str) -> set[str]:
    """Modules of the package that module ``name`` imports, directly or through others."""
    seen: set[str] = set()
    todo = [name]
    while todo:
        tree = ast.parse((FOLDER / f"{todo.pop()}.py").read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(PACKAGE + "."):
                found = node.module.removeprefix(PACKAGE + ".")
                if found not in seen:
                    seen.add(found)
                    todo.append(found)
    return seen


def _digest(names: tuple[str, ...]) -> str:
    sha = hashlib.sha256()
    for name in names:
        sha.update((FOLDER / f"{name}.py").read_bytes())
    return sha.hexdigest()[:16]


@pytest.mark.parametrize("kernel", [ipm_kernel, ipm_single], ids=lambda m: m.__name__)
def test_a_kernel_lists_every_module_built_into_it(kernel: ModuleType):
    name = kernel.__name__.removeprefix(PACKAGE + ".")
    assert set(kernel.INLINED_MODULES) == _package_imports(name)


@pytest.mark.parametrize("kernel", [ipm_kernel, ipm_single], ids=lambda m: m.__name__)
def test_a_kernel_carries_the_hash_of_the_modules_built_into_it(kernel: ModuleType):
    now = _digest(kernel.INLINED_MODULES)
    assert kernel.INLINED_SHA256 == now, (
        f"a module inlined into {kernel.__name__} changed: set its INLINED_SHA256 to "
        f"{now!r}, so that numba compiles the kernel again instead of loading the old one")


def test_the_hash_changes_with_any_inlined_module(tmp_path):
    """The check can fail: one byte more in any listed module gives another hash."""
    names = ipm_kernel.INLINED_MODULES
    base = _digest(names)
    for changed in names:
        sha = hashlib.sha256()
        for name in names:
            source = (FOLDER / f"{name}.py").read_bytes()
            sha.update(source + b" " if name == changed else source)
        assert sha.hexdigest()[:16] != base
