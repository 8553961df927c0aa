"""Fixtures of the pytest-benchmark suites (cases and modes: see :mod:`_bench_cases`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from _bench_cases import CASES, BenchCase, full_mode, make_case

FULL_ROUNDS = 10
"""Rounds of a fresh-setup benchmark in full mode (each compiles its problem anew)."""


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config: pytest.Config) -> None:
    """In short mode (``make test``, plain ``pytest``) run each benchmark body once as a test.

    ``--benchmark-disable``: the bodies and their assertions run, no timing table is printed
    (a one-round table measures nothing). Before pytest-benchmark reads its options.
    """
    if not full_mode(config) and hasattr(config.option, "benchmark_disable"):
        config.option.benchmark_disable = True


@pytest.fixture(scope="session")
def bench_full(request: pytest.FixtureRequest) -> bool:
    """Tell whether the benchmarks run in full mode."""
    return full_mode(request.config)


@pytest.fixture(scope="session", params=CASES)
def case(request: pytest.FixtureRequest, bench_full: bool) -> BenchCase:
    """Each benchmark case in turn."""
    return make_case(request.param, bench_full)


@pytest.fixture
def run_bench(benchmark: Any, bench_full: bool) -> Callable[..., Any]:
    """``run_bench(fn, *args, **kwargs)``: benchmark ``fn``; one round in short mode."""

    def run(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        if bench_full:
            return benchmark(fn, *args, **kwargs)
        return benchmark.pedantic(fn, args=args, kwargs=kwargs, rounds=1, iterations=1,
                                  warmup_rounds=0)

    return run


@pytest.fixture
def run_fresh(benchmark: Any, bench_full: bool) -> Callable[..., Any]:
    """``run_fresh(setup, fn)``: benchmark ``fn(setup())`` with a fresh ``setup()`` per round.

    For stateful objects (compiled problems warm-start from their previous solve): only
    ``fn`` is timed, and every round starts from a new object. One round in short mode.
    """

    def run(setup: Callable[[], Any], fn: Callable[[Any], Any]) -> Any:
        return benchmark.pedantic(fn, setup=lambda: ((setup(),), {}),
                                  rounds=FULL_ROUNDS if bench_full else 1, iterations=1,
                                  warmup_rounds=0)

    return run
