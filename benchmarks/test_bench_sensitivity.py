"""pytest-benchmark pairs: one ``solve`` against one ``sensitivity`` on the flask, per formulation.

Each pair of the group ``flask sensitivity`` times one call per wrench over the trajectory:
``solve`` (validation, backend, verification) and ``sensitivity`` of the solved answer with
respect to every parameter (its Clarabel re-solve, Newton polish and KKT solve). The ratio is
measured side by side, in one loop that interleaves the two calls wrench by wrench, by
:func:`sensitivity_ratio` (``python benchmarks/test_bench_sensitivity.py``, one line per
formulation); the machine's load enters both alike.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np
import pytest

import gripbench as gb

CASES = {  # name -> (formulation, objective, flask contact model, compile options)
    "socp/sum_normal": ("socp", "sum_normal", "elliptical", {}),
    "socp/max_normal": ("socp", "max_normal", "elliptical", {}),
    "socp/norm2": ("socp", "norm2", "elliptical", {}),
    "polar_lp/sum_normal": ("polar_lp", "sum_normal", "linear", {"J": 10, "K": 2}),
    "primal_lp/max_normal": ("primal_lp", "max_normal", "linear", {"J": 10, "K": 2}),
    "qp/norm2": ("qp", "norm2", "linear", {"J": 10, "K": 2}),
}
"""The flask (elliptical soft fingers for the exact SOCP, linear ones for the linearized
programs at J=10, K=2) with every formulation that has sensitivities, default backends."""


def _flask(name: str, n_points: int) -> tuple[Any, np.ndarray]:
    formulation, objective, kind, options = CASES[name]
    flask = gb.scenarios.whirling_flask(kind)
    problem = gb.compile(flask.grasp, formulation, objective=objective, **options)
    return problem, flask.trajectory(n_points)[1]


def sensitivity_ratio(name: str = "socp/sum_normal", n_points: int = 60, rounds: int = 3
                      ) -> dict[str, float]:
    """Median seconds of one solve and of one sensitivity, interleaved, and their ratio."""
    problem, wrenches = _flask(name, n_points)
    problem.sensitivity(wrenches[0])  # the per-problem force-closure check, once
    solve_s, sens_s = [], []
    clock = time.perf_counter
    for _ in range(rounds):
        for w in wrenches:
            t0 = clock()
            sol = problem.solve(w)
            t1 = clock()
            problem.sensitivity(w, solution=sol)
            t2 = clock()
            solve_s.append(t1 - t0)
            sens_s.append(t2 - t1)
    solve, sens = float(np.median(solve_s)), float(np.median(sens_s))
    return {"solve_s": solve, "sensitivity_s": sens, "ratio": sens / solve}


@pytest.fixture(scope="module", params=list(CASES))
def flask_problem(request, bench_full):
    problem, wrenches = _flask(request.param, 60 if bench_full else 4)
    problem.sensitivity(wrenches[0])
    return problem, wrenches


@pytest.mark.benchmark(group="flask sensitivity")
def test_solve_flask(benchmark, flask_problem):
    problem, wrenches = flask_problem
    sols = benchmark(lambda: [problem.solve(w) for w in wrenches])
    assert all(s.found for s in sols)


@pytest.mark.benchmark(group="flask sensitivity")
def test_sensitivity_flask(benchmark, flask_problem):
    problem, wrenches = flask_problem
    sols = [problem.solve(w) for w in wrenches]
    out = benchmark(lambda: [problem.sensitivity(w, solution=s) for w, s in zip(wrenches, sols)])
    assert all(s.found for s in out)


if __name__ == "__main__":
    for case in sys.argv[1:] or list(CASES):
        r = sensitivity_ratio(case)
        print(f"{case:22s} solve {r['solve_s'] * 1e3:7.3f} ms  sensitivity "
              f"{r['sensitivity_s'] * 1e3:7.3f} ms  ratio {r['ratio']:5.2f}")
