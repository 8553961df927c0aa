"""The side-by-side flask comparison table and its summary."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.studies.comparison import COLUMNS, compare_on_flask, summarize_comparison


@pytest.fixture(scope="module")
def table():
    return compare_on_flask(J=10, K=1, n_points=6)


@pytest.mark.slow
def test_one_row_per_model_wrench_and_pair(table):
    pairs = [(f, b) for f in gb.formulations() for b in gb.backends(f)]
    assert list(table.columns) == list(COLUMNS)
    assert len(table) == 2 * 6 * len(pairs)
    counts = table.groupby(["model", "formulation", "backend"]).size()
    assert set(counts) == {6}
    assert table["found"].all()
    assert (table["solve_time"] > 0).all()


@pytest.mark.slow
def test_values_match_direct_solves(table):
    flask = gb.scenarios.whirling_flask(model="elliptical")
    _, wrenches = flask.trajectory(n_points=6)
    direct = [s.total_normal_force for s in gb.compile(flask.grasp, "socp").solve_many(wrenches)]
    rows = table.query("model == 'elliptical' and formulation == 'socp' and backend == 'clarabel'")
    np.testing.assert_allclose(rows["total_normal_force"], direct, rtol=1e-9)


def test_summary_ranges_and_ordering(table):
    summary = summarize_comparison(table).set_index(["model", "formulation", "backend"])
    for model in ("linear", "elliptical"):
        lp = summary.loc[(model, "primal_lp", "highs")]
        exact = summary.loc[(model, "socp", "clarabel")]
        qp = summary.loc[(model, "qp", "qpsolvers")]
        assert lp["min_total"] >= exact["min_total"] * (1 - 1e-6)
        assert lp["max_total"] >= exact["max_total"] * (1 - 1e-6)
        assert qp["min_total"] >= lp["min_total"] * (1 - 1e-6)
        assert lp["n_found"] == 6
    assert (summary["time_ratio"] >= 1.0).all()
    assert np.isclose(summary.groupby(level="model")["time_ratio"].min(), 1.0).all()


@pytest.mark.slow
def test_selected_pairs_and_options():
    table = compare_on_flask(
        n_points=3, models=("linear",), pairs=[("qp", "qpsolvers")],
        options={("qp", "qpsolvers"): {"solver": "clarabel"}},
    )
    assert set(table["solver"]) == {"clarabel"}
    assert len(table) == 3
