r"""A third-party backend as a plugin file: the paper's polar LP on scipy.optimize.linprog.

The polar LP (eq. 24 of Zheng & Qian) of a grasp with primitive wrenches ``W`` (6 x N) is

    maximize  -w_ext^T u   subject to   W^T u <= 1,

whose optimum is the least total normal force of the linearized problem; the optimal edge
coefficients ``lambda`` are the LP's row duals. This file registers it as the backend
``linprog`` of the formulation ``polar_lp``, using only gripbench's public API:

    gripbench bench --plugin examples/linprog_backend.py --scenario flask \
        --methods polar_lp/linprog polar_lp/fast socp/clarabel --J 8 --K 1

or, in Python, ``gb.load_plugin("examples/linprog_backend.py")`` and then
``gb.compile(grasp, "polar_lp", "linprog", J=10)``. gripbench verifies every solution it
returns (coefficients, equilibrium, exact cones), and ``gripbench.testing.check_backend``
checks the backend against the exact references:

    python -c "import gripbench as gb, gripbench.testing as t
    gb.load_plugin('examples/linprog_backend.py')
    print(t.check_backend('polar_lp', 'linprog'))"
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

import gripbench as gb
from gripbench.programs import CompiledProblem, RawResult

# scipy.optimize.linprog status codes: 0 solved, 1 iteration limit, 2 infeasible,
# 3 unbounded (the polar LP is unbounded exactly when the wrench cannot be balanced),
# 4 numerical difficulties. u = 0 is always feasible, so "infeasible" can only be HiGHS's
# presolve saying "infeasible or unbounded": unbalanceable too (check_backend's
# unbalanceable-square case catches the mapping that forgets it).
_STATUS = {0: gb.Status.OPTIMAL, 2: gb.Status.UNBALANCEABLE, 3: gb.Status.UNBALANCEABLE}


@gb.register_backend("polar_lp", "linprog")
class LinprogPolarLP(CompiledProblem):
    """The polar LP (24) solved afresh per wrench by ``scipy.optimize.linprog`` (HiGHS).

    Parameters
    ----------
    grasp : gripbench.Grasp
    J, K : int
        Linearization resolution.
    method : str
        ``linprog``'s method (``"highs"``, ``"highs-ds"``, ``"highs-ipm"``).
    tolerances : gripbench.Tolerances, optional
    """

    formulation = "polar_lp"
    backend = "linprog"

    def __init__(self, grasp, *, J=10, K=1, method="highs", tolerances=None):
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        self.lin = grasp.linearize(self.J, self.K)  # primitive wrenches W = lin.W (6 x N)
        self.method = method
        self._ones = np.ones(self.lin.W.shape[1])
        self._free = [(None, None)] * 6

    @property
    def solver(self):
        """The solver's name: ``scipy-`` and the linprog method."""
        return f"scipy-{self.method}"

    def _solve(self, w_ext):
        # minimize w_ext^T u  ==  maximize -w_ext^T u, subject to W^T u <= 1, u free
        res = linprog(w_ext, A_ub=self.lin.W.T, b_ub=self._ones, bounds=self._free,
                      method=self.method)
        status = _STATUS.get(res.status, gb.Status.SOLVER_FAILED)
        if status is not gb.Status.OPTIMAL:
            return RawResult(status, f"linprog status {res.status}", message=res.message)
        lam = np.maximum(-res.ineqlin.marginals, 0.0)  # duals of W^T u <= 1 are <= 0
        return RawResult(status, "linprog optimal", forces=self.lin.forces(lam),
                         coefficients=lam, iterations=int(res.nit),
                         extras={"polar_value": float(-w_ext @ res.x)})
