"""``qp/qpsolvers`` without a named solver: Clarabel, and HiGHS for what Clarabel loses.

Two elliptical soft fingers of mu 7 to 10 and mu_s near 0.5, 1e4 apart (a hostile tester's
draw): Clarabel fails half the wrenches that HiGHS, DAQP, quadprog and the exact SOCP solve.
The reference is quadprog (an active-set dual method) on the same QP.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from _qp_draws import hostile_pair


def _hostile_pair():
    grasp, wrenches, J, K, m, model = hostile_pair()  # as tests/test_qp_repair.py draws it
    assert (m, model, J, K) == (2, "elliptical", 4, 8)
    return grasp, wrenches[:12], J, K


def test_the_default_solver_falls_back_to_highs_and_matches_quadprog():
    grasp, wrenches, J, K = _hostile_pair()
    alone = gb.compile(grasp, "qp", "qpsolvers", J=J, K=K, solver="clarabel")
    assert alone.fallback is None  # a named solver is measured on its own
    assert not all(s.found for s in alone.solve_many(wrenches))  # the case is hostile
    problem = gb.compile(grasp, "qp", "qpsolvers", J=J, K=K)
    assert (problem.qp_solver, problem.fallback) == ("clarabel", "highs")
    sols = problem.solve_many(wrenches)
    ref = gb.compile(grasp, "qp", "qpsolvers", J=J, K=K, solver="quadprog").solve_many(wrenches)
    assert any(s.extras.get("fallback") == "highs" for s in sols)
    for got, want in zip(sols, ref):
        assert want.found and got.found, got.message
        assert got.objective == pytest.approx(want.objective, rel=1e-8)
        if got.extras.get("fallback"):
            assert got.solver == "clarabel+highs" and "clarabel" in got.extras["fallback_reason"]


def test_a_named_fallback_is_used_and_checked(flask_grasp):
    grasp, wrenches, J, K = _hostile_pair()
    sols = gb.compile(grasp, "qp", "qpsolvers", J=J, K=K, solver="clarabel",
                      fallback="quadprog").solve_many(wrenches)
    assert all(s.found for s in sols)
    with pytest.raises(gb.SolverNotFoundError):
        gb.compile(flask_grasp(), "qp", "qpsolvers", fallback="no-such-solver")
    with pytest.raises(gb.InputError):
        gb.compile(flask_grasp(), "qp", "qpsolvers", solver="highs", fallback="highs")


def test_unbalanceable_wrenches_do_not_fall_back(antipodal):
    problem = gb.compile(antipodal(gb.HardFinger(0.5)), "qp", "qpsolvers", J=8)
    sol = problem.solve(np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]))  # twist about the axis
    assert sol.status is gb.Status.UNBALANCEABLE and "fallback" not in sol.extras
