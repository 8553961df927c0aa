"""Formulations of the force-distribution problem, registered by name and backend.

``compile(grasp, formulation, backend)`` builds a :class:`~.base.CompiledProblem` once per
grasp; its ``solve`` / ``solve_many`` return verified :class:`~gripbench.Solution` objects.
Backend modules register themselves with :func:`register` when imported; a backend whose
optional dependency is missing simply does not register.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from typing import Any

from ..errors import UnknownNameError
from ..grasp import Grasp
from .base import CompiledProblem, RawResult

__all__ = [
    "CompiledProblem",
    "RawResult",
    "backends",
    "compile",
    "formulations",
    "register",
    "solve",
]

_REGISTRY: dict[str, dict[str, type[CompiledProblem]]] = {}
_DEFAULT_BACKEND: dict[str, str] = {}

_BACKEND_MODULES = ("polar_lp", "primal_lp", "socp_cvxpy", "socp_clarabel", "qp", "fast_polar")


def register(
    formulation: str, backend: str, default: bool = False
) -> Callable[[type[CompiledProblem]], type[CompiledProblem]]:
    """Class decorator registering a :class:`CompiledProblem` under (formulation, backend)."""

    def decorate(cls: type[CompiledProblem]) -> type[CompiledProblem]:
        _REGISTRY.setdefault(formulation, {})[backend] = cls
        if default or formulation not in _DEFAULT_BACKEND:
            _DEFAULT_BACKEND[formulation] = backend
        return cls

    return decorate


def _load_backends() -> None:
    for name in _BACKEND_MODULES:
        try:
            importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise


def formulations() -> list[str]:
    """Names of the registered formulations."""
    return sorted(_REGISTRY)


def backends(formulation: str) -> list[str]:
    """Names of the backends registered for ``formulation``."""
    return sorted(_lookup(formulation))


def default_backend(formulation: str) -> str:
    """The backend used when none is named."""
    _lookup(formulation)
    return _DEFAULT_BACKEND[formulation]


def _lookup(formulation: str) -> dict[str, type[CompiledProblem]]:
    if formulation not in _REGISTRY:
        raise UnknownNameError(
            f"unknown formulation {formulation!r}; known: {', '.join(formulations())}"
        )
    return _REGISTRY[formulation]


def compile(
    grasp: Grasp,
    formulation: str = "polar_lp",
    backend: str | None = None,
    **options: Any,
) -> CompiledProblem:
    """Compile a grasp into a formulation and backend, once, for many wrenches.

    Parameters
    ----------
    grasp : Grasp
    formulation : str
        One of :func:`formulations` (``polar_lp``, ``primal_lp``, ``socp``, ``qp``...).
    backend : str, optional
        One of :func:`backends` for that formulation; its default when omitted.
    **options
        Passed to the backend: ``J``, ``K``, ``tolerances``, and backend settings such as
        ``recovery`` (polar LP) or ``solver`` (QP).

    Returns
    -------
    CompiledProblem
        With ``build_time`` (seconds) set.
    """
    table = _lookup(formulation)
    backend = backend or _DEFAULT_BACKEND[formulation]
    if backend not in table:
        raise UnknownNameError(
            f"unknown backend {backend!r} for {formulation!r}; known: {', '.join(sorted(table))}"
        )
    start = time.perf_counter()
    problem = table[backend](grasp, **options)
    problem.build_time = time.perf_counter() - start
    return problem


def solve(
    grasp: Grasp,
    w_ext: Any,
    formulation: str = "polar_lp",
    backend: str | None = None,
    **options: Any,
):
    """One-shot convenience: ``compile(grasp, formulation, backend, **options).solve(w_ext)``."""
    return compile(grasp, formulation, backend, **options).solve(w_ext)


_load_backends()
