"""pytest-benchmark suite: socp / batch (vectorized interior point), flask and random grasps."""

from _bench_cases import suite

test_build_socp_batch, test_solve_socp_batch = suite("socp", "batch")
