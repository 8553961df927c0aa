"""pytest-benchmark suite: socp / cvxpy on the flask and random grasps."""

from _bench_cases import suite

test_build, test_solve = suite("socp", "cvxpy")
