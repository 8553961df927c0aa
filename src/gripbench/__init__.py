"""gripbench: force analysis of multifingered grasps with soft-finger contacts."""

from . import scenarios
from .closure import force_closure, force_closure_margin, wrench_rank
from .contact import Contact, default_tangent
from .contact_models import ContactModel, Frictionless, HardFinger, SoftFinger
from .errors import (
    GripbenchError,
    GripbenchWarning,
    InputError,
    NotForceClosureError,
    PluginError,
    SolverError,
    SolverNotFoundError,
    UnknownNameError,
)
from .grasp import Grasp, Linearization
from .plugins import load_plugin
from .programs import backends, compile, formulations, solve
from .programs import register as register_backend
from .quality import Quality, grasp_quality
from .row_metrics import register_metric
from .scenarios.registry import register_scenario
from .solution import Solution, Status
from .verify import Tolerances, Verification, verify_forces

__version__ = "0.1.0"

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
    "solutions_frame",
    "solve",
    "verify_forces",
    "wrench_rank",
]


def __getattr__(name: str) -> object:
    """Load the analysis entry points on first use (they import pandas or the SOCP path).

    ``check_forces`` and ``ForceCheck`` (:mod:`gripbench.analysis.force_check`) and
    ``solutions_frame`` (:mod:`gripbench.analysis.export`).
    """
    if name in ("check_forces", "ForceCheck"):
        from .analysis import force_check

        return getattr(force_check, name)
    if name == "solutions_frame":
        from .analysis.export import solutions_frame

        return solutions_frame
    raise AttributeError(f"module 'gripbench' has no attribute {name!r}")
