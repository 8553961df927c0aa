"""The compile-once / solve-many interface every formulation implements.

A formulation module subclasses :class:`CompiledProblem`, does its per-grasp work in
``__init__`` (edges, primitive wrenches, the solver model) and implements :meth:`_solve`,
which returns a :class:`RawResult`. The base class validates wrenches, times each solve with
``time.perf_counter``, verifies the forces against the exact cones and equilibrium, and
builds the :class:`~gripbench.solution.Solution`: no formulation can hand back unchecked
forces.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..grasp import Grasp
from ..solution import Solution, Status
from ..validation import as_wrench, as_wrench_array, check_resolution
from ..verify import Tolerances, Verifier, verify_forces

__all__ = ["CompiledProblem", "RawResult"]


@dataclass
class RawResult:
    """What a backend produced for one wrench, before verification.

    ``status`` is the backend's verdict mapped onto :class:`Status` (``OPTIMAL`` when the
    backend claims success); ``forces`` may be None when nothing was found.
    """

    status: Status
    backend_status: str
    forces: np.ndarray | None = None
    coefficients: np.ndarray | None = None
    iterations: int | None = None
    message: str = ""
    extras: dict[str, Any] = field(default_factory=dict)


class CompiledProblem(ABC):
    """A grasp compiled into one formulation and backend, ready to solve many wrenches.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Linearization resolution (ignored by the exact formulations but recorded).
    tolerances : Tolerances, optional
        Verification tolerances.
    """

    formulation: ClassVar[str]
    backend: ClassVar[str]

    def __init__(
        self, grasp: Grasp, *, J: int = 10, K: int = 1, tolerances: Tolerances | None = None
    ) -> None:
        self.grasp = grasp
        self.J, self.K = check_resolution(J, K)
        self.tolerances = tolerances or Tolerances()
        self.verifier = Verifier(grasp, self.tolerances)
        self.build_time = 0.0

    @property
    def solver(self) -> str:
        """Name of the underlying numerical solver."""
        return self.backend

    @abstractmethod
    def _solve(self, w_ext: np.ndarray) -> RawResult:
        """Solve for one validated wrench; must not raise on solver failure."""

    def solve(self, w_ext: Any) -> Solution:
        """Solve the force distribution for one external wrench (6,)."""
        return self._solve_checked(as_wrench(w_ext))

    def solve_many(self, wrenches: Any) -> list[Solution]:
        """Solve for each row of an (n, 6) array of external wrenches."""
        return [self._solve_checked(w) for w in as_wrench_array(wrenches)]

    def _solve_checked(self, w_ext: np.ndarray) -> Solution:
        start = time.perf_counter()
        raw = self._solve(w_ext)
        sol = self._finish(w_ext, raw)
        sol.solve_time = time.perf_counter() - start
        return sol

    def _finish(self, w_ext: np.ndarray, raw: RawResult) -> Solution:
        """Verify a raw result and wrap it as a :class:`Solution`."""
        sol = Solution(
            formulation=self.formulation,
            backend=self.backend,
            solver=self.solver,
            found=False,
            status=raw.status,
            backend_status=raw.backend_status,
            build_time=self.build_time,
            iterations=raw.iterations,
            message=raw.message,
            extras=dict(raw.extras),
        )
        if raw.status is not Status.OPTIMAL or raw.forces is None:
            if raw.status is Status.OPTIMAL:
                sol.status = Status.SOLVER_FAILED
                sol.message = sol.message or "backend reported success but returned no forces"
            return sol
        forces = np.asarray(raw.forces, dtype=float).reshape(self.grasp.m, 4)
        passed = self.verifier.one(w_ext, forces, raw.coefficients)
        if passed is None:
            check = verify_forces(self.grasp, w_ext, forces, raw.coefficients, self.tolerances)
            sol.residual = check.residual
            sol.cone_violation = check.cone_violation
            sol.status = Status.VERIFICATION_FAILED
            sol.message = "; ".join(check.reasons)
            sol.extras["rejected_forces"] = forces
            if raw.coefficients is not None:
                sol.extras["rejected_coefficients"] = np.asarray(raw.coefficients)
            return sol
        sol.total_normal_force, sol.residual, sol.cone_violation = passed
        sol.found = True
        sol.forces = forces
        sol.coefficients = raw.coefficients
        return sol

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(grasp={self.grasp!r}, J={self.J}, K={self.K}, "
            f"build_time={self.build_time:.3g}s)"
        )
