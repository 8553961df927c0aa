"""QP baseline: minimum-norm contact forces over the linearized cones, through qpsolvers."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import gripbench as gb

PD_ONLY = {"quadprog", "ecos"}  # need a positive definite P (qpsolvers)


@pytest.fixture(scope="module")
def flask():
    return gb.scenarios.whirling_flask()


def test_one_shot_solve_with_named_solver(flask):
    sol = gb.solve(flask.grasp, flask.external_wrench(0.7), formulation="qp", solver="osqp",
                   J=10, K=1)
    assert sol.found, sol.message
    assert (sol.formulation, sol.backend, sol.solver) == ("qp", "qpsolvers", "osqp")
    assert sol.coefficients.shape == (flask.grasp.n_primitives(10, 1),)
    assert sol.iterations > 0
    assert sol.extras["backend_solve_time"] > 0


def test_default_solver_is_clarabel(flask):
    assert gb.compile(flask.grasp, "qp").solver == "clarabel"


def test_unknown_solver_lists_available(flask):
    with pytest.raises(gb.SolverNotFoundError) as info:
        gb.compile(flask.grasp, "qp", solver="no_such_qp_solver")
    for name in qpsolvers.available_solvers:
        assert name in str(info.value)
    assert isinstance(info.value, gb.UnknownNameError)


@pytest.mark.parametrize("solver", sorted(qpsolvers.available_solvers))
def test_every_available_solver_finds_the_min_norm_point(flask, solver):
    # The objective is strictly convex in the forces, so the optimal forces are unique
    # (the coefficients need not be): every solver that succeeds must give the OSQP forces.
    # Solvers that demand a positive definite P (quadprog, ECOS) cannot take this P of rank
    # <= 4 m; they must say so (not found), never return other forces.
    _, wrenches = flask.trajectory(n_points=5)
    ref = gb.compile(flask.grasp, "qp", solver="osqp").solve_many(wrenches)
    got = gb.compile(flask.grasp, "qp", solver=solver).solve_many(wrenches)
    for a, b in zip(ref, got):
        assert a.found, a.message
        if solver in PD_ONLY and not b.found:
            continue
        assert b.found, b.message
        scale = np.abs(a.forces).max()
        np.testing.assert_allclose(b.forces, a.forces, atol=1e-4 * scale)
        assert b.objective == pytest.approx(a.objective, rel=1e-5)


def test_min_norm_optimality_conditions(flask):
    # KKT of min 1/2 lam^T P lam, W lam = b, lam >= 0: P lam = W^T y + nu with nu >= 0 and
    # nu = 0 where lam > 0, for some y; P = 2 E^T E with E the edge matrix (spin_scale 1).
    lin = flask.grasp.linearize(10, 1)
    W, E = lin.W, lin.edge_matrix
    sol = gb.solve(flask.grasp, flask.external_wrench(1.3), "qp")
    lam = sol.coefficients
    grad = 2.0 * E.T @ (E @ lam)
    active = lam > 1e-6 * lam.max()
    y, *_ = np.linalg.lstsq(W[:, active].T, grad[active], rcond=None)
    tol = 1e-5 * np.abs(grad).max()
    np.testing.assert_allclose(W[:, active].T @ y, grad[active], atol=tol)
    assert np.all(grad[~active] - W[:, ~active].T @ y >= -tol)
    assert sol.objective == pytest.approx(float(np.sum(sol.forces**2)), rel=1e-12)


def test_qp_pays_for_its_objective_but_stays_in_the_cones(flask):
    _, wrenches = flask.trajectory(n_points=40)
    qp = gb.compile(flask.grasp, "qp").solve_many(wrenches)
    lp = gb.compile(flask.grasp, "primal_lp").solve_many(wrenches)
    for q, p in zip(qp, lp):
        assert q.found and p.found
        assert q.total_normal_force >= p.total_normal_force * (1 - 1e-7)
        assert flask.grasp.cone_violations(q.forces).max() <= 1e-6 * q.total_normal_force
        assert np.all(q.coefficients >= -1e-8 * q.coefficients.sum())


@pytest.mark.parametrize("seed", range(4))
def test_random_grasps(random_fc_grasp, random_wrenches, seed):
    grasp = random_fc_grasp(seed)
    wrenches = random_wrenches(seed, 5, torque_scale=50.0)
    qp = gb.compile(grasp, "qp", J=6).solve_many(wrenches)
    lp = gb.compile(grasp, "primal_lp", J=6).solve_many(wrenches)
    for q, p in zip(qp, lp):
        assert q.found, q.message
        assert q.total_normal_force >= p.total_normal_force * (1 - 1e-7)


def test_infeasible_wrench_is_unbalanceable(antipodal):
    # Two hard fingers cannot resist a torque about the line through them.
    grasp = antipodal(gb.HardFinger(0.5))
    sol = gb.solve(grasp, [0, 0, 0, 1.0, 0, 0], "qp", solver="osqp")
    assert not sol.found
    assert sol.status is gb.Status.UNBALANCEABLE
    # the torque row about the fingers' line is zero for every primitive wrench: gripbench
    # answers it without calling OSQP
    assert sol.backend_status == "unreachable"
    assert sol.forces is None and sol.coefficients is None


def test_iteration_limit_is_not_found(flask):
    sol = gb.solve(flask.grasp, flask.external_wrench(0.4), "qp", solver="osqp",
                   solver_options={"max_iter": 3})
    assert not sol.found
    assert sol.status is gb.Status.SOLVER_FAILED
    assert sol.backend_status == "maximum iterations reached"
    assert sol.forces is None


def test_kept_osqp_matches_qpsolvers_on_a_trajectory(flask):
    # The kept, warm-started model solves the same QP: same forces, one setup per grasp.
    _, wrenches = flask.trajectory(n_points=6)
    kept = gb.compile(flask.grasp, "qp", "osqp")
    ref = gb.compile(flask.grasp, "qp", "qpsolvers", solver="clarabel").solve_many(wrenches)
    for a, b in zip(ref, kept.solve_many(wrenches)):
        assert a.found and b.found, b.message
        assert (b.backend, b.solver) == ("osqp", "osqp")
        assert b.objective == pytest.approx(a.objective, rel=1e-6)
        np.testing.assert_allclose(b.forces, a.forces, atol=1e-4 * np.abs(a.forces).max())


def test_kept_osqp_infeasible_then_recovers(antipodal):
    grasp = antipodal(gb.HardFinger(0.5))
    kept = gb.compile(grasp, "qp", "osqp", J=4)
    bad, good = kept.solve_many([[0, 0, 0, 1.0, 0, 0], [0, 0, 2.0, 0, 0, 0]])
    assert not bad.found and bad.status is gb.Status.UNBALANCEABLE
    assert good.found, good.message
    assert good.objective == pytest.approx(2.0**2 / 2 * (1 + 1 / 0.5**2), rel=1e-6)


def test_kept_osqp_iteration_limit_is_not_found(flask):
    sol = gb.solve(flask.grasp, flask.external_wrench(0.4), "qp", "osqp",
                   settings={"max_iter": 3})
    assert not sol.found and sol.status is gb.Status.SOLVER_FAILED
    assert sol.forces is None
