"""Read the entry points installed packages declare for gripbench, once per group.

The low level of :mod:`.loading`: each registry (backends in
:mod:`gripbench.programs`, scenarios in :mod:`gripbench.scenarios.registry`, metrics in
:mod:`gripbench.harness.row_metrics`) calls :func:`discover` with its group and a handler that
registers one entry point. This module imports no registry, so none of them imports back.
"""

from __future__ import annotations

import inspect
import threading
import warnings
from collections.abc import Callable
from importlib import metadata
from typing import Any

from gripbench.errors import GripbenchWarning, InputError, NameTakenError, PluginError

__all__ = [
    "ENTRY_POINT_GROUPS", "describe", "discover", "load", "register_named", "register_with",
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


def discover(kind: str, handle: Callable[[metadata.EntryPoint], None]) -> None:
    """Hand each entry point of one group (``backends``, ``scenarios``, ``metrics``) to ``handle``.

    Done once per group and process; cheap after the first call. A failing entry point
    raises :class:`PluginError` (and the group is read again on the next call).
    """
    group = ENTRY_POINT_GROUPS[kind]
    with _lock:
        if group in _discovered or group in _loading:
            return
        _loading.add(group)
        try:
            for ep in sorted(metadata.entry_points(group=group), key=lambda ep: ep.name):
                handle(ep)
            _discovered.add(group)
        finally:
            _loading.discard(group)


def describe(ep: metadata.EntryPoint) -> str:
    """Name an entry point, its group and the package that declares it, for messages."""
    where = f"entry point {ep.name!r} = {ep.value!r} of group {ep.group!r}"
    dist = getattr(ep, "dist", None)
    if dist is not None:
        where += f" (package {dist.name} {dist.version})"
    return where


def load(ep: metadata.EntryPoint) -> Any:
    """Import what an entry point names; a failure is a :class:`PluginError` naming it."""
    try:
        return ep.load()
    except Exception as exc:
        raise PluginError(
            f"cannot load the {describe(ep)}: {type(exc).__name__}: {exc}"
        ) from exc


def register_with(ep: metadata.EntryPoint, decorator: Callable[[Any], Any], obj: Any) -> None:
    """Apply a registry's decorator to ``obj`` for the entry point ``ep``.

    A name another backend or scenario already has (a built-in one, or an entry point read
    before) refuses this entry point alone, with a :class:`GripbenchWarning`: everything
    else keeps working, and an entry point cannot ask to replace what it collides with.
    Any other bad registration is a :class:`PluginError` naming it.
    """
    try:
        decorator(obj)
    except NameTakenError as exc:
        reason = str(exc).split("; pass replace=True", 1)[0]
        warnings.warn(
            f"the {describe(ep)} is refused and not registered: {reason}; an installed "
            "entry point cannot replace a name gripbench already has, so rename it (code can "
            "replace one with register_backend(..., replace=True))",
            GripbenchWarning, stacklevel=2)
    except InputError as exc:
        raise PluginError(f"cannot register the {describe(ep)}: {exc}") from exc


def register_named(
    ep: metadata.EntryPoint, register: Callable[[str], Callable[[Any], Any]], what: str
) -> None:
    """Register what an entry point names under the entry point's name.

    A module registers what it defines by being imported; anything else must be callable
    and goes to ``register(ep.name)`` (a registry's decorator factory). ``what`` names the
    callable a registry expects, for the :class:`PluginError` of anything else.
    """
    obj = load(ep)
    if inspect.ismodule(obj):
        return  # importing it registered what it defines
    if not callable(obj):
        raise PluginError(f"the {describe(ep)} is neither a module nor a {what}")
    register_with(ep, register(ep.name), obj)
