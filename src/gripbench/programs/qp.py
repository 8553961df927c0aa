"""The classic minimum-norm force distribution over the linearized cones, via qpsolvers.

    minimize 1/2 ||lambda||^2   subject to   W lambda = -w_ext,  lambda >= 0

A QP baseline: its forces lie in the inscribed polyhedral cones (so in the exact ones), but
its sum of normal forces is above the LP optimum (that gap is the price of the quadratic
objective). The solver is chosen by name among ``qpsolvers.available_solvers``: OSQP by
default, with tolerances tight enough for gripbench's verification (SCS gets tight ones
too; other solvers run on their own defaults). The equality is conditioned in two exact
steps: torques are taken about the contacts' centroid ``c`` instead of the object origin
(both sides mapped by ``[F; T] -> [F; T - c x F]``, which is invertible), then the rows are
scaled to unit norm (forces in N and torques in N mm weigh alike in the solver's
residuals). Without the first step an object origin far from the contacts makes the torque
rows nearly ``c x`` the force rows, and OSQP declares feasible problems primal infeasible.
``P``, ``A`` and the bounds are built once per grasp; qpsolvers sets
the solver up again on every call, and that setup is part of the per-wrench time
(``extras["backend_setup_time"]``; ``extras["backend_solve_time"]`` is the solve alone).
"""

from __future__ import annotations

import warnings
from typing import Any, ClassVar

import numpy as np
import qpsolvers
import scipy.sparse as sp

from ..errors import SolverNotFoundError
from ..grasp import Grasp
from ..solution import Status
from ..verify import Tolerances
from .base import CompiledProblem, RawResult
from .socp_clarabel import map_clarabel_status

__all__ = ["MinNormQP", "centroid_shift", "default_solver_options"]

_OSQP_STATUS = {
    "solved": Status.OPTIMAL,
    "solved inaccurate": Status.INACCURATE,
    "primal infeasible": Status.UNBALANCEABLE,
    "primal infeasible inaccurate": Status.INACCURATE,
}
_SCS_STATUS = {
    "solved": Status.OPTIMAL,
    "solved_inaccurate": Status.INACCURATE,
    "infeasible": Status.UNBALANCEABLE,
    "infeasible_inaccurate": Status.INACCURATE,
}


def default_solver_options(solver: str) -> dict[str, Any]:
    """Return the settings gripbench uses for ``solver`` unless overridden (tight for OSQP)."""
    if solver == "osqp":
        import osqp

        major = int(str(getattr(osqp, "__version__", "1")).split(".")[0])
        polish_key = "polishing" if major >= 1 else "polish"
        return {"eps_abs": 1e-10, "eps_rel": 1e-10, polish_key: True, "max_iter": 200_000}
    if solver == "scs":
        return {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000}
    return {}


ZERO_ROW = 1e-12
"""An equilibrium row (after the centroid shift) below this relative norm is all zero."""


def centroid_shift(grasp: Grasp) -> np.ndarray:
    """Return the 6 x 6 map ``[F; T] -> [F; T - c x F]``: torques about the contacts' centroid."""
    c = np.mean([contact.position for contact in grasp.contacts], axis=0)
    skew = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    shift = np.eye(6)
    shift[3:, :3] = -skew
    return shift


def _status(solver: str, solution: qpsolvers.Solution) -> tuple[Status, str]:
    """Map a qpsolvers solution to (gripbench status, backend status text)."""
    extras = solution.extras or {}
    if solver == "osqp" and "info" in extras:
        text = str(extras["info"].status)
        status = _OSQP_STATUS.get(text, Status.SOLVER_FAILED)
    elif solver == "clarabel" and "status" in extras:
        text = str(extras["status"])
        status = map_clarabel_status(extras["status"])
    elif solver == "scs" and "status" in extras:
        text = str(extras["status"])
        status = _SCS_STATUS.get(text, Status.SOLVER_FAILED)
    else:
        text = "found" if solution.found else "not found"
        status = Status.OPTIMAL if solution.found else Status.SOLVER_FAILED
    if status is Status.OPTIMAL and not solution.found:
        status = Status.SOLVER_FAILED
    return status, text


