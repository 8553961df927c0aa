"""pytest-benchmark suite: socp / clarabel on the flask and random grasps."""

from _bench_cases import suite

test_build, test_solve = suite("socp", "clarabel")
