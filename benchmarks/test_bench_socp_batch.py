"""pytest-benchmark suite: socp / batch (vectorized interior point), flask and random grasps."""

from _bench_cases import suite

test_build, test_solve = suite("socp", "batch")
