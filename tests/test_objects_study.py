"""The "Real objects" study: its tables, section and Findings, and its skip without the extra."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from gripbench.report.sections.real_objects import (
    HEADING,
    error_table,
    real_objects_findings,
    refusal_table,
    render_real_objects,
)
from gripbench.studies import real_objects

pytest.importorskip("trimesh")


@pytest.fixture(scope="module")
def tables():
    cfg = real_objects.config(True)
    cfg["n_objects"] = 2
    cfg["timing"]["m"] = [3]
    cfg["epsilon"]["n_grasps"] = 3
    return real_objects.run(cfg)


@pytest.mark.slow
def test_the_study_returns_its_tables(tables):
    assert set(tables) == {"real_objects_catalogue", "real_objects_rows",
                           "real_objects_epsilon", "real_objects_timing",
                           "real_objects_grasps"}
    rows = tables["real_objects_rows"]
    assert set(rows["scenario"]) == {"objects", "random"}
    lp = rows[(rows["method"] == "polar_lp/highs") & rows["found"].astype(bool)]
    assert (lp["rel_error"] >= -1e-7).all()  # inscribed cones: never below the exact optimum
    timing = tables["real_objects_timing"]
    assert set(timing["method"]) == {"polar_lp/fast", "socp/batch", "socp/clarabel"}
    # timed like the speed study: every wrench found in every round, the solver's own
    # share of each path's wall time within it
    assert (timing["wrenches"] == real_objects.config(True)["timing"]["n_wrenches"]).all()
    assert ((timing["solver_s"] > 0) & (timing["solver_s"] <= timing["median_s"])).all()


@pytest.mark.slow
def test_section_and_findings_come_from_the_stored_tables(tables, tmp_path):
    from gripbench.harness.tables import read_table, write_table
    from gripbench.report.study import RenderContext

    for name, frame in tables.items():
        write_table(tmp_path, name, frame)
    stored = {name: read_table(tmp_path, name) for name in tables}
    text = render_real_objects(stored, RenderContext(tmp_path, tmp_path, {}))
    assert text.startswith(f"## {HEADING}")
    assert "ratio_of_medians" in text and "kendall_tau" in text
    found = real_objects_findings({"real_objects": stored})
    assert found and all(f.kind == "observation" and not f.quote and not f.verdict
                         and f.source for f in found)
    err = error_table(stored["real_objects_rows"])
    ell = err[err["model"] == "elliptical"].sort_values(["J", "K"])
    first = next(f for f in found if "real meshes" in f.claim)
    coarse = ell["ratio_of_medians"].iloc[0]
    assert first.values["real_objects_coarse_ratio"] == pytest.approx(coarse)
    gb_found = [f.claim for f in __import__("gripbench.report.findings", fromlist=["x"])
                .findings({"real_objects": stored})]
    assert first.claim in gb_found


def test_refusals_count_exact_yes_linearized_no():
    rows = pd.DataFrame({
        "scenario": ["objects"] * 4, "case": ["a", "a", "b", "b"],
        "model": ["linear"] * 4, "J": [4, 4, 4, 4], "K": [1, 1, 1, 1],
        "method": ["polar_lp/highs"] * 4, "fc_linearized": [0.0, 0.0, 1.0, 1.0],
        "fc_exact": [1.0] * 4, "wrench": [0, 1, 0, 1]})
    table = refusal_table(rows)
    assert table[["refused", "evaluations"]].values.tolist() == [[1, 2]]


def test_a_skipped_study_renders_one_line():
    reason = 'skipped: trimesh is not installed (pip install "gripbench[objects]")'
    text = render_real_objects({"real_objects_skipped": pd.DataFrame({"reason": [reason]})},
                               None)
    assert text.splitlines()[-1] == reason
    assert real_objects_findings({"real_objects": {"real_objects_skipped": None}}) == []


def test_set_n_objects_reaches_the_config_and_rejects_nonsense():
    try:
        real_objects.set_n_objects(150)
        assert real_objects.config(False)["n_objects"] == 150
    finally:
        real_objects.set_n_objects(None)
    assert real_objects.config(False)["n_objects"] == 20
    with pytest.raises(gb.InputError):
        real_objects.set_n_objects(0)


@pytest.mark.slow
def test_cli_report_takes_objects(capsys):
    from gripbench.cli import main

    with pytest.raises(SystemExit):
        main(["report", "--objects", "many"])
    assert "--objects" in capsys.readouterr().err
    help_text = subprocess.run([sys.executable, "-m", "gripbench.cli", "report", "--help"],
                               capture_output=True, text=True, timeout=120).stdout
    assert "--objects N" in help_text


@pytest.mark.slow
def test_without_the_extra_the_report_header_says_the_study_was_skipped(tmp_path):
    code = textwrap.dedent(f"""
        import sys

        class Block:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("trimesh", "pybullet_data"):
                    raise ImportError("blocked: " + name)
                return None

        sys.meta_path.insert(0, Block())
        from gripbench.report import write_report
        write_report({str(tmp_path)!r}, quick=True, only=["real_objects"], progress=False)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert 'real_objects: skipped: trimesh is not installed' in proc.stdout
    report = (tmp_path / "report.md").read_text()
    header = report.split("## Findings")[0]
    assert "skipped: trimesh is not installed" in header
    assert f"## {HEADING}" in report


