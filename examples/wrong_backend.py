r"""A deliberately wrong backend, for ``gripbench.testing.check_backend`` to catch.

It balances each wrench with non-negative least squares over the primitive wrenches
(``min ||W lambda + w_ext||, lambda >= 0``): the forces are balanced and lie in the
cones, so gripbench verifies them, but

* the total normal force is not the least one, so the ``optimum`` rule fails (a backend
  registered for ``polar_lp`` must return the polar LP's optimum);
* a wrench it cannot balance is reported ``solver_failed``, not ``unbalanceable``, so the
  ``unbalanceable`` rule fails.

    python -c "import gripbench as gb, gripbench.testing as t; \
        gb.load_plugin('examples/wrong_backend.py'); t.check_backend('polar_lp', 'nnls')"

raises ``AssertionError`` with the table of failed checks.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import nnls

import gripbench as gb
from gripbench.programs import CompiledProblem, RawResult


@gb.register_backend("polar_lp", "nnls")
class NNLSBalance(CompiledProblem):
    """Balanced, verified and wrong: NNLS instead of the least total normal force."""

    formulation = "polar_lp"
    backend = "nnls"

    def __init__(self, grasp, *, J=10, K=1, tolerances=None):
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        self.lin = grasp.linearize(self.J, self.K)

    def _solve(self, w_ext):
        lam, residual = nnls(self.lin.W, -w_ext)
        if residual > 1e-9 * max(1.0, float(np.linalg.norm(w_ext))):
            return RawResult(gb.Status.SOLVER_FAILED, "nnls residual")  # the second bug
        return RawResult(gb.Status.OPTIMAL, "nnls", forces=self.lin.forces(lam),
                         coefficients=lam)
