"""pytest-benchmark suite: qp / osqp (a kept, warm-started OSQP model) beside qp / qpsolvers.

Besides the common build/solve pair, the flask (elliptical, J = 16, K = 4) is solved by both
QP backends with OSQP, single (``solve`` per wrench) and batch (``solve_many``), in one group
per mode so that pytest-benchmark prints them side by side.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

import gripbench as gb
from _bench_cases import full_mode, suite
from gripbench.scenarios import whirling_flask

test_build, test_solve = suite("qp", "osqp")


@pytest.fixture(scope="module")
def flask_wrenches(request):
    flask = whirling_flask("elliptical")
    _, wrenches = flask.trajectory(100 if full_mode(request.config) else 3)
    return flask.grasp, wrenches


PAIRS = [(b, mode) for mode in ("single", "batch") for b in ("qpsolvers", "osqp")]


@pytest.mark.parametrize(("backend", "mode"), PAIRS, ids=[f"qp/{b}/{m}" for b, m in PAIRS])
def test_qp_flask_elliptical_j16_k4(
    flask_wrenches, backend: str, mode: str, run_bench: Callable, benchmark: Any
) -> None:
    grasp, wrenches = flask_wrenches
    benchmark.group = f"qp/osqp flask-elliptical J16 K4 {mode}"
    options = {"solver": "osqp"} if backend == "qpsolvers" else {}
    problem = gb.compile(grasp, "qp", backend, J=16, K=4, **options)
    if mode == "single":
        sols = run_bench(lambda: [problem.solve(w) for w in wrenches])
    else:
        sols = run_bench(problem.solve_many, wrenches)
    assert all(s.found for s in sols), [s.message for s in sols if not s.found][:1]
