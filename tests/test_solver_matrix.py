"""The solver matrix study: one row per combination, errors against the tight references."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from gripbench.cli import main
from gripbench.errors import InputError
from gripbench.harness.tasks import Method
from gripbench.report.sections.solver_matrix import kept_sentence, matrix_findings
from gripbench.studies.kept_osqp import kept_osqp_comparison
from gripbench.studies.solver_matrix import (
    matrix_entries,
    solver_matrix,
    solver_name,
)

ENTRIES = [
    Method("polar_lp", "highs", options=(("objective", "sum_normal"),)),
    Method("socp", "cvxpy", "SCS", (("objective", "max_normal"),)),
    Method("socp", "clarabel", options=(("objective", "norm2"),)),
    Method("qp", "qpsolvers", "quadprog", (("objective", "norm2"),)),
]


@pytest.fixture(scope="module")
def table():
    return solver_matrix(quick=True, J=6, K=1, entries=ENTRIES)


def test_every_installed_combination_is_an_entry():
    entries = matrix_entries()
    keys = {(e.objective, e.formulation, e.backend) for e in entries}
    assert ("max_normal", "primal_lp", "highs") in keys
    assert ("norm2", "qp", "osqp") in keys
    assert not any(e.formulation == "polar_lp" and e.objective != "sum_normal" for e in entries)
    cvxpy = {solver_name(e) for e in entries if e.backend == "cvxpy" and e.objective == "norm2"}
    assert {"clarabel", "scs"} <= cvxpy


@pytest.mark.slow
def test_table_rows_and_errors(table):
    assert list(table["solver"]) == ["highs", "scs", "clarabel", "quadprog"]
    assert list(table["solver"]) == [solver_name(e) for e in ENTRIES]
    assert (table["success"] == 1.0).all()
    # HiGHS polar LP vs the primal LP, Clarabel vs tight Clarabel, SCS at 1e-9 tolerances,
    # quadprog (the QP's Hessian is positive definite) vs Clarabel on the same QP
    assert (table["max_rel_error"] < 1e-4).all()
    assert (table["sgm_single_us"] > 0).all() and (table["sgm_batch_us"] > 0).all()
    for mode in ("single", "batch"):
        wall, solver = table[f"wall_{mode}_us"], table[f"solver_{mode}_us"]
        assert ((solver > 0) & (solver <= wall)).all()
        np.testing.assert_allclose(solver + table[f"overhead_{mode}_us"], wall, rtol=1e-12)
        assert (table[f"verification_{mode}_us"] > 0).all()


@pytest.mark.slow
def test_the_split_by_scenario_adds_up_to_the_matrix_row():
    from gripbench.studies.solver_matrix import _run_matrix

    matrix, split = _run_matrix(True, 6, 1, 2024, ENTRIES[2:], None, 2, 2, 2)
    assert set(split["scenario"]) == {"flask", "random"}
    assert set(split["mode"]) == {"single", "batch"} and (split["wrenches"] == [
        2, 2, 4, 4] * 2).all()  # 2 flask wrenches; 2 random grasps of 2 wrenches
    np.testing.assert_allclose(split["solver_us"] + split["overhead_us"], split["wall_us"],
                               rtol=1e-12)
    for (solver, mode), rows in split.groupby(["solver", "mode"]):
        mean = float((rows["wall_us"] * rows["wrenches"]).sum() / rows["wrenches"].sum())
        row = matrix[matrix["solver"] == solver].iloc[0]
        assert row[f"wall_{mode}_us"] == pytest.approx(mean, rel=1e-12)


def _with_a_failure(table):
    """Return the table with quadprog's success rate set to one half (a table to read)."""
    failing = table.copy()
    failing.loc[failing["solver"] == "quadprog", "success"] = 0.5
    return failing


@pytest.mark.slow
def test_findings_read_the_table(table):
    failing = _with_a_failure(table)
    lines = matrix_findings(failing)
    assert len(lines) == 3
    norm2 = next(line for line in lines if line.startswith("norm2"))
    assert "socp/clarabel/clarabel" in norm2 and "qp/qpsolvers/quadprog (50%)" in norm2
    best = failing[(failing["objective"] == "norm2") & (failing["success"] == 1.0)].iloc[0]
    assert f"{best['sgm_single_us']:.0f} us single" in norm2


@pytest.mark.slow
def test_cli_writes_the_csv(tmp_path, monkeypatch, capsys):
    import gripbench.studies.solver_matrix as module

    monkeypatch.setattr(module, "matrix_entries", lambda: ENTRIES[:1])
    assert main(["matrix", "--quick", "--J", "4", "--K", "1", "--out", str(tmp_path)]) == 0
    stored = pd.read_csv(tmp_path / "solver_matrix.csv")
    assert list(stored["formulation"]) == ["polar_lp"]
    assert "sum_normal: fastest fully successful combination" in capsys.readouterr().out


