"""Metrics (hand-computed references) and linearization geometry (closed forms)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gripbench as gb
from gripbench.harness.metrics import (
    closure_disagreements,
    error_pivot,
    error_summary,
    shifted_geometric_mean,
    timing_summary,
)
from gripbench.harness.tasks import COLUMNS
from gripbench.model.linearization_geometry import (
    exact_volume,
    geometry_table,
    inscribed_ratio,
    section_vertices,
    support,
    volume_fraction,
)


def test_shifted_geometric_mean_by_hand():
    # exp(mean(log([1+10, 10+10, 100+10]))) - 10 = (11 * 20 * 110)^(1/3) - 10
    expected = (11 * 20 * 110) ** (1 / 3) - 10
    assert shifted_geometric_mean([1, 10, 100], shift=10) == pytest.approx(expected, rel=1e-12)
    assert shifted_geometric_mean([5, 5], shift=0) == pytest.approx(5.0)
    assert math.isnan(shifted_geometric_mean([]))
    with pytest.raises(ValueError):
        shifted_geometric_mean([-1.0])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0, 1e4), min_size=1, max_size=20), st.floats(0.1, 100))
def test_shifted_geometric_mean_lies_between_min_and_mean(values, shift):
    sgm = shifted_geometric_mean(values, shift)
    assert min(values) - 1e-6 <= sgm <= np.mean(values) + 1e-6 * max(1, max(values))


def _frame(records: list[dict]) -> pd.DataFrame:
    base = {name: (np.nan if kind == "float" else 0 if kind == "int" else "")
            for name, kind in COLUMNS.items()}
    base.update(timing=True, found=True, status="optimal", scenario="s", model="linear")
    return pd.DataFrame([{**base, **r} for r in records])


def test_error_summary_by_hand():
    errs = [0.01, 0.02, 0.03, 0.10]
    df = _frame(
        [{"method": "polar_lp/highs", "formulation": "polar_lp", "J": 4, "K": 1, "wrench": i,
          "rel_error": e, "force_diff": 2 * e} for i, e in enumerate(errs)]
        + [{"method": "qp/qpsolvers", "formulation": "qp", "J": 4, "K": 1, "wrench": 0,
            "rel_error": 5.0}]  # not a linearization error: left out
        + [{"method": "polar_lp/highs", "formulation": "polar_lp", "J": 4, "K": 1,
            "wrench": 9, "rel_error": np.nan, "found": False}]
    )
    (row,) = error_summary(df).to_dict("records")
    assert row["n"] == 4
    assert row["median"] == pytest.approx(0.025)
    assert row["mean"] == pytest.approx(0.04)
    assert row["p95"] == pytest.approx(np.quantile(errs, 0.95))
    assert row["max"] == pytest.approx(0.10)
    assert row["force_diff_max"] == pytest.approx(0.20)
    piv = error_pivot(df, scenario="s", model="linear", method="polar_lp/highs")
    assert piv.loc[1, 4] == pytest.approx(0.025)


def test_timing_summary_by_hand():
    recs = []
    for t in (100e-6, 200e-6, 400e-6):
        recs.append({"method": "socp/clarabel", "formulation": "socp", "solve_time": t,
                     "build_time": 1e-3, "case": "a"})
        recs.append({"method": "polar_lp/highs", "formulation": "polar_lp", "J": 8, "K": 1,
                     "solve_time": t / 2, "build_time": 2e-3, "case": "a"})
    recs.append({"method": "polar_lp/highs", "formulation": "polar_lp", "J": 8, "K": 1,
                 "solve_time": 1.0, "case": "b", "build_time": 4e-3, "timing": False})
    out = timing_summary(_frame(recs)).set_index("method")
    exact_sgm = (110 * 210 * 410) ** (1 / 3) - 10
    lp_sgm = (60 * 110 * 210) ** (1 / 3) - 10
    assert out.loc["socp/clarabel", "sgm_us"] == pytest.approx(exact_sgm)
    assert out.loc["polar_lp/highs", "sgm_us"] == pytest.approx(lp_sgm)
    assert out.loc["polar_lp/highs", "ratio_to_exact"] == pytest.approx(lp_sgm / exact_sgm)
    assert out.loc["polar_lp/highs", "median_us"] == pytest.approx(100.0)
    assert out.loc["polar_lp/highs", "n"] == 3  # the untimed row is left out
    assert out.loc["polar_lp/highs", "build_ms"] == pytest.approx(2.0)
    assert out.loc["socp/clarabel", "ratio_to_exact"] == pytest.approx(1.0)


def test_closure_disagreements_by_hand():
    recs = []
    for case, fc_lin in (("a", 0.0), ("b", 1.0)):
        for w, (found, exact) in enumerate([(False, 1.0), (True, 1.0), (False, np.nan)]):
            recs.append({"method": "primal_lp/highs", "formulation": "primal_lp", "J": 4,
                         "K": 1, "case": case, "wrench": w, "found": found,
                         "exact_optimum": exact, "fc_linearized": fc_lin, "fc_exact": 1.0})
    (row,) = closure_disagreements(_frame(recs)).to_dict("records")
    assert row["grasps"] == 2 and row["fc_no_exact_yes"] == 1
    assert row["wrenches"] == 6 and row["exact_balanced"] == 4
    assert row["unbalanced_exact_yes"] == 2


LINEAR = gb.SoftFinger(0.2, 0.4, "linear")
ELLIPTICAL = gb.SoftFinger(0.2, 0.4, "elliptical")


@pytest.mark.parametrize("J", [3, 4, 5, 8, 13, 32])
def test_geometry_closed_forms(J):
    c = math.cos(math.pi / J)
    area = J * math.sin(2 * math.pi / J) / (2 * math.pi)
    assert inscribed_ratio(LINEAR, J) == pytest.approx(c, rel=1e-10)
    assert volume_fraction(LINEAR, J) == pytest.approx(area, rel=1e-10)
    # the elliptical model at K = 1 has the same bipyramid, inside a fatter ellipsoid
    assert inscribed_ratio(ELLIPTICAL, J, 1) == pytest.approx(c / math.sqrt(1 + c * c),
                                                              rel=1e-10)
    assert volume_fraction(ELLIPTICAL, J, 1) == pytest.approx(area / 2, rel=1e-10)
    hard = gb.HardFinger(0.7)
    assert inscribed_ratio(hard, J) == pytest.approx(c, rel=1e-10)
    assert volume_fraction(hard, J) == pytest.approx(area, rel=1e-10)


def test_exact_volumes():
    assert exact_volume(LINEAR) == pytest.approx(2 * math.pi * 0.2**2 * 0.4 / 3)
    assert exact_volume(ELLIPTICAL) == pytest.approx(4 * math.pi * 0.2**2 * 0.4 / 3)


def test_fine_elliptical_linearization_fills_the_ellipsoid():
    assert inscribed_ratio(ELLIPTICAL, 64, 16) > 0.995
    assert volume_fraction(ELLIPTICAL, 64, 16) > 0.99
    # for large J and K the polytope tends to the ellipsoid (not to the K = 1 bipyramid)
    assert inscribed_ratio(ELLIPTICAL, 256, 1) == pytest.approx(1 / math.sqrt(2), rel=1e-4)


@pytest.mark.parametrize("J,K", [(4, 1), (4, 2), (6, 3), (8, 4)])
def test_nested_refinement_grows_the_polytope(J, K):
    rho, vol = inscribed_ratio(ELLIPTICAL, J, K), volume_fraction(ELLIPTICAL, J, K)
    for finer in ((2 * J, K), (J, 2 * K)):
        assert inscribed_ratio(ELLIPTICAL, *finer) >= rho - 1e-12
        assert volume_fraction(ELLIPTICAL, *finer) > vol


@settings(max_examples=25, deadline=None)
@given(st.floats(0.05, 2.0), st.floats(0.01, 5.0), st.integers(3, 12), st.integers(1, 4))
def test_geometry_does_not_depend_on_the_coefficients(mu, mu_s, J, K):
    model = gb.SoftFinger(mu, mu_s, "elliptical")
    assert inscribed_ratio(model, J, K) == pytest.approx(inscribed_ratio(ELLIPTICAL, J, K),
                                                         rel=1e-8)
    assert volume_fraction(model, J, K) == pytest.approx(volume_fraction(ELLIPTICAL, J, K),
                                                         rel=1e-8)


def test_vertices_lie_on_the_exact_surface():
    for model in (LINEAR, ELLIPTICAL):
        t = section_vertices(model, 8, 3)
        # a vertex on the boundary attains the support value in its own direction for the
        # ellipsoid; for both, the exact cone at f_n = 1 holds it with zero slack
        f = np.column_stack([np.ones(len(t)), t])
        np.testing.assert_allclose(model.cone_violation(f), 0.0, atol=1e-12)
        assert np.all(support(model, t) >= np.sum(t * t, axis=1) - 1e-12)


def test_geometry_table_uses_K_for_elliptical_only():
    table = geometry_table({"lin": LINEAR, "ell": ELLIPTICAL}, [4, 8], [1, 2])
    assert set(table.loc[table.model == "lin", "K"]) == {1}
    assert set(table.loc[table.model == "ell", "K"]) == {1, 2}
    assert len(table) == 2 + 4
