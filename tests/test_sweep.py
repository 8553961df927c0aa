"""Sweep tasks and driver: grid, exact reference, interleaving, failures, executors."""

from __future__ import annotations

import pickle
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from _sweep_funcs import FailingFinger
from gripbench.harness.sweep import (
    ScenarioSpec,
    SweepConfig,
    build_tasks,
    config_from_dict,
    load_config,
    run_sweep,
)
from gripbench.harness.tasks import Method, Task, run_task, run_task_safe

LP = (Method("polar_lp", "highs"), Method("primal_lp", "highs"))


def _flask_config(**changes) -> SweepConfig:
    base = {
        "scenarios": (ScenarioSpec.make("flask", n_points=6),),
        "J": (4, 8), "K": (1, 2), "methods": LP, "reference": Method("socp", "clarabel"),
    }
    base.update(changes)
    return SweepConfig(**base)


def test_tasks_one_per_case_and_model_with_K_only_where_it_matters():
    tasks = build_tasks(_flask_config())
    assert [(t.scenario, t.case, t.model) for t in tasks] == [
        ("flask", "flask", "linear"), ("flask", "flask", "elliptical")]
    linear, elliptical = tasks
    assert linear.resolutions() == [(4, 1), (8, 1)]
    assert elliptical.resolutions() == [(4, 1), (8, 1), (4, 2), (8, 2)]
    # keys are stable and depend on the content
    assert [t.key for t in build_tasks(_flask_config())] == [t.key for t in tasks]
    assert build_tasks(_flask_config(J=(4,)))[0].key != linear.key


@pytest.mark.slow
def test_task_pickles_and_runs_the_same():
    (task,) = build_tasks(_flask_config(models=("elliptical",)))
    clone = pickle.loads(pickle.dumps(task))
    a, b = pd.DataFrame(run_task(task)), pd.DataFrame(run_task(clone))
    cols = ["wrench", "J", "K", "method", "optimum", "rel_error", "status"]
    pd.testing.assert_frame_equal(a[cols], b[cols])


@pytest.mark.slow
def test_rows_match_direct_solves_and_the_grid():
    (task,) = build_tasks(_flask_config(models=("elliptical",)))
    rows = pd.DataFrame(run_task(task))
    assert len(rows) == 6 * 4 * 2  # wrenches x (J, K) x methods (the reference is one of them)
    assert set(rows["task_rows"]) == {len(rows)}
    flask = gb.scenarios.whirling_flask("elliptical")
    _, W = flask.trajectory(6)
    direct = gb.compile(flask.grasp, "polar_lp", J=8, K=2).solve_many(W)
    sel = rows[(rows.method == "polar_lp/highs") & (rows.J == 8) & (rows.K == 2)]
    np.testing.assert_allclose(sel["optimum"], [s.total_normal_force for s in direct],
                               rtol=1e-9)
    # polar and primal LPs share the optimum
    piv = rows.pivot_table(index=["wrench", "J", "K"], columns="method", values="optimum")
    np.testing.assert_allclose(piv["polar_lp/highs"], piv["primal_lp/highs"], rtol=1e-7)


@pytest.mark.slow
def test_nested_refinement_never_raises_the_lp_optimum():
    config = _flask_config(J=(4, 8, 16), K=(1, 2, 4), models=("elliptical",))
    rows = pd.DataFrame(run_task(build_tasks(config)[0]))
    opt = rows[rows.method == "primal_lp/highs"].pivot_table(
        index="wrench", columns=["J", "K"], values="optimum")
    for (J, K) in [(4, 1), (8, 1), (4, 2), (8, 2)]:
        assert np.all(opt[(2 * J, K)] <= opt[(J, K)] * (1 + 1e-9))
        assert np.all(opt[(J, 2 * K)] <= opt[(J, K)] * (1 + 1e-9))


@pytest.mark.slow
def test_exact_reference_once_per_wrench_and_lp_above_it():
    config = _flask_config(methods=(*LP, Method("socp", "clarabel")),
                           reference=Method("socp", "clarabel"), models=("linear",))
    rows = pd.DataFrame(run_task(build_tasks(config)[0]))
    exact = rows[rows.formulation == "socp"]
    assert len(exact) == 6 and set(exact["J"]) == {0}
    lp = rows[rows.formulation != "socp"]
    ok = lp["rel_error"].notna()
    assert ok.any()
    assert (lp.loc[ok, "rel_error"] > -1e-6).all()  # inscribed cones: LP >= exact
    expected = (lp["optimum"] - lp["exact_optimum"]) / lp["exact_optimum"]
    np.testing.assert_allclose(lp.loc[ok, "rel_error"], expected[ok])


@pytest.mark.slow
def test_reference_outside_the_methods_is_not_recorded():
    config = _flask_config(methods=(Method("polar_lp", "highs"),), models=("linear",))
    # a sweep's reference is exact; a task (the harness's lower level) may take an LP
    task = replace(build_tasks(config)[0], reference=Method("primal_lp", "highs"))
    rows = pd.DataFrame(run_task(task))
    assert set(rows["method"]) == {"polar_lp/highs"}
    np.testing.assert_allclose(rows["rel_error"], 0.0, atol=1e-7)  # primal = polar optimum


