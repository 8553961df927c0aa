"""pytest-benchmark suite: qp / osqp (a kept, warm-started OSQP model) beside qp / qpsolvers.

Besides the common build/solve pair, the flask (elliptical, J = 16, K = 4) is solved by both
QP backends with OSQP at OSQP's own accuracy (eps 1e-3, polishing on; an answer that is not
polished or fails the verification is repaired on OSQP's active-set guess or else solved
again tighter, so every answer is verified),
single (``solve`` per wrench) and batch (``solve_many``), in one group per mode and
trajectory so that pytest-benchmark prints them side by side. Two trajectories: the
300-point one (10 ms steps) and a 3000-point one (1 ms steps; in full mode 300 wrenches of
each, in ten runs of 30 consecutive ones spread over the period); the kept model's warm
start is worth more the closer consecutive wrenches are.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

import gripbench as gb
from _bench_cases import full_mode, suite
from gripbench.programs.qp.osqp_backend import accuracy_settings
from gripbench.scenarios import whirling_flask
from gripbench.studies.kept_osqp import trajectory_runs

test_build, test_solve = suite("qp", "osqp")

STEPS = {"10ms": 300, "1ms": 3000}
"""Trajectory resolution (points over the flask's period of 3 s) by time step."""


@pytest.fixture(scope="module", params=sorted(STEPS))
def flask_wrenches(request):
    flask = whirling_flask("elliptical")
    _, wrenches = flask.trajectory(STEPS[request.param])
    rows = trajectory_runs(len(wrenches), 300 if full_mode(request.config) else 3, 10)
    return request.param, flask.grasp, wrenches[rows]


PAIRS = [(b, mode) for mode in ("single", "batch") for b in ("qpsolvers", "osqp")]


@pytest.mark.parametrize(("backend", "mode"), PAIRS, ids=[f"qp/{b}/{m}" for b, m in PAIRS])
def test_qp_flask_elliptical_j16_k4(
    flask_wrenches, backend: str, mode: str, run_bench: Callable, benchmark: Any
) -> None:
    step, grasp, wrenches = flask_wrenches
    benchmark.group = f"qp/osqp flask-elliptical J16 K4 {step} steps {mode}"
    if backend == "qpsolvers":
        options: dict[str, Any] = {"solver": "osqp", "solver_options": accuracy_settings()}
    else:
        options = {"settings": accuracy_settings()}
    problem = gb.compile(grasp, "qp", backend, J=16, K=4, **options)
    if mode == "single":
        sols = run_bench(lambda: [problem.solve(w) for w in wrenches])
    else:
        sols = run_bench(problem.solve_many, wrenches)
    assert all(s.found for s in sols), [s.message for s in sols if not s.found][:1]
