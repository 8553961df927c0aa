"""Plugins: formulation backends, scenarios and per-row metrics from outside gripbench.

Three ways to add a method of your own, all ending in the same registries:

Decorators (in your own code, imported before use)::

    import gripbench as gb
    from gripbench.programs import CompiledProblem, RawResult

    @gb.register_backend("polar_lp", "linprog")
    class LinprogPolarLP(CompiledProblem):
        def _solve(self, w_ext):
            ...
            return RawResult(gb.Status.OPTIMAL, "ok", forces=forces)

    @gb.register_scenario("my-grasps")
    def my_grasps(*, seed=0):
        return [gb.scenarios.Case("g0", wrenches, {"given": grasp})]

    @gb.register_metric("max_normal_share")
    def max_normal_share(rows):        # a DataFrame of result rows -> one value per row
        return rows["optimum"] / rows["exact_optimum"]

Entry points (an installed package, found without any import): declare, in its
``pyproject.toml``, ::

    [project.entry-points."gripbench.backends"]
    linprog = "my_package.backend"            # a module whose import registers it
    [project.entry-points."gripbench.scenarios"]
    my-grasps = "my_package.scenarios:my_grasps"   # or a factory, registered by name
    [project.entry-points."gripbench.metrics"]
    max_normal_share = "my_package.metrics:max_normal_share"

The groups are read with :mod:`importlib.metadata` (by :mod:`.entry_points`,
for each registry) the first time a listing or a look-up needs them (``gb.formulations()``,
``gb.backends()``, ``gb.compile``, scenario and metric look-ups), never at
``import gripbench``. An entry point may name a module (imported: it registers itself with
the decorators), a :class:`~gripbench.programs.CompiledProblem`
subclass (registered under its ``formulation`` and ``backend`` attributes), or, for the
scenario and metric groups, a function registered under the entry point's name. A backend
entry point named ``"formulation/backend"`` is registered by its ``module:Class`` path
without importing anything: its module (and solver) is imported when first compiled::

    [project.entry-points."gripbench.backends"]
    "polar_lp/linprog" = "my_package.backend:LinprogPolarLP"

Modules and files (``gripbench bench --plugin MODULE_OR_FILE``, ``plugins = [...]`` in a
sweep TOML): :func:`load_plugin` imports a module by name or a ``.py`` file by path; the
sweep loads the same plugins in the worker processes of the processes and Dask executors.

A plugin that cannot be imported raises :class:`~gripbench.errors.PluginError` naming it.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from gripbench.errors import InputError, PluginError
from gripbench.plugins.entry_points import ENTRY_POINT_GROUPS

__all__ = [
    "ENTRY_POINT_GROUPS",
    "load_plugin",
    "load_plugins",
    "loaded_plugins",
    "plugin_spec",
    "with_plugins",
]

_lock = threading.RLock()
_loaded: dict[str, str] = {}  # plugin spec -> module name


def plugin_spec(spec: str | Path) -> str:
    """Return the canonical form of a plugin spec: a module name, or a file's absolute path.

    A spec ending in ``.py`` or containing a path separator is a file; it must exist.
    """
    text = str(spec).strip()
    if not text:
        raise InputError("a plugin is a module name or a .py file, got an empty string")
    if text.endswith(".py") or "/" in text or "\\" in text:
        path = Path(text).expanduser().resolve()
        if not path.is_file():
            raise PluginError(f"plugin file {text!r} does not exist")
        return str(path)
    return text


def _module_name_for(path: Path) -> str:
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:8]
    stem = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in path.stem)
    return f"gripbench_plugin_{stem}_{digest}"


def load_plugin(spec: str | Path) -> str:
    """Import one plugin, a module name or a ``.py`` file, once per process.

    A file is imported as a module named ``gripbench_plugin_<stem>_<hash>`` (kept in
    :data:`sys.modules`, so its classes pickle). What it registers with the decorators is
    then known to gripbench.

    Returns
    -------
    str
        The canonical spec (see :func:`plugin_spec`).

    Raises
    ------
    PluginError
        If the module cannot be found or raises while importing; the message names it.
    """
    key = plugin_spec(spec)
    with _lock:
        if key in _loaded:
            return key
        if key.endswith(".py") or Path(key).is_absolute():
            path = Path(key)
            name = _module_name_for(path)
            module_spec = importlib.util.spec_from_file_location(name, path)
            if module_spec is None or module_spec.loader is None:
                raise PluginError(f"plugin file {key!r} cannot be imported as a module")
            module = importlib.util.module_from_spec(module_spec)
            sys.modules[name] = module
            try:
                module_spec.loader.exec_module(module)
            except Exception as exc:
                del sys.modules[name]
                raise PluginError(
                    f"plugin file {key!r} failed to import: {type(exc).__name__}: {exc}"
                ) from exc
        else:
            name = key
            try:
                importlib.import_module(name)
            except ModuleNotFoundError as exc:
                if exc.name is not None and name.startswith(exc.name):
                    raise PluginError(
                        f"plugin module {name!r} not found (is it installed, or on "
                        "PYTHONPATH? a file needs its .py path)"
                    ) from exc
                raise PluginError(
                    f"plugin module {name!r} failed to import: {type(exc).__name__}: {exc}"
                ) from exc
            except Exception as exc:
                raise PluginError(
                    f"plugin module {name!r} failed to import: {type(exc).__name__}: {exc}"
                ) from exc
        _loaded[key] = name
        return key


def load_plugins(specs: Iterable[str | Path]) -> tuple[str, ...]:
    """:func:`load_plugin` for each spec, in order; returns the canonical specs."""
    return tuple(load_plugin(spec) for spec in specs)


def loaded_plugins() -> tuple[str, ...]:
    """Return the canonical specs of the plugins loaded in this process, in load order."""
    with _lock:
        return tuple(_loaded)


def with_plugins(
    fn: Callable[[Any], Any], plugins: Sequence[str]
) -> Callable[[Any], Any]:
    """Wrap ``fn`` in a picklable function that loads ``plugins`` (once per process) first.

    The sweep hands it to the executors, so that worker processes and Dask workers know
    the plugins' backends and metrics before they run a task.
    """
    if not plugins:
        return fn
    return _PluginCall(fn, tuple(plugins))


class _PluginCall:
    """``fn`` preceded by loading plugins; a module-level class so that it pickles."""

    def __init__(self, fn: Callable[[Any], Any], plugins: tuple[str, ...]) -> None:
        self.fn = fn
        self.plugins = plugins

    def __call__(self, item: Any) -> Any:
        load_plugins(self.plugins)
        return self.fn(item)

    def __repr__(self) -> str:
        return f"with_plugins({self.fn.__name__}, {list(self.plugins)})"
