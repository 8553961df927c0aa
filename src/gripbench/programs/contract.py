"""What a backend's hooks must hand back, checked before anything is verified.

:class:`~.base.CompiledProblem` calls a backend's ``_solve``, ``_solve_batch`` and
``_solve_flat`` (its own code or a plugin's); whatever goes wrong there reaches the caller as
a :class:`~gripbench.errors.SolverError` naming the backend, with the original exception as
``__cause__``: an exception raised by the hook, a result that is not a
:class:`~.raw_result.RawResult` (or :class:`~.raw_result.RawBatch`,
:class:`~.raw_result.FlatAnswer`), a status that is not a :class:`~.solution.Status`, forces
or coefficients of the wrong shape. gripbench's own errors raised by a hook (an
:class:`~gripbench.errors.InputError`, say) pass unchanged.

How a problem is built is the contract's too (:class:`Construction`): the class takes
``objective`` and ``spin_scale`` and measures ``build_time``; one call at a time runs on a
problem (:func:`one_at_a_time`).
"""

from __future__ import annotations

import functools
import threading
import time
from abc import ABCMeta
from collections.abc import Callable
from typing import Any

import numpy as np

from gripbench.errors import GripbenchError, SolverError
from gripbench.programs.objectives import check_spin_scale, require_objective
from gripbench.programs.raw_result import FlatAnswer, RawBatch, RawResult
from gripbench.programs.solution import Status

__all__ = [
    "Construction",
    "backend_error",
    "call_hook",
    "checked_batch",
    "checked_flat",
    "checked_result",
    "one_at_a_time",
]


_FLOAT64 = np.dtype(np.float64)  # a singleton: ``is`` tells it


def _name(problem: Any) -> str:
    cls = type(problem)
    return (f"{getattr(cls, 'formulation', '?')}/{getattr(cls, 'backend', '?')} "
            f"({cls.__module__}.{cls.__qualname__})")


def backend_error(problem: Any, exc: BaseException, hook: str) -> GripbenchError:
    """Return the error to raise for an exception of a backend's hook.

    gripbench's own errors pass as they are; anything else becomes a :class:`SolverError`
    naming the backend and the hook (raise it ``from exc``).
    """
    if isinstance(exc, GripbenchError):
        return exc
    return SolverError(f"backend {_name(problem)} raised in {hook}: "
                       f"{type(exc).__name__}: {exc}")


def call_hook(problem: Any, hook: str, *args: Any) -> Any:
    """Call ``problem.<hook>(*args)``; an exception it raises becomes :func:`backend_error`'s."""
    try:
        return getattr(problem, hook)(*args)
    except Exception as exc:
        raise backend_error(problem, exc, hook) from exc


def _shaped(values: Any, shape: tuple[int, ...], what: str, problem: Any) -> np.ndarray:
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SolverError(f"backend {_name(problem)} returned {what} that are not numbers: "
                          f"{type(exc).__name__}: {exc}") from exc
    if array.size != int(np.prod(shape)):
        raise SolverError(f"backend {_name(problem)} returned {what} of shape {array.shape}, "
                          f"expected {shape}")
    return array.reshape(shape)


def _status(value: Any, problem: Any) -> Status:
    if not isinstance(value, Status):
        raise SolverError(f"backend {_name(problem)} returned the status {value!r}, not a "
                          "gripbench.Status (write gb.Status.OPTIMAL, ...)")
    return value


def checked_result(problem: Any, raw: Any) -> RawResult:
    """Return the :class:`RawResult` of ``_solve`` with its forces as a float (m, 4) array.

    Raises
    ------
    SolverError
        When ``raw`` is not a RawResult, its status not a Status, or its forces not ``m x 4``
        numbers.
    """
    if not isinstance(raw, RawResult):
        raise SolverError(f"backend {_name(problem)} returned {type(raw).__name__} from "
                          "_solve, not a gripbench.programs.RawResult")
    _status(raw.status, problem)
    if raw.forces is not None and not (type(raw.forces) is np.ndarray
                                       and raw.forces.shape == problem._shape
                                       and raw.forces.dtype == np.float64):
        raw.forces = _shaped(raw.forces, problem._shape, "forces", problem)
    if raw.coefficients is not None and not (type(raw.coefficients) is np.ndarray
                                             and raw.coefficients.ndim == 1):
        raw.coefficients = _shaped(raw.coefficients, (np.size(raw.coefficients),),
                                   "coefficients", problem)
    return raw


