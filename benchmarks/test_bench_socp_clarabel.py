"""pytest-benchmark suite: socp / clarabel on the flask and random grasps."""

from __future__ import annotations

import gripbench as gb
from _bench_cases import J, K, check_solutions

FORMULATION, BACKEND = "socp", "clarabel"
OPTIONS = {"J": J, "K": K}

def test_build(case, run_bench, benchmark):
    benchmark.group = f"build {case.name}"
    problem = run_bench(gb.compile, case.grasp, FORMULATION, BACKEND, **OPTIONS)
    assert problem.build_time > 0

def test_solve(case, run_bench, benchmark):
    benchmark.group = f"solve {case.name}"
    problem = gb.compile(case.grasp, FORMULATION, BACKEND, **OPTIONS)
    solutions = run_bench(problem.solve_many, case.wrenches)
    check_solutions(case, solutions)
