"""pytest-benchmark pair: one ``solve`` against one ``sensitivity`` on the flask (socp/clarabel).

Each row of the group ``flask sensitivity`` times one call per wrench over the trajectory:
``solve`` (validation, backend, verification) and ``sensitivity`` of the solved answer with
respect to every parameter (its Clarabel re-solve, Newton polish and KKT solve). The ratio is
printed side by side, in one loop, by :func:`sensitivity_ratio` (``python
benchmarks/test_bench_sensitivity.py``); the machine's load enters both alike.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import gripbench as gb


def _flask(n_points: int) -> tuple[gb.Grasp, np.ndarray]:
    flask = gb.scenarios.whirling_flask("elliptical")
    return flask.grasp, flask.trajectory(n_points)[1]


def sensitivity_ratio(n_points: int = 60, rounds: int = 3) -> dict[str, float]:
    """Median seconds of one solve and of one sensitivity, interleaved, and their ratio."""
    grasp, wrenches = _flask(n_points)
    problem = gb.compile(grasp, "socp")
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


@pytest.fixture(scope="module")
def flask_problem(bench_full):
    grasp, wrenches = _flask(60 if bench_full else 4)
    problem = gb.compile(grasp, "socp")
    problem.sensitivity(wrenches[0])
    return problem, wrenches


@pytest.mark.benchmark(group="flask sensitivity")
def test_solve_socp_clarabel_flask(benchmark, flask_problem):
    problem, wrenches = flask_problem
    sols = benchmark(lambda: [problem.solve(w) for w in wrenches])
    assert all(s.found for s in sols)


@pytest.mark.benchmark(group="flask sensitivity")
def test_sensitivity_socp_clarabel_flask(benchmark, flask_problem):
    problem, wrenches = flask_problem
    sols = [problem.solve(w) for w in wrenches]
    out = benchmark(lambda: [problem.sensitivity(w, solution=s) for w, s in zip(wrenches, sols)])
    assert all(s.found for s in out)


if __name__ == "__main__":
    print(sensitivity_ratio())
