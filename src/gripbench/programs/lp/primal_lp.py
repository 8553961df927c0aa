"""The direct primal LP of the linearized DFD, the cross-check of the polar LP.

    minimize 1^T lambda   subject to   W lambda = -w_ext,  lambda >= 0      (sum_normal)

It is the LP dual of the polar LP (24), so both give the same optimum. With
``objective="max_normal"`` the LP gains one column ``t`` and one row per contact:

    minimize t   subject to   W lambda = -w_ext,  B lambda <= t,  lambda >= 0

where ``B lambda`` are the normal forces (every edge has normal component 1). The model is
kept in HiGHS; per wrench only the six equality right-hand sides change. Infeasibility means
the grasp cannot resist the wrench (``unbalanceable``); no force-closure grasp is required.
"""

from __future__ import annotations

import numpy as np

from gripbench.model.grasp import Grasp
from gripbench.programs.base import CompiledProblem, RawResult
from gripbench.programs.lp.highs_model import INF, HighsLP
from gripbench.verify import Tolerances

__all__ = ["PrimalLP"]


class PrimalLP(CompiledProblem):
    """``min 1^T lambda, W lambda = -w_ext, lambda >= 0`` with a kept HiGHS model.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
    tolerances : Tolerances, optional
    highs_options : dict, optional
        Extra HiGHS options.
    objective : {"sum_normal", "max_normal"}
        What the LP minimizes (:mod:`gripbench.programs.objectives`).
    """

    formulation = "primal_lp"
    backend = "highs"
    objectives = ("sum_normal", "max_normal")

    def __init__(
        self,
        grasp: Grasp,
        *,
        J: int = 10,
        K: int = 1,
        tolerances: Tolerances | None = None,
        highs_options: dict | None = None,
    ) -> None:
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        self.lin = grasp.linearize(self.J, self.K)
        n_prim = self.lin.n_primitives
        if self.objective == "sum_normal":
            c, A = np.ones(n_prim), self.lin.W
            row_lo, row_hi = np.zeros(6), np.zeros(6)
            col_lo, col_hi = np.zeros(n_prim), np.full(n_prim, INF)
        else:  # max_normal: columns [lambda, t], rows [W lambda = -w; B lambda - t <= 0]
            m = grasp.m
            normal_rows = self.lin.edge_matrix[0::4]  # B: (m, N), f_n = B lambda
            A = np.block([[self.lin.W, np.zeros((6, 1))], [normal_rows, -np.ones((m, 1))]])
            c = np.r_[np.zeros(n_prim), 1.0]
            row_lo, row_hi = np.r_[np.zeros(6), np.full(m, -INF)], np.zeros(6 + m)
            col_lo, col_hi = np.zeros(n_prim + 1), np.full(n_prim + 1, INF)
        self._n_prim = n_prim
        self._eq_rows = np.arange(6)
        self.lp = HighsLP(
            c=c, A=A, row_lo=row_lo, row_hi=row_hi, col_lo=col_lo, col_hi=col_hi,
            options=highs_options,
        )

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`CompiledProblem.solver`)."""
        return "highs"

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        self.lp.set_row_bounds(-w_ext, -w_ext, rows=self._eq_rows)
        t0 = self.lp.run_time()
        status, text, iters = self.lp.run()
        ran = self.lp.run_time() - t0  # HiGHS's own clock
        extras = {"backend_solve_time": ran}
        if status.value != "optimal":
            return RawResult(status, text, iterations=iters, extras=extras,
                             message=self.lp.message, solver_time=ran)
        lam = self.lp.primal()[: self._n_prim]
        return RawResult(
            status, text, forces=self.lin.forces(lam), coefficients=lam, iterations=iters,
            extras=extras, solver_time=ran,
        )
