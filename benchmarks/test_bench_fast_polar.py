"""pytest-benchmark suite: polar_lp / fast (facet table or warm dual simplex).

Besides the shared cases (:mod:`_bench_cases`, J = 8, K = 2), the paper's own setting: the
flask at J = 10, K = 1 over a 300-wrench trajectory, with ``solve_many`` and with one
``solve`` per wrench (compare with ``gripbench speed`` for the side-by-side ratio).
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from _bench_cases import J, K, suite

FORMULATION, BACKEND = "polar_lp", "fast"
OPTIONS = {"J": J, "K": K}
_, test_solve_polar_lp_fast = suite(FORMULATION, BACKEND)


def test_build_polar_lp_fast(case, run_bench, benchmark):
    benchmark.group = f"build {case.name}"
    problem = run_bench(gb.compile, case.grasp, FORMULATION, BACKEND, **OPTIONS)
    assert problem.build_time > 0 and problem.route in ("facets", "active_set")


@pytest.fixture(scope="module")
def flask_j10():
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(300)
    primal = gb.compile(flask.grasp, "primal_lp", J=10, K=1).solve_many(wrenches)
    return flask.grasp, wrenches, np.array([s.total_normal_force for s in primal])


def _check_flask(solutions, reference):
    assert all(s.found for s in solutions)
    values = np.array([s.total_normal_force for s in solutions])
    np.testing.assert_allclose(values, reference, rtol=1e-9)


@pytest.mark.parametrize("method", ["auto", "facets", "active_set"])
def test_polar_lp_fast_flask_j10_solve_many(flask_j10, run_fresh, benchmark, method):
    benchmark.group = "flask J=10 K=1, 300 wrenches"
    grasp, wrenches, reference = flask_j10
    solutions = run_fresh(
        lambda: gb.compile(grasp, FORMULATION, BACKEND, J=10, K=1, method=method),
        lambda problem: problem.solve_many(wrenches),
    )
    _check_flask(solutions, reference)


def test_polar_lp_fast_flask_j10_solve_one_by_one(flask_j10, run_fresh, benchmark):
    benchmark.group = "flask J=10 K=1, 300 wrenches"
    grasp, wrenches, reference = flask_j10
    solutions = run_fresh(
        lambda: gb.compile(grasp, FORMULATION, BACKEND, J=10, K=1),
        lambda problem: [problem.solve(w) for w in wrenches],
    )
    _check_flask(solutions, reference)
