"""Exact DFD as an SOCP modelled in cvxpy and solved by Clarabel.

The same problem as :mod:`.socp_clarabel` (cones from :mod:`.socp_model`), written as a
``cvxpy.Problem`` whose external wrench is a ``cvxpy.Parameter``. The problem is DPP, so
cvxpy canonicalizes it once per grasp and, per wrench, only maps the new parameter value
into the solver data before calling Clarabel. Set side by side with the direct Clarabel
backend, it measures what the modelling layer costs.
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np

from ..errors import InputError
from ..grasp import Grasp
from ..solution import Status
from ..verify import Tolerances
from .base import CompiledProblem, RawResult
from .socp_model import SOCPModel, build_socp_model

__all__ = ["CvxpySOCP", "map_cvxpy_status"]

_STATUS = {
    cp.OPTIMAL: Status.OPTIMAL,
    cp.OPTIMAL_INACCURATE: Status.INACCURATE,
    cp.INFEASIBLE: Status.UNBALANCEABLE,
    cp.INFEASIBLE_INACCURATE: Status.INACCURATE,
    cp.UNBOUNDED_INACCURATE: Status.INACCURATE,
}


def map_cvxpy_status(status: str | None) -> Status:
    """Map a cvxpy problem status to a gripbench status (anything unexpected is a failure)."""
    return Status.SOLVER_FAILED if status is None else _STATUS.get(status, Status.SOLVER_FAILED)


class CvxpySOCP(CompiledProblem):
    """Exact SOCP in cvxpy (DPP, the wrench a ``cp.Parameter``) solved by ``cp.CLARABEL``.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Recorded only (the exact cones need no resolution).
    tolerances : Tolerances, optional
        Verification tolerances.
    solver_options : dict, optional
        Keyword arguments for ``Problem.solve`` passed on to Clarabel (``tol_gap_rel``...).
    """

    formulation = "socp"
    backend = "cvxpy"

    def __init__(
        self,
        grasp: Grasp,
        *,
        J: int = 10,
        K: int = 1,
        tolerances: Tolerances | None = None,
        solver_options: dict | None = None,
    ) -> None:
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        self.model: SOCPModel = build_socp_model(grasp)
        self.solver_options = dict(solver_options or {})
        x = cp.Variable(self.model.n_vars, name="x")
        self.w_ext = cp.Parameter(6, name="w_ext")
        inv_scale = 1.0 / self.model.equilibrium_row_scale()  # same row scaling as Clarabel
        eq = self.model.equilibrium * inv_scale[:, None]
        constraints = [eq @ x == -cp.multiply(inv_scale, self.w_ext)]
        for blk in self.model.blocks:
            s = blk.D @ x
            if blk.kind == "nonneg":
                constraints.append(s >= 0)
            else:
                constraints.append(cp.SOC(s[0], s[1:]))
        self.x = x
        self.problem = cp.Problem(cp.Minimize(self.model.cost @ x), constraints)
        if not self.problem.is_dpp():  # pragma: no cover - guards the modelling above
            raise InputError("the cvxpy SOCP is not DPP; it would be recanonicalized per wrench")
        # canonicalize once now, so that build time holds it and solves do not
        self.w_ext.value = np.zeros(6)
        self.problem.get_problem_data(cp.CLARABEL)

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`CompiledProblem.solver`)."""
        return "clarabel"

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        self.w_ext.value = w_ext
        try:
            with warnings.catch_warnings():  # the status is reported, not warned
                warnings.simplefilter("ignore")
                self.problem.solve(solver=cp.CLARABEL, **self.solver_options)
        except cp.error.SolverError as exc:
            return RawResult(Status.SOLVER_FAILED, "solver_error", message=f"cvxpy: {exc}")
        except Exception as exc:  # never let a backend exception escape solve()
            return RawResult(Status.SOLVER_FAILED, "exception",
                             message=f"cvxpy: {type(exc).__name__}: {exc}")
        stats = self.problem.solver_stats
        extras = {"backend_solve_time": stats.solve_time}
        iters = None if stats.num_iters is None else int(stats.num_iters)
        status = map_cvxpy_status(self.problem.status)
        if status is not Status.OPTIMAL or self.x.value is None:
            text = str(self.problem.status)
            return RawResult(
                status, text, iterations=iters, extras=extras,
                message=f"cvxpy/Clarabel stopped with status {text!r}",
            )
        extras["objective"] = float(self.problem.value)
        return RawResult(
            status, str(self.problem.status), forces=self.model.forces(self.x.value),
            iterations=iters, extras=extras,
        )
