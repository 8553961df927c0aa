"""The backends that plugins add to the studies (``gripbench report --plugin FILE``).

A study whose tables hold the plugins' backends records the loaded plugins in its
configuration (:func:`with_plugins`), so that resuming its folder with other plugins (or
none) is refused instead of keeping the old tables.
"""

from __future__ import annotations

from typing import Any

from gripbench.harness.sweep import all_methods
from gripbench.harness.tasks import Method
from gripbench.plugins.loading import loaded_plugins
from gripbench.programs import BUILTIN_BACKENDS

__all__ = ["plugin_methods", "with_plugins"]


def plugin_methods() -> tuple[Method, ...]:
    """Return the methods registered beyond gripbench's own (``--plugin`` files, modules)."""
    return tuple(m for m in all_methods() if (m.formulation, m.backend) not in BUILTIN_BACKENDS)


def with_plugins(config: dict[str, Any]) -> dict[str, Any]:
    """Return ``config`` with the loaded plugins recorded, when there are any."""
    plugins = loaded_plugins()
    return {**config, "plugins": list(plugins)} if plugins else config
