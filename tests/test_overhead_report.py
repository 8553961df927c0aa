"""Solver time against overhead in the report: tables, charts and Findings from stored tables.

Small synthetic stored tables, with the split columns and without them (tables stored
before ``Solution.solver_time``): the sections and Findings render either way.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from gripbench.report.findings import MAX_WORDS, findings, findings_table, word_count
from gripbench.report.sections.layer_costs import layer_findings
from gripbench.report.sections.layer_overhead import (
    MATRIX_SPLIT_HEADING,
    NOT_MEASURED,
    SPEED_SPLIT_HEADING,
    render_matrix_split,
    render_speed_split,
)
from gripbench.report.study import RenderContext

# (path, mode): (wall, solver) us per wrench
FLASK = {("polar_lp/fast", "single"): (8.0, 2.0), ("polar_lp/fast", "batch"): (5.0, 4.0),
         ("socp/clarabel", "single"): (80.0, 50.0), ("socp/clarabel", "batch"): (90.0, 60.0),
         ("socp/batch", "batch"): (40.0, 30.0)}


def _flask(split: bool = True) -> pd.DataFrame:
    rows = []
    for model in ("linear", "elliptical"):
        for (path, mode), (wall, solver) in FLASK.items():
            row = {"model": model, "path": path, "mode": mode, "median_us": wall,
                   "vectorized": mode == "batch", "J": 10, "K": 1}
            if split:
                row.update(wall_us=wall, solver_us=solver, overhead_us=wall - solver,
                           verification_us=1.0)
            rows.append(row)
        rows.append({"model": model, "path": "socp/clarabel (solver call)", "mode": "single",
                     "median_us": 45.0, "vectorized": False, "J": 10, "K": 1,
                     **({"wall_us": 45.0, "solver_us": float("nan"),
                         "overhead_us": float("nan"), "verification_us": float("nan")}
                        if split else {})})
    return pd.DataFrame(rows)


# (objective, formulation, backend, solver): (wall, solver) single; batch is twice both
MATRIX = {("sum_normal", "socp", "cvxpy", "clarabel"): (1000.0, 100.0),
          ("sum_normal", "socp", "clarabel", "clarabel"): (200.0, 150.0),
          ("norm2", "qp", "qpsolvers", "osqp"): (900.0, 200.0),
          ("norm2", "qp", "qpsolvers", "daqp"): (400.0, 40.0),
          ("norm2", "qp", "osqp", "osqp"): (300.0, 100.0)}


def _split() -> pd.DataFrame:
    rows = []
    for (objective, form, backend, solver), (wall, took) in MATRIX.items():
        for scenario, factor in (("flask", 1.0), ("random", 1.5)):
            for mode, more in (("single", 1.0), ("batch", 2.0)):
                w, s = wall * factor * more, took * factor * more
                rows.append({"objective": objective, "formulation": form, "backend": backend,
                             "solver": solver, "scenario": scenario, "mode": mode,
                             "wrenches": 4, "wall_us": w, "solver_us": s,
                             "overhead_us": w - s, "verification_us": 2.0})
    return pd.DataFrame(rows)


def _ctx(tmp_path: Path) -> RenderContext:
    return RenderContext(out=tmp_path, source=tmp_path, manifest={"studies": {}})


def test_the_speed_section_has_the_split_and_one_chart_per_flask_model(tmp_path):
    ctx = _ctx(tmp_path)
    text = render_speed_split({"speed_flask": _flask()}, ctx)
    assert text.startswith(f"### {SPEED_SPLIT_HEADING}")
    assert "| linear | socp/clarabel | single | 80 | 50 | 30 | 1 | 0.625 |" in text
    assert "(solver call)" not in text  # a solver time itself, not a path
    charts = sorted(p.name for p in ctx.figures)
    assert charts == ["overhead_flask_elliptical.png", "overhead_flask_linear.png"]
    assert all((tmp_path / name).stat().st_size > 1000 for name in charts)
    assert all(f"![{name}]({name})" in text for name in charts)


def test_the_matrix_section_has_one_chart_per_scenario(tmp_path):
    ctx = _ctx(tmp_path)
    text = render_matrix_split({"solver_matrix_split": _split()}, ctx)
    assert text.startswith(f"### {MATRIX_SPLIT_HEADING}")
    assert "| flask | qp/qpsolvers/daqp (norm2) | single | 4 | 400 | 40 | 360 | 2 | 0.1 |" \
        in text
    assert sorted(p.name for p in ctx.figures) == ["overhead_matrix_flask.png",
                                                   "overhead_matrix_random.png"]


def test_tables_stored_before_solver_times_render_not_measured(tmp_path):
    ctx = _ctx(tmp_path)
    speed = render_speed_split({"speed_flask": _flask(split=False)}, ctx)
    matrix = render_matrix_split({"solver_matrix": pd.DataFrame({"objective": ["norm2"]})},
                                 ctx)
    for text in (speed, matrix):
        assert f"Solver time: {NOT_MEASURED}." in text
    assert ctx.figures == []
    tables = {"speed": {"speed_flask": _flask(split=False)},
              "solver_matrix": {"solver_matrix": pd.DataFrame()}}
    (stale,) = layer_findings(tables)
    assert "not measured" in stale.measured and stale.values == {}
    assert stale.source == ("solver_matrix", "speed_flask")


def test_layer_findings_state_the_overhead_and_its_share_from_the_tables():
    tables = {"speed": {"speed_flask": _flask()},
              "solver_matrix": {"solver_matrix": pd.DataFrame(),
                                "solver_matrix_split": _split()}}
    cvxpy, qp, own = layer_findings(tables)
    # cvxpy over Clarabel on the flask: 1000 - 100 = 900 us single, 90 % of the wall
    assert cvxpy.values["cvxpy_clarabel_single_overhead_us"] == 900.0
    assert cvxpy.values["cvxpy_clarabel_single_overhead_share"] == pytest.approx(0.9)
    assert cvxpy.values["cvxpy_clarabel_batch_overhead_us"] == 1800.0
    assert cvxpy.values["kept_clarabel_single_overhead_us"] == 50.0
    assert "single 900 us (90 %); batch 1800 us (90 %)" in cvxpy.measured
    # qpsolvers per solver, and the kept OSQP model, single, sorted by overhead
    assert "kept qp/osqp 200 (67%); daqp 360 (90%); osqp 700 (78%)" in qp.measured
    assert qp.values["qpsolvers_daqp_single_overhead_us"] == 360.0
    # gripbench's own layer, flask (linear) of the speed study
    assert "polar_lp/fast single 6 us (75 %), verification 1 us" in own.measured
    assert own.values["socp_batch_batch_overhead_us"] == 10.0
    assert own.source == ("speed_flask",)
    for f in (cvxpy, qp, own):
        assert word_count(f.measured) <= MAX_WORDS
    many = _split()  # ten QP solvers, as an installation with all of qpsolvers' has
    extra = many[many["solver"] == "daqp"]
    names = ["clarabel", "ecos", "highs", "piqp", "proxqp", "quadprog", "scs", "cvxopt"]
    many = pd.concat([many, *[extra.assign(solver=n) for n in names]], ignore_index=True)
    (_, qp) = layer_findings({"solver_matrix": {"solver_matrix_split": many,
                                                "solver_matrix": pd.DataFrame()}})
    assert word_count(qp.measured) <= MAX_WORDS


def test_the_layer_findings_are_among_the_reports_findings():
    matrix = pd.DataFrame([{"objective": "norm2", "formulation": "qp", "backend": "osqp",
                            "solver": "osqp", "success": 1.0, "sgm_single_us": 300.0,
                            "sgm_batch_us": 300.0, "max_rel_error": 1e-9}])
    tables = {"solver_matrix": {"solver_matrix": matrix, "solver_matrix_split": _split()}}
    rows = findings_table([f for f in findings(tables)
                           if f.source == ("solver_matrix_split",)])
    assert {"cvxpy_clarabel_single_overhead_us", "qpsolvers_daqp_single_overhead_share",
            "osqp_osqp_single_overhead_us"} <= set(rows["name"])
