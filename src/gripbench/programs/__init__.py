"""Formulations of the force-distribution problem and their backends, one subpackage per family.

``lp/`` (the paper's polar LP and the primal LP on HiGHS), ``fast_polar/`` (the polar LP's
facet tables and warm dual simplex), ``socp/`` (the exact SOCP on Clarabel or cvxpy),
``socp_batch/`` (gripbench's own interior-point method for many wrenches) and ``qp/`` (the
norm2 QP). The registry (:mod:`.registry`) maps ``(formulation, backend)`` to a backend class;
:mod:`.base` is the contract every backend implements.
"""

from gripbench.programs.registry import (
    BUILTIN_BACKENDS,
    CompiledProblem,
    RawBatch,
    RawResult,
    backend_class,
    backend_facts,
    backends,
    compile,
    default_backend,
    exact_backends,
    formulations,
    is_exact,
    objective_table,
    options_of,
    register,
    register_path,
    solve,
    takes_resolution,
    takes_solver,
)

__all__ = [
    "BUILTIN_BACKENDS",
    "CompiledProblem",
    "RawBatch",
    "RawResult",
    "backend_class",
    "backend_facts",
    "backends",
    "compile",
    "default_backend",
    "exact_backends",
    "formulations",
    "is_exact",
    "objective_table",
    "options_of",
    "register",
    "register_path",
    "solve",
    "takes_resolution",
    "takes_solver",
]
