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

The groups are read with :mod:`importlib.metadata` the first time a listing or a look-up
needs them (``gb.formulations()``, ``gb.backends()``, ``gb.compile``, scenario and metric
look-ups), never at ``import gripbench``. An entry point may name a module (imported: it
registers itself with the decorators), a :class:`~gripbench.programs.CompiledProblem`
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
import inspect
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from .errors import InputError, PluginError

__all__ = [
    "ENTRY_POINT_GROUPS",
    "discover",
    "load_plugin",
    "load_plugins",
    "loaded_plugins",
    "plugin_spec",
    "with_plugins",
]

ENTRY_POINT_GROUPS = {
    "backends": "gripbench.backends",
    "scenarios": "gripbench.scenarios",
    "metrics": "gripbench.metrics",
}
"""The entry-point groups gripbench reads, by the kind of thing they add."""

_lock = threading.RLock()
_discovered: set[str] = set()
_loading: set[str] = set()
_loaded: dict[str, str] = {}  # plugin spec -> module name


def _entry_points(group: str) -> list[metadata.EntryPoint]:
    return sorted(metadata.entry_points(group=group), key=lambda ep: ep.name)


def discover(kind: str) -> None:
    """Load the entry points of one group (``backends``, ``scenarios`` or ``metrics``) once.

    Called by the registries' listings and look-ups; cheap after the first call. A
    failing entry point raises :class:`PluginError` (and is tried again on the next call).
    """
    group = ENTRY_POINT_GROUPS[kind]
    with _lock:
        if group in _discovered or group in _loading:
            return
        _loading.add(group)
        try:
            for ep in _entry_points(group):
                _register_entry_point(kind, ep)
            _discovered.add(group)
        finally:
            _loading.discard(group)


def _register_entry_point(kind: str, ep: metadata.EntryPoint) -> None:
    where = f"entry point {ep.name!r} = {ep.value!r} of group {ep.group!r}"
    dist = getattr(ep, "dist", None)
    if dist is not None:
        where += f" (package {dist.name} {dist.version})"
    if kind == "backends" and "/" in ep.name:  # "formulation/backend": imported on first use
        from .programs import register_path

        formulation, _, backend = ep.name.partition("/")
        try:
            register_path(formulation, backend, ep.value)
        except InputError as exc:
            raise PluginError(f"cannot register the {where}: {exc}") from exc
        return
    try:
        obj = ep.load()
    except Exception as exc:
        raise PluginError(f"cannot load the {where}: {type(exc).__name__}: {exc}") from exc
    if inspect.ismodule(obj):
        return  # importing it registered what it defines
    if kind == "backends":
        from .programs import CompiledProblem, register

        if not (inspect.isclass(obj) and issubclass(obj, CompiledProblem)):
            raise PluginError(f"the {where} is neither a module nor a CompiledProblem class")
        names = (getattr(obj, "formulation", None), getattr(obj, "backend", None))
        if not all(isinstance(name, str) for name in names):
            raise PluginError(f"the {where} names a class without formulation/backend names")
        formulation, backend = str(names[0]), str(names[1])
        _register(where, register(formulation, backend), obj)
    elif kind == "scenarios":
        from .scenarios.registry import register_scenario

        if not callable(obj):
            raise PluginError(f"the {where} is neither a module nor a scenario factory")
        _register(where, register_scenario(ep.name), obj)
    else:
        from .row_metrics import register_metric

        if not callable(obj):
            raise PluginError(f"the {where} is neither a module nor a metric function")
        _register(where, register_metric(ep.name), obj)


def _register(where: str, decorator: Callable[[Any], Any], obj: Any) -> None:
    try:
        decorator(obj)
    except InputError as exc:  # a name already taken by another backend or scenario
        raise PluginError(f"cannot register the {where}: {exc}") from exc


def plugin_spec(spec: str | Path) -> str:
    """The canonical form of a plugin spec: a module name, or a file's absolute path.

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
    """The canonical specs of the plugins loaded in this process, in load order."""
    with _lock:
        return tuple(_loaded)


def with_plugins(
    fn: Callable[[Any], Any], plugins: Sequence[str]
) -> Callable[[Any], Any]:
    """A picklable function that loads ``plugins`` (once per process) and then calls ``fn``.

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
