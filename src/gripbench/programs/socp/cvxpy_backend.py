"""Exact DFD as an SOCP modelled in cvxpy and solved by any installed conic solver.

The same problem as :mod:`.clarabel_backend` (cones from :mod:`.cone_blocks`, objectives from
:mod:`.objective`), written as a ``cvxpy.Problem`` whose external wrench is a
``cvxpy.Parameter``. The problem is DPP, so cvxpy canonicalizes it once per grasp and, per
wrench, only maps the new parameter value into the solver data before calling the solver.
Set side by side with the direct Clarabel backend, it measures what the modelling layer
costs; with ``solver=`` (``"CLARABEL"`` by default, ``"ECOS"``, ``"SCS"``, ``"QOCO"``... any
conic solver cvxpy has installed that takes second-order cones) it compares solvers on one
model.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import cvxpy as cp
import numpy as np

from gripbench.errors import InputError, SolverNotFoundError
from gripbench.model.grasp import Grasp
from gripbench.programs.base import CompiledProblem, RawResult
from gripbench.programs.objectives import OBJECTIVES
from gripbench.programs.socp.cone_blocks import (
    SOCPModel,
    build_socp_model,
    map_wrenches,
    rhs_scale,
    solver_equilibrium,
    torque_arm,
)
from gripbench.programs.socp.objective import exact_objective
from gripbench.programs.socp.within import near_edge
from gripbench.programs.solution import Status
from gripbench.validation import as_option_dict
from gripbench.verify import Tolerances

if TYPE_CHECKING:
    from gripbench.programs.socp.clarabel_backend import ClarabelSOCP

__all__ = ["CvxpySOCP", "default_solver_options", "installed_socp_solvers", "map_cvxpy_status"]

_STATUS = {
    cp.OPTIMAL: Status.OPTIMAL,
    cp.OPTIMAL_INACCURATE: Status.INACCURATE,
    cp.INFEASIBLE: Status.UNBALANCEABLE,
    cp.INFEASIBLE_INACCURATE: Status.INACCURATE,
    cp.UNBOUNDED_INACCURATE: Status.INACCURATE,
}


def _probe_options(solver: str, options: dict, given: dict) -> None:
    """Solve a one-cone problem with ``options``; a solver that rejects them is an InputError.

    cvxpy hands the options to the conic solver, which raises on a key it does not know
    (Clarabel, ECOS, SCS ``TypeError``): at compile, not as a failure of every wrench. A
    solver that ignores unknown keys, or fails on the probe itself, is not judged.
    ``given`` are the caller's options (the message names them); the probe runs quietly.
    """
    x = cp.Variable(2)
    probe = cp.Problem(cp.Minimize(x[0]), [cp.SOC(x[0], x[1:]), x[1] == 1.0])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            probe.solve(solver=solver, **{**options, "verbose": False})
    except cp.error.SolverError:
        return  # the solver failed on the probe itself: that says nothing of the options
    except (TypeError, ValueError, AttributeError, KeyError) as exc:
        raise InputError(f"{solver} rejected the solver_options {given!r}: "
                         f"{type(exc).__name__}: {exc}") from exc


def default_solver_options(solver: str) -> dict:
    """Return settings gripbench uses for a cvxpy ``solver`` unless overridden.

    SCS, a first-order method, stops at 1e-4 by default, far outside gripbench's
    verification tolerances; it gets tight ones. The interior-point solvers keep theirs.
    """
    if solver == "SCS":
        return {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 100_000}
    return {}


def installed_socp_solvers() -> list[str]:
    """Return the installed cvxpy conic solvers that accept second-order cones.

    ``ECOS_BB`` (ECOS's branch and bound for integer variables) is left out: on this
    continuous problem it is ECOS again. So is ``DIFFCP`` (diffcp, which the ``[diff]``
    extra installs as the outside reference of the gradients): it is a differentiation
    layer over SCS or ECOS, not a solver of its own.
    """
    from cvxpy.reductions.solvers.defines import INSTALLED_CONIC_SOLVERS, SOLVER_MAP_CONIC

    return sorted(
        name for name in INSTALLED_CONIC_SOLVERS
        if cp.SOC in SOLVER_MAP_CONIC[name].SUPPORTED_CONSTRAINTS
        and name not in ("ECOS_BB", "DIFFCP")
    )


def map_cvxpy_status(status: str | None) -> Status:
    """Map a cvxpy problem status to a gripbench status (anything unexpected is a failure)."""
    return Status.SOLVER_FAILED if status is None else _STATUS.get(status, Status.SOLVER_FAILED)


class CvxpySOCP(CompiledProblem):
    """Exact SOCP in cvxpy (DPP, the wrench a ``cp.Parameter``) solved by a conic solver.

    Parameters
    ----------
    grasp : Grasp
    tolerances : Tolerances, optional
        Verification tolerances.
    solver : str
        A cvxpy conic solver that takes second-order cones (:func:`installed_socp_solvers`),
        case-insensitive; ``"CLARABEL"`` by default.
    solver_options : dict, optional
        Keyword arguments for ``Problem.solve`` passed on to the solver (``tol_gap_rel``...),
        merged over :func:`default_solver_options`.
    objective : {"sum_normal", "max_normal", "norm2"}
        What is minimized (:mod:`gripbench.programs.objectives`).
    spin_scale : float
        Length dividing the spin moment in ``norm2``.

    Raises
    ------
    SolverNotFoundError
        If ``solver`` is not an installed cvxpy conic solver with second-order cones.
    """

    formulation = "socp"
    exact = True  # the exact cones: may serve as the exact reference
    backend = "cvxpy"
    objectives = OBJECTIVES
    default_solver = "CLARABEL"  # solver= picks any cvxpy conic solver with SOC cones

    def __init__(
        self,
        grasp: Grasp,
        *,
        tolerances: Tolerances | None = None,
        solver: str | None = None,
        solver_options: dict | None = None,
    ) -> None:
        super().__init__(grasp, tolerances=tolerances)
        solver = self.default_solver if solver is None else solver
        available = installed_socp_solvers()
        name = str(solver).upper()
        if name not in available:
            raise SolverNotFoundError(
                f"cvxpy conic solver {solver!r} is not available; installed ones with "
                f"second-order cones: {', '.join(available)}"
            )
        self.conic_solver = name
        self.model: SOCPModel = build_socp_model(grasp)
        options = as_option_dict(solver_options, "solver_options")
        if "solver" in options:  # Problem.solve's own keyword, set from solver=
            raise InputError("solver_options may not set solver: choose the conic solver "
                             "with compile(..., solver=...)")
        self.solver_options = {**default_solver_options(name), **options}
        if options:
            _probe_options(name, self.solver_options, options)
        goal = exact_objective(self.model, self.objective, self.spin_scale)
        n = self.model.n_vars
        xw = cp.Variable(goal.n_vars, name="x")
        x = xw[:n] if goal.n_extra else xw
        self.w_ext = cp.Parameter(6, name="w_ext")
        eq, wrench_map, row_scale = solver_equilibrium(self.model, grasp)  # as Clarabel's
        self._wrench_map, self._arm = wrench_map, torque_arm(grasp, wrench_map)
        self._degree = 2 if goal.quadratic else 1  # of the objective in the forces
        # the parameter holds the wrench as the rows take it (torques about the centroid
        # far from the origin: map_wrenches, exact products, in _solve_cvxpy)
        constraints = [eq @ x == -cp.multiply(1.0 / row_scale, self.w_ext)]
        for blk in self.model.blocks:
            s = blk.D @ x
            if blk.kind == "nonneg":
                constraints.append(s >= 0)
            else:
                constraints.append(cp.SOC(s[0], s[1:]))
        if goal.extra_rows.shape[0]:
            constraints.append(goal.extra_rows @ xw >= 0)
        cost = goal.q @ xw
        if goal.quadratic:
            cost = cost + cp.sum_squares(goal.weighted_forces @ xw)
        self.x = x
        self.problem = cp.Problem(cp.Minimize(cost), constraints)
        self._checker: ClarabelSOCP | None = None  # when a solver gave no verified forces
        if not self.problem.is_dpp():  # pragma: no cover - guards the modelling above
            raise InputError("the cvxpy SOCP is not DPP; it would be recanonicalized per wrench")
        # canonicalize once now, so that build time holds it and solves do not
        self.w_ext.value = np.zeros(6)
        self.problem.get_problem_data(self.conic_solver)

    @classmethod
    def installed_solvers(cls) -> list[str]:
        """Return the solvers ``solver=`` accepts on this machine."""
        return installed_socp_solvers()

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`CompiledProblem.solver`)."""
        return self.conic_solver.lower()

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        """Solve on cvxpy; an answer without verified forces is settled by Clarabel.

        When the chosen solver gives no verified forces (it failed without saying why, as
        QOCO does on an infeasible problem; it called the wrench infeasible; or it reported
        success with forces that fail verification, as Clarabel's divergent ``Solved``
        runs), :meth:`ClarabelSOCP.decide <.socp_clarabel.ClarabelSOCP.decide>` asks the
        exact SOCP relaxed to the verification's tolerance: ``unbalanceable`` where it is
        infeasible; with the Clarabel solver, its forces where the wrench is balanced to
        within the tolerance. The ``socp/clarabel`` problem is built on first need.
        """
        raw = self._solve_cvxpy(w_ext)
        if raw.status is Status.OPTIMAL and raw.forces is not None \
                and self.verifier.accepts(w_ext, raw.forces):
            if not near_edge(self.verifier, w_ext, raw.forces):
                return raw
            return self._clarabel().settle_edge(w_ext, raw)
        return self._clarabel().decide(w_ext, raw, rescue=self.conic_solver == "CLARABEL")

    def _clarabel(self) -> ClarabelSOCP:
        """Return the kept ``socp/clarabel`` problem of the same grasp (built on first need)."""
        if self._checker is None:
            from gripbench.programs.socp.clarabel_backend import ClarabelSOCP

            self._checker = ClarabelSOCP.build(self.grasp, tolerances=self.tolerances,
                                               objective=self.objective,
                                               spin_scale=self.spin_scale)
        return self._checker

    def _solve_cvxpy(self, w_ext: np.ndarray) -> RawResult:
        """Solve on cvxpy with the chosen solver (the status as it says)."""
        scale = rhs_scale(w_ext, self._wrench_map, self._arm)
        self.w_ext.value = map_wrenches(self._wrench_map, w_ext[None])[0] / scale  # rhs_scale
        try:
            with warnings.catch_warnings():  # the status is reported, not warned
                warnings.simplefilter("ignore")
                self.problem.solve(solver=self.conic_solver, **self.solver_options)
        except (cp.error.SolverError, ValueError, ArithmeticError) as exc:
            return RawResult(Status.SOLVER_FAILED, "solver_error", message=f"cvxpy: {exc}")
        except Exception as exc:  # never let a backend exception escape solve()
            return RawResult(Status.SOLVER_FAILED, "exception",
                             message=f"cvxpy: {type(exc).__name__}: {exc}")
        stats = self.problem.solver_stats
        extras = {"backend_solve_time": stats.solve_time}
        # the solver's own time as cvxpy passes it on (Clarabel's solve_time: its setup and
        # solve of the problem cvxpy rebuilt); None when the solver does not report one
        took = None if stats.solve_time is None else float(stats.solve_time)
        iters = None if stats.num_iters is None else int(stats.num_iters)
        status = map_cvxpy_status(self.problem.status)
        if status is not Status.OPTIMAL or self.x.value is None:
            text = str(self.problem.status)
            return RawResult(
                status, text, iterations=iters, extras=extras,
                message=f"cvxpy/{self.conic_solver} stopped with status {text!r}",
                solver_time=took,
            )
        extras["backend_objective"] = float(self.problem.value) * scale ** self._degree
        return RawResult(
            status, str(self.problem.status),
            forces=self.model.forces(self.x.value) * scale,
            iterations=iters, extras=extras, solver_time=took,
        )
