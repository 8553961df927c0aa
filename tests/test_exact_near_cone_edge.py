"""Exact optima of wrenches at the edge of the balanceable set are never above the inscribed LP's.

The kit's ``unbalanceable-square`` (frictionless, so its inscribed LP is its exact problem)
with wrenches 1 and 3 moved ``1e-9`` out of the plane it balances, along every signed
out-of-plane axis. Verified exact forces of ``3e8`` (an exact "optimum" 2e8 times the LP's)
came back as found for the ``-T_x`` direction on every exact backend: the relaxed decision
only ran on unverified answers.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb

EXACT = [("clarabel", {}), ("cvxpy", {}), ("batch", {}), ("batch", {"engine": "numpy"})]


def _edge_wrenches() -> tuple[gb.Grasp, np.ndarray]:
    from gripbench.testing import case

    ref = case("unbalanceable-square")
    out = []
    for j in (1, 3):
        for k in (2, 3, 4):  # F_z, T_x, T_y: out of the plane, both signs
            for sign in (1.0, -1.0):
                w = np.array(ref.wrenches[j], dtype=float)
                w[k] += sign * 1e-9
                out.append(w)
    return ref.grasp, np.array(out)


def _lp_reference(grasp: gb.Grasp, wrenches: np.ndarray, objective: str) -> list[float]:
    """Return the inscribed LP's optimum or (norm2) the norm of its sum_normal forces."""
    lp_objective = "sum_normal" if objective == "norm2" else objective
    sols = gb.compile(grasp, "primal_lp", J=4, objective=lp_objective).solve_many(wrenches)
    assert all(s.found for s in sols), [s.message for s in sols if not s.found]
    if objective == "norm2":  # the LP's forces are in the exact cones, balanced as verified
        return [float(np.sum(s.forces**2)) for s in sols]
    return [s.objective for s in sols]


CONFIGS = [(b, o, obj) for b, o in EXACT
           for obj in (("sum_normal",) if b == "batch" else ("sum_normal", "max_normal", "norm2"))]


@pytest.mark.parametrize(("backend", "options", "objective"), CONFIGS,
                         ids=[f"{b}{'-numpy' if o else ''}-{obj}" for b, o, obj in CONFIGS])
def test_exact_optima_at_the_edge_are_never_above_the_inscribed_lps(backend, options,
                                                                   objective):
    grasp, wrenches = _edge_wrenches()
    lp = _lp_reference(grasp, wrenches, objective)
    problem = gb.compile(grasp, "socp", backend, objective=objective, **options)
    for mode, sols in (("solve", [problem.solve(w) for w in wrenches]),
                       ("solve_many", problem.solve_many(wrenches))):
        for i, (sol, bound) in enumerate(zip(sols, lp)):
            assert sol.found or sol.status is gb.Status.UNBALANCEABLE, (mode, i, sol.message)
            if sol.found:
                assert sol.objective <= bound * (1 + 1e-5), (mode, i, sol.objective, bound)


def test_forces_near_the_edge_are_settled_by_the_relaxed_problem_and_say_so():
    grasp, wrenches = _edge_wrenches()
    w = wrenches[3]  # wrench 1, T_x - 1e-9: verified forces of 3e8 before
    sol = gb.compile(grasp, "socp", "clarabel").solve(w)
    assert sol.found and sol.total_normal_force == pytest.approx(1.5, rel=1e-6)
    assert sol.extras.get("within_tolerance") and sol.extras["exact_objective"] > 1e6
    assert "near the edge" in sol.message


def test_ordinary_verified_forces_skip_the_relaxed_problem(flask_grasp):
    grasp = flask_grasp("elliptical")
    problem = gb.compile(grasp, "socp", "clarabel")
    sol = problem.solve(np.array([0.1, 0.0, -0.98, 0.0, -0.65, 0.0]))
    assert sol.found and "within_tolerance" not in sol.extras
    assert problem._within is None  # never built: ordinary forces are not near the edge


@pytest.mark.parametrize("distance", [1e6, 1e8])
@pytest.mark.parametrize(("backend", "options"), EXACT,
                         ids=["clarabel", "cvxpy", "batch", "batch-numpy"])
def test_edge_wrenches_far_from_the_origin_are_never_above_the_lps(backend, options,
                                                                  distance):
    # the two fixes together: the square moved far away, its edge wrenches moved with it
    grasp, wrenches = _edge_wrenches()
    lp = _lp_reference(grasp, wrenches, "sum_normal")  # at the origin
    t = np.array([1.0, -0.3, 0.7]) * distance
    far = grasp.moved(np.eye(3), t)
    moved = np.array([np.r_[w[:3], w[3:] + np.cross(t, w[:3])] for w in wrenches])
    problem = gb.compile(far, "socp", backend, **options)
    one = [problem.solve(w) for w in moved]
    for i, (a, b, bound) in enumerate(zip(one, problem.solve_many(moved), lp)):
        assert a.status is b.status, (i, a.message, b.message)
        assert a.found or a.status is gb.Status.UNBALANCEABLE, (i, a.message)
        if a.found:
            assert a.objective <= bound * (1 + 1e-5), (i, a.objective, bound)
            assert b.objective == pytest.approx(a.objective, rel=1e-7)
