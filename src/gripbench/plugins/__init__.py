"""Plugins: formulation backends, scenarios and per-row metrics from outside gripbench.

:mod:`.loading` loads a plugin module or file; :mod:`.entry_points` reads the entry points that
installed packages declare.
"""

from gripbench.plugins.loading import (
    ENTRY_POINT_GROUPS,
    load_plugin,
    load_plugins,
    loaded_plugins,
    plugin_spec,
    with_plugins,
)

__all__ = [
    "ENTRY_POINT_GROUPS",
    "load_plugin",
    "load_plugins",
    "loaded_plugins",
    "plugin_spec",
    "with_plugins",
]
