"""An unbalanceable wrench is ``unbalanceable`` on every QP and cvxpy solver, not a failure.

Several solvers find no solution without saying why (qpsolvers' ``found`` is False for
DAQP, ECOS, HiGHS, PIQP, ProxQP and quadprog; cvxpy's QOCO raises a solver error on an
infeasible problem). The QP backend then asks HiGHS whether its constraints are feasible
and the cvxpy backend asks Clarabel; a solver that fails on a wrench that *can* be balanced
stays a solver failure.
"""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import gripbench as gb
from gripbench.programs.socp.cvxpy_backend import installed_socp_solvers

MODELS = [gb.HardFinger(0.5), gb.SoftFinger(0.5, 0.2), gb.SoftFinger(0.5, 0.2, "elliptical")]


def _from_below(model):
    """Three contacts that push the object up: an upward external force cannot be balanced."""
    positions = [(1.0, 0.0, 0.0), (-0.5, 0.866, 0.0), (-0.5, -0.866, 0.0)]
    return gb.Grasp.from_arrays(positions, [(0, 0, 1)] * 3, model, tangents=[(1, 0, 0)] * 3)


UPWARD = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("model", MODELS, ids=["hard", "soft-linear", "soft-elliptical"])
@pytest.mark.parametrize("solver", sorted(qpsolvers.available_solvers))
def test_every_qp_solver_reports_an_unbalanceable_wrench(model, solver):
    sol = gb.solve(_from_below(model), UPWARD, "qp", "qpsolvers", solver=solver, J=6, K=2)
    assert sol.status is gb.Status.UNBALANCEABLE, sol.message
    assert not sol.found and sol.forces is None


@pytest.mark.parametrize("model", MODELS, ids=["hard", "soft-linear", "soft-elliptical"])
@pytest.mark.parametrize("solver", installed_socp_solvers())
def test_every_cvxpy_solver_reports_an_unbalanceable_wrench(model, solver):
    sol = gb.solve(_from_below(model), UPWARD, "socp", "cvxpy", solver=solver)
    assert sol.status is gb.Status.UNBALANCEABLE, sol.message
    assert not sol.found and sol.forces is None


@pytest.mark.parametrize(("solver", "options"), [("proxqp", {"max_iter": 1}),
                                                  ("daqp", {"iter_limit": 1})])
def test_a_qp_solver_stopped_early_on_a_balanceable_wrench_is_still_a_failure(solver, options):
    if solver not in qpsolvers.available_solvers:
        pytest.skip(f"{solver} is not installed")
    flask = gb.scenarios.whirling_flask()
    sol = gb.solve(flask.grasp, flask.external_wrench(0.4), "qp", "qpsolvers", solver=solver,
                   solver_options=options)
    assert sol.status is gb.Status.SOLVER_FAILED, sol.message
    assert "linearized cones" not in sol.message


def test_a_cvxpy_solver_stopped_early_on_a_balanceable_wrench_is_still_a_failure():
    if "QOCO" not in installed_socp_solvers():
        pytest.skip("QOCO is not installed")
    flask = gb.scenarios.whirling_flask()
    sol = gb.solve(flask.grasp, flask.external_wrench(0.4), "socp", "cvxpy", solver="QOCO",
                   solver_options={"max_iters": 1})
    assert sol.status is gb.Status.SOLVER_FAILED, sol.message
    assert "Clarabel" not in sol.message


def _interior(models, J, K, seed):
    """Return forces strictly inside each linearized cone (positive sums of all its edges)."""
    rng = np.random.default_rng(seed)
    return np.array([(0.1 + rng.random(len(E))) @ E for E in (m.edges(J, K) for m in models)])


# Found by a hostile tester: HiGHS's presolve called these feasibility LPs infeasible (a
# right-hand side near its tolerance, friction coefficients far apart); the check scales
# the right-hand side and asks again without presolve.
EXTREME = [
    ("three soft fingers, mu = mu_s = 1e8",
     [(1.0, 0.0, 0.0), (-0.5, 0.866, 0.0), (-0.5, -0.866, 0.0)], [(0, 0, 1)] * 3,
     [gb.SoftFinger(1e8, 1e8)] * 3, 6, 2),
    ("a soft finger with mu = 0.0057 and a hard one with mu = 5.4e6",
     [[-0.00540345274502801, -0.0003893046699213165, -0.0034943128205026605],
      [-0.0010493125639994573, -0.0040795137306536096, -0.0004923824214200871]],
     [[-0.0565983175199107, 0.3367321207529968, -0.9398979249403121],
      [-0.7086475749983334, 0.6390952816370307, 0.2989579158314193]],
     [gb.SoftFinger(0.005696661320963431, 140725.48636101247),
      gb.HardFinger(5416872.310363709)], 9, 3),
]


@pytest.mark.parametrize(("name", "positions", "normals", "models", "J", "K"), EXTREME,
                         ids=["mu-1e8", "mu-far-apart"])
def test_a_balanceable_wrench_is_never_called_unbalanceable(name, positions, normals,
                                                            models, J, K):
    grasp = gb.Grasp.from_arrays(positions, normals, models)
    for seed in range(12):
        forces = _interior(models, J, K, seed)
        w = -(grasp.grasp_matrix() @ forces.ravel())
        assert gb.verify_forces(grasp, w, forces).ok
        problem = gb.compile(grasp, "qp", "qpsolvers", solver="highs", J=J, K=K)
        assert not problem.qp.infeasible(w / problem.wrench_scale(w)[0]), (name, seed)
