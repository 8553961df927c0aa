"""The kept-DAQP comparison (qp/daqp beside qpsolvers' DAQP): its table, section and Finding."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from gripbench.studies.kept_daqp import kept_daqp_comparison


@pytest.fixture(scope="module")
def small():
    return kept_daqp_comparison(n_points=8, J=8, K=2, rounds=1, warmup=2)


@pytest.mark.slow
def test_the_comparison_is_side_by_side_and_agrees_with_clarabel(small):
    assert list(small["mode"]) == ["single", "batch"] and small["found"].all()
    assert (small.rel_diff_daqp <= 1e-8).all() and (small.rel_diff_qpsolvers_daqp <= 1e-8).all()
    np.testing.assert_allclose(small.ratio, small.qpsolvers_daqp_us / small.daqp_us)
    # DAQP's own time is inside each path's wall time
    assert ((small.daqp_solver_us > 0) & (small.daqp_solver_us <= small.daqp_us)).all()
    assert (small.qpsolvers_daqp_solver_us <= small.qpsolvers_daqp_us).all()
    # the hot start: fewer iterations after the first wrench than from an empty working set
    assert (small.daqp_mean_iterations < small.daqp_cold_mean_iterations).all()


def _stored() -> pd.DataFrame:
    return pd.DataFrame({
        "mode": ["single", "batch"], "n_points": 300, "J": 16, "K": 4, "rounds": 5,
        "qpsolvers_daqp_us": [270.0, 255.0], "daqp_us": [30.0, 25.5], "ratio": [9.0, 10.0],
        "qpsolvers_daqp_solver_us": [14.0, 14.0], "daqp_solver_us": [1.7, 1.8],
        "rel_diff_daqp": [1.5e-13, 1.6e-13], "rel_diff_qpsolvers_daqp": [1.6e-13, 1.6e-13],
        "daqp_first_iterations": [17, 17], "daqp_mean_iterations": [1.48, 1.48],
        "daqp_cold_mean_iterations": [19.3, 19.3], "found": [True, True]})


@pytest.mark.slow
def test_section_and_finding_state_the_stored_table(table_of_matrix):
    from gripbench.report.findings import findings
    from gripbench.report.sections.solver_matrix import render_solver_matrix

    tables = {"solver_matrix": table_of_matrix, "kept_daqp": _stored()}
    section = render_solver_matrix(tables, None)
    assert "9.00x single, 10.00x batch" in section and "1.48 after the first (17)" in section
    (found,) = [f for f in findings({"solver_matrix": tables}) if "hot-started" in f.claim]
    assert "**9.00x** single, **10.00x** batch" in found.measured
    assert "19.3 from an empty working set" in found.measured
    assert found.values["kept_daqp_speedup_batch"] == 10.0
    assert found.source == ("kept_daqp",)
    assert len(found.measured.split()) <= 60


@pytest.fixture(scope="module")
def table_of_matrix():
    from gripbench.studies.solver_matrix import solver_matrix

    return solver_matrix(quick=True)
