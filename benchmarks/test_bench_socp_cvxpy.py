"""pytest-benchmark suite: socp / cvxpy on the flask and random grasps."""

from _bench_cases import suite

test_build_socp_cvxpy, test_solve_socp_cvxpy = suite("socp", "cvxpy")