@pytest.mark.slow
def test_a_toml_sweep_runs_the_objects_scenario(tmp_path):
    from gripbench.harness.sweep import load_config, run_sweep

    path = tmp_path / "objects.toml"
    path.write_text(textwrap.dedent("""
        J = [8]
        K = [1]
        models = ["linear"]
        methods = ["polar_lp/highs", "socp/clarabel"]
        timing = false

        [[scenarios]]
        name = "objects"
        objects = ["duck"]
        m = [3]
        n_wrenches = 2
        closure = "linearized"
    """))
    rows = run_sweep(load_config(path), None, progress=False)
    assert set(rows["scenario"]) == {"objects"} and set(rows["case"]) == {"duck-m03-g000"}
    lp = rows[rows["method"] == "polar_lp/highs"]
    assert lp["found"].astype(bool).all() and (lp["rel_error"] >= -1e-7).all()


def _stored_tables():
    """Hand-made stored tables: 2 object grasps, 3 sphere grasps, one J and K."""
    cases = [("objects", "duck-m03-g000", 0.30), ("objects", "random-001-m03-g000", 0.50),
             ("random", "r0", 0.10), ("random", "r1", 0.20), ("random", "r2", 0.40)]
    rows = pd.DataFrame([{
        "scenario": s, "case": c, "model": "elliptical", "m": 3, "wrench": 0, "J": 8, "K": 2,
        "method": "polar_lp/highs", "found": True, "status": "optimal", "optimum": 1 + e,
        "exact_optimum": 1.0, "rel_error": e, "fc_linearized": 1.0, "fc_exact": 1.0}
        for s, c, e in cases])
    catalogue = pd.DataFrame({"object": ["duck", "random/001", "random/002"],
                              "mass_kg": [0.15, 0.12, np.nan],
                              "refused": ["", "", "not watertight"]})
    epsilon = pd.DataFrame({"object": "duck", "grasp": [0, 1, 2], "J": 8, "K": 2,
                            "linearized": [0.1, 0.2, 0.3], "exact": [0.2, 0.3, 0.5]})
    timing = pd.DataFrame({"object": "duck", "m": [3, 3], "J": 8, "K": 2,
                           "method": ["polar_lp/fast", "socp/batch"],
                           "median_s": [1e-4, 3e-4], "wrenches": 10})
    return {"real_objects_catalogue": catalogue, "real_objects_rows": rows,
            "real_objects_epsilon": epsilon, "real_objects_timing": timing}


@pytest.mark.slow
def test_section_counts_the_grasps_of_both_populations_and_findings_match_by_hand(tmp_path):
    from gripbench.report.study import RenderContext

    tables = _stored_tables()
    text = render_real_objects(tables, RenderContext(tmp_path, tmp_path, {}))
    assert "random-sphere grasps (3, beside 2 on the objects)" in text
    assert "2 of 3 catalogue objects loaded" in text
    found = {f.claim: f.values for f in real_objects_findings(
        {"real_objects": tables})}
    err = next(v for k, v in found.items() if "real meshes" in k)
    # medians by hand: objects (0.3, 0.5) -> 0.4, sphere (0.1, 0.2, 0.4) -> 0.2
    assert err["real_objects_coarse_objects_median"] == pytest.approx(0.4)
    assert err["real_objects_coarse_random_median"] == pytest.approx(0.2)
    assert err["real_objects_coarse_ratio"] == pytest.approx(2.0)
    eps = next(v for k, v in found.items() if "epsilon" in k)
    # errors 0.5, 1/3, 0.4: median 0.4; linearized and exact rank the grasps alike: tau 1
    assert eps["real_objects_coarse_median_error"] == pytest.approx(0.4)
    assert eps["real_objects_fine_tau"] == pytest.approx(1.0)
    speed = next(v for k, v in found.items() if "fastest exact path" in k)
    assert speed["real_objects_exact_over_fast_m3"] == pytest.approx(3.0)
