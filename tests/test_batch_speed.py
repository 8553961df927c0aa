"""The side-by-side timing table of socp/batch against socp/clarabel (shape, not speed)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from gripbench.report.sections.batch_speed import model_gap, speed_ratios
from gripbench.studies.batch_speed import (
    BackendCase,
    default_cases,
    grasp_groups,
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


def _rows(case: str, model: str, mode: str, batch: float, clarabel: float, steps: float,
          kernel: float) -> list[dict]:
    common = {"case": case, "model": model, "m": 3, "mode": mode, "n": 10, "found": 10,
              "unbalanceable": 0, "fallbacks": 0, "max_rel_diff": 1e-9}
    return [
        {**common, "backend": "batch", "time_per_wrench": batch, "solver_per_wrench": kernel,
         "overhead_per_wrench": batch - kernel, "mean_iterations": steps},
        {**common, "backend": "clarabel", "time_per_wrench": clarabel,
         "solver_per_wrench": clarabel / 2, "overhead_per_wrench": clarabel / 2,
         "mean_iterations": 7.0},
    ]


def test_model_gap_pairs_the_two_models_of_each_grasp_per_mode():
    table = pd.DataFrame(
        _rows("flask-linear", "linear", "batch", 12e-6, 70e-6, 10.0, 8e-6)
        + _rows("flask-elliptical", "elliptical", "batch", 8e-6, 60e-6, 8.0, 4e-6)
        + _rows("flask-linear", "linear", "single", 30e-6, 80e-6, 9.0, 18e-6)
        + _rows("flask-elliptical", "elliptical", "single", 20e-6, 70e-6, 8.0, 16e-6)
        + _rows("random-5-linear", "linear", "batch", 20e-6, 90e-6, 11.0, 11e-6))
    ratios = speed_ratios(table)
    by_case = ratios.set_index(["case", "mode"])
    assert by_case.loc[("flask-linear", "batch"), "step_time"] == pytest.approx(0.8e-6)
    assert by_case.loc[("flask-linear", "batch"), "batch_solver"] == pytest.approx(8e-6)
    gap = model_gap(ratios).set_index(["grasp", "mode"])
    assert list(gap.index) == [("flask", "batch"), ("flask", "single")]  # random-5: one model
    assert gap.loc[("flask", "batch"), "linear_over_elliptical"] == pytest.approx(1.5)
    assert gap.loc[("flask", "single"), "linear_over_elliptical"] == pytest.approx(1.5)
    assert gap.loc[("flask", "batch"), "linear_steps"] == 10.0
    assert gap.loc[("flask", "batch"), "elliptical_step_time"] == pytest.approx(0.5e-6)


def test_model_gap_is_empty_without_both_models():
    table = pd.DataFrame(_rows("random-5-linear", "linear", "batch", 20e-6, 90e-6, 11.0, 1e-5))
    assert model_gap(speed_ratios(table)).empty


def test_grasp_groups_pair_the_two_models_of_a_grasp_on_the_same_wrenches():
    cases = default_cases(4, sizes=(3,))
    assert [[c.name for c in g] for g in grasp_groups(cases)] == [
        ["flask-linear", "flask-elliptical"], ["random-3-linear", "random-3-elliptical"]]
    flask_lin, flask_ell = cases[0], cases[1]
    other = BackendCase(flask_ell.name, flask_ell.model, flask_ell.grasp,
                        flask_ell.wrenches + 1.0)
    assert [[c.name for c in g] for g in grasp_groups([flask_lin, other])] == [
        ["flask-linear"], ["flask-elliptical"]]  # other wrenches: not side by side
    alone = BackendCase("mine", "linear", flask_lin.grasp, flask_lin.wrenches)
    assert [[c.name for c in g] for g in grasp_groups([alone, flask_lin])] == [
        ["mine"], ["flask-linear"]]


@pytest.mark.slow
def test_both_models_of_a_grasp_are_timed_in_one_table_with_their_own_rows(flask_grasp,
                                                                           random_wrenches):
    wrenches = random_wrenches(4, 3, torque_scale=20.0)
    cases = [BackendCase(f"flask-{model}", model, flask_grasp(model), wrenches)
             for model in ("linear", "elliptical")]
    table = measure_batch_socp(cases, repeats=1, n_single=2)
    assert len(table) == 8
    assert set(zip(table["case"], table["mode"], table["backend"])) == {
        (f"flask-{model}", mode, b) for model in ("linear", "elliptical")
        for mode in ("batch", "single") for b in ("batch", "clarabel")}
    assert (table["found"] == table["n"]).all()
    assert (table["max_rel_diff"] <= 1e-7).all()
    gap = model_gap(speed_ratios(table))
    assert list(zip(gap["grasp"], gap["mode"])) == [("flask", "batch"), ("flask", "single")]
