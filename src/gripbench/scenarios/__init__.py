"""Reference grasping scenarios.

The built-in scenarios (``flask``, ``random``, ``random-exact``, ``file``) are registered
when this package is imported.
"""

from gripbench.scenarios import builtin as _builtin  # noqa: F401  (registers the built-in scenarios)
from gripbench.scenarios.files import load_grasp, load_grasps, load_wrenches, save_grasp
from gripbench.scenarios.flask import WhirlingFlask, whirling_flask
from gripbench.scenarios.random_grasps import (
    RandomGeometry,
    random_geometry,
    random_grasp,
    random_wrenches,
)
from gripbench.scenarios.registry import Case, get_scenario, register_scenario, scenarios

__all__ = [
    "Case",
    "RandomGeometry",
    "WhirlingFlask",
    "get_scenario",
    "load_grasp",
    "load_grasps",
    "load_wrenches",
    "random_geometry",
    "random_grasp",
    "random_wrenches",
    "register_scenario",
    "save_grasp",
    "scenarios",
    "whirling_flask",
]
