"""Exact SOCP formulation: closed-form optima, statuses, and both backends (cvxpy, Clarabel)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gripbench as gb
from gripbench.programs.socp.clarabel_backend import map_clarabel_status
from gripbench.programs.socp.cone_blocks import build_socp_model
from gripbench.programs.socp.cvxpy_backend import map_cvxpy_status

BACKENDS = ("clarabel", "cvxpy")
FAST = settings(max_examples=20, deadline=None)


def test_registered_names(flask_grasp):
    assert {"polar_lp", "primal_lp", "socp", "qp"} <= set(gb.formulations())
    assert set(BACKENDS) <= set(gb.backends("socp"))
    problem = gb.compile(flask_grasp(), "socp")  # default backend
    assert problem.backend == "clarabel"


def test_cvxpy_problem_is_dpp_and_canonicalized_once(flask_grasp):
    problem = gb.compile(flask_grasp(), "socp", "cvxpy")
    assert problem.problem.is_dpp()
    assert problem.problem.parameters() == [problem.w_ext]


@pytest.mark.parametrize("backend", BACKENDS)
@FAST
@given(
    F=st.floats(0.1, 100.0),
    theta=st.floats(0.0, 2 * np.pi),
    mu=st.floats(0.1, 1.5),
    d=st.floats(0.5, 200.0),
)
def test_antipodal_hard_squeeze_closed_form(antipodal, backend, F, theta, mu, d):
    # External force F in the tangent plane (y, z): each finger takes half of it in
    # friction, so each needs f_n >= F / (2 mu) and the optimum is F / mu.
    grasp = antipodal(gb.HardFinger(mu), d)
    w = np.array([0.0, F * np.sin(theta), F * np.cos(theta), 0.0, 0.0, 0.0])
    sol = gb.solve(grasp, w, "socp", backend)
    assert sol.found, sol.message
    assert sol.total_normal_force == pytest.approx(F / mu, rel=1e-6)
    assert sol.forces[0, 0] == pytest.approx(sol.forces[1, 0], rel=1e-5)
    np.testing.assert_allclose(sol.forces[:, 3], 0.0, atol=0)  # hard fingers: no spin


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("model", ["linear", "elliptical"])
@FAST
@given(tau=st.floats(-50.0, 50.0).filter(lambda v: abs(v) > 1e-3), mu_s=st.floats(0.01, 2.0))
def test_single_axis_twist_closed_form(antipodal, backend, model, tau, mu_s):
    # Torque tau about the common normal axis x: only the spin moments can resist it,
    # f_s1 - f_s2 = -tau, best split |tau| / 2 each: optimum |tau| / mu_s for both models.
    grasp = antipodal(gb.SoftFinger(0.5, mu_s, model))
    w = np.array([0.0, 0.0, 0.0, tau, 0.0, 0.0])
    sol = gb.solve(grasp, w, "socp", backend)
    assert sol.found, sol.message
    assert sol.total_normal_force == pytest.approx(abs(tau) / mu_s, rel=1e-6)
    np.testing.assert_allclose(sol.forces[:, 3], [-tau / 2, tau / 2], rtol=1e-5)


@pytest.mark.parametrize("backend", BACKENDS)
@FAST
@given(F=st.floats(0.1, 20.0), tau=st.floats(0.1, 20.0), mu=st.floats(0.1, 1.0),
       mu_s=st.floats(0.05, 2.0))
def test_force_and_twist_distinguish_linear_from_elliptical(antipodal, backend, F, tau, mu, mu_s):
    # Force F along o (= z) and torque tau about x: per finger f_o = -F/2, f_s = -+tau/2.
    w = np.array([0.0, 0.0, F, tau, 0.0, 0.0])
    linear = gb.solve(antipodal(gb.SoftFinger(mu, mu_s, "linear")), w, "socp", backend)
    ellip = gb.solve(antipodal(gb.SoftFinger(mu, mu_s, "elliptical")), w, "socp", backend)
    assert linear.found and ellip.found
    assert linear.total_normal_force == pytest.approx(F / mu + tau / mu_s, rel=1e-6)
    assert ellip.total_normal_force == pytest.approx(np.hypot(F / mu, tau / mu_s), rel=1e-6)


@pytest.mark.parametrize("backend", BACKENDS)
def test_frictionless_push(antipodal, backend):
    grasp = antipodal(gb.Frictionless())
    sol = gb.solve(grasp, [3.0, 0, 0, 0, 0, 0], "socp", backend)
    assert sol.found
    np.testing.assert_allclose(sol.forces, [[0, 0, 0, 0], [3.0, 0, 0, 0]], atol=1e-7)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("model", ["linear", "elliptical"])
def test_soft_finger_without_spin(antipodal, backend, model):
    # mu_s = 0: the soft finger is a hard finger; no spin moment, a twist is unbalanceable.
    grasp = antipodal(gb.SoftFinger(0.4, 0.0, model))
    push = gb.solve(grasp, [0, 0, 2.0, 0, 0, 0], "socp", backend)
    assert push.found
    assert push.total_normal_force == pytest.approx(2.0 / 0.4, rel=1e-6)
    assert np.all(push.forces[:, 3] == 0.0)
    twist = gb.solve(grasp, [0, 0, 0, 1.0, 0, 0], "socp", backend)
    assert not twist.found
    assert twist.status is gb.Status.UNBALANCEABLE
    assert twist.forces is None


def test_model_layout_per_contact_type():
    grasp = gb.Grasp.from_arrays(
        [(-1, 0, 0), (1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1)],
        [(1, 0, 0), (-1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1)],
        [gb.Frictionless(), gb.HardFinger(0.5), gb.SoftFinger(0.5, 0.1),
         gb.SoftFinger(0.5, 0.1, "elliptical"), gb.SoftFinger(0.5, 0.0)],
    )
    model = build_socp_model(grasp)
    assert model.n_vars == 1 + 3 + 5 + 4 + 3
    kinds = [(b.contact, b.kind, b.size) for b in model.blocks]
    assert kinds == [(0, "nonneg", 1), (1, "soc", 3), (2, "soc", 3), (2, "nonneg", 2),
                     (3, "soc", 4), (4, "soc", 3)]
    np.testing.assert_array_equal(model.normal_index, [0, 1, 4, 9, 13])


@pytest.mark.parametrize("backend", BACKENDS)
def test_solution_fields_and_timing(backend):
    flask = gb.scenarios.whirling_flask()
    _, wrenches = flask.trajectory(n_points=7)
    problem = gb.compile(flask.grasp, formulation="socp", backend=backend)
    sols = problem.solve_many(wrenches)
    assert len(sols) == 7
    for sol in sols:
        assert sol.found and sol.status is gb.Status.OPTIMAL
        assert sol.forces.shape == (3, 4)
        assert sol.coefficients is None
        assert sol.residual <= 1e-6 and sol.cone_violation <= 1e-6
        assert sol.build_time == problem.build_time > 0
        assert sol.solve_time > 0 and sol.extras["backend_solve_time"] > 0
        assert sol.iterations is not None and sol.iterations > 0
        assert sol.extras["backend_objective"] == pytest.approx(sol.objective, rel=1e-6)


@pytest.mark.parametrize("backend", BACKENDS)
def test_kept_solver_recovers_after_infeasible(antipodal, backend):
    grasp = antipodal(gb.HardFinger(0.5))
    problem = gb.compile(grasp, "socp", backend)
    first = problem.solve([0, 0, 1.0, 0, 0, 0])
    bad = problem.solve([0, 0, 0, 1.0, 0, 0])  # torque about the finger axis
    again = problem.solve([0, 0, 1.0, 0, 0, 0])
    assert first.found and again.found and not bad.found
    assert bad.status is gb.Status.UNBALANCEABLE
    assert again.total_normal_force == pytest.approx(first.total_normal_force, rel=1e-9)


@pytest.mark.parametrize(
    ("backend", "opts"),
    [("clarabel", {"settings": {"max_iter": 2}}), ("cvxpy", {"solver_options": {"max_iter": 2}})],
)
def test_iteration_limit_is_not_found(backend, opts):
    flask = gb.scenarios.whirling_flask()
    sol = gb.solve(flask.grasp, flask.external_wrench(0.4), "socp", backend, **opts)
    assert not sol.found
    assert sol.status is gb.Status.SOLVER_FAILED
    assert sol.forces is None and np.isnan(sol.total_normal_force)
    assert sol.backend_status in ("MaxIterations", "user_limit")
    assert sol.backend_status in sol.message


def test_unknown_clarabel_setting(flask_grasp):
    with pytest.raises(gb.InputError, match="Clarabel setting"):
        gb.compile(flask_grasp(), "socp", "clarabel", settings={"no_such_setting": 1})


@pytest.mark.parametrize(
    ("status", "expected"),
    [("Solved", gb.Status.OPTIMAL), ("AlmostSolved", gb.Status.INACCURATE),
     ("PrimalInfeasible", gb.Status.UNBALANCEABLE),
     ("AlmostPrimalInfeasible", gb.Status.INACCURATE),
     ("DualInfeasible", gb.Status.SOLVER_FAILED), ("MaxIterations", gb.Status.SOLVER_FAILED),
     ("NumericalError", gb.Status.SOLVER_FAILED)],
)
def test_clarabel_status_map(status, expected):
    import clarabel

    assert map_clarabel_status(getattr(clarabel.SolverStatus, status)) is expected


@pytest.mark.parametrize(
    ("status", "expected"),
    [("optimal", gb.Status.OPTIMAL), ("optimal_inaccurate", gb.Status.INACCURATE),
     ("infeasible", gb.Status.UNBALANCEABLE), ("infeasible_inaccurate", gb.Status.INACCURATE),
     ("unbounded", gb.Status.SOLVER_FAILED), ("user_limit", gb.Status.SOLVER_FAILED),
     (None, gb.Status.SOLVER_FAILED)],
)
def test_cvxpy_status_map(status, expected):
    assert map_cvxpy_status(status) is expected
