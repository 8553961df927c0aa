"""pytest-benchmark suite: socp / clarabel on the flask and random grasps."""

from _bench_cases import suite

test_build_socp_clarabel, test_solve_socp_clarabel = suite("socp", "clarabel")
