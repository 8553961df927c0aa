"""The report: studies write tables (manifest, CSV + LaTeX), the report renders them."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

from gripbench.cli import main
from gripbench.report import (
    Study,
    StudyConflictError,
    register_study,
    render_report,
    write_report,
)
from gripbench.report.study import read_manifest

CHEAP = ["flask", "degenerate", "geometry"]
SOLVERS = ("cvxpy", "clarabel", "highspy", "osqp", "qpsolvers")


@pytest.fixture(scope="module")
def cheap(tmp_path_factory):
    """Build a report folder of the studies that take well under a second each."""
    out = tmp_path_factory.mktemp("cheap")
    write_report(out, quick=True, only=CHEAP, progress=False)
    return out


@pytest.fixture(scope="module")
def bench_csv(tmp_path_factory):
    """Run a small custom ``gripbench bench`` sweep (single and batch); give its results table."""
    out = tmp_path_factory.mktemp("bench") / "results.csv"
    assert main(["bench", "--scenario", "flask", "--n-points", "4", "--J", "4", "8",
                 "--K", "1", "2", "--methods", "polar_lp/highs", "polar_lp/fast",
                 "socp/clarabel", "--modes", "single", "batch", "--no-progress",
                 "--out", str(out)]) == 0
    return out


def _tables_equal_latex(folder, name):
    tex = (folder / f"{name}.tex").read_text()
    assert "\\toprule" in tex and "\\midrule" in tex and "\\bottomrule" in tex


@pytest.mark.slow
def test_studies_write_tables_latex_and_a_manifest(cheap):
    manifest = read_manifest(cheap)
    env = manifest["environment"]
    assert {"date", "cpu", "platform", "python", "versions", "git_commit",
            "load_average"} <= set(env)
    assert {"numpy", "clarabel", "cvxpy", "highspy", "gripbench"} <= set(env["versions"])
    assert set(manifest["studies"]) == set(CHEAP)
    for entry in manifest["studies"].values():
        assert entry["complete"] and entry["wall_time_s"] >= 0 and entry["config"]
        for table in entry["tables"]:
            assert (cheap / f"{table}.csv").exists()
            _tables_equal_latex(cheap, table)
    w = pd.read_csv(cheap / "flask_primitive_wrenches.csv")
    assert w.shape == (36, 7)


def test_report_opens_with_findings_linked_to_sections(cheap):
    text = (cheap / "report.md").read_text()
    body = text.split("## Findings", 1)[1]
    assert text.index("## Findings") < text.index("## Foundation facts")
    assert "(#step-4-of-the-paper-on-a-degenerate-face)" in body
    assert "## Step 4 of the paper on a degenerate face" in text
    lines = text.splitlines()
    for i, line in enumerate(lines):  # every table has a one-line bold title above it
        if line.startswith("|---"):
            above = [ln for ln in lines[: i - 1] if ln.strip()][-1]
            assert above.startswith("**") and above.endswith("**"), above


def test_findings_numbers_are_the_stored_tables_values(cheap):
    found = pd.read_csv(cheap / "findings.csv")
    values = dict(zip(found["name"], found["value"]))
    face = pd.read_csv(cheap / "degenerate_face.csv").set_index("recovery")
    assert values["face_size"] == face.loc["pinv", "face_size"] > 6
    assert values["pinv_min_coefficient"] == face.loc["pinv", "min_coefficient"] < 0
    assert values["auto_total"] == face.loc["auto", "total_normal_force"]
    np.testing.assert_allclose(face.loc["auto", "total_normal_force"],
                               face.loc["auto", "primal_optimum"], rtol=1e-9)
    text = (cheap / "report.md").read_text()
    assert f"{face.loc['pinv', 'min_coefficient']:.3g}" in text
    assert f"{int(face.loc['pinv', 'face_size'])} primitive wrenches" in text


def test_nesting_check_counts_rises_of_nested_and_non_nested_refinements():
    from gripbench.report.findings import nesting_check

    optima = {(4, 1): [1.0, 2.0], (6, 1): [1.01, 2.0], (8, 1): [0.99, 1.9]}
    rows = pd.DataFrame([
        {"scenario": "flask", "case": "c", "model": "elliptical", "wrench": w, "J": J,
         "K": K, "method": "polar_lp/highs", "found": True, "optimum": v[w]}
        for (J, K), v in optima.items() for w in (0, 1)])
    out = nesting_check(rows)
    # 4 -> 8 is nested (no rise); 4 -> 6 (one rise, wrench 0) and 6 -> 8 are not
    assert (out["nested_pairs"], out["nested_rises"]) == (2, 0)
    assert (out["non_nested_pairs"], out["non_nested_rises"]) == (4, 1)
    assert out["worst_rise"] == pytest.approx(0.01)
    assert out["worst"] == "c (elliptical), wrench 0: J, K = 4, 1 -> 6, 1"  # case (model)


def _eager_solver_import() -> bool:
    code = f"import sys, gripbench; print(any(m in sys.modules for m in {SOLVERS!r}))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    return done.stdout.strip() == "True"


@pytest.mark.slow
@pytest.mark.xfail(_eager_solver_import(), strict=True,
                   reason="import gripbench still loads the solver packages")
def test_render_from_a_folder_with_solver_imports_blocked(cheap, tmp_path):
    script = textwrap.dedent(f"""
        import importlib.abc, sys
        BLOCK = {SOLVERS!r}
        class Blocker(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in BLOCK:
                    raise ImportError("blocked " + name)
                return None
        sys.meta_path.insert(0, Blocker())
        from gripbench.cli import main
        code = main(["report", "--from", sys.argv[1], "--out", sys.argv[2]])
        assert not any(m in sys.modules for m in BLOCK)
        sys.exit(code)
    """)
    out = tmp_path / "again"
    done = subprocess.run([sys.executable, "-c", script, str(cheap), str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (out / "report.md").read_text().split("\n", 3)[3] \
        .count("## ") == (cheap / "report.md").read_text().split("\n", 3)[3].count("## ")


def test_rendering_again_from_the_folder_gives_the_same_sections(cheap, tmp_path):
    report = render_report(cheap, tmp_path)
    again = report.read_text()
    first = (cheap / "report.md").read_text()
    heads = [ln for ln in first.splitlines() if ln.startswith("## ")]
    assert heads == [ln for ln in again.splitlines() if ln.startswith("## ")]
    assert (tmp_path / "findings.csv").exists() and (tmp_path / "manifest.json").exists()


def test_stored_studies_resume_and_other_configs_are_refused(tmp_path):
    write_report(tmp_path, quick=True, only=["geometry"], progress=False)
    stamp = (tmp_path / "geometry.csv").stat().st_mtime_ns
    write_report(tmp_path, quick=True, only=["geometry"], progress=False)  # same: kept
    assert (tmp_path / "geometry.csv").stat().st_mtime_ns == stamp
    with pytest.raises(StudyConflictError, match="another configuration"):
        write_report(tmp_path, quick=False, only=["geometry"], progress=False)
    assert (tmp_path / "geometry.csv").stat().st_mtime_ns == stamp
    write_report(tmp_path, quick=False, only=["geometry"], fresh=True, progress=False)
    assert json.loads((tmp_path / "manifest.json").read_text())["studies"]["geometry"][
        "config"]["J"][-1] == 32


def test_a_folder_of_foreign_tables_is_refused(tmp_path, capsys):
    (tmp_path / "results.csv").write_text("a,b\n1,2\n")
    assert main(["report", "--quick", "--out", str(tmp_path), "--only", "geometry",
                 "--no-progress"]) == 2
    assert "does not overwrite" in capsys.readouterr().err
    assert (tmp_path / "results.csv").read_text() == "a,b\n1,2\n"


def test_a_registered_study_runs_and_renders(tmp_path):
    register_study(Study("squares", "squares", lambda quick: {"n": 3 if quick else 10},
                         "_study_funcs:run_squares", _render_squares(), order=200),
                   replace=True)
    try:
        write_report(tmp_path, quick=True, only=["squares"], progress=False)
    finally:
        from gripbench.report import study

        study._STUDIES.pop("squares")
    assert pd.read_csv(tmp_path / "squares.csv")["square"].tolist() == [0, 1, 4]
    assert "The largest square is 4." in (tmp_path / "report.md").read_text()


def _render_squares():
    from _study_funcs import render_squares

    return render_squares


@pytest.mark.slow
def test_a_custom_bench_is_rendered(bench_csv, tmp_path, capsys):
    assert main(["report", "--from", str(bench_csv), "--out", str(tmp_path)]) == 0
    text = (tmp_path / "report.md").read_text()
    for heading in ("## Linearization error: flask", "## Timing",
                    "## Success and failure by status"):
        assert heading in text
    summary = pd.read_csv(tmp_path / "timing_summary.csv")
    assert set(summary["mode"]) == {"single", "batch"}
    exact = summary[summary["method"] == "socp/clarabel"]
    assert (exact["J"] == 0).all()
    assert "| - | - |" in text  # exact methods show "-" for J and K
    counts = pd.read_csv(tmp_path / "status_counts.csv")
    assert pd.api.types.is_integer_dtype(counts["optimal"])
    assert (tmp_path / "flask_error_vs_J.png").stat().st_size > 1000
    assert any(p.name.startswith("flask_time_vs_edges") for p in tmp_path.glob("*.png"))


@pytest.mark.slow
def test_compare_of_a_run_with_itself_gives_ratios_of_one(bench_csv, tmp_path, capsys):
    out = tmp_path / "cmp.md"
    assert main(["compare", str(bench_csv), str(bench_csv), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    text = out.read_text()
    assert text.strip() in printed
    assert "No optimum changed beyond the tolerance." in text
    from gripbench.report.compare import compare_results, load_results

    rows = load_results(bench_csv)
    table = compare_results(rows, rows)
    assert np.allclose(table["time_ratio"], 1.0) and not table["optimum_flag"].any()
    assert set(table["mode"]) == {"single", "batch"}


@pytest.mark.slow
def test_compare_flags_a_changed_optimum(bench_csv):
    from gripbench.report.compare import compare_results, load_results

    a = load_results(bench_csv)
    b = a.copy()
    b.loc[b["method"] == "polar_lp/fast", "optimum"] *= 1.01
    table = compare_results(a, b, rtol=1e-6)
    flagged = table[table["optimum_flag"]]
    assert set(flagged["method"]) == {"polar_lp/fast"}
    assert np.allclose(flagged["optimum_rel_change"], 0.01)


@pytest.mark.slow
def test_quick_report_runs_every_study_and_states_their_numbers(tmp_path):
    report = write_report(tmp_path, quick=True, progress=False)
    text = report.read_text()
    for heading in ("## Findings", "## Foundation facts", "## Linearization error on the flask",
                    "## Geometry", "## Timing", "## Speed", "## The flask's contact forces",
                    "## Formulations side by side", "## Step 4"):
        assert heading in text
    for png in ("flask_error_vs_J.png", "flask_fig3_linear.png", "flask_fig3_elliptical.png",
                "speed_flask.png"):
        assert (tmp_path / png).stat().st_size > 1000 and f"({png})" in text
    results = pd.read_csv(tmp_path / "results.csv")
    assert {"flask", "random", "random-exact"} == set(results["scenario"])
    assert 10 in set(results.loc[results["scenario"] == "flask", "J"])
    values = dict(zip(*pd.read_csv(tmp_path / "findings.csv")[["name", "value"]].T.values))
    from gripbench.report.sections.speed import like_ratios

    ratios = like_ratios(pd.read_csv(tmp_path / "speed_flask.csv"))
    for r in ratios.itertuples():
        assert values[f"{r.model}_{r.mode}_ratio"] == pytest.approx(r.ratio, rel=1e-12)
        assert f"**{r.ratio:.3g}x**" in text
    from gripbench.report.sections.speed import fingers_ratios

    by_m = fingers_ratios(pd.read_csv(tmp_path / "speed_fingers.csv"))
    for r in by_m[by_m.m == by_m.m.max()].itertuples():
        assert values[f"{r.mode}_ratio_m{r.m}"] == pytest.approx(r.ratio, rel=1e-12)
    routes = pd.read_csv(tmp_path / "route_costs.csv")
    assert values["auto_over_exact_max"] == pytest.approx(routes.auto_over_exact.max())
    assert values["cases"] == len(routes) and "## The fast backend's routes" in text
    smooth = pd.read_csv(tmp_path / "fig3_smoothness.csv")
    lp = smooth[(smooth.model == "linear") & (smooth.formulation == "polar_lp")].iloc[0]
    assert values["linear_lp_step"] == pytest.approx(lp.largest_step_N, rel=1e-12)
    forces = pd.read_csv(tmp_path / "fig3_forces.csv")
    assert set(forces.formulation) == {"polar_lp", "socp"}
    # every finding is short, the claims carry a verdict, the long tables are in the appendix
    from gripbench.report.findings import MAX_WORDS, findings, word_count
    from gripbench.report.study import read_tables

    manifest = read_manifest(tmp_path)
    found = findings({n: read_tables(tmp_path, n, manifest) for n in manifest["studies"]})
    assert all(word_count(f.measured) <= MAX_WORDS for f in found), [
        (f.claim, word_count(f.measured)) for f in found if word_count(f.measured) > MAX_WORDS]
    table = pd.read_csv(tmp_path / "findings.csv")
    assert {"kind", "quote", "where", "verdict", "source"} <= set(table.columns)
    assert set(table["kind"]) == {"claim", "observation"}
    assert text.index("## Findings") < text.index("## Assumptions") < text.index(
        "## Foundation facts") < text.index("## Appendix: long tables")
    assert "| w1.1 |" in text.split("## Appendix: long tables", 1)[1]  # primitive wrenches
    assert "Paper:" not in text


def test_the_assumptions_state_the_recorded_load_and_compare_ignores_it():
    from gripbench.harness.environment import environment, environment_differences
    from gripbench.report.front import assumptions

    env = environment()
    text = assumptions({"environment": {**env, "load_average": "1.50, 0.75, 0.25"}})
    assert "load average 1.50, 0.75, 0.25 (1, 5, 15 min)" in text
    assert "load average not recorded" in assumptions({"environment": {}})
    other = {**env, "load_average": "9.00, 9.00, 9.00", "date": "another day"}
    assert environment_differences(env, other) == []
