"""The compile-once / solve-many interface every formulation implements.

A formulation module subclasses :class:`CompiledProblem`, does its per-grasp work in
``__init__`` (edges, primitive wrenches, the solver model) and implements :meth:`_solve`,
which returns a :class:`RawResult`. The base class validates wrenches, times each solve with
``time.perf_counter``, verifies the forces against the exact cones and equilibrium, and
builds the :class:`~gripbench.solution.Solution`: no formulation can hand back unchecked
forces.

Force units. Every formulation's optimum is homogeneous of degree one in the wrench, but
solvers have absolute tolerances and floating point has a range. So a backend never sees
the wrench as given: :meth:`CompiledProblem.wrench_scale` (the largest force component, or
torque component over the grasp's length scale) divides it out before the solve, the forces
are verified in those normalized units, and only the verified answer is scaled back. The
zero wrench is balanced by zero forces (the unique optimum of every formulation: normal
forces are non-negative and a cone's only point with ``f_n = 0`` is zero); no backend is
called for it.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..errors import InputError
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
    scaled_extras: ClassVar[dict[str, int]] = {"objective": 1, "polar_value": 1}
    """Extras that are homogeneous in the wrench, with their degree (scaled back per solve)."""

    def __init__(
        self, grasp: Grasp, *, J: int = 10, K: int = 1, tolerances: Tolerances | None = None
    ) -> None:
        self.grasp = grasp
        self.J, self.K = check_resolution(J, K)
        if tolerances is not None and not isinstance(tolerances, Tolerances):
            raise InputError(
                f"tolerances must be a gripbench.Tolerances, got {tolerances!r}; "
                "write tolerances=gb.Tolerances(residual=...)"
            )
        self.tolerances = tolerances or Tolerances()
        self.verifier = Verifier(grasp, self.tolerances)
        self.length_scale = float(self.verifier.radius.max()) or 1.0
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

    def wrench_scale(self, wrenches: np.ndarray) -> np.ndarray:
        """The force unit of each wrench: ``max(max_k |F_k|, max_k |T_k| / L)``, shape (n,).

        ``L`` is the largest distance of a contact from the object origin (1 if all sit at
        it), so the scale does not depend on the length unit; maxima of absolute values
        neither overflow nor underflow. Zero for the zero wrench.
        """
        w = np.abs(np.atleast_2d(wrenches))
        return np.maximum(w[:, :3].max(axis=1), w[:, 3:].max(axis=1) / self.length_scale)

    def unit_wrenches(self, wrenches: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wrenches (n, 6) divided by :meth:`wrench_scale`, and the scales (n,).

        For the batch paths of backends that override ``solve_many``: the zero wrench keeps
        the scale 1 (it stays zero). Solve and verify the divided wrenches, then multiply
        forces, coefficients and total normal force of row ``i`` by ``scales[i]``.
        """
        units = self.wrench_scale(wrenches)
        units[units == 0.0] = 1.0
        return wrenches / units[:, None], units

    def _zero_result(self) -> RawResult:
        """The zero wrench's answer: zero forces (and zero coefficients where there are)."""
        lin = getattr(self, "lin", None)
        return RawResult(
            Status.OPTIMAL,
            "zero wrench",
            forces=np.zeros((self.grasp.m, 4)),
            coefficients=None if lin is None else np.zeros(lin.n_primitives),
            iterations=0,
        )

    def _solve_checked(self, w_ext: np.ndarray) -> Solution:
        start = time.perf_counter()
        scale = float(self.wrench_scale(w_ext)[0])
        if scale == 0.0:
            sol = self._finish(w_ext, self._zero_result())
        else:
            w_unit = w_ext / scale
            sol = self._finish(w_unit, self._solve(w_unit), scale)
        sol.solve_time = time.perf_counter() - start
        return sol

    def _finish(self, w_ext: np.ndarray, raw: RawResult, scale: float = 1.0) -> Solution:
        """Verify a raw result and wrap it as a :class:`Solution`.

        ``w_ext`` and the raw result are in normalized units (the wrench divided by
        ``scale``); forces, coefficients, the total normal force and the homogeneous extras
        of the solution are scaled back to the caller's units.
        """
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
        if scale != 1.0:
            sol.extras["wrench_scale"] = scale
            with np.errstate(over="ignore"):  # a squared 1e200 is inf, honestly
                for key, degree in self.scaled_extras.items():
                    if isinstance(sol.extras.get(key), float):
                        sol.extras[key] = float(sol.extras[key] * np.float64(scale) ** degree)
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
            sol.extras["rejected_forces"] = forces * scale
            if raw.coefficients is not None:
                sol.extras["rejected_coefficients"] = np.asarray(raw.coefficients) * scale
            return sol
        total, sol.residual, sol.cone_violation = passed
        sol.total_normal_force = total * scale
        sol.found = True
        sol.forces = forces * scale
        sol.coefficients = (
            None if raw.coefficients is None else np.asarray(raw.coefficients) * scale
        )
        return sol

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(grasp={self.grasp!r}, J={self.J}, K={self.K}, "
            f"build_time={self.build_time:.3g}s)"
        )
