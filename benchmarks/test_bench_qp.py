"""pytest-benchmark suite: qp / qpsolvers (OSQP) on the flask and random grasps."""

from _bench_cases import suite

test_build, test_solve = suite("qp", "qpsolvers", solver="osqp")
