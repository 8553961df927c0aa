"""pytest-benchmark pair: one ``solve`` call, polar_lp/fast against socp/clarabel (flask).

The flask at J = 10, K = 1 (the paper's setting): each benchmark times one ``solve`` per
wrench over the trajectory, validation, verification and the Solution included, so that
the two rows of the group ``flask J=10 K=1 single solve`` compare like with like (their
ratio is the single-wrench speed-up of the linearized DFD over the exact SOCP).
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb

PATHS = [("polar_lp", "fast"), ("socp", "clarabel")]


@pytest.fixture(scope="module")
def flask_trajectory(bench_full):
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(300 if bench_full else 4)
    return flask.grasp, wrenches


@pytest.mark.parametrize(
    "formulation, backend", PATHS, ids=[f"{f}-{b}-single" for f, b in PATHS]
)
def test_flask_j10_single_solve(flask_trajectory, run_bench, benchmark, formulation, backend):
    benchmark.group = "flask J=10 K=1 single solve"
    grasp, wrenches = flask_trajectory
    problem = gb.compile(grasp, formulation, backend, J=10, K=1)
    solutions = run_bench(lambda: [problem.solve(w) for w in wrenches])
    assert all(s.found for s in solutions)
    exact = gb.compile(grasp, "socp", "clarabel").solve_many(wrenches)
    lp = np.array([s.total_normal_force for s in solutions])
    ref = np.array([s.total_normal_force for s in exact])
    assert np.all(lp >= ref * (1 - 1e-7))  # the linearized optimum is never below the exact
