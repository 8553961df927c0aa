"""Exact DFD for many wrenches at once: a vectorized interior-point method in numpy.

``compile(grasp, "socp", backend="batch")`` solves the same exact SOCP as the Clarabel
backend (the cones of :mod:`.socp_model`), but ``solve_many`` takes the Newton steps of all
its wrenches together as array operations (:mod:`._batch_ipm`): each step is a 6 x 6 Schur
complement per wrench, which no general sparse solver exploits.

Every answer carries its own certificate: ``extras`` holds the relative primal and dual
residuals and the duality gap at the stop (all ``<= tol``, 1e-9 by default), and the
forces are verified like every backend's. A wrench the method does not finish within
``max_iter`` steps, or whose forces fail verification, is solved again by a kept Clarabel
solver (:class:`~.socp_clarabel.ClarabelSOCP`): its solution has ``extras["fallback"]``
True, and every solution of a batch has ``extras["fallbacks"]``, the number of wrenches of
that batch that fell back (``problem.fallbacks`` counts them over the problem's life). A
wrench the grasp cannot balance is recognized by a Farkas certificate (``extras["gap"]`` is
then its relative residual) and reported ``unbalanceable``, not as a failure.

Timing. ``solve_many`` gives every solution the batch's wall time divided by ``n``
(``extras["batch_size"]`` is ``n``); ``extras["backend_solve_time"]`` is the interior-point
part of it (also per wrench).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..errors import InputError
from ..grasp import Grasp
from ..solution import Solution, Status
from ..validation import as_scalar, as_wrench, as_wrench_array
from ..verify import Tolerances
from ._batch_ipm import (
    IPM_OPTIMAL,
    IPM_UNBALANCEABLE,
    BatchResult,
    conic_data,
    solve_conic_batch,
)
from .base import CompiledProblem, RawResult
from .socp_clarabel import ClarabelSOCP
from .socp_model import build_socp_model

__all__ = ["BatchSOCP"]


class BatchSOCP(CompiledProblem):
    """Exact SOCP for many wrenches by a vectorized primal-dual interior-point method.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Recorded only (the exact cones need no resolution).
    tolerances : Tolerances, optional
        Verification tolerances.
    tol : float
        Relative tolerance of the certificate (residuals, duality gap, infeasibility).
    max_iter : int
        Newton steps before a wrench falls back to Clarabel.
    fallback_settings : dict, optional
        Clarabel settings of the fallback solver (see :class:`~.socp_clarabel.ClarabelSOCP`).
    """

    formulation = "socp"
    backend = "batch"

    def __init__(
        self,
        grasp: Grasp,
        *,
        J: int = 10,
        K: int = 1,
        tolerances: Tolerances | None = None,
        tol: float = 1e-9,
        max_iter: int = 50,
        fallback_settings: dict | None = None,
    ) -> None:
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        self.tol = as_scalar(tol, "tol", lower=0.0)
        if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or (
            max_iter < 1
        ):
            raise InputError(f"max_iter must be an integer >= 1, got {max_iter!r}")
        self.max_iter = int(max_iter)
        self.model = build_socp_model(grasp)
        self.data = conic_data(self.model)
        self.fallbacks = 0
        self._fallback_settings = fallback_settings
        self._clarabel: ClarabelSOCP | None = None

    @property
    def solver(self) -> str:
        return "numpy-ipm"

    def fallback_solver(self) -> ClarabelSOCP:
        """The kept Clarabel solver of the fallback (built on first use)."""
        if self._clarabel is None:
            self._clarabel = ClarabelSOCP(self.grasp, J=self.J, K=self.K,
                                          tolerances=self.tolerances,
                                          settings=self._fallback_settings)
            self._clarabel.build_time = self.build_time
        return self._clarabel

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        res = solve_conic_batch(self.data, w_ext[None, :], tol=self.tol,
                                max_iter=self.max_iter)
        code = int(res.code[0])
        extras = _certificate(res, 0)
        if code == IPM_OPTIMAL:
            return RawResult(Status.OPTIMAL, "optimal", forces=res.forces[0],
                             iterations=int(res.iterations[0]), extras=extras)
        if code == IPM_UNBALANCEABLE:
            return RawResult(Status.UNBALANCEABLE, "infeasible",
                             iterations=int(res.iterations[0]), extras=extras,
                             message=_UNBALANCEABLE)
        return RawResult(Status.SOLVER_FAILED, "not converged",
                         iterations=int(res.iterations[0]), extras=extras,
                         message=f"no convergence in {self.max_iter} steps")

    def solve(self, w_ext: Any) -> Solution:
        """Solve for one external wrench (6,); ``solve_time`` is this call's wall time."""
        start = time.perf_counter()
        sol = self._solve_wrenches(as_wrench(w_ext)[None, :])[0]
        sol.solve_time = time.perf_counter() - start
        return sol

    def solve_many(self, wrenches: Any) -> list[Solution]:
        """Solve for each row of an (n, 6) array together.

        Every solution's ``solve_time`` is the batch's wall time divided by ``n``.
        """
        start = time.perf_counter()
        sols = self._solve_wrenches(as_wrench_array(wrenches))
        each = (time.perf_counter() - start) / max(len(sols), 1)
        for sol in sols:
            sol.solve_time = each
        return sols

    def _solve_wrenches(self, W_given: np.ndarray) -> list[Solution]:
        n = len(W_given)
        W_ext, units = self.unit_wrenches(W_given)  # see CompiledProblem.wrench_scale
        zero = ~W_ext.any(axis=1)
        start = time.perf_counter()
        res = solve_conic_batch(self.data, W_ext, tol=self.tol, max_iter=self.max_iter)
        ipm_each = (time.perf_counter() - start) / max(n, 1)
        check = self.verifier(W_ext, res.forces)
        codes = res.code.tolist()
        ok, total = check.ok.tolist(), check.total_normal_force.tolist()
        residual, cone = check.residual.tolist(), check.cone_violation.tolist()
        iters = res.iterations.tolist()
        sols: list[Solution] = []
        retry: list[int] = []
        for i in range(n):
            extras = _certificate(res, i, float(units[i]))
            extras.update(backend_solve_time=ipm_each, batch_size=n, fallback=False)
            common = dict(formulation=self.formulation, backend=self.backend,
                          solver=self.solver, build_time=self.build_time,
                          iterations=iters[i], extras=extras)
            if zero[i]:  # zero forces, the unique optimum (as every backend)
                sols.append(self._finish(W_ext[i], self._zero_result()))
                sols[-1].extras.update(extras)
            elif codes[i] == IPM_OPTIMAL and ok[i]:
                sols.append(Solution(found=True, status=Status.OPTIMAL,
                                     backend_status="optimal",
                                     forces=res.forces[i] * units[i],
                                     total_normal_force=total[i] * units[i],
                                     residual=residual[i],
                                     cone_violation=cone[i], **common))
            elif codes[i] == IPM_UNBALANCEABLE:
                sols.append(Solution(found=False, status=Status.UNBALANCEABLE,
                                     backend_status="infeasible", message=_UNBALANCEABLE,
                                     **common))
            else:
                sols.append(None)  # type: ignore[arg-type]  # filled in below
                retry.append(i)
        for i in retry:
            sols[i] = self._fall_back(W_ext[i], res, i, ipm_each, n, float(units[i]))
        for sol in sols:
            sol.extras["fallbacks"] = len(retry)
        self.fallbacks += len(retry)
        return sols

    def _fall_back(self, w: np.ndarray, res: BatchResult, i: int, ipm_each: float,
                   n: int, unit: float = 1.0) -> Solution:
        """Solve one wrench with the kept Clarabel solver and verify its answer."""
        reason = ("verification of the interior-point forces failed"
                  if res.code[i] == IPM_OPTIMAL else
                  f"the interior-point method did not converge in {self.max_iter} steps")
        raw = self.fallback_solver()._solve(w)  # w is already divided by unit
        sol = self._finish(w, raw, unit)
        sol.solver = f"{self.solver}+clarabel"
        sol.extras.update(fallback=True, fallback_reason=reason, batch_size=n,
                          ipm_iterations=int(res.iterations[i]),
                          backend_solve_time=ipm_each + raw.extras.get("backend_solve_time", 0.0))
        return sol


_UNBALANCEABLE = "the grasp cannot balance this wrench (Farkas certificate)"


def _certificate(res: BatchResult, i: int, unit: float = 1.0) -> dict[str, Any]:
    """The certificate numbers of wrench ``i`` as ``extras`` entries.

    The residuals and the gap are relative; the objective is scaled back by ``unit``.
    """
    return {
        "primal_residual": float(res.primal_residual[i]),
        "dual_residual": float(res.dual_residual[i]),
        "gap": float(res.gap[i]),
        "objective": float(res.objective[i]) * unit,
    }
