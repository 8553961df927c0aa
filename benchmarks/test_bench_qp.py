"""pytest-benchmark suite: qp / qpsolvers (OSQP) on the flask and random grasps."""

from _bench_cases import suite

test_build_qp_qpsolvers, test_solve_qp_qpsolvers = suite("qp", "qpsolvers", solver="osqp")
