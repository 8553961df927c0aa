"""What a backend hands back before verification: RawResult, RawBatch and FlatAnswer.

:meth:`CompiledProblem._solve <gripbench.programs.base.CompiledProblem._solve>` returns a
:class:`RawResult` for one wrench, ``_solve_batch`` a :class:`RawBatch` for many, the
optional ``_solve_flat`` a :class:`FlatAnswer` (or None); the base class checks them
(:mod:`.contract`), verifies them and builds the :class:`~.solution.Solution` objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from gripbench.programs.solution import Status

__all__ = ["RawBatch", "RawResult"]


@dataclass
class RawResult:
    """What a backend produced for one wrench, before verification.

    ``status`` is the backend's verdict mapped onto :class:`Status` (``OPTIMAL`` when the
    backend claims success); ``forces`` may be None when nothing was found. ``solver``
    names the numerical solver when it is not the problem's own (a fallback).
    ``solver_time`` is the seconds the numerical solver itself took (its own report, or a
    clock around exactly its calls), None when the backend has none
    (:attr:`~.solution.Solution.solver_time`).
    """

    status: Status
    backend_status: str
    forces: np.ndarray | None = None
    coefficients: np.ndarray | None = None
    iterations: int | None = None
    message: str = ""
    extras: dict[str, Any] = field(default_factory=dict)
    solver: str | None = None
    solver_time: float | None = None


@dataclass
class RawBatch:
    """What a backend produced for ``n`` wrenches, before verification.

    Attributes
    ----------
    status, backend_status : list
        Per wrench, as in :class:`RawResult`.
    forces : ndarray, shape (n, m, 4)
        Forces per wrench; rows where ``has_forces`` is False are ignored.
    has_forces : ndarray of bool, shape (n,)
    coefficients : ndarray, shape (n, N), optional
    iterations, messages, extras, solvers : list, optional
        Per wrench (None: no iterations, empty messages, empty extras, the problem's
        solver).
    backend_time : ndarray, shape (n,), optional
        Seconds per wrench when the backend measured them one by one; None when it solved
        the batch at once (its time is then divided evenly).
    solver_time : list, optional
        Per wrench, the seconds the numerical solver itself took (a batch kernel's time
        over ``n``); None: the backend has no such time.
    """

    status: list[Status]
    backend_status: list[str]
    forces: np.ndarray
    has_forces: np.ndarray
    coefficients: np.ndarray | None = None
    iterations: list[int | None] | None = None
    messages: list[str] | None = None
    extras: list[dict[str, Any]] | None = None
    solvers: list[str | None] | None = None
    backend_time: np.ndarray | None = None
    solver_time: list[float | None] | None = None

    def row(self, i: int) -> RawResult:
        """Wrench ``i`` as a single result."""
        has = bool(self.has_forces[i])
        return RawResult(
            self.status[i], self.backend_status[i],
            forces=self.forces[i] if has else None,
            coefficients=None if self.coefficients is None or not has
            else self.coefficients[i],
            iterations=None if self.iterations is None else self.iterations[i],
            message="" if self.messages is None else self.messages[i],
            extras={} if self.extras is None else self.extras[i],
            solver=None if self.solvers is None else self.solvers[i],
            solver_time=None if self.solver_time is None else self.solver_time[i],
        )

    @classmethod
    def from_results(
        cls, results: list[RawResult], m: int, backend_time: np.ndarray | None = None
    ) -> RawBatch:
        """Stack per-wrench results (rows without forces or coefficients hold zeros)."""
        n = len(results)
        forces = np.zeros((n, m, 4))
        has = np.zeros(n, dtype=bool)
        width = next((len(r.coefficients) for r in results if r.coefficients is not None), 0)
        coefficients = np.zeros((n, width)) if width else None
        for i, r in enumerate(results):
            if r.forces is not None:
                forces[i] = np.asarray(r.forces, dtype=float).reshape(m, 4)
                has[i] = True
            if coefficients is not None and r.coefficients is not None:
                coefficients[i] = r.coefficients
        return cls(
            status=[r.status for r in results],
            backend_status=[r.backend_status for r in results],
            forces=forces,
            has_forces=has,
            coefficients=coefficients,
            iterations=[r.iterations for r in results],
            messages=[r.message for r in results],
            extras=[r.extras for r in results],
            solvers=[r.solver for r in results],
            backend_time=backend_time,
            solver_time=[r.solver_time for r in results],
        )


class FlatAnswer(NamedTuple):
    """A backend's optimal answer on the lean single-wrench hook (``_solve_flat``).

    Any backend may return one from ``_solve_flat`` (``docs/backends.md``). ``out`` is a
    fresh writable float64 array of shape ``(n_coefficients + 4m,)`` that the caller then
    owns (it is scaled in place): its first ``n_coefficients`` entries are the coefficients
    (none when 0), the rest the forces, contact by contact; the backend status is
    ``"optimal"``. ``extras`` is a dict (:attr:`RawResult.extras`); ``solver_time`` the
    seconds of the solver's own call (None: not measured); ``iterations`` the solver's
    iteration count (0: none). :func:`.contract.checked_flat` refuses any other shape.
    """

    out: np.ndarray
    n_coefficients: int
    extras: dict[str, Any]
    solver_time: float | None = None
    iterations: int = 0
