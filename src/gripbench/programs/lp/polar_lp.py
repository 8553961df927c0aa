"""The paper's dynamic force distribution: the polar LP (24) and its face recovery.

Per grasp (``compile``): primitive wrenches ``W`` and a kept HiGHS model of

    maximize  -w_ext^T u   subject to   W^T u <= 1            (eq. 24)

Per wrench only the cost changes. The LP's optimum is ``s_min = p(-w_ext)`` (Theorem 1).
Coefficients come from one of the recoveries (``recovery=``):

* ``"auto"`` (default): the LP's own row duals, which are the optimal ``lambda`` of the dual
  LP ``min 1^T lambda, W lambda = -w_ext, lambda >= 0``; if they fail verification, NNLS on
  the active face (tolerance :attr:`Tolerances.active`).
* ``"duals"``, ``"nnls"``: one of the two alone.
* ``"pinv"``: the paper's eq. (20); kept for comparison, it fails on non-simplicial faces
  (the rejected coefficients stay in ``extras["rejected_coefficients"]``).

An unbounded polar LP means the grasp cannot resist the wrench: status ``unbalanceable``.
"""

from __future__ import annotations

import numpy as np

from gripbench.errors import InputError
from gripbench.model import closure
from gripbench.model.grasp import Grasp
from gripbench.programs.base import CompiledProblem, RawResult
from gripbench.programs.lp.highs_model import INF, HighsLP
from gripbench.programs.lp.recovery import active_face, recover_nnls, recover_pinv
from gripbench.programs.solution import Status
from gripbench.verify import Tolerances

__all__ = ["PolarLP"]

RECOVERIES = ("auto", "duals", "nnls", "pinv")


class PolarLP(CompiledProblem):
    """The paper's polar LP with a kept HiGHS model and verified face recovery.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Linearization resolution.
    recovery : {"auto", "duals", "nnls", "pinv"}
        How edge coefficients are obtained from the optimal face.
    require_force_closure : bool
        The paper's algorithm assumes a force-closure grasp (Theorem 1 needs the origin
        inside ``Q``); by default a grasp that is not linearized force-closure raises
        :class:`~gripbench.NotForceClosureError`. With False, the LP is solved anyway (LP
        duality still holds) and unresistible wrenches come back ``unbalanceable``.
    tolerances : Tolerances, optional
    highs_options : dict, optional
        Extra HiGHS options.
    """

    formulation = "polar_lp"
    backend = "highs"

    def __init__(
        self,
        grasp: Grasp,
        *,
        J: int = 10,
        K: int = 1,
        recovery: str = "auto",
        require_force_closure: bool = True,
        tolerances: Tolerances | None = None,
        highs_options: dict | None = None,
    ) -> None:
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        if recovery not in RECOVERIES:
            raise InputError(f"recovery must be one of {RECOVERIES}, got {recovery!r}")
        self.recovery = recovery
        self.lin = grasp.linearize(self.J, self.K)
        W = self.lin.W
        if require_force_closure:
            closure.require_force_closure(
                grasp, self.J, self.K, "the paper's DFD",
                "Pass require_force_closure=False, or use formulation='primal_lp'.",
            )
        n_prim = W.shape[1]
        self.lp = HighsLP(
            c=np.zeros(6),
            A=W.T,
            row_lo=np.full(n_prim, -INF),
            row_hi=np.ones(n_prim),
            col_lo=np.full(6, -INF),
            col_hi=np.full(6, INF),
            options=highs_options,
        )

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`CompiledProblem.solver`)."""
        return "highs"

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        self.lp.set_cost(w_ext)  # minimize w_ext^T u  ==  maximize -w_ext^T u
        t0 = self.lp.run_time()
        status, text, iters = self.lp.run()
        ran = self.lp.run_time() - t0  # HiGHS's own clock
        extras = {"backend_solve_time": ran}
        if status is not Status.OPTIMAL:
            return RawResult(status, text, iterations=iters, extras=extras,
                             message=self.lp.message, solver_time=ran)
        u = self.lp.primal()
        W = self.lin.W
        face = active_face(W, u, self.tolerances.active)
        extras.update(polar_value=float(-w_ext @ u), face_size=int(face.size))
        lam, used = self._recover(w_ext, u, face)
        extras["recovery"] = used
        return RawResult(
            Status.OPTIMAL,
            text,
            forces=self.lin.forces(lam),
            coefficients=lam,
            iterations=iters,
            extras=extras,
            solver_time=ran,
        )

    def _recover(self, w_ext: np.ndarray, u: np.ndarray, face: np.ndarray) -> tuple:
        W = self.lin.W
        if self.recovery == "pinv":
            return recover_pinv(W, face, w_ext), "pinv"
        if self.recovery == "nnls":
            return recover_nnls(W, face, w_ext), "nnls"
        duals = -self.lp.row_duals()  # HiGHS: minimization duals of <= rows are <= 0
        if self.recovery == "duals":
            return duals, "duals"
        lam = np.maximum(duals, 0.0)  # clip round-off; verification still checks balance
        if self.verifier.accepts(w_ext, self.lin.forces(lam), lam):
            return lam, "duals"
        return recover_nnls(W, face, w_ext), "nnls"
