"""Commands that run one study store it as the report does: tables, LaTeX and the manifest."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from gripbench.cli import main
from gripbench.errors import GripbenchError
from gripbench.report import render_report, studies
from gripbench.report.study import StudyConflictError, read_manifest, run_study

GEOMETRY = {"J": [4, 8], "K": [1]}


def _entry(folder, name):
    return read_manifest(folder)["studies"][name]


def test_run_study_writes_the_tables_and_the_manifest_entry(tmp_path):
    tables = run_study("geometry", tmp_path, GEOMETRY)
    assert set(tables) == {"geometry"}
    stored = pd.read_csv(tmp_path / "geometry.csv")
    assert sorted(stored["J"].unique()) == [4, 8]
    assert (tmp_path / "geometry.tex").exists()
    entry = _entry(tmp_path, "geometry")
    assert entry["complete"] and entry["config"] == GEOMETRY and entry["tables"] == ["geometry"]
    assert "versions" in read_manifest(tmp_path)["environment"]


def test_run_study_keeps_the_same_config_and_refuses_another(tmp_path):
    run_study("geometry", tmp_path, GEOMETRY)
    stamp = (tmp_path / "geometry.csv").stat().st_mtime_ns
    kept = run_study("geometry", tmp_path, GEOMETRY)  # read back, not run again
    assert (tmp_path / "geometry.csv").stat().st_mtime_ns == stamp
    assert sorted(kept["geometry"]["J"].unique()) == [4, 8]
    with pytest.raises(StudyConflictError, match="another configuration"):
        run_study("geometry", tmp_path, {"J": [4], "K": [1]})
    assert (tmp_path / "geometry.csv").stat().st_mtime_ns == stamp
    run_study("geometry", tmp_path, {"J": [4], "K": [1]}, fresh=True)
    assert _entry(tmp_path, "geometry")["config"]["J"] == [4]


def test_run_study_names_the_studies_when_one_is_unknown(tmp_path):
    with pytest.raises(GripbenchError, match=r"no study named 'nope'; the studies: .*geometry"):
        run_study("nope", tmp_path, {})


def test_batch_speed_is_a_study_outside_the_whole_report():
    by_name = {s.name: s for s in studies()}
    assert not by_name["batch_speed"].in_report
    assert all(s.in_report for n, s in by_name.items() if n != "batch_speed")


def test_the_flask_command_stores_the_fig3_study(tmp_path, capsys):
    assert main(["flask", "--out", str(tmp_path), "--model", "linear", "--n-points", "8",
                 "--J", "6"]) == 0
    entry = _entry(tmp_path, "fig3")
    assert entry["config"] == {"models": ["linear"], "J": 6, "K": 1, "n_points": 8}
    assert set(entry["tables"]) == {"fig3_forces", "fig3_smoothness"}
    forces = pd.read_csv(tmp_path / "fig3_forces.csv")
    assert set(forces["model"]) == {"linear"} and set(forces["formulation"]) == {"polar_lp",
                                                                                 "socp"}
    assert (tmp_path / "flask_fig3_linear.png").stat().st_size > 1000
    assert "fig3_forces.csv" in capsys.readouterr().out
    # other settings into the same folder: refused, then replaced with --fresh
    assert main(["flask", "--out", str(tmp_path), "--model", "linear", "--n-points", "6"]) == 2
    assert "another configuration" in capsys.readouterr().err
    assert main(["flask", "--out", str(tmp_path), "--model", "linear", "--n-points", "6",
                 "--fresh"]) == 0
    assert _entry(tmp_path, "fig3")["config"]["n_points"] == 6


@pytest.mark.slow  # runs the study
def test_the_batch_speed_command_stores_its_table_and_the_report_renders_it(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["batch-speed", "--quick", "--sizes", "--wrenches", "6", "--out",
                 str(out)]) == 0
    printed = capsys.readouterr().out
    assert "flask-linear" in printed and "ratio" in printed
    entry = _entry(out, "batch_speed")
    assert entry["config"]["sizes"] == [] and entry["config"]["n_wrenches"] == 6
    table = pd.read_csv(out / "batch_speed.csv")
    assert set(table["case"]) == {"flask-linear", "flask-elliptical"}
    assert set(table["backend"]) == {"batch", "clarabel"}
    report = render_report(out, tmp_path / "r")
    text = report.read_text()
    assert "## The exact SOCP batched by its structure against Clarabel" in text


@pytest.mark.slow  # runs the study
def test_report_only_runs_a_study_outside_the_whole_report(tmp_path, monkeypatch):
    from gripbench.studies import batch_speed

    small = {"n_wrenches": 4, "sizes": [], "repeats": 1, "n_single": 2}
    monkeypatch.setattr(batch_speed, "config", lambda quick: small)
    assert main(["report", "--quick", "--only", "batch_speed", "--out", str(tmp_path),
                 "--no-progress"]) == 0
    assert list(read_manifest(tmp_path)["studies"]) == ["batch_speed"]
    assert _entry(tmp_path, "batch_speed")["config"] == small


@pytest.mark.slow  # runs the study
def test_the_speed_command_with_out_stores_the_speed_study(tmp_path, capsys):
    assert main(["speed", "--quick", "--n-points", "6", "--repeats", "1", "--model",
                 "linear", "--out", str(tmp_path)]) == 0
    entry = _entry(tmp_path, "speed")
    assert entry["config"]["models"] == ["linear"] and entry["config"]["n_points"] == 6
    assert set(entry["tables"]) == {"speed_flask", "speed_fingers", "speed_resolution",
                                    "speed_fits"}
    flask = pd.read_csv(tmp_path / "speed_flask.csv")
    assert {"formulation", "backend", "exact"} <= set(flask.columns)
    assert (tmp_path / "speed.md").exists() and (tmp_path / "speed_flask.png").exists()
    assert "ratio linear single" in capsys.readouterr().out
    text = render_report(tmp_path, tmp_path / "r").read_text()
    assert "## Speed: the linearized DFD against the exact SOCP" in text


@pytest.mark.slow  # runs the study
def test_the_matrix_command_stores_the_solver_matrix_study(tmp_path, capsys, monkeypatch):
    from gripbench.harness.tasks import Method
    from gripbench.studies import solver_matrix

    monkeypatch.setattr(solver_matrix, "matrix_entries", lambda: [
        Method("polar_lp", "highs", options=(("objective", "sum_normal"),))])
    assert main(["matrix", "--quick", "--J", "4", "--K", "1", "--out", str(tmp_path)]) == 0
    entry = _entry(tmp_path, "solver_matrix")
    assert entry["config"]["J"] == 4 and entry["config"]["kept"] == []
    assert set(entry["tables"]) == {"solver_matrix", "solver_matrix_split"}
    assert json.loads((tmp_path / "manifest.json").read_text())["studies"]["solver_matrix"][
        "complete"]
    assert (tmp_path / "solver_matrix.tex").exists()
    assert "written:" in capsys.readouterr().out
