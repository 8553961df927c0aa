"""QP baseline: minimum-norm coefficients over the linearized cones, through qpsolvers."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import gripbench as gb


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


def test_default_solver_is_osqp(flask):
    assert gb.compile(flask.grasp, "qp").solver == "osqp"


def test_unknown_solver_lists_available(flask):
    with pytest.raises(gb.SolverNotFoundError) as info:
        gb.compile(flask.grasp, "qp", solver="no_such_qp_solver")
    for name in qpsolvers.available_solvers:
        assert name in str(info.value)
    assert isinstance(info.value, gb.UnknownNameError)


@pytest.mark.parametrize("solver", sorted(qpsolvers.available_solvers))
def test_every_available_solver_finds_the_min_norm_point(flask, solver):
    # The QP is strictly convex, so its minimizer is unique: every solver must give the
    # OSQP coefficients (an independent reference per solver), verified.
    _, wrenches = flask.trajectory(n_points=5)
    ref = gb.compile(flask.grasp, "qp", solver="osqp").solve_many(wrenches)
    got = gb.compile(flask.grasp, "qp", solver=solver).solve_many(wrenches)
    for a, b in zip(ref, got):
        assert a.found and b.found, b.message
        scale = np.abs(a.coefficients).max()
        np.testing.assert_allclose(b.coefficients, a.coefficients, atol=1e-5 * scale)


def test_min_norm_optimality_conditions(flask):
    # KKT of min 1/2 |lam|^2, W lam = b, lam >= 0: lam = max(W^T y, 0) for some y.
    W = flask.grasp.primitive_wrenches(10, 1)
    sol = gb.solve(flask.grasp, flask.external_wrench(1.3), "qp")
    lam = sol.coefficients
    active = lam > 1e-6 * lam.max()
    y, *_ = np.linalg.lstsq(W[:, active].T, lam[active], rcond=None)
    np.testing.assert_allclose(W[:, active].T @ y, lam[active], atol=1e-6 * lam.max())
    assert np.all(W[:, ~active].T @ y <= 1e-6 * lam.max())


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
    sol = gb.solve(grasp, [0, 0, 0, 1.0, 0, 0], "qp")
    assert not sol.found
    assert sol.status is gb.Status.UNBALANCEABLE
    # the torque row about the fingers' line is zero for every primitive wrench: gripbench
    # answers it without calling OSQP
    assert sol.backend_status == "unreachable"
    assert sol.forces is None and sol.coefficients is None


def test_iteration_limit_is_not_found(flask):
    sol = gb.solve(flask.grasp, flask.external_wrench(0.4), "qp",
                   solver_options={"max_iter": 3})
    assert not sol.found
    assert sol.status is gb.Status.SOLVER_FAILED
    assert sol.backend_status == "maximum iterations reached"
    assert sol.forces is None
