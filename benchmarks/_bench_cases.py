"""Benchmark cases of the pytest-benchmark suites: the flask and random grasps of 3, 10, 50.

Each suite file benchmarks one formulation/backend on every case of :data:`CASES`
(``case`` fixture): compiling the grasp once (``build``), and solving all of the case's
wrenches with ``solve_many`` (``solve``).

Two modes:

* full, with ``--benchmark-only`` (``make bench``) or ``GRIPBENCH_BENCH_FULL=1``: 300 flask
  wrenches and 20 per random grasp, and pytest-benchmark's own calibration and rounds;
* short, otherwise (``make test``, CI): 4 wrenches per case and one round, so that the
  suites run in seconds and never rot. The correctness asserts run in both modes.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

import gripbench as gb
from gripbench.scenarios import random_grasp, random_wrenches, whirling_flask

J, K = 8, 2
"""Resolution of the linearized formulations in every suite."""

CASES = ("flask-linear", "flask-elliptical", "random-3", "random-10", "random-50")
"""Benchmark cases: the flask (both soft-finger models) and soft-elliptical random grasps."""


@dataclass(frozen=True, eq=False)
class BenchCase:
    """A grasp and its wrenches."""

    name: str
    grasp: gb.Grasp
    wrenches: np.ndarray


def full_mode(config: pytest.Config) -> bool:
    """Whether the suites run in full (``--benchmark-only`` or GRIPBENCH_BENCH_FULL=1)."""
    if os.environ.get("GRIPBENCH_BENCH_FULL", "") not in ("", "0"):
        return True
    return bool(config.getoption("benchmark_only", default=False))


def make_case(name: str, full: bool) -> BenchCase:
    """Build one of :data:`CASES` (seeded)."""
    if name.startswith("flask-"):
        flask = whirling_flask(name.removeprefix("flask-"))
        _, wrenches = flask.trajectory(300 if full else 4)
        return BenchCase(name, flask.grasp, wrenches)
    m = int(name.removeprefix("random-"))
    rng = np.random.default_rng(1000 + m)
    grasp = random_grasp(m, rng, model="elliptical")
    wrenches, _ = random_wrenches(20 if full else 4, rng)
    return BenchCase(name, grasp, wrenches)


def check_solutions(case: BenchCase, solutions: list[gb.Solution]) -> None:
    """Every wrench of a force-closure grasp is balanced and verified."""
    assert len(solutions) == len(case.wrenches)
    bad = [s for s in solutions if not s.found]
    assert not bad, f"{case.name}: {len(bad)} not found, first: {bad[0]!r}"


def suite(formulation: str, backend: str, **options: Any) -> tuple[Callable, Callable]:
    """Make the two benchmarks of a formulation/backend file: ``test_build`` and ``test_solve``.

    ``test_build`` times ``gb.compile`` on each case; ``test_solve`` times ``solve_many`` on
    the case's wrenches, on a freshly compiled problem every round (the backends keep state
    between solves: warm-started HiGHS and OSQP models, the fast backend's basis pool), and
    checks every solution. ``options`` go to ``gb.compile`` (J and K default to this
    module's). A file assigns them to names that carry the formulation and the backend
    (``test_solve_socp_clarabel``), so that every benchmark's name says what it measures.
    """
    options = {"J": J, "K": K} | options

    def test_build(case: BenchCase, run_bench: Callable, benchmark: Any) -> None:
        benchmark.group = f"build {case.name}"
        problem = run_bench(gb.compile, case.grasp, formulation, backend, **options)
        assert problem.build_time > 0

    def test_solve(case: BenchCase, run_fresh: Callable, benchmark: Any) -> None:
        benchmark.group = f"solve {case.name}"
        solutions = run_fresh(
            lambda: gb.compile(case.grasp, formulation, backend, **options),
            lambda problem: problem.solve_many(case.wrenches),
        )
        check_solutions(case, solutions)

    return test_build, test_solve
