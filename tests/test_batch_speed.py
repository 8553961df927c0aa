"""The side-by-side timing table of socp/batch against socp/clarabel (shape, not speed)."""

from __future__ import annotations

import numpy as np
import pytest

from gripbench.report.sections.batch_speed import speed_ratios
from gripbench.studies.batch_speed import (
    BackendCase,
    default_cases,
    measure_batch_socp,
)


@pytest.mark.slow
def test_table_has_both_backends_and_modes_and_agreeing_optima(flask_grasp, random_wrenches):
    case = BackendCase("flask", "linear", flask_grasp("linear"),
                       random_wrenches(4, 5, torque_scale=20.0))
    table = measure_batch_socp([case], repeats=1, n_single=2)
    assert len(table) == 4
    assert set(zip(table["mode"], table["backend"])) == {
        (mode, b) for mode in ("batch", "single") for b in ("batch", "clarabel")}
    assert (table["time_per_wrench"] > 0).all()
    assert ((table["solver_per_wrench"] > 0)
            & (table["solver_per_wrench"] <= table["time_per_wrench"])).all()
    np.testing.assert_allclose(table["solver_per_wrench"] + table["overhead_per_wrench"],
                               table["time_per_wrench"], rtol=1e-12)
    assert table.set_index(["mode", "backend"])["n"].to_dict() == {
        ("batch", "batch"): 5, ("batch", "clarabel"): 5, ("single", "batch"): 2,
        ("single", "clarabel"): 2}
    assert (table["found"] == table["n"]).all()
    assert (table["max_rel_diff"] <= 1e-7).all()
    ratios = speed_ratios(table)
    assert list(ratios["mode"]) == ["batch", "single"]
    np.testing.assert_allclose(ratios["ratio"],
                               ratios["clarabel_time"] / ratios["batch_time"])


def test_default_cases_cover_the_flask_and_growing_grasps():
    cases = default_cases(3, sizes=(3, 4))
    assert [c.name for c in cases] == ["flask-linear", "flask-elliptical", "random-3-linear",
                                       "random-3-elliptical", "random-4-linear",
                                       "random-4-elliptical"]
    assert [c.grasp.m for c in cases[2:]] == [3, 3, 4, 4]
    assert all(c.wrenches.shape == (3, 6) for c in cases)
