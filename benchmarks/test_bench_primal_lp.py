"""pytest-benchmark suite: primal_lp / highs on the flask and random grasps."""

from _bench_cases import suite

test_build_primal_lp_highs, test_solve_primal_lp_highs = suite("primal_lp", "highs")
