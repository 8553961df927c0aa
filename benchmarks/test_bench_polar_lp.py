"""pytest-benchmark suite: polar_lp / highs on the flask and random grasps."""

from _bench_cases import suite

test_build_polar_lp_highs, test_solve_polar_lp_highs = suite("polar_lp", "highs")
