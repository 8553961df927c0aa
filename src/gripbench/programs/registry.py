"""Formulations of the force-distribution problem, registered by name and backend.

``compile(grasp, formulation, backend)`` builds a :class:`~.base.CompiledProblem` once per
grasp; its ``solve`` / ``solve_many`` return verified :class:`~gripbench.Solution` objects.

The registry is lazy: it maps ``(formulation, backend)`` to either a class or a
``"module:Class"`` path, and a backend's module (with its solver package: HiGHS, Clarabel,
cvxpy, qpsolvers) is imported on first use, so ``import gripbench`` loads no solver.
The built-in backends are listed in :data:`BUILTIN_BACKENDS`; outside code adds its own
with :func:`register` (a class decorator) or :func:`register_path` (a ``"module:Class"``
path, imported when first compiled).
Backends of installed packages (the ``gripbench.backends`` entry points, see
:mod:`gripbench.plugins.loading`) are added the first time a listing or a look-up needs them.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Mapping
from typing import Any

from gripbench.errors import InputError, NameTakenError, PluginError, UnknownNameError
from gripbench.model.grasp import Grasp
from gripbench.plugins import entry_points
from gripbench.programs.base import CompiledProblem, RawBatch, RawResult
from gripbench.programs.objectives import check_spin_scale, require_objective
from gripbench.validation import check_resolution

__all__ = [
    "BUILTIN_BACKENDS",
    "CONTRACT_OPTIONS",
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

BUILTIN_BACKENDS: Mapping[tuple[str, str], str] = {
    ("polar_lp", "highs"): "gripbench.programs.lp.polar_lp:PolarLP",
    ("polar_lp", "fast"): "gripbench.programs.fast_polar.backend:FastPolarLP",
    ("primal_lp", "highs"): "gripbench.programs.lp.primal_lp:PrimalLP",
    ("socp", "clarabel"): "gripbench.programs.socp.clarabel_backend:ClarabelSOCP",
    ("socp", "cvxpy"): "gripbench.programs.socp.cvxpy_backend:CvxpySOCP",
    ("socp", "batch"): "gripbench.programs.socp_batch.backend:BatchSOCP",
    ("qp", "qpsolvers"): "gripbench.programs.qp.qpsolvers_backend:MinNormQP",
    ("qp", "osqp"): "gripbench.programs.qp.osqp_backend:KeptOSQP",
    ("qp", "daqp"): "gripbench.programs.qp.daqp_backend:KeptDAQP",
}
"""The built-in backends: ``(formulation, backend) -> "module:Class"``."""

_BUILTIN_DEFAULTS = {"polar_lp": "highs", "primal_lp": "highs", "socp": "clarabel",
                     "qp": "daqp"}

_REGISTRY: dict[str, dict[str, type[CompiledProblem] | str]] = {}
_DEFAULT_BACKEND: dict[str, str] = {}


def _add(
    formulation: str, backend: str, target: type[CompiledProblem] | str, default: bool,
    replace: bool,
) -> None:
    for what, name in (("formulation", formulation), ("backend", backend)):
        if not isinstance(name, str) or not name:
            raise InputError(f"{what} name must be a non-empty string, got {name!r}")
    table = _REGISTRY.setdefault(formulation, {})
    current = table.get(backend)
    same = current is not None and _describe(current) == _describe(target)
    if current is not None and not replace and not same:
        raise NameTakenError(
            f"backend {backend!r} of {formulation!r} is already registered "
            f"({_describe(current)}); pass replace=True to replace it"
        )
    if not (same and isinstance(current, type)):
        table[backend] = target
    if default or formulation not in _DEFAULT_BACKEND:
        _DEFAULT_BACKEND[formulation] = backend


def _describe(target: type[CompiledProblem] | str) -> str:
    if isinstance(target, str):
        return target
    return f"{target.__module__}:{target.__qualname__}"


def register(
    formulation: str, backend: str, default: bool = False, replace: bool = False
) -> Callable[[type[CompiledProblem]], type[CompiledProblem]]:
    """Class decorator registering a :class:`CompiledProblem` under (formulation, backend).

    Parameters
    ----------
    formulation, backend : str
        The names :func:`compile` takes.
    default : bool
        Make it the formulation's default backend (the first one registered is the default
        otherwise).
    replace : bool
        Allow replacing a backend already registered under these names (an error
        otherwise).

    Returns
    -------
    Callable
        The decorator; it returns the class unchanged.
    """

    def decorate(cls: type[CompiledProblem]) -> type[CompiledProblem]:
        if not (isinstance(cls, type) and issubclass(cls, CompiledProblem)):
            raise InputError(f"{cls!r} is not a CompiledProblem subclass")
        _add(formulation, backend, cls, default, replace)
        return cls

    return decorate


def register_path(
    formulation: str, backend: str, path: str, default: bool = False, replace: bool = False
) -> None:
    """Register a backend by its ``"module:Class"`` path, imported on first use.

    Nothing is imported here, so a package can list its backends without loading their
    solvers. Parameters as in :func:`register`; ``path`` names a :class:`CompiledProblem`
    subclass, e.g. ``"mypkg.backends:MyLP"``.
    """
    module, sep, name = path.partition(":") if isinstance(path, str) else ("", "", "")
    if not (module and sep and name):
        raise InputError(f"backend path must look like 'module:Class', got {path!r}")
    _add(formulation, backend, path, default, replace)


def _load(formulation: str, backend: str) -> type[CompiledProblem]:
    target = _REGISTRY[formulation][backend]
    if not isinstance(target, str):
        return target
    module_name, _, attr = target.partition(":")
    obj: Any = importlib.import_module(module_name)
    for part in attr.split("."):
        obj = getattr(obj, part)
    if not (isinstance(obj, type) and issubclass(obj, CompiledProblem)):
        raise InputError(f"backend {target!r} is not a CompiledProblem subclass")
    _REGISTRY[formulation][backend] = obj
    return obj


def _discover_plugins() -> None:
    entry_points.discover("backends", _register_entry_point)


def _register_entry_point(ep: Any) -> None:
    """Register one ``gripbench.backends`` entry point (see :mod:`gripbench.plugins.loading`)."""
    if "/" in ep.name:  # "formulation/backend" = "module:Class": imported on first use
        formulation, _, backend = ep.name.partition("/")
        entry_points.register_with(
            ep, lambda path: register_path(formulation, backend, path), ep.value)
        return
    obj = entry_points.load(ep)
    if inspect.ismodule(obj):
        return  # importing it registered what it defines
    where = entry_points.describe(ep)
    if not (inspect.isclass(obj) and issubclass(obj, CompiledProblem)):
        raise PluginError(f"the {where} is neither a module nor a CompiledProblem class")
    names = (getattr(obj, "formulation", None), getattr(obj, "backend", None))
    if not all(isinstance(name, str) for name in names):
        raise PluginError(f"the {where} names a class without formulation/backend names")
    entry_points.register_with(ep, register(str(names[0]), str(names[1])), obj)


def formulations() -> list[str]:
    """Names of the registered formulations (entry-point plugins included)."""
    _discover_plugins()
    return sorted(_REGISTRY)


def backends(formulation: str) -> list[str]:
    """Names of the backends registered for ``formulation``."""
    return sorted(_lookup(formulation))


def default_backend(formulation: str) -> str:
    """Return the backend used when none is named."""
    _lookup(formulation)
    return _DEFAULT_BACKEND[formulation]


def objective_table() -> list[tuple[str, str, tuple[str, ...]]]:
    """``(formulation, backend, objectives)`` of every registered backend (imports them)."""
    return [
        (form, name, _load(form, name).objectives)
        for form, table in sorted(_REGISTRY.items())
        for name in sorted(table)
    ]


def backend_class(formulation: str, backend: str | None = None) -> type[CompiledProblem]:
    """Return the :class:`CompiledProblem` subclass of a backend, importing its module if needed.

    Raises
    ------
    UnknownNameError
        When the formulation or the backend is not registered.
    """
    table = _lookup(formulation)
    backend = backend or _DEFAULT_BACKEND[formulation]
    if backend not in table:
        raise UnknownNameError(
            f"unknown backend {backend!r} for {formulation!r}; known: {', '.join(sorted(table))}"
        )
    return _load(formulation, backend)


def is_exact(formulation: str, backend: str | None = None) -> bool:
    """Tell whether a backend optimizes over the exact cones (:attr:`CompiledProblem.exact`).

    The one place gripbench asks it (the sweep's reference, the conformance kit's rules,
    which methods take ``J, K``): the backend class says so, not its formulation's name, so
    a linearization registered under ``socp`` is not exact. Imports the backend's module.
    """
    return bool(backend_class(formulation, backend).exact)


def exact_backends() -> list[tuple[str, str]]:
    """``(formulation, backend)`` of every registered exact backend (imports them)."""
    return [(form, name) for form in formulations() for name in backends(form)
            if is_exact(form, name)]


def takes_resolution(formulation: str, backend: str | None = None) -> bool:
    """Tell whether a backend takes ``J, K`` (a linearization: not :func:`is_exact`)."""
    return not is_exact(formulation, backend)


def takes_solver(formulation: str, backend: str | None = None) -> bool:
    """Tell whether a backend picks its numerical solver by name (``solver=``).

    Its class says so with a :attr:`CompiledProblem.default_solver` (``socp/cvxpy``,
    ``qp/qpsolvers``); the others run their one solver.
    """
    return backend_class(formulation, backend).default_solver is not None


def backend_facts(formulation: str, backend: str | None = None) -> dict[str, Any]:
    """Return the facts a backend's class declares, by name (imports its module).

    ``exact``, ``objectives`` (the first is the default), ``default_objective``,
    ``takes_resolution`` (``J, K``), ``takes_solver`` and ``default_solver`` (the solver
    that runs when none is named: its own name for a backend with one solver).
    """
    cls = backend_class(formulation, backend)
    return {
        "exact": bool(cls.exact),
        "objectives": tuple(cls.objectives),
        "default_objective": cls.objectives[0],
        "takes_resolution": not cls.exact,
        "takes_solver": cls.default_solver is not None,
        "default_solver": cls.default_solver or cls.backend,
    }


CONTRACT_OPTIONS = ("tolerances", "objective", "spin_scale")
"""Options every backend takes, through the base contract (:class:`CompiledProblem`)."""


def options_of(formulation: str, backend: str | None = None) -> list[str]:
    """List the keyword options a (formulation, backend) accepts.

    The keyword-only parameters of its ``__init__`` in their order (``J``, ``K`` of a
    linearized backend, its settings: ``recovery``, ``solver``, ...), then those of the
    contract it does not declare (:data:`CONTRACT_OPTIONS`, taken by the class).
    """
    cls = backend_class(formulation, backend)
    params = inspect.signature(cls.__init__).parameters
    own = [p.name for p in params.values() if p.kind is inspect.Parameter.KEYWORD_ONLY]
    return [*own, *(name for name in CONTRACT_OPTIONS if name not in own)]


def _lookup(formulation: str) -> dict[str, type[CompiledProblem] | str]:
    _discover_plugins()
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
        The grasp to compile.
    formulation : str
        One of :func:`formulations` (``polar_lp``, ``primal_lp``, ``socp``, ``qp``...).
    backend : str, optional
        One of :func:`backends` for that formulation; its default when omitted.
    **options
        The contract's options: ``J``, ``K`` (a linearized backend's resolution; checked and
        ignored for an exact one, :func:`is_exact`), ``tolerances``, ``objective`` (one of
        :data:`~.objectives.OBJECTIVES` that the backend has; its first by default),
        ``spin_scale`` (for ``norm2``); and the backend's own settings such as
        ``recovery`` (polar LP) or ``solver`` (:func:`takes_solver`).

    Returns
    -------
    CompiledProblem
        With ``build_time`` (seconds, measured by the class) set.
    """
    if not isinstance(grasp, Grasp):
        raise InputError(f"compile needs a gripbench.Grasp, got {grasp!r}")
    if not isinstance(formulation, str):
        raise InputError(
            f"formulation must be a name (str), got {formulation!r}; known: "
            f"{', '.join(formulations())}"
        )
    if backend is not None and not isinstance(backend, str):
        raise InputError(f"backend must be a name (str) or None, got {backend!r}")
    cls = backend_class(formulation, backend)
    backend = backend or _DEFAULT_BACKEND[formulation]
    requested = options.pop("objective", None)
    missing = requested is not None and requested not in cls.objectives
    objective = require_objective(  # the table imports every backend: only for the message
        formulation, backend, cls.objectives, requested, objective_table() if missing else ()
    )
    spin_scale = check_spin_scale(options.pop("spin_scale", 1.0))
    if cls.exact:  # no linearization: J and K are checked, then dropped
        check_resolution(options.pop("J", 10), options.pop("K", 1))
    known = options_of(formulation, backend)
    unknown = sorted(set(options) - set(known))
    if unknown:
        takers = [b for b in sorted(_lookup(formulation)) if b != backend
                  and set(unknown) <= set(options_of(formulation, b))]
        hint = (f"; backend {', '.join(map(repr, takers))} takes "
                f"{'it' if len(unknown) == 1 else 'them'}: compile(grasp, {formulation!r}, "
                f"{takers[0]!r}, ...)") if takers else ""
        raise InputError(
            f"unknown option(s) {', '.join(map(repr, unknown))} for {formulation}/"
            f"{backend or default_backend(formulation)}; known: {', '.join(known)}{hint}"
        )
    return cls.build(grasp, objective=objective, spin_scale=spin_scale, **options)


def solve(
    grasp: Grasp,
    w_ext: Any,
    formulation: str = "polar_lp",
    backend: str | None = None,
    **options: Any,
):
    """One-shot convenience: ``compile(grasp, formulation, backend, **options).solve(w_ext)``."""
    return compile(grasp, formulation, backend, **options).solve(w_ext)


def _register_builtin() -> None:
    for (formulation, backend), path in BUILTIN_BACKENDS.items():
        register_path(formulation, backend, path,
                      default=_BUILTIN_DEFAULTS.get(formulation) == backend)


_register_builtin()
