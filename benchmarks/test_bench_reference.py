"""Side-by-side reference runs (:mod:`_reference`): the suites' paths timed together.

Each benchmark here runs one reference comparison with gripbench's one timing method
(:func:`gripbench.harness.timing.measure`) and stores its per-path medians and
like-for-like ratios in the benchmark's ``extra_info`` (``make bench`` saves them in the
JSON); pytest-benchmark's own time of it is the whole comparison's. Short mode (``make
test``): one round on 4 wrenches per case. The asserts check what the ratios rest on:
every path solved every wrench, and paths of one family agree on the optima.
"""

from __future__ import annotations

import pytest

import gripbench as gb
from _bench_cases import J, K
from _reference import FLASK_J10, SUITES, side_by_side


def _check(table, paths):
    assert list(zip(table.path, table["mode"])) == [(p[0], p[1]) for p in paths]
    assert table.all_found.all()
    same = table[~table.path.str.startswith("qp")]
    assert (same.max_rel_diff <= 1e-6).all(), same
    assert (table.median_us > 0).all() and table.exact_over_path.notna().all()


@pytest.mark.slow
def test_reference_suites_side_by_side(case, bench_full, benchmark):
    benchmark.group = f"reference {case.name}"
    table = benchmark.pedantic(
        side_by_side, args=(case.grasp, case.wrenches, SUITES),
        kwargs={"J": J, "K": K, "rounds": 3 if bench_full else 1,
                "warmup": 5 if bench_full else 0},
        rounds=1, iterations=1, warmup_rounds=0)
    benchmark.extra_info["side_by_side"] = table.to_dict("records")
    _check(table, SUITES)


@pytest.fixture(scope="module")
def flask_j10_trajectory(bench_full):
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(300 if bench_full else 4)
    return flask.grasp, wrenches


@pytest.mark.slow
def test_reference_flask_j10_routes_side_by_side(flask_j10_trajectory, bench_full,
                                                 benchmark):
    benchmark.group = "reference flask J=10 K=1"
    grasp, wrenches = flask_j10_trajectory
    table = benchmark.pedantic(
        side_by_side, args=(grasp, wrenches, FLASK_J10),
        kwargs={"J": 10, "K": 1, "rounds": 5 if bench_full else 1,
                "warmup": 10 if bench_full else 0},
        rounds=1, iterations=1, warmup_rounds=0)
    benchmark.extra_info["side_by_side"] = table.to_dict("records")
    _check(table, FLASK_J10)
    assert set(table["mode"]) == {"single", "batch"}
