"""Fixtures of the pytest-benchmark suites (cases and modes: see :mod:`_bench_cases`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from _bench_cases import CASES, BenchCase, full_mode, make_case


@pytest.fixture(scope="session")
def bench_full(request: pytest.FixtureRequest) -> bool:
    """True in full mode."""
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
