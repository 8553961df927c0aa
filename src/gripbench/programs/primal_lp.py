"""The direct primal LP of the linearized DFD, the cross-check of the polar LP.

    minimize 1^T lambda   subject to   W lambda = -w_ext,  lambda >= 0

It is the LP dual of the polar LP (24), so both give the same optimum. The model is kept in
HiGHS; per wrench only the equality right-hand side changes. Infeasibility means the grasp
cannot resist the wrench (``unbalanceable``); no force-closure grasp is required.
"""

from __future__ import annotations

import numpy as np

from ..grasp import Grasp
from ..verify import Tolerances
from ._highs import INF, HighsLP
from .base import CompiledProblem, RawResult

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
    """

    formulation = "primal_lp"
    backend = "highs"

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
        self.lp = HighsLP(
            c=np.ones(n_prim),
            A=self.lin.W,
            row_lo=np.zeros(6),
            row_hi=np.zeros(6),
            col_lo=np.zeros(n_prim),
            col_hi=np.full(n_prim, INF),
            options=highs_options,
        )

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`CompiledProblem.solver`)."""
        return "highs"

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        self.lp.set_row_bounds(-w_ext, -w_ext)
        t0 = self.lp.run_time()
        status, text, iters = self.lp.run()
        extras = {"backend_solve_time": self.lp.run_time() - t0}
        if status.value != "optimal":
            return RawResult(status, text, iterations=iters, extras=extras,
                             message=self.lp.message)
        lam = self.lp.primal()
        return RawResult(
            status, text, forces=self.lin.forces(lam), coefficients=lam, iterations=iters,
            extras=extras,
        )
