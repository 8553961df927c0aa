"""gripbench: force analysis of multifingered grasps with soft-finger contacts."""

from gripbench import scenarios
from gripbench.analysis.closure import force_closure, force_closure_margin
from gripbench.analysis.quality import Quality, grasp_quality
from gripbench.errors import (
    GripbenchError,
    GripbenchWarning,
    InputError,
    NotForceClosureError,
    PluginError,
    SolverError,
    SolverNotFoundError,
    UnknownNameError,
)
from gripbench.harness.row_metrics import register_metric
from gripbench.model.closure import wrench_rank
from gripbench.model.contact import Contact, default_tangent
from gripbench.model.contact_models import ContactModel, Frictionless, HardFinger, SoftFinger
from gripbench.model.grasp import Grasp, Linearization
from gripbench.plugins.loading import load_plugin
from gripbench.programs import backends, compile, formulations, solve
from gripbench.programs import register as register_backend
from gripbench.programs.solution import Solution, Status
from gripbench.scenarios.registry import register_scenario
from gripbench.verify import Tolerances, Verification, verify_forces

__version__ = "0.1.0"

_LAZY = {
    "sensitivity": ("gripbench.analysis.grasp_sensitivity", "sensitivity"),
    "Sensitivity": ("gripbench.analysis.sensitivity", "Sensitivity"),
    "check_forces": ("gripbench.analysis.force_check", "check_forces"),
    "ForceCheck": ("gripbench.analysis.force_check", "ForceCheck"),
    "solutions_frame": ("gripbench.analysis.export", "solutions_frame"),
}
"""Names loaded on first use (their modules need no solver at import, but stay out of it)."""


def __getattr__(name: str) -> object:
    """Load the names of :data:`_LAZY` on first use."""
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'gripbench' has no attribute {name!r}")


__all__ = [
    "Contact",
    "ContactModel",
    "ForceCheck",
    "Frictionless",
    "Grasp",
    "GripbenchError",
    "GripbenchWarning",
    "HardFinger",
    "InputError",
    "Linearization",
    "NotForceClosureError",
    "PluginError",
    "Quality",
    "Sensitivity",
    "SoftFinger",
    "Solution",
    "SolverError",
    "SolverNotFoundError",
    "Status",
    "Tolerances",
    "UnknownNameError",
    "Verification",
    "__version__",
    "backends",
    "check_forces",
    "compile",
    "default_tangent",
    "force_closure",
    "force_closure_margin",
    "formulations",
    "grasp_quality",
    "load_plugin",
    "register_backend",
    "register_metric",
    "register_scenario",
    "scenarios",
    "sensitivity",
    "solutions_frame",
    "solve",
    "verify_forces",
    "wrench_rank",
]