@pytest.mark.slow
def test_not_force_closure_grasp_gives_status_rows():
    grasp = gb.Grasp.from_arrays([(-1, 0, 0), (1, 0, 0)], [(1, 0, 0), (-1, 0, 0)],
                                 gb.HardFinger(0.5))
    W = np.array([[0.0, 0, 1, 0, 0, 0], [1.0, 0, 0, 0, 0, 0]])
    task = Task("t", "pair", "given", grasp, W, (4,), (1,), LP,
                Method("primal_lp", "highs"), False)
    rows = pd.DataFrame(run_task(task))
    polar = rows[rows.method == "polar_lp/highs"]
    assert set(polar["status"]) == {"not_force_closure"}
    assert not polar["found"].any()
    assert set(rows["fc_linearized"]) == {0.0}


def test_exceptions_become_error_rows():
    flask = gb.scenarios.whirling_flask()
    cs = flask.grasp.contacts
    bad = gb.Grasp([cs[0], cs[1], gb.Contact(cs[2].position, cs[2].normal, cs[2].tangent,
                                             model=FailingFinger(0.5))])
    task = Task("t", "bad", "linear", bad, np.zeros((2, 6)), (4,), (1,), LP, None, False)
    with pytest.raises(RuntimeError, match="injected failure"):
        run_task(task)
    (row,) = run_task_safe(task)
    assert row["status"] == "error" and row["task_key"] == task.key and row["task_rows"] == 1
    assert "injected failure" in row["message"]


@pytest.mark.slow
def test_sweep_in_memory_and_into_a_store_agree(tmp_path):
    config = _flask_config()
    mem = run_sweep(config, None, progress=False)
    stored = run_sweep(config, tmp_path / "r.csv", progress=False)
    again = run_sweep(config, tmp_path / "r.csv", progress=False)  # everything skipped
    cols = ["model", "wrench", "J", "K", "method", "optimum", "status"]
    pd.testing.assert_frame_equal(mem[cols], stored[cols])
    pd.testing.assert_frame_equal(stored, again)


def test_timing_sweeps_refuse_other_processes():
    with pytest.raises(gb.InputError, match="timing"):
        run_sweep(_flask_config(timing=True), None, executor="processes", workers=2,
                  progress=False)


@pytest.mark.slow
def test_process_executor_gives_the_serial_accuracy_columns():
    config = SweepConfig(
        (ScenarioSpec.make("random", m=[3, 5], n_grasps=2, n_wrenches=3,
                           models=["linear", "mixed"]),),
        J=(4, 8), K=(1, 2), methods=LP, reference=Method("socp", "clarabel"),
        timing=False, seed=3,
    )
    serial = run_sweep(config, None, progress=False)
    spread = run_sweep(config, None, executor="processes", workers=2, progress=False)
    cols = ["case", "model", "wrench", "J", "K", "method", "optimum", "rel_error", "status"]
    order = ["case", "model", "method", "J", "K", "wrench"]
    pd.testing.assert_frame_equal(
        serial[cols].sort_values(order).reset_index(drop=True),
        spread[cols].sort_values(order).reset_index(drop=True),
    )


def test_config_from_toml(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(
        'J = [4, 8]\nK = [1]\nmethods = ["primal_lp", "polar_lp/highs"]\n'
        'reference = "socp/clarabel"\ntiming = false\nseed = 4\n'
        '[[scenarios]]\nname = "random"\nm = [3]\nn_grasps = 1\nn_wrenches = 2\n'
    )
    config = load_config(path)
    assert config.J == (4, 8) and config.K == (1,) and config.timing is False
    assert [m.label for m in config.methods] == ["primal_lp/highs", "polar_lp/highs"]
    assert config.scenarios[0].kwargs() == {"m": [3], "n_grasps": 1, "n_wrenches": 2}
    assert len(build_tasks(config)) == 2  # random offers linear and elliptical
    with pytest.raises(gb.InputError, match="unknown sweep settings"):
        config_from_dict({"scenarios": ["flask"], "Jay": [4]})


def test_a_method_with_another_objective_is_refused():
    # primal_lp/highs with objective=max_normal ran, labelled "primal_lp/highs" like the
    # default, its optimum column the total normal force against the sum_normal reference.
    with pytest.raises(gb.InputError, match="gripbench matrix"):
        config_from_dict({"scenarios": ["flask"], "methods": [
            {"method": "primal_lp/highs", "objective": "max_normal"}]})
    default = config_from_dict({"scenarios": ["flask"], "methods": [
        {"method": "primal_lp/highs", "objective": "sum_normal"}, "qp/qpsolvers"]})
    assert [m.label for m in default.methods] == ["primal_lp/highs", "qp/qpsolvers"]


def test_a_top_level_models_filter_that_drops_a_scenarios_own_models_is_an_error(tmp_path):
    path = tmp_path / "sweep.toml"
    scenario = ('[[scenarios]]\nname = "random"\nm = [3]\nn_grasps = 1\nn_wrenches = 2\n'
                'models = ["linear", "elliptical"]\n')
    path.write_text('J = [4]\nK = [1]\nmodels = ["linear"]\nmethods = ["polar_lp/highs"]\n'
                    + scenario)
    with pytest.raises(gb.InputError, match=r"drop \['elliptical'\].*in one place"):
        build_tasks(load_config(path))
    path.write_text('J = [4]\nK = [1]\nmodels = ["elliptical", "linear"]\n'
                    'methods = ["polar_lp/highs"]\n' + scenario)
    tasks = build_tasks(load_config(path))  # the same models in both places: no loss
    assert sorted({t.model for t in tasks}) == ["elliptical", "linear"]
