"""pytest-benchmark suite: primal_lp / highs on the flask and random grasps."""

from _bench_cases import suite

test_build, test_solve = suite("primal_lp", "highs")