@pytest.mark.slow
def test_kept_osqp_comparison_is_side_by_side():
    table = kept_osqp_comparison(n_points=300, count=3, J=4, K=1, rounds=1)
    assert list(table["mode"]) == ["single", "batch"]
    assert (table["n_points"] == 300).all() and (table["wrenches"] == 3).all()
    assert (table["found"] == 1.0).all()
    # both at OSQP's own accuracy (eps 1e-3, polishing on): the same optimum within 1e-3,
    # of each other and of OSQP at 1e-10
    assert (table["eps"] == 1e-3).all()
    assert (table["max_rel_diff"] < 1e-3).all() and (table["max_rel_error"] < 1e-3).all()
    # (the ratio of the times in seconds, the columns in us: equal up to rounding)
    assert np.allclose(table["speedup"], table["qpsolvers_us"] / table["osqp_us"], rtol=1e-12)
    for part in ("previous", "cold"):
        assert np.allclose(table[f"speedup_{part}"],
                           table["qpsolvers_us"] / table[f"osqp_{part}_us"], rtol=1e-12)
    names = ["qpsolvers", "osqp", "osqp_previous", "osqp_cold"]
    assert (table[[f"{k}_iterations" for k in names]] > 0).all(axis=None)
    for k in names:  # OSQP's own time, within each path's wall time
        assert ((table[f"{k}_solver_us"] > 0) & (table[f"{k}_solver_us"]
                                                 <= table[f"{k}_us"])).all()
    for share in ("repaired", "resolves"):
        shares = table[[f"{k}_{share}" for k in names]]
        assert ((shares >= 0) & (shares <= 1)).all(axis=None)
    text = kept_sentence(table)
    assert f"{table['osqp_repaired'].iloc[0]:.0%} (kept)" in text
    assert "without the warm start" in text and "along the 300-point trajectory" in text
    assert "OSQP's last iterate only (not extrapolated)" in text
    assert f"{table['osqp_previous_iterations'].iloc[0]:.0f} (kept, last iterate)" in text
    assert f"{table['speedup'].iloc[0]:.2f}x single" in text


@pytest.mark.parametrize(("name", "value"), [("count", 0), ("count", -1), ("count", 2.5),
                                             ("count", True), ("windows", 0)])
def test_kept_osqp_comparison_refuses_a_bad_count(name, value):
    with pytest.raises(InputError, match=name):
        kept_osqp_comparison(n_points=300, J=4, K=1, rounds=1, **{"count": 3, name: value})


@pytest.mark.slow
def test_kept_osqp_comparison_in_runs_of_consecutive_wrenches():
    table = kept_osqp_comparison(n_points=40, count=4, windows=2, J=4, K=1, rounds=1)
    assert (table["wrenches"] == 4).all() and (table["runs"] == 2).all()
    assert (table["found"] == 1.0).all()
    assert "(4 wrenches in 2 runs of consecutive ones)" in kept_sentence(table)


def test_kept_sentence_states_every_trajectory():
    rows = [{"mode": mode, "n_points": n, "wrenches": 5, "eps": 1e-3, "qpsolvers_us": 10.0,
             "osqp_us": 10.0 / speed, "speedup": speed, "max_rel_diff": 1e-5,
             "max_rel_error": 2e-5}
            for n, speeds in ((300, (3.0, 4.0)), (3000, (6.0, 7.0)))
            for mode, speed in zip(("single", "batch"), speeds)]
    text = kept_sentence(pd.DataFrame(rows))
    assert "300-point trajectory (5 consecutive wrenches) 3.00x single, 4.00x batch" in text
    assert "3000-point trajectory (5 consecutive wrenches) 6.00x single, 7.00x batch" in text
    assert "both at eps 0.001 with polishing" in text and "at 1e-10 2.0e-05" in text


@pytest.mark.slow
def test_report_section_and_finding_from_stored_tables(table, tmp_path):
    from gripbench.report.findings import findings
    from gripbench.report.sections.solver_matrix import MATRIX, render_solver_matrix

    kept = pd.DataFrame({"mode": ["single", "batch"], "qpsolvers_us": [300.0, 200.0],
                         "osqp_us": [100.0, 100.0], "speedup": [3.0, 2.0],
                         "max_rel_diff": [1e-9, 2e-9], "found": [1.0, 1.0]})
    table = _with_a_failure(table)
    tables = {"solver_matrix": table, "kept_osqp": kept}
    section = render_solver_matrix(tables, None)
    assert section.startswith(f"## {MATRIX}")
    assert "3.00x single, 2.00x batch" in section
    (found,) = [f for f in findings({"solver_matrix": tables}) if f.section == MATRIX]
    assert "qp/qpsolvers/quadprog (50%)" in found.measured
    assert found.values["kept_osqp_speedup_single"] == 3.0
    best = table[(table["objective"] == "norm2") & (table["success"] == 1.0)].iloc[0]
    assert found.values["norm2_best_sgm_single_us"] == best["sgm_single_us"]


@pytest.mark.parametrize("extra", [["--kept-osqp", "-3"], ["--J", "2"], ["--out-is-a-file"]])
def test_matrix_cli_checks_its_arguments_before_any_work(tmp_path, capsys, extra):
    # --kept-osqp -3 was silently ignored after the whole matrix ran; --out naming a file
    # ended in a FileExistsError traceback; --J 2 left an empty output folder behind.
    out = tmp_path / "m"
    if extra == ["--out-is-a-file"]:
        out.write_text("")
        extra = []
    assert main(["matrix", "--quick", "--out", str(out), *extra]) == 2
    assert "gripbench: error:" in capsys.readouterr().err
    assert not out.is_dir()  # nothing made