def checked_batch(problem: Any, raw: Any, n: int) -> RawBatch:
    """Return the :class:`RawBatch` of ``_solve_batch`` for ``n`` wrenches, checked likewise."""
    if not isinstance(raw, RawBatch):
        raise SolverError(f"backend {_name(problem)} returned {type(raw).__name__} from "
                          "_solve_batch, not a gripbench.programs.RawBatch")
    if len(raw.status) != n or len(raw.backend_status) != n or len(raw.has_forces) != n:
        raise SolverError(f"backend {_name(problem)} returned {len(raw.status)} statuses "
                          f"for {n} wrenches")
    for value in raw.status:
        _status(value, problem)
    if not (isinstance(raw.has_forces, np.ndarray) and raw.has_forces.dtype == bool):
        raw.has_forces = np.asarray(raw.has_forces, dtype=bool).reshape(n)
    if not (isinstance(raw.forces, np.ndarray) and raw.forces.shape == (n, *problem._shape)):
        raw.forces = _shaped(raw.forces, (n, *problem._shape), "forces", problem)
    if raw.coefficients is not None and not (isinstance(raw.coefficients, np.ndarray)
                                             and raw.coefficients.ndim == 2
                                             and len(raw.coefficients) == n):
        raise SolverError(f"backend {_name(problem)} returned coefficients of shape "
                          f"{np.shape(raw.coefficients)} for {n} wrenches")
    if raw.solver_time is not None and len(raw.solver_time) != n:
        raise SolverError(f"backend {_name(problem)} returned {len(raw.solver_time)} solver "
                          f"times for {n} wrenches")
    return raw


def checked_flat(problem: Any, flat: Any) -> FlatAnswer:
    """Return the :class:`FlatAnswer` of ``_solve_flat``, checked before the verifier reads it.

    Its ``out`` must be a fresh (writable) one-dimensional float64 array of the ``n``
    coefficients and the ``4m`` forces (``n = n_coefficients``, an int >= 0), its extras a dict.

    Raises
    ------
    SolverError
        When ``flat`` is not a FlatAnswer or its array not of that shape and type (the
        compiled verification would read outside it).
    """
    if type(flat) is FlatAnswer:
        out, n, extras = flat[0], flat[1], flat[2]
        if (type(out) is np.ndarray and type(n) is int and out.dtype is _FLOAT64
                and out.ndim == 1 and out.size == n + problem._shape[0] * 4 and n >= 0
                and type(extras) is dict and out.flags.writeable):
            return flat  # C-contiguous or not: the verifier takes both
        raise SolverError(
            f"backend {_name(problem)} returned from _solve_flat a FlatAnswer whose out is "
            f"{type(out).__name__} {getattr(out, 'dtype', '')} of shape "
            f"{getattr(out, 'shape', '?')} with n_coefficients={n!r} and extras of type "
            f"{type(extras).__name__}; expected a writable float64 array of shape "
            f"(n_coefficients + {4 * problem._shape[0]},), an int n_coefficients >= 0 and "
            "a dict")
    raise SolverError(f"backend {_name(problem)} returned {type(flat).__name__} from "
                      "_solve_flat, not a gripbench.programs.raw_result.FlatAnswer (or None)")


class Construction(ABCMeta):
    """Builds every :class:`CompiledProblem`: takes the contract's options, times the build.

    ``objective`` and ``spin_scale`` are taken here (checked against the class's
    :attr:`~CompiledProblem.objectives`) and set on the problem before its ``__init__``
    runs; the rest goes to ``__init__``. The construction's time is the ``build_time``.
    """

    def __call__(cls, *args: Any, objective: str | None = None, spin_scale: float = 1.0,
                 **options: Any) -> Any:
        """Build a problem of this class: the contract's options here, the rest to ``__init__``."""
        start = time.perf_counter()
        made: Any = cls  # a CompiledProblem subclass
        problem = made.__new__(made)
        problem.objective = require_objective(
            getattr(made, "formulation", "?"), getattr(made, "backend", "?"),
            made.objectives, objective)
        problem.spin_scale = check_spin_scale(spin_scale)  # against the grasp in __init__
        problem.__init__(*args, **options)
        problem.build_time = time.perf_counter() - start
        problem._calls = threading.RLock()  # one solve at a time: see contract.one_at_a_time
        return problem


def one_at_a_time(method: Callable[..., Any]) -> Callable[..., Any]:
    """Run ``method`` of a :class:`CompiledProblem` under the problem's own lock.

    A compiled problem keeps one solver model (HiGHS, OSQP, Clarabel, a cvxpy problem, the
    fast LP's last simplex) that is changed in place per wrench; two threads in it at once
    crash the process or mix their answers. So calls on one problem from several threads
    take turns (an uncontended lock costs well under a microsecond); for parallel solving
    compile one problem per thread.
    """

    @functools.wraps(method)
    def locked(self: Any, *args: Any) -> Any:
        with self._calls:
            return method(self, *args)

    return locked

