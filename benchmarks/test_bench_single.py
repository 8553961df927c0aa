"""pytest-benchmark pair: one ``solve`` call, polar_lp/fast against socp/clarabel (flask).

The flask at J = 10, K = 1 (the paper's setting), both soft-finger models: each benchmark
times one ``solve`` per wrench over the trajectory, validation, verification and the
Solution included, so that the two rows of a group ``flask <model> J=10 K=1 single solve``
compare like with like (their ratio is the single-wrench speed-up of the linearized DFD
over the exact SOCP). pytest-benchmark times the two rows one after the other;
:func:`single_ratios` (``test_flask_j10_single_side_by_side``, and ``python
benchmarks/test_bench_single.py`` at full size) times them together with gripbench's one
timing method (:func:`_reference.side_by_side`) and gives the ratio.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from _reference import side_by_side

PATHS = [("polar_lp", "fast"), ("socp", "clarabel")]
MODELS = ("linear", "elliptical")
SINGLE = (
    ("polar_lp/fast", "single", "polar_lp/fast", {}),
    ("socp/clarabel", "single", "socp/clarabel", {}),
)
"""The single-solve pair, in the path format of :func:`_reference.side_by_side`."""


def flask_case(model: str, n_points: int) -> tuple[gb.Grasp, np.ndarray]:
    """Return the flask grasp of ``model`` and ``n_points`` wrenches of its trajectory."""
    flask = gb.scenarios.whirling_flask(model)
    _, wrenches = flask.trajectory(n_points)
    return flask.grasp, wrenches


def single_ratios(n_points: int = 300, rounds: int = 5, warmup: int = 20) -> pd.DataFrame:
    """Side-by-side single-solve medians of :data:`SINGLE` on the flask, per soft-finger model.

    Returns the rows of :func:`_reference.side_by_side` with a ``model`` column;
    ``exact_over_path`` of the ``polar_lp/fast`` row is Clarabel's median over its own.
    """
    tables = []
    for model in MODELS:
        grasp, wrenches = flask_case(model, n_points)
        table = side_by_side(grasp, wrenches, SINGLE, J=10, K=1, rounds=rounds,
                             warmup=warmup)
        tables.append(table.assign(model=model))
    return pd.concat(tables, ignore_index=True)


@pytest.fixture(scope="module", params=MODELS)
def flask_trajectory(request, bench_full):
    return (request.param, *flask_case(request.param, 300 if bench_full else 4))


@pytest.mark.parametrize(
    "formulation, backend", PATHS, ids=[f"{f}-{b}-single" for f, b in PATHS]
)
def test_flask_j10_single_solve(flask_trajectory, run_bench, benchmark, formulation, backend):
    model, grasp, wrenches = flask_trajectory
    benchmark.group = f"flask {model} J=10 K=1 single solve"
    problem = gb.compile(grasp, formulation, backend, J=10, K=1)
    solutions = run_bench(lambda: [problem.solve(w) for w in wrenches])
    assert all(s.found for s in solutions)
    exact = gb.compile(grasp, "socp", "clarabel").solve_many(wrenches)
    lp = np.array([s.total_normal_force for s in solutions])
    ref = np.array([s.total_normal_force for s in exact])
    assert np.all(lp >= ref * (1 - 1e-7))  # the linearized optimum is never below the exact


@pytest.mark.slow
def test_flask_j10_single_side_by_side(flask_trajectory, bench_full, benchmark):
    model, grasp, wrenches = flask_trajectory
    benchmark.group = f"reference flask {model} J=10 K=1 single solve"
    table = benchmark.pedantic(
        side_by_side, args=(grasp, wrenches, SINGLE),
        kwargs={"J": 10, "K": 1, "rounds": 5 if bench_full else 1,
                "warmup": 20 if bench_full else 0},
        rounds=1, iterations=1, warmup_rounds=0)
    benchmark.extra_info["side_by_side"] = table.to_dict("records")
    assert list(table.path) == [p[0] for p in SINGLE] and set(table["mode"]) == {"single"}
    assert table.all_found.all() and (table.median_us > 0).all()
    fast = table.set_index("path").loc["polar_lp/fast"]
    assert fast.exact_over_path == pytest.approx(
        table.median_us.iloc[1] / table.median_us.iloc[0])


if __name__ == "__main__":
    pd.set_option("display.width", 160)
    print("flask J = 10, K = 1, 300 wrenches, one solve per wrench (single against single):")
    print(single_ratios().to_string())
