"""Answers do not depend on the force unit: from 1e-300 to 1e300, and beyond float64.

Every formulation's optimum is homogeneous of degree one in the wrench: for ``alpha * w``
gripbench must return ``alpha * s(w)``, found, at every magnitude, and the zero wrench is
balanced by zero forces. The reference is the same solve at ``alpha = 1`` (a property, not
a stored number), and forces that come back found are re-checked by ``verify_forces``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gripbench as gb

METHODS = [("polar_lp", "highs"), ("polar_lp", "fast"), ("primal_lp", "highs"),
           ("socp", "clarabel"), ("socp", "cvxpy"), ("socp", "batch"), ("qp", "qpsolvers")]
WRENCHES = np.array([[0.1, 0.0, -0.98, 0.0, -0.65, 0.0],
                     [0.3, -0.2, -1.0, 4.0, 2.0, -1.5],
                     [-0.5, 0.4, 0.2, -3.0, 10.0, 0.7]])


@pytest.fixture(scope="module")
def problems(flask_grasp):
    grasp = flask_grasp(gb.SoftFinger(0.5, 0.3))
    return {m: gb.compile(grasp, *m, J=8) for m in METHODS}


@pytest.fixture(scope="module")
def unit_optima(problems):
    out = {}
    for m, prob in problems.items():
        sols = [prob.solve(w) for w in WRENCHES]
        assert all(s.found for s in sols), m
        out[m] = np.array([s.total_normal_force for s in sols])
    return out


def _check_scaled(prob, method, idx, alpha, unit_optima):
    sol = prob.solve(alpha * WRENCHES[idx])
    assert sol.found, (method, alpha, sol.status, sol.message)
    expected = alpha * unit_optima[method][idx]
    assert sol.total_normal_force == pytest.approx(expected, rel=1e-6), (method, alpha)
    np.testing.assert_allclose(sol.forces[:, 0].sum(), sol.total_normal_force, rtol=1e-9)
    check = gb.verify_forces(prob.grasp, alpha * WRENCHES[idx], sol.forces)
    assert check.ok, (method, alpha, check.reasons)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(exponent=st.floats(-15, 15), idx=st.integers(0, len(WRENCHES) - 1),
       method=st.sampled_from(METHODS))
def test_optimum_is_homogeneous_in_the_wrench(problems, unit_optima, exponent, idx, method):
    _check_scaled(problems[method], method, idx, 10.0**exponent, unit_optima)


@pytest.mark.parametrize("alpha", [1e-300, 1e-200, 1e-16, 1e-9, 1e-5, 1e9, 1e200, 1e300])
@pytest.mark.parametrize("method", METHODS)
def test_extreme_magnitudes(problems, unit_optima, method, alpha):
    _check_scaled(problems[method], method, 0, alpha, unit_optima)


@pytest.mark.parametrize("method", METHODS)
def test_zero_wrench_is_balanced_by_zero_forces(problems, method):
    for sol in (problems[method].solve(np.zeros(6)), problems[method].solve_many(
            np.zeros((2, 6)))[1]):
        assert sol.found, (method, sol.status, sol.message)
        assert sol.total_normal_force == 0.0
        np.testing.assert_array_equal(sol.forces, 0.0)


def test_solve_many_scales_each_row(problems, unit_optima):
    alphas = np.array([1e-12, 1.0, 1e12])
    for method, prob in problems.items():
        sols = prob.solve_many(alphas[:, None] * WRENCHES[:1])
        assert all(s.found for s in sols), method
        got = np.array([s.total_normal_force for s in sols])
        np.testing.assert_allclose(got, alphas * unit_optima[method][0], rtol=1e-6)


@pytest.mark.parametrize("alpha", [1e-300, 1e300])
def test_verify_forces_neither_overflows_nor_underflows(problems, alpha):
    prob = problems[("primal_lp", "highs")]
    sol = prob.solve(WRENCHES[1])
    check = gb.verify_forces(prob.grasp, alpha * WRENCHES[1], alpha * sol.forces)
    assert check.ok, check.reasons
    assert check.total_normal_force == pytest.approx(alpha * sol.total_normal_force, rel=1e-12)
    wrong = alpha * sol.forces * 0.5  # half the forces: never balanced at any magnitude
    assert not gb.verify_forces(prob.grasp, alpha * WRENCHES[1], wrong).ok


@pytest.mark.parametrize("method", METHODS)
def test_forces_beyond_float64_in_the_callers_units_are_not_found(problems, method):
    """A wrench near 1e308 (forces overflow) or 5e-324 (they round away): not found, why."""
    prob = problems[method]
    cases = [(1e308 / np.abs(WRENCHES[0]).max(), "overflow"), (5e-324, "underflow")]
    for alpha, word in cases:
        w = alpha * WRENCHES[0] if word == "overflow" else np.array([0, 0, -5e-324, 0, 0, 0])
        for sol in (prob.solve(w), prob.solve_many(np.vstack([w, WRENCHES[0]]))[0]):
            assert not sol.found, (method, word, sol.total_normal_force)
            assert sol.status is gb.Status.VERIFICATION_FAILED and word in sol.message
            assert sol.forces is None and "rejected_forces" in sol.extras
    tiny = np.array([0, 0, -1e-310, 0, 0, 0])  # subnormal, but still to the tolerance
    sol = prob.solve(tiny)
    assert sol.found and gb.verify_forces(prob.grasp, tiny, sol.forces).ok


def test_a_tiny_friction_coefficient_overflows_the_forces_not_the_verdict(flask_grasp):
    prob = gb.compile(flask_grasp(gb.SoftFinger(1e-6, 0.4)), "socp", "batch")
    w = np.array([0.0, 0.0, -1e305, 0.0, 0.0, 0.0])
    sols = [prob.solve(w), *prob.solve_many(np.vstack([w, w / 1e305]))]
    assert [s.found for s in sols] == [False, False, True]
    assert all("overflow" in s.message for s in sols[:2])
