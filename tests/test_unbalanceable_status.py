"""An unbalanceable wrench is ``unbalanceable`` on every QP and cvxpy solver, not a failure.

Several solvers find no solution without saying why (qpsolvers' ``found`` is False for
DAQP, ECOS, HiGHS, PIQP, ProxQP and quadprog; cvxpy's QOCO raises a solver error on an
infeasible problem). The QP backend then asks HiGHS whether its constraints are feasible
and the cvxpy backend asks Clarabel; a solver that fails on a wrench that *can* be balanced
stays a solver failure.
"""

from __future__ import annotations

import pytest
import qpsolvers

import gripbench as gb
from gripbench.programs.socp_cvxpy import installed_socp_solvers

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