def _iterations(solver: str, solution: qpsolvers.Solution) -> int | None:
    extras = solution.extras or {}
    if solver == "osqp" and "info" in extras:
        return int(extras["info"].iter)
    for key in ("iter", "iterations", "num_iters"):
        if key in extras:
            return int(extras[key])
    return None


class MinNormQP(CompiledProblem):
    """Minimum-norm edge coefficients through ``qpsolvers.solve_problem``.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Linearization resolution.
    solver : str
        A name in ``qpsolvers.available_solvers``; ``"osqp"`` by default.
    solver_options : dict, optional
        Backend settings, merged over :func:`default_solver_options`.
    tolerances : Tolerances, optional

    Raises
    ------
    SolverNotFoundError
        If ``solver`` is not installed (the message lists the available ones).
    """

    formulation = "qp"
    backend = "qpsolvers"
    scaled_extras: ClassVar[dict[str, int]] = {"objective": 2}  # 1/2 ||lambda||^2

    def __init__(
        self,
        grasp: Grasp,
        *,
        J: int = 10,
        K: int = 1,
        solver: str = "osqp",
        solver_options: dict | None = None,
        tolerances: Tolerances | None = None,
    ) -> None:
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        available = list(qpsolvers.available_solvers)
        if solver not in available:
            raise SolverNotFoundError(
                f"QP solver {solver!r} is not available; qpsolvers.available_solvers: "
                f"{', '.join(sorted(available))}"
            )
        self.qp_solver = solver
        self.options = {**default_solver_options(solver), **(solver_options or {})}
        self.lin = grasp.linearize(self.J, self.K)
        self._shift = centroid_shift(grasp)
        W = self._shift @ self.lin.W
        scale = np.linalg.norm(W, axis=1)
        # rows no primitive wrench reaches (a planar frictionless grasp's torques about its
        # centroid) are 0 = b: kept out of the solver, whose residual of an all-zero row
        # would be the round-off of b; _solve checks that b is zero there
        self._rows = np.flatnonzero(scale > ZERO_ROW * scale.max())
        self._dropped = np.setdiff1d(np.arange(6), self._rows)
        self._row_scale = 1.0 / scale[self._rows]
        n_prim = W.shape[1]
        self._P = sp.identity(n_prim, format="csc")
        self._q = np.zeros(n_prim)
        self._A = sp.csc_matrix(W[self._rows] * self._row_scale[:, None])
        self._lb = np.zeros(n_prim)

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`CompiledProblem.solver`)."""
        return self.qp_solver

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        b = -(self._shift @ w_ext)
        if self._dropped.size and np.abs(b[self._dropped]).max() > ZERO_ROW * max(
                np.abs(b).max(), self.length_scale):
            return RawResult(
                Status.UNBALANCEABLE, "unreachable",
                message="the wrench has a component that no contact force can produce",
            )
        problem = qpsolvers.Problem(
            P=self._P, q=self._q, A=self._A, b=b[self._rows] * self._row_scale, lb=self._lb,
        )
        try:
            with warnings.catch_warnings():  # the status is reported, not warned
                warnings.simplefilter("ignore")
                result = qpsolvers.solve_problem(problem, solver=self.qp_solver, **self.options)
        except Exception as exc:  # never let a backend exception escape solve()
            return RawResult(Status.SOLVER_FAILED, "exception",
                             message=f"{self.qp_solver} raised {type(exc).__name__}: {exc}")
        status, text = _status(self.qp_solver, result)
        if text == "interrupted":  # OSQP's own SIGINT handler caught a Ctrl-C: pass it on
            raise KeyboardInterrupt(f"{self.qp_solver} was interrupted")
        extras = {
            "backend_solve_time": getattr(result, "solve_time", None),
            "backend_setup_time": getattr(result, "build_time", None),
        }
        iters = _iterations(self.qp_solver, result)
        if status is not Status.OPTIMAL or result.x is None:
            return RawResult(
                status, text, iterations=iters, extras=extras,
                message=f"{self.qp_solver} stopped with status {text!r}",
            )
        lam = np.asarray(result.x, dtype=float)
        extras["objective"] = 0.5 * float(lam @ lam)
        return RawResult(
            status, text, forces=self.lin.forces(lam), coefficients=lam, iterations=iters,
            extras=extras,
        )
