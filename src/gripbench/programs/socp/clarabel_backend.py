"""Exact DFD as an SOCP on a kept ``clarabel.DefaultSolver``: the fast exact path.

    minimize   sum_i f_n,i      (or max_i f_n,i, or sum_i ||f_i||^2: ``objective=``)
    subject to G E x = -w_ext,   every contact force in its exact cone

with the cones of :mod:`.cone_blocks`. Clarabel's standard form is
``min 1/2 x^T P x + q^T x  s.t.  A x + s = b, s in K``; here ``P`` and ``q`` come from
:mod:`.objective` (``P = 0`` and ``q`` the normal-force cost for ``sum_normal``; a
conic QP for ``norm2``), ``A = [S G E; -D]``, ``b = [-S w_ext; 0]`` and
``K = {0}^6 x (nonnegative and second-order cones)``, where ``S`` scales the six
equilibrium rows to unit norm (so forces in N and torques in N mm weigh alike).
The solver is built once per grasp from sparse
matrices; per wrench only the first six entries of ``b`` change (``solver.update(b=...)``,
which needs presolve off).

Timing. ``extras["backend_solve_time"]`` is ``time.perf_counter`` around the update and
``solve()`` calls. Clarabel's own ``solution.solve_time`` (kept as
``extras["clarabel_solve_time"]``) adds the one-off setup done at compile time
(equilibration, KKT initialization) to every solve of a kept solver, so it overstates the
per-wrench cost of this backend (it exceeds the whole ``solve`` call's wall time); for the
cvxpy backend, which sets Clarabel up afresh for every wrench, that sum is the real
per-wrench cost. So ``Solution.solver_time`` is the clock around exactly Clarabel's
``update`` and ``solve()`` calls: the exact solve's, plus the relaxed solve's of
:class:`WithinTolerance` when one ran.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import clarabel
import numpy as np
import scipy.sparse as sp

from gripbench.model.grasp import Grasp
from gripbench.programs.base import CompiledProblem, RawResult
from gripbench.programs.objectives import OBJECTIVES, objective_value
from gripbench.programs.socp.clarabel_data import clarabel_cones, clarabel_settings
from gripbench.programs.socp.cone_blocks import (
    SOCPModel,
    build_socp_model,
    map_wrenches,
    rhs_scale,
    solver_equilibrium,
    torque_arm,
)
from gripbench.programs.socp.objective import exact_objective
from gripbench.programs.socp.within import EDGE_RTOL, TOLERANCE_SHARE, WithinTolerance, near_edge
from gripbench.programs.solution import Status
from gripbench.verify import Tolerances

__all__ = ["ClarabelSOCP", "clarabel_cones", "map_clarabel_status"]

_STATUS = {
    "Solved": Status.OPTIMAL,
    "AlmostSolved": Status.INACCURATE,
    "PrimalInfeasible": Status.UNBALANCEABLE,
    "AlmostPrimalInfeasible": Status.INACCURATE,
    "AlmostDualInfeasible": Status.INACCURATE,
}


def map_clarabel_status(status: Any) -> Status:
    """Map a ``clarabel.SolverStatus`` to a gripbench status (anything unexpected is a failure).

    ``DualInfeasible`` cannot occur for a bounded objective such as ``sum f_n >= 0`` and is
    a failure like the iteration and time limits and numerical errors.
    """
    return _STATUS.get(str(status), Status.SOLVER_FAILED)


class ClarabelSOCP(CompiledProblem):
    """Exact SOCP on a ``clarabel.DefaultSolver`` built once per grasp.

    Parameters
    ----------
    grasp : Grasp
    tolerances : Tolerances, optional
        Verification tolerances.
    settings : dict, optional
        Clarabel settings (``tol_gap_rel``, ``max_iter``...); ``presolve_enable`` must stay
        False for the per-wrench update.
    objective : {"sum_normal", "max_normal", "norm2"}
        What is minimized (:mod:`gripbench.programs.objectives`; the contract's option,
        taken by :class:`~gripbench.programs.base.CompiledProblem`).
    spin_scale : float
        Length dividing the spin moment in ``norm2`` (the contract's option too).
    """

    formulation = "socp"
    exact = True  # the exact cones: may serve as the exact reference
    backend = "clarabel"
    objectives = OBJECTIVES

    def __init__(
        self,
        grasp: Grasp,
        *,
        tolerances: Tolerances | None = None,
        settings: dict | None = None,
    ) -> None:
        super().__init__(grasp, tolerances=tolerances)
        self.model: SOCPModel = build_socp_model(grasp)
        goal = exact_objective(self.model, self.objective, self.spin_scale)
        D, kinds = self.model.stacked_cones()
        if goal.extra_rows.shape[0]:
            kinds = [*kinds, ("nonneg", goal.extra_rows.shape[0])]
        eq, self._wrench_map, self._row_scale = solver_equilibrium(self.model, grasp)
        self._arm = torque_arm(grasp, self._wrench_map)
        A = sp.vstack(
            [goal.widen(sp.csr_matrix(eq)), -goal.widen(D), -goal.extra_rows], format="csc"
        )
        self._degree = 2 if goal.quadratic else 1  # of the objective in the forces
        self._checker: ClarabelSOCP | None = None  # sum_normal, for _exactly_unbalanceable
        self._b = np.zeros(A.shape[0])
        self._n_model = self.model.n_vars
        cones = clarabel_cones([("zero", 6), *kinds])
        self._solver = clarabel.DefaultSolver(
            sp.triu(goal.P, format="csc"), goal.q.copy(), A, self._b.copy(), cones,
            clarabel_settings(settings),
        )
        self._goal, self._settings = goal, settings
        self._within: WithinTolerance | None = None  # built on first need
        self._certificate: np.ndarray | None = None  # of the last "PrimalInfeasible"

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`CompiledProblem.solver`)."""
        return "clarabel"

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        """Solve the exact SOCP; forces it cannot verify, and "infeasible", go to :meth:`decide`."""
        raw = self._solve_exact(w_ext)
        if raw.status is Status.OPTIMAL and raw.forces is not None \
                and self.verifier.accepts(w_ext, raw.forces):
            return self.settle_edge(w_ext, raw)
        if raw.backend_status == "exception" or self._far_from_balanced(w_ext, raw):
            return raw
        return self.decide(w_ext, raw)

    def _far_from_balanced(self, w_ext: np.ndarray, raw: RawResult) -> bool:
        """Tell whether Clarabel's infeasibility certificate also rules out the relaxed problem.

        A certificate ``y`` of ``A x + s = b, s in K`` has ``A^T y = 0``, ``y in K*`` and
        ``b^T y < 0``; changing the six equilibrium entries of ``b`` by ``d`` keeps it one
        while ``|d^T y_eq| < -b^T y``. The relaxed problem of :class:`WithinTolerance`
        changes them by at most its tolerance, so when that bound holds with a factor two
        to spare, the wrench is unbalanceable without the second solve.
        """
        y = self._certificate
        if raw.status is not Status.UNBALANCEABLE or y is None:
            return False
        margin = -float(self._b[:6] @ y)
        if not margin > 0.0:
            return False
        verifier = self.verifier
        about_c = verifier.shift @ w_ext
        length = verifier.length
        scale = max(float(np.linalg.norm(about_c[:3])), float(np.linalg.norm(about_c[3:])) / length)
        bound_f = TOLERANCE_SHARE * verifier.tol.residual * scale
        bound_t = bound_f * length  # torques about the centroid, or about the origin:
        if self._wrench_map is None:
            bound_t += bound_f * float(np.linalg.norm(verifier.center))
        bounds = np.r_[np.full(3, bound_f), np.full(3, bound_t)] / self._row_scale
        return float(np.abs(y) @ bounds) < 0.5 * margin

    def settle_edge(self, w_ext: np.ndarray, raw: RawResult) -> RawResult:
        """Check verified exact forces near the edge against :class:`WithinTolerance`.

        A wrench ``1e-9`` outside what a grasp can balance can get an exact "optimum" of
        ``3e8`` whose forces balance it to ``3e-8`` (verified), while forces balancing it
        to within the tolerance cost 1.5 (an inscribed LP's optimum): the exact answer is
        no optimum of the question the verification asks. Forces that are
        :func:`.within.near_edge` are compared with the relaxed problem's; its verified forces
        replace them when their objective is lower by more than :data:`EDGE_RTOL`
        (``extras["within_tolerance"]``). Other answers pass unchanged, at no cost.
        """
        forces = raw.forces
        if forces is None or not near_edge(self.verifier, w_ext, forces):
            return raw
        start = time.perf_counter()
        relaxed_problem = self.within_tolerance()
        within = relaxed_problem.solve(w_ext)
        elapsed = time.perf_counter() - start
        raw = _more_solver_time(raw, relaxed_problem.solver_time)
        if within is None or within.forces is None \
                or not self.verifier.accepts(w_ext, within.forces):
            return raw
        exact = objective_value(forces, self.objective, self.spin_scale)
        relaxed = objective_value(within.forces, self.objective, self.spin_scale)
        if not relaxed < exact * (1.0 - EDGE_RTOL):
            return raw
        extras = {**raw.extras, **within.extras, "exact_status": raw.backend_status,
                  "exact_objective": exact,
                  "backend_solve_time": raw.extras.get("backend_solve_time", 0.0) + elapsed}
        return RawResult(Status.OPTIMAL, within.backend_status, forces=within.forces,
                         iterations=within.iterations, extras=extras, solver="clarabel",
                         message=(f"{within.message}; the exact solve's verified forces "
                                  f"near the edge cost {exact:.6g}"),
                         solver_time=raw.solver_time)

    def within_tolerance(self) -> WithinTolerance:
        """Return the grasp's exact SOCP relaxed to the verification's tolerance (kept)."""
        if self._within is None:
            self._within = WithinTolerance(self.model, self._goal, self.verifier,
                                           clarabel_settings(self._settings))
        return self._within

    def decide(self, w_ext: np.ndarray, raw: RawResult, rescue: bool = True) -> RawResult:
        """Settle an exact solve that gave no verified forces with :class:`WithinTolerance`.

        ``raw`` is the exact solve's answer for the unit-free wrench ``w_ext``. Where no
        forces in the exact cones balance the wrench even to within the verification's
        tolerance, it is ``unbalanceable`` (whatever ``raw`` said: Clarabel reports some
        such runs ``Solved``, with forces of 1e17). Where ``raw`` claimed success or
        infeasibility and ``rescue`` is True, the relaxed problem's verified forces are the
        answer (``extras["within_tolerance"]``): the least objective among forces that
        balance the wrench to within the tolerance, as the verification and the LPs read
        "balanced". Otherwise ``raw`` stands.
        """
        start = time.perf_counter()
        relaxed_problem = self.within_tolerance()
        within = relaxed_problem.solve(w_ext)
        elapsed = time.perf_counter() - start
        raw = _more_solver_time(raw, relaxed_problem.solver_time)
        if within is None:
            return raw
        extras = {**raw.extras, "exact_status": raw.backend_status,
                  "backend_solve_time": raw.extras.get("backend_solve_time", 0.0) + elapsed}
        said = raw.message or f"the exact solve ended {raw.backend_status!r}"
        if within.status is Status.UNBALANCEABLE:
            return RawResult(Status.UNBALANCEABLE, raw.backend_status,
                             iterations=raw.iterations, extras=extras,
                             message=f"{said}; {within.message}",
                             solver_time=raw.solver_time)
        if not (rescue and raw.status in (Status.OPTIMAL, Status.UNBALANCEABLE)):
            return raw
        if within.forces is None or not self.verifier.accepts(w_ext, within.forces):
            return raw
        extras.update(within.extras)
        return RawResult(Status.OPTIMAL, within.backend_status, forces=within.forces,
                         iterations=within.iterations, extras=extras, solver="clarabel",
                         message=f"{within.message}; {said}", solver_time=raw.solver_time)

    def _solve_exact(self, w_ext: np.ndarray) -> RawResult:
        """Solve the exact SOCP for one unit-free wrench (Clarabel's status as it says)."""
        scale = rhs_scale(w_ext, self._wrench_map, self._arm)
        if self._wrench_map is not None:  # torques about the centroid (solver_equilibrium)
            w_ext = map_wrenches(self._wrench_map, w_ext[None])[0]
        self._b[:6] = -w_ext / (self._row_scale * scale)  # a wrench of unit size: rhs_scale
        try:
            start = time.perf_counter()
            self._solver.update(b=self._b)
            result = self._solver.solve()
            elapsed = time.perf_counter() - start
        except Exception as exc:  # never let a backend exception escape solve()
            return RawResult(Status.SOLVER_FAILED, "exception", message=f"Clarabel: {exc}")
        status = map_clarabel_status(result.status)
        extras = {
            "backend_solve_time": elapsed,
            "clarabel_solve_time": float(result.solve_time),
        }
        iters = int(result.iterations)
        self._certificate = None
        if status is Status.UNBALANCEABLE:  # the equilibrium rows of the Farkas certificate
            self._certificate = np.array(result.z[:6], dtype=float)
        if status is not Status.OPTIMAL:
            text = str(result.status)
            return RawResult(
                status, text, iterations=iters, extras=extras,
                message=f"Clarabel stopped with status {text!r}", solver_time=elapsed,
            )
        x = np.asarray(result.x)[: self._n_model] * scale
        extras["backend_objective"] = float(result.obj_val) * scale ** self._degree
        return RawResult(
            status, str(result.status), forces=self.model.forces(x), iterations=iters,
            extras=extras, solver_time=elapsed,
        )


def _more_solver_time(raw: RawResult, seconds: float) -> RawResult:
    """Return ``raw`` with ``seconds`` more solver time (a further Clarabel solve's)."""
    if raw.solver_time is None:
        return raw
    return dataclasses.replace(raw, solver_time=raw.solver_time + seconds)
